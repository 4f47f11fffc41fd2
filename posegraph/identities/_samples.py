"""The sample batches every check of the identity sheet runs on.

Every batch includes the hard cases: rotation angles 0, 1e-12, 1e-8, near pi
(pi - 1e-6), zero and tiny vectors, translations up to |rho| = 10, parallel
vector pairs.  Twists are ``xi = [rho, phi]`` (translation first), points are
homogeneous ``p = [eps, eta]``.  Each helper draws from the generator it is
given, so a seed fixes the batch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

SPECIAL_ANGLES = (0.0, 1e-12, 1e-8, 1e-5, 1e-3, 0.1, 1.0, 2.0, 3.0, np.pi - 1e-3, np.pi - 1e-6)
SPECIAL_NORMS = (0.0, 1e-8, 1.0, 10.0)
N_RANDOM = 16


def _unit(rng: np.random.Generator, n: int, d: int = 3) -> np.ndarray:
    """n random unit vectors (n, d)."""
    v = rng.normal(size=(n, d))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@dataclass(frozen=True)
class _Twists:
    """Samples xi = [rho, phi] with phi = angle * axis."""

    angle: np.ndarray  # (n,)
    axis: np.ndarray  # (n, 3), unit, also where angle = 0
    rho: np.ndarray  # (n, 3)

    @property
    def phi(self) -> np.ndarray:
        """The rotation vectors (n, 3)."""
        return self.angle[:, None] * self.axis

    @property
    def xi(self) -> np.ndarray:
        """The twists [rho, phi] (n, 6)."""
        return np.concatenate([self.rho, self.phi], axis=-1)

    def __len__(self) -> int:
        return len(self.angle)


def _twists(rng: np.random.Generator) -> _Twists:
    """Every special angle with every special |rho|, then random angles in [0, pi) and |rho| in [0, 10)."""
    angle = np.concatenate([np.repeat(SPECIAL_ANGLES, len(SPECIAL_NORMS)), rng.uniform(0.0, np.pi, N_RANDOM)])
    norm = np.concatenate([np.tile(SPECIAL_NORMS, len(SPECIAL_ANGLES)), rng.uniform(0.0, 10.0, N_RANDOM)])
    n = len(angle)
    return _Twists(angle, _unit(rng, n), norm[:, None] * _unit(rng, n))


def _directions(rng: np.random.Generator) -> np.ndarray:
    """Base directions (n, 3) of the approximations about 0 (phi = h d): the sample rotation vectors."""
    return _twists(rng).phi


def _pairs3(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Vectors u, v (n, 3): all pairs of special norms, random norms up to 10, and parallel pairs."""
    m = np.asarray(SPECIAL_NORMS)
    nu = np.concatenate([np.repeat(m, len(m)), rng.uniform(0.0, 10.0, N_RANDOM)])
    nv = np.concatenate([np.tile(m, len(m)), rng.uniform(0.0, 10.0, N_RANDOM)])
    u = nu[:, None] * _unit(rng, len(nu))
    v = nv[:, None] * _unit(rng, len(nv))
    par = rng.uniform(0.5, 5.0, size=(4, 3))
    return np.concatenate([u, par]), np.concatenate([v, par * np.array([[-2.0], [0.5], [3.0], [1.0]])])


def _pairs6(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """x = [u, v], y (n, 6) with the norms of _pairs3 in both halves."""
    u1, v1 = _pairs3(rng)
    u2, v2 = _pairs3(rng)
    perm = rng.permutation(len(u2))
    return np.concatenate([u1, v1], axis=-1), np.concatenate([v2[perm], u2], axis=-1)


def _scalars(rng: np.random.Generator, n: int, special: Sequence[float], low: float, high: float) -> np.ndarray:
    """n scalars (n,): the special values, then uniform in [low, high), shuffled."""
    out = np.concatenate([np.asarray(special, dtype=float), rng.uniform(low, high, max(0, n - len(special)))])[:n]
    return rng.permutation(np.resize(out, n))


def _matrices3(rng: np.random.Generator, n: int) -> np.ndarray:
    """Arbitrary matrices W (n, 3, 3), scaled by 0, 1e-3, 1, 10 and random scales up to 10."""
    return _scalars(rng, n, (0.0, 1e-3, 1.0, 10.0), 0.0, 10.0)[:, None, None] * rng.normal(size=(n, 3, 3))


def _points(rng: np.random.Generator, n: int) -> np.ndarray:
    """Homogeneous points p = [eps, eta] (n, 4), |eps| up to 10, eta in {0, 1, -2.5, 0.3, random}."""
    eps = _scalars(rng, n, (0.0, 1.0, 10.0), 0.0, 10.0)[:, None] * _unit(rng, n)
    eta = _scalars(rng, n, (0.0, 1.0, -2.5, 0.3), -3.0, 3.0)
    return np.concatenate([eps, eta[:, None]], axis=-1)


def _alphas(rng: np.random.Generator, n: int) -> np.ndarray:
    """Interpolation fractions alpha (n,): 0, 1e-8, 0.25, 0.5, 1, -0.5, 1.5, then uniform in [0, 1)."""
    return _scalars(rng, n, (0.0, 1e-8, 0.25, 0.5, 1.0, -0.5, 1.5), 0.0, 1.0)
