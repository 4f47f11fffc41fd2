"""50-digit reference values of the SO(3)/SE(3) functions, from their series (needs mpmath).

Used by the accuracy tests and ``scripts/lie_accuracy.py`` as the judge of the
float64 closed forms.  Each function takes float64 inputs for one sample (no
batch axes), sums the defining series in 60-digit arithmetic until the terms
fall below 1e-60 of the result, and returns an ``mpmath.matrix``; ``to_numpy``
rounds it to float64.  Inverses are exact matrix inverses at that precision.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = [
    "DIGITS",
    "so3_exp",
    "so3_left_jacobian",
    "so3_left_jacobian_inv",
    "so3_interp_jacobian",
    "se3_exp",
    "se3_adjoint",
    "se3_left_jacobian",
    "se3_left_jacobian_inv",
    "se3_q_matrix",
    "se3_interp_jacobian",
    "to_numpy",
    "relative_error",
]

try:
    import mpmath as mp
except ImportError as exc:  # pragma: no cover
    raise ImportError("posegraph.lie.reference needs mpmath: pip install 'posegraph[test]'") from exc

DIGITS = 60
_EPS_EXP = -65


def _mp_hat(u) -> mp.matrix:
    x, y, z = (mp.mpf(float(v)) for v in u)
    return mp.matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])


def _norm(m: mp.matrix) -> mp.mpf:
    return mp.sqrt(sum(abs(m[i, j]) ** 2 for i in range(m.rows) for j in range(m.cols)))


def _sum(term: Callable[[int], mp.matrix]) -> mp.matrix:
    total = term(0)
    n = 1
    quiet = 0
    while True:
        t = term(n)
        total += t
        small = _norm(t) <= mp.mpf(10) ** _EPS_EXP * max(1, _norm(total))
        quiet = quiet + 1 if small else 0
        if quiet >= 3:  # three negligible terms in a row (odd/even powers can vanish)
            return total
        n += 1


class _Powers:
    """Powers of (s phi)^ and the upper-right blocks U_n of (s xi^curly)^n, computed once."""

    def __init__(self, xi, scale: float = 1.0) -> None:
        s = mp.mpf(float(scale))
        self.p = s * _mp_hat(xi[3:])
        self.r = s * _mp_hat(xi[:3])
        self.phi = [mp.eye(3)]
        self.u = [mp.zeros(3, 3)]

    def get(self, n: int) -> tuple[mp.matrix, mp.matrix]:
        while len(self.phi) <= n:
            # (xi^curly)^n = [[P^n, U_n], [0, P^n]],  U_n = P U_{n-1} + R P^{n-1}
            self.u.append(self.p * self.u[-1] + self.r * self.phi[-1])
            self.phi.append(self.p * self.phi[-1])
        return self.phi[n], self.u[n]


def _rotation_series(phi, shift: int, scale: float = 1.0) -> mp.matrix:
    """sum ((s phi)^)^n / (n + shift)!."""
    pw = _Powers(np.r_[0.0, 0.0, 0.0, phi], scale)
    return _sum(lambda n: pw.get(n)[0] / mp.factorial(n + shift))


def _blocks(a, b, c) -> mp.matrix:
    out = mp.zeros(6, 6)
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, j]
            out[i, j + 3] = b[i, j]
            out[i + 3, j + 3] = c[i, j]
    return out


def so3_exp(phi) -> mp.matrix:
    """C = sum (phi^)^n / n!."""
    with mp.workdps(DIGITS):
        return _rotation_series(phi, 0)


def so3_left_jacobian(phi) -> mp.matrix:
    """J = sum (phi^)^n / (n + 1)!."""
    with mp.workdps(DIGITS):
        return _rotation_series(phi, 1)


def so3_left_jacobian_inv(phi) -> mp.matrix:
    with mp.workdps(DIGITS):
        return mp.inverse(so3_left_jacobian(phi))


def so3_interp_jacobian(alpha: float, phi) -> mp.matrix:
    """A(alpha, phi) = alpha J(alpha phi) J(phi)^-1."""
    with mp.workdps(DIGITS):
        return mp.mpf(float(alpha)) * _rotation_series(phi, 1, alpha) * so3_left_jacobian_inv(phi)


def _se3_series(xi, shift: int, scale: float = 1.0) -> mp.matrix:
    """sum (s xi^curly)^n / (n + shift)! as a 6x6 matrix."""
    pw = _Powers(xi, scale)

    def term(n: int) -> mp.matrix:
        p, u = pw.get(n)
        return _blocks(p, u, p) / mp.factorial(n + shift)

    return _sum(term)


def se3_exp(xi) -> mp.matrix:
    """T = exp(xi^) as 4x4: sum (xi^)^n / n! in 4x4 form, [[C, J rho], [0, 1]]."""
    with mp.workdps(DIGITS):
        x = mp.zeros(4, 4)
        p = _mp_hat(xi[3:])
        for i in range(3):
            for j in range(3):
                x[i, j] = p[i, j]
            x[i, 3] = mp.mpf(float(xi[i]))
        power = [mp.eye(4)]

        def term(n: int) -> mp.matrix:
            while len(power) <= n:
                power.append(power[-1] * x)
            return power[n] / mp.factorial(n)

        return _sum(term)


def se3_adjoint(xi) -> mp.matrix:
    """Ad(exp(xi^)) = exp(xi^curly) = sum (xi^curly)^n / n!."""
    with mp.workdps(DIGITS):
        return _se3_series(xi, 0)


def se3_left_jacobian(xi) -> mp.matrix:
    """J(xi) = sum (xi^curly)^n / (n + 1)!."""
    with mp.workdps(DIGITS):
        return _se3_series(xi, 1)


def se3_left_jacobian_inv(xi) -> mp.matrix:
    with mp.workdps(DIGITS):
        return mp.inverse(se3_left_jacobian(xi))


def se3_q_matrix(xi) -> mp.matrix:
    """The upper-right 3x3 block of J(xi)."""
    with mp.workdps(DIGITS):
        j = se3_left_jacobian(xi)
        return j[0:3, 3:6]


def se3_interp_jacobian(alpha: float, xi) -> mp.matrix:
    """A(alpha, xi) = alpha J(alpha xi) J(xi)^-1."""
    with mp.workdps(DIGITS):
        a = mp.mpf(float(alpha))
        return a * _se3_series(xi, 1, scale=alpha) * se3_left_jacobian_inv(xi)


def to_numpy(m: mp.matrix) -> np.ndarray:
    """Round an mpmath matrix to a float64 array."""
    return np.array([[float(m[i, j]) for j in range(m.cols)] for i in range(m.rows)])


def relative_error(value: np.ndarray, reference: mp.matrix) -> float:
    """||value - reference||_F / max(1, ||reference||_F), computed in extended precision."""
    with mp.workdps(DIGITS):
        diff = mp.matrix(value.tolist()) - reference
        return float(_norm(diff) / max(mp.mpf(1), _norm(reference)))
