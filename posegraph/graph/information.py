"""Information matrices as files give them: diagnose and repair the ones that are not positive definite.

Real g2o files carry broken information (SE-Sync's cubicle.g2o: 5,021 of 16,869
matrices indefinite, from cross terms at (z, roll) and (z, pitch)).  How a
broken matrix is read is a choice, ``mode``, one of ``MODES``:

- ``strict``: refuse the graph (``InputError``: the count, the first lines, the likely cause).
- ``clip`` (the default): every matrix that is not positive definite (its
  Cholesky factorisation, LAPACK's ``potrf`` through numpy, fails) is replaced
  by its eigen-decomposition with every eigenvalue below ``FLOOR * lambda_max``
  raised to ``FLOOR * lambda_max``, then symmetrised: the nearest symmetric
  matrix in the Frobenius norm with that eigenvalue floor.  Positive definite
  matrices are untouched, bit for bit, however ill-conditioned.
- ``block-diagonal``: every matrix loses its translation-rotation cross terms
  (SE-Sync's reading of the two diagonal blocks); a block still not positive
  definite is then clipped as above, and a block with no positive eigenvalue
  at all (nothing to clip) is refused.
- ``isotropic``: SE-Sync's reading, for every edge: translation precision
  ``d / trace(inv(I_tt))`` times the identity, rotation precision
  ``r / trace(inv(I_rr))`` times the identity (``d, r`` = 3, 3 in 3D; 2, 1 in
  2D), cross terms dropped; a block that is not positive definite is clipped first
  (refused, as above, when it has no positive eigenvalue).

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
    "check_mode",
    "cross_term_causes",
    "describe",
    "empty_blocks",
]

MODES = ("clip", "strict", "block-diagonal", "isotropic")
FLOOR = 1e-9
"""Eigenvalues below ``FLOOR * lambda_max`` are raised to it by ``clip``."""
AXES = {3: ("x", "y", "z", "roll", "pitch", "yaw"), 2: ("x", "y", "theta")}


@dataclass(frozen=True)
class Diagnosis:
    """What is wrong with a stack of information matrices (edge indices into the stack).

    Attributes:
        indefinite: (a,) broken matrices (not positive definite) with an eigenvalue below
            ``-FLOOR * lambda_max``.
        singular: (b,) the other broken matrices: positive semi-definite, or indefinite only by
            rounding (``|lambda_min| <= FLOOR * lambda_max``).
        empty: (c,) matrices with no positive eigenvalue (no information at all).
    """

    indefinite: np.ndarray
    singular: np.ndarray
    empty: np.ndarray

    @property
    def broken(self) -> np.ndarray:
        """Indices of every matrix ``clip`` changes (indefinite or singular), sorted."""
        return np.sort(np.concatenate([self.indefinite, self.singular]))  # disjoint

    @property
    def ok(self) -> bool:
        return not (self.indefinite.size or self.singular.size or self.empty.size)


def _symmetric(information: np.ndarray) -> np.ndarray:
    information = np.asarray(information, dtype=float)
    return 0.5 * (information + np.swapaxes(information, -1, -2))


def _surely_fine(information: np.ndarray) -> np.ndarray:
    """(m,) True where Gershgorin's discs prove ``lambda_min >= FLOOR * lambda_max`` (no eigenvalues
    needed: most files' matrices are diagonal or nearly)."""
    diag = np.diagonal(information, axis1=-2, axis2=-1)
    radius = np.abs(information).sum(axis=-1) - np.abs(diag)
    low = (diag - radius).min(axis=-1)
    return (low > 0) & (low >= FLOOR * (diag + radius).max(axis=-1))


def _cholesky_fails(information: np.ndarray) -> np.ndarray:
    """(m,) True where numpy's (LAPACK's) Cholesky factorisation fails: the matrix is not positive
    definite as the optimiser needs it (one batched call; one call a matrix only if that fails)."""
    try:
        np.linalg.cholesky(information)
        return np.zeros(len(information), dtype=bool)
    except np.linalg.LinAlgError:
        pass
    fails = np.zeros(len(information), dtype=bool)
    for r in range(len(information)):
        try:
            np.linalg.cholesky(information[r])
        except np.linalg.LinAlgError:
            fails[r] = True
    return fails


