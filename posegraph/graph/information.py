"""Information matrices as files give them: diagnose and repair the ones that are not positive definite.

Real g2o files carry broken information (SE-Sync's cubicle.g2o: 5,021 of 16,869
matrices indefinite, from cross terms at (z, roll) and (z, pitch)).  How a
broken matrix is read is a choice, ``mode``, one of ``MODES``:

- ``strict``: refuse the graph (``InputError``: the count, the first lines, the likely cause).
- ``clip`` (the default): every matrix whose smallest eigenvalue is below
  ``FLOOR * lambda_max`` is replaced by its eigen-decomposition with each such
  eigenvalue raised to ``FLOOR * lambda_max``: the nearest symmetric matrix in
  the Frobenius norm with that eigenvalue floor.  Other matrices are untouched.
- ``block-diagonal``: every matrix loses its translation-rotation cross terms
  (SE-Sync's reading of the two diagonal blocks); a block still not positive
  definite is then clipped as above.
- ``isotropic``: SE-Sync's reading, for every edge: translation precision
  ``d / trace(inv(I_tt))`` times the identity, rotation precision
  ``r / trace(inv(I_rr))`` times the identity (``d, r`` = 3, 3 in 3D; 2, 1 in
  2D), cross terms dropped; a block that is not positive definite is clipped first.

A matrix with no positive eigenvalue carries no information and is refused in
every mode.  Matrices are in the sheet's order (``[rho, phi]``: x, y, z, roll,
pitch, yaw in 3D; x, y, theta in 2D), shape ``(m, k, k)``, symmetric.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "MODES",
    "FLOOR",
    "AXES",
    "Diagnosis",
    "diagnose",
    "clip",
    "block_diagonal",
    "isotropic",
    "repair",
    "cross_term_causes",
]

MODES = ("clip", "strict", "block-diagonal", "isotropic")
FLOOR = 1e-9
"""Eigenvalues below ``FLOOR * lambda_max`` are raised to it by ``clip``."""
AXES = {3: ("x", "y", "z", "roll", "pitch", "yaw"), 2: ("x", "y", "theta")}


@dataclass(frozen=True)
class Diagnosis:
    """What is wrong with a stack of information matrices (edge indices into the stack).

    Attributes:
        indefinite: (a,) matrices with a negative eigenvalue below ``-FLOOR * lambda_max``.
        singular: (b,) matrices positive semi-definite but with an eigenvalue within the floor
            (zero or nearly: ``|lambda_min| < FLOOR * lambda_max``).
        empty: (c,) matrices with no positive eigenvalue (no information at all).
        lambda_min, lambda_max: (m,) their extreme eigenvalues.
    """

    indefinite: np.ndarray
    singular: np.ndarray
    empty: np.ndarray
    lambda_min: np.ndarray
    lambda_max: np.ndarray

    @property
    def broken(self) -> np.ndarray:
        """Indices of every matrix ``clip`` changes (indefinite or singular), sorted."""
        return np.union1d(self.indefinite, self.singular)

    @property
    def ok(self) -> bool:
        return not (self.indefinite.size or self.singular.size or self.empty.size)


def _symmetric(information: np.ndarray) -> np.ndarray:
    information = np.asarray(information, dtype=float)
    return 0.5 * (information + np.swapaxes(information, -1, -2))


def diagnose(information: np.ndarray) -> Diagnosis:
    """Classify each matrix of ``information`` (m, k, k) by its eigenvalues (batched ``eigvalsh``)."""
    lam = np.linalg.eigvalsh(_symmetric(information)) if len(information) else np.zeros((0, 1))
    low, high = lam[:, 0], lam[:, -1]
    empty = ~(high > 0)
    floor = FLOOR * np.where(empty, 0.0, high)
    indefinite = ~empty & (low < -floor)
    singular = ~empty & ~indefinite & (low < floor)
    return Diagnosis(
        np.flatnonzero(indefinite), np.flatnonzero(singular), np.flatnonzero(empty), low.copy(), high.copy()
    )


def clip(information: np.ndarray) -> np.ndarray:
    """Each matrix (m, k, k) with an eigenvalue below ``FLOOR * lambda_max`` rebuilt with those raised
    to it (``V max(Lambda, floor) V^T``); the others returned as given (bit for bit)."""
    out = np.array(information, dtype=float)
    if not len(out):
        return out
    lam, vec = np.linalg.eigh(_symmetric(out))
    floor = FLOOR * lam[:, -1:]
    change = (lam[:, 0] < floor[:, 0]) & (lam[:, -1] > 0)
    if change.any():
        raised = np.maximum(lam[change], floor[change])
        v = vec[change]
        out[change] = (v * raised[:, None, :]) @ np.swapaxes(v, -1, -2)
    return out


def _split(k: int) -> int:
    """Size of the translation block of a k x k information matrix."""
    return 3 if k == 6 else 2


def block_diagonal(information: np.ndarray) -> np.ndarray:
    """The translation and rotation blocks of each matrix (m, k, k), cross terms dropped, each block clipped."""
    info = np.asarray(information, dtype=float)
    d = _split(info.shape[-1])
    out = np.zeros_like(info)
    out[:, :d, :d] = clip(info[:, :d, :d])
    out[:, d:, d:] = clip(info[:, d:, d:])
    return out


def isotropic(information: np.ndarray) -> np.ndarray:
    """SE-Sync's isotropic reading of each matrix (m, k, k): ``n / trace(inv(block))`` times the
    identity for the translation block (n = its size) and the rotation block, no cross terms."""
    blocks = block_diagonal(information)
    d = _split(blocks.shape[-1])
    out = np.zeros_like(blocks)
    for lo, hi in ((0, d), (d, blocks.shape[-1])):
        n = hi - lo
        precision = n / np.trace(np.linalg.inv(blocks[:, lo:hi, lo:hi]), axis1=1, axis2=2)
        out[:, lo:hi, lo:hi] = precision[:, None, None] * np.eye(n)
    return out


def repair(information: np.ndarray, mode: str = "clip") -> tuple[np.ndarray, np.ndarray]:
    """(the information as ``mode`` reads it (m, k, k), indices of the matrices it changed).

    ``strict`` changes nothing (the caller refuses a graph whose diagnosis is not ok);
    ``isotropic`` and ``block-diagonal`` change every matrix that has cross terms or unequal
    diagonal entries, ``clip`` only the broken ones.
    """
    if mode not in MODES:
        raise ValueError(f"information mode {mode!r} is unknown: expected one of {', '.join(MODES)}")
    info = np.asarray(information, dtype=float)
    if mode == "strict":
        return info, np.zeros(0, dtype=np.intp)
    out = {"clip": clip, "block-diagonal": block_diagonal, "isotropic": isotropic}[mode](info)
    changed = np.flatnonzero(np.any(out != info, axis=(1, 2))) if len(info) else np.zeros(0, dtype=np.intp)
    return out, changed


def cross_term_causes(information: np.ndarray, most: int = 3) -> list[tuple[str, str]]:
    """The coordinate pairs most often to blame in indefinite matrices (m, k, k): the pairs (a, b)
    whose 2x2 principal minor ``I_aa I_bb - I_ab^2`` is negative, most common first."""
    info = _symmetric(information)
    if not len(info):
        return []
    axes = AXES[3 if info.shape[-1] == 6 else 2]
    diag = np.diagonal(info, axis1=1, axis2=2)
    minors = diag[:, :, None] * diag[:, None, :] - info**2
    a, b = np.triu_indices(info.shape[-1], 1)
    counts = np.sum(minors[:, a, b] < 0, axis=0)
    order = [p for p in np.argsort(-counts, kind="stable") if counts[p]][:most]
    return [(axes[a[p]], axes[b[p]]) for p in order]
