"""Helpers shared by the test files: ``from helpers import ...`` (pytest puts tests/ on sys.path).

Random test data, the numerical judge of the factors' Jacobians in a chart (the differencing
itself is the library's ``posegraph.lie.numerical.numerical_jacobian``), GTSAM interop and
reading with the ``InputWarning``s silenced.  GTSAM is imported by the functions that need it,
so that numpy-only test files do not load it.
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from posegraph.errors import InputWarning
from posegraph.lie import se3
from posegraph.lie.numerical import numerical_jacobian

# Analytic factor Jacobians against numerical ones (five-point differences, h = 1e-4: their own
# error is ~1e-12 times the scale of the residual); the bound is the one the three-point h = 1e-6
# differences needed before, kept.
JAC_TOL = 2e-7


# ------------------------------------------------------------- random data ---


def unit(rng: np.random.Generator, m: int) -> np.ndarray:
    """m random unit vectors (m, 3)."""
    v = rng.normal(size=(m, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def twists(rng: np.random.Generator, m: int, angles, rho_scale: float = 2.0) -> np.ndarray:
    """m twists [rho, phi] (m, 6): normal translations of scale rho_scale, rotations of the given angles."""
    angles = np.broadcast_to(np.asarray(angles, dtype=float), (m,))
    return np.concatenate([rng.normal(scale=rho_scale, size=(m, 3)), angles[:, None] * unit(rng, m)], axis=1)


def random_poses(rng: np.random.Generator, m: int) -> np.ndarray:
    """m poses (m, 4, 4) anywhere: rotations of any angle, translations of scale 5."""
    return se3.exp(twists(rng, m, rng.uniform(0, np.pi, m), rho_scale=5.0))


# ---------------------------------------------- numerical Jacobians in a chart ---


def perturbed(poses: np.ndarray, d: np.ndarray, side: str = "left") -> np.ndarray:
    """exp(d^) T (left) or T exp(d^) (right) of poses (..., 4, 4)."""
    if side not in ("left", "right"):
        raise ValueError(f"side must be 'left' or 'right', got {side!r}")
    step = se3.exp(d)
    return step @ poses if side == "left" else poses @ step


def numerical_factor_jacobians(factors, touched: np.ndarray, side: str = "left") -> np.ndarray:
    """Numerical Jacobians (m, k, 6, 6) of a factor set's residuals e (m, 6) with respect to the
    perturbation exp(d^) T (left) or T exp(d^) (right) of each touched slot (m, k, 4, 4)."""

    def residual(poses: np.ndarray) -> np.ndarray:
        return factors._local(poses, jacobians=False)[0]

    def slot(s: int) -> np.ndarray:
        def moved(d: np.ndarray) -> np.ndarray:
            poses = touched.copy()
            poses[:, s] = perturbed(touched[:, s], d, side)
            return residual(poses)

        return numerical_jacobian(moved, np.zeros(6))  # the same d on every factor: (m, 6, 6)

    return np.stack([slot(s) for s in range(touched.shape[1])], axis=1)


# ------------------------------------------------------------------- GTSAM ---


def gtsam_values(poses: np.ndarray):
    """gtsam.Values with Pose3 k = poses[k]."""
    import gtsam

    values = gtsam.Values()
    for k, t in enumerate(poses):
        values.insert(k, gtsam.Pose3(t))
    return values


def gtsam_poses(values, n: int) -> np.ndarray:
    """The Pose3 of keys 0..n-1 as (n, 4, 4)."""
    return np.stack([values.atPose3(k).matrix() for k in range(n)])


def numerical_gtsam_jacobian(factor, values, key: int) -> np.ndarray:
    """Numerical Jacobian of a GTSAM factor's whitened error under GTSAM's retract of one key."""
    import gtsam

    base = values.atPose3(key)

    def error(d: np.ndarray) -> np.ndarray:
        moved = gtsam.Values(values)
        moved.update(key, base.retract(d))
        return factor.whitenedError(moved)

    return numerical_jacobian(error, np.zeros(6))


def adapter_jacobians(factor, values, keys) -> tuple[dict[int, np.ndarray], np.ndarray]:
    """Whitened A per key and b of one CustomFactor linearised by GTSAM."""
    jf = factor.linearize(values)
    a = np.array(jf.getA())  # a copy: getA is a view into jf
    order = list(jf.keys())
    return {k: a[:, 6 * order.index(k) : 6 * order.index(k) + 6] for k in keys}, np.array(jf.getb())


def check_adapter(factor_set, poses: np.ndarray, atol: float, scaled: bool = False) -> None:
    """The factor set's GTSAM adapter (posegraph.bridge.custom_factors): each factor's cost is the
    set's, b is minus the whitened error, and each key's block of A is the numerical Jacobian
    under GTSAM's retract, to atol (times max(1, |numerical|) if scaled)."""
    from posegraph.bridge import custom_factors

    values = gtsam_values(poses)
    costs = factor_set.costs(poses)
    for k, custom in enumerate(custom_factors(factor_set)):
        assert custom.error(values) == pytest.approx(costs[k], rel=1e-12)
        keys = list(dict.fromkeys(int(x) for x in factor_set.keys[k]))
        blocks, b = adapter_jacobians(custom, values, keys)
        np.testing.assert_allclose(-b, custom.whitenedError(values), atol=1e-12)
        for key in keys:
            num = numerical_gtsam_jacobian(custom, values, key)
            tol = atol * max(1.0, np.abs(num).max()) if scaled else atol
            np.testing.assert_allclose(blocks[key], num, atol=tol, rtol=0)


# ------------------------------------------------------------------ input ---


def quiet(fn, *args, **kwargs):
    """fn(*args, **kwargs) with posegraph's InputWarnings silenced."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", InputWarning)
        return fn(*args, **kwargs)


# -- the command line, in this process or through the entry point ------------------------------------

SCRIPT = Path(sys.executable).parent / "posegraph"
ENTRY = [str(SCRIPT)] if SCRIPT.exists() else [sys.executable, "-m", "posegraph"]


@dataclass(frozen=True)
class Outcome:
    """What a run of the command line left: its exit code and what it printed."""

    returncode: int
    stdout: str
    stderr: str


def cli(*args: str) -> Outcome:
    """Run ``posegraph ARGS`` in this process (argparse's exits included)."""
    from posegraph.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exc:  # argparse: --help, bad usage
            code = exc.code if isinstance(exc.code, int) else 2
    return Outcome(code, out.getvalue(), err.getvalue())


def entry(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    """Run ``posegraph ARGS`` through the installed entry point, in its own process."""
    return subprocess.run([*ENTRY, *args], capture_output=True, text=True, timeout=timeout, check=False)


def assert_one_line_error(proc: Outcome | subprocess.CompletedProcess, *fragments: str) -> None:
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    errors = [line for line in proc.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1, proc.stderr
    for fragment in fragments:
        assert fragment in errors[0], errors[0]