def diagnose(information: np.ndarray) -> Diagnosis:
    """Classify each matrix of ``information`` (m, k, k).  Broken: not positive definite, i.e. its
    Cholesky factorisation fails; of those, ``indefinite`` have an eigenvalue below
    ``-FLOOR * lambda_max``, ``empty`` no positive eigenvalue, ``singular`` the others.  Matrices that
    Gershgorin's discs prove positive definite are not factorised at all."""
    info = _symmetric(information)
    suspect = np.flatnonzero(~_surely_fine(info)) if len(info) else np.zeros(0, dtype=np.intp)
    lam = np.linalg.eigvalsh(info[suspect]) if suspect.size else np.zeros((0, 1))
    low, high = lam[:, 0], lam[:, -1]
    sure = low < 0  # a negative eigenvalue: no factorisation; the others are tried
    broken = sure.copy()
    broken[~sure] = _cholesky_fails(info[suspect[~sure]])
    empty = broken & ~(high > 0)
    indefinite = broken & ~empty & (low < -FLOOR * high)
    singular = broken & ~empty & ~indefinite
    return Diagnosis(suspect[indefinite], suspect[singular], suspect[empty])


def clip(information: np.ndarray, broken: np.ndarray | None = None) -> np.ndarray:
    """Each matrix (m, k, k) that is not positive definite (``diagnose``) rebuilt from its
    eigen-decomposition with every eigenvalue below ``FLOOR * lambda_max`` raised to it
    (``V max(Lambda, floor) V^T``, symmetrised); the others returned as given (bit for bit).
    ``broken``: their indices when the caller has diagnosed them already (``Diagnosis.broken``)."""
    out = np.array(information, dtype=float)
    if broken is not None:
        change = np.asarray(broken, dtype=np.intp)
    else:
        change = diagnose(out).broken if len(out) else np.zeros(0, dtype=np.intp)
    if not change.size:
        return out
    lam, vec = np.linalg.eigh(_symmetric(out[change]))
    raised = np.maximum(lam, FLOOR * lam[:, -1:])
    rebuilt = (vec * raised[:, None, :]) @ np.swapaxes(vec, -1, -2)
    out[change] = 0.5 * (rebuilt + np.swapaxes(rebuilt, -1, -2))  # symmetric to the last bit
    return out


def _split(k: int) -> int:
    """Size of the translation block of a k x k information matrix."""
    return 3 if k == 6 else 2


def empty_blocks(information: np.ndarray) -> np.ndarray:
    """(e,) indices of the matrices (m, k, k) whose translation or rotation block has no positive
    eigenvalue: ``block-diagonal`` and ``isotropic`` cannot read them (clip the whole matrix instead)."""
    info = _symmetric(information)
    if not len(info):
        return np.zeros(0, dtype=np.intp)
    d = _split(info.shape[-1])
    blocks = (info[:, :d, :d], info[:, d:, d:])
    empty = np.zeros(len(info), dtype=bool)
    for block in blocks:
        empty |= ~(np.linalg.eigvalsh(block)[:, -1] > 0)
    return np.flatnonzero(empty)


def block_diagonal(information: np.ndarray) -> np.ndarray:
    """The translation and rotation blocks of each matrix (m, k, k), cross terms dropped, each block clipped.
    ValueError for a block with no positive eigenvalue (``empty_blocks``): nothing to clip."""
    info = np.asarray(information, dtype=float)
    empty = empty_blocks(info)
    if empty.size:
        raise ValueError(f"matrix {int(empty[0])}: a diagonal block has no positive eigenvalue")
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


def check_mode(mode: str) -> str:
    """``mode`` if it is one of ``MODES``, else ValueError naming the parameter first."""
    if mode not in MODES:
        raise ValueError(f"information {mode!r} is unknown: expected one of {', '.join(MODES)}")
    return mode


def repair(
    information: np.ndarray, mode: str = "clip", broken: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(the information as ``mode`` reads it (m, k, k), indices of the matrices it changed).

    ``strict`` changes nothing (the caller refuses a graph whose diagnosis is not ok);
    ``isotropic`` and ``block-diagonal`` change every matrix that has cross terms or unequal
    diagonal entries, ``clip`` only the broken ones (``broken``: their indices, if known).
    """
    info = np.asarray(information, dtype=float)
    if check_mode(mode) == "strict":
        return info, np.zeros(0, dtype=np.intp)
    if mode == "clip":
        out = clip(info, broken)
    else:
        out = {"block-diagonal": block_diagonal, "isotropic": isotropic}[mode](info)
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


def describe(information: np.ndarray) -> str:
    """One line on a stack of information matrices (m, k, k): ``all positive definite``, or how many
    are indefinite (and the cross terms to blame), singular, or empty."""
    d = diagnose(information)
    if d.ok:
        return f"all {len(information)} positive definite"
    parts = []
    if d.indefinite.size:
        pairs = cross_term_causes(np.asarray(information)[d.indefinite])
        blame = f" (cross terms at {', '.join(f'({a}, {b})' for a, b in pairs)})" if pairs else ""
        parts.append(f"{d.indefinite.size} indefinite{blame}")
    if d.singular.size:
        parts.append(f"{d.singular.size} singular")
    if d.empty.size:
        parts.append(f"{d.empty.size} with no information")
    return f"{', '.join(parts)} of {len(information)}"
