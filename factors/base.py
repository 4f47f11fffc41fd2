"""What every batched factor set shares: whitening, robust weights, cost, subsets.

A factor set holds ``m`` factors of one kind as arrays with a leading axis of
length ``m``.  Each factor touches ``k`` poses, ``keys`` of shape ``(m, k)``
(indices into a pose array ``(n, 4, 4)``).  A subclass implements ``_local``:
from the touched poses ``(m, k, 4, 4)``, the residual ``e`` (m, 6) in the
sheet's order and, on request, its Jacobians ``(m, k, 6, 6)`` with respect to
left perturbations ``T <- exp(d^) T`` of each touched pose.  Everything else
(whitening by the square-root information, robust reweighting, the cost in
GTSAM's convention, slicing, change of world frame) is here, once; the GTSAM
adapter is ``posegraph.bridge.custom_factors``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from .jacobians import check_mode
from .loss import RobustLoss

__all__ = ["Linearization", "FactorSet", "indices", "scalars"]


@dataclass(frozen=True)
class Linearization:
    """A factor set linearised at some poses, whitened and robust-weighted.

    Attributes:
        keys: (m, k) pose indices.
        residual: (m, 6) whitened residual ``sqrt(w) R e``.
        jacobians: (m, k, 6, 6) whitened Jacobians ``sqrt(w) R H`` (left chart).
        cost: (m,) cost of each factor, ``loss(|R e|)`` or ``|R e|^2 / 2``.
    """

    keys: np.ndarray
    residual: np.ndarray
    jacobians: np.ndarray
    cost: np.ndarray


def _as_matrices(name: str, value, m: int | None, shape: tuple[int, ...]) -> np.ndarray:
    value = np.asarray(value, dtype=float)
    if value.ndim != len(shape) + 1 or value.shape[1:] != shape or (m is not None and value.shape[0] != m):
        want = ("m" if m is None else str(m),) + tuple(str(s) for s in shape)
        raise ValueError(f"{name} must have shape ({', '.join(want)}), got {value.shape}")
    return value


@dataclass(frozen=True, kw_only=True)
class FactorSet:
    """Base of the batched factor sets; see the module docstring."""

    measured: np.ndarray
    sqrt_information: np.ndarray
    loss: RobustLoss | None = None
    jacobian: str = "exact"  # or "identity", "first-order": see factors.jacobians

    absolute = False  # True where ``measured`` is a pose in the world frame (priors, interpolation)
    opposite_slots = False  # True where the Jacobians of slot 0 are those of slot 1 negated (between factors)

    def __post_init__(self) -> None:
        check_mode(self.jacobian)
        m = np.asarray(self.measured).shape[0] if np.ndim(self.measured) == 3 else None
        object.__setattr__(self, "measured", _as_matrices("measured", self.measured, None, (4, 4)))
        object.__setattr__(self, "sqrt_information", _as_matrices("sqrt_information", self.sqrt_information, m, (6, 6)))

    # -- to implement -------------------------------------------------------
    @property
    def keys(self) -> np.ndarray:
        """(m, k) pose indices."""
        raise NotImplementedError

    def _local(
        self, poses: np.ndarray, jacobians: bool, e: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """From the touched poses (m, k, 4, 4): e (m, 6) and, if asked, H (m, k, 6, 6), a new array
        (``linearize`` whitens it in place).  ``e`` given: the residual ``residuals`` returned at these
        poses, which the Jacobians may reuse instead of computing it again (returned as it is)."""
        raise NotImplementedError

    # -- shared -------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.measured.shape[0])

    def _touched(self, poses: np.ndarray) -> np.ndarray:
        poses = np.asarray(poses, dtype=float)
        if poses.ndim != 3 or poses.shape[1:] != (4, 4):
            raise ValueError(f"poses must have shape (n, 4, 4), got {poses.shape}")
        return poses[self.keys]

    def residuals(self, poses: np.ndarray) -> np.ndarray:
        """Unwhitened residuals e (m, 6) in the sheet's order, at poses (n, 4, 4)."""
        return self._local(self._touched(poses), jacobians=False)[0]

    def jacobians(self, poses: np.ndarray, e: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Unwhitened residuals e (m, 6) and left-chart Jacobians H (m, k, 6, 6); ``e`` given: the
        ``residuals`` at these poses (reused where the Jacobians allow)."""
        e, h = self._local(self._touched(poses), jacobians=True, e=e)
        return e, h

    def _whiten(self, e: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
        r = np.einsum("mij,mj->mi", self.sqrt_information, e)
        s2 = np.einsum("mi,mi->m", r, r)
        if self.loss is None:
            return r, 0.5 * s2, None
        s = np.sqrt(s2)
        return r, self.loss.loss(s), np.sqrt(self.loss.weight(s))

    def costs(self, poses: np.ndarray) -> np.ndarray:
        """Cost of each factor (m,): ``|R e|^2 / 2`` or the robust ``loss(|R e|)``."""
        return self.costs_of(self.residuals(poses))

    def costs_of(self, e: np.ndarray) -> np.ndarray:
        """``costs`` from the unwhitened residuals e (m, 6) that ``residuals`` returned."""
        return self._whiten(e)[1]

    def cost(self, poses: np.ndarray) -> float:
        """Total cost in GTSAM's convention."""
        return float(np.sum(self.costs(poses)))

    def linearize(self, poses: np.ndarray, e: np.ndarray | None = None) -> Linearization:
        """Whitened, robust-weighted residuals and Jacobians at poses (n, 4, 4); ``e`` given: the
        ``residuals`` at these poses (reused where the Jacobians allow: the same numbers, less work)."""
        e, h = self.jacobians(poses, e)
        r, cost, sqrt_w = self._whiten(e)
        if self.opposite_slots:  # R (-H) is -(R H) to the bit: one product
            np.matmul(self.sqrt_information, h[:, 1], out=h[:, 1])
            np.negative(h[:, 1], out=h[:, 0])
        else:
            for s in range(h.shape[1]):  # R H in place, one pose's slot at a time (no second (m, k, 6, 6) array)
                np.matmul(self.sqrt_information, h[:, s], out=h[:, s])
        if sqrt_w is not None:
            r = sqrt_w[:, None] * r
            h *= sqrt_w[:, None, None, None]
        return Linearization(self.keys, r, h, cost)

    def reframed(self, w_inv: np.ndarray) -> FactorSet:
        """The same factors for poses given in another world frame, ``T' = W^-1 T`` (w_inv: (4, 4)).

        Relative measurements do not change; absolute ones become ``W^-1 Z``.  Every
        residual is unchanged: ``(W^-1 Z)^-1 W^-1 T = Z^-1 T``.
        """
        if not self.absolute:
            return self
        return dataclasses.replace(self, measured=np.asarray(w_inv, dtype=float) @ self.measured)

    def take(self, index) -> FactorSet:
        """The factors at ``index`` (an index array, a mask or a slice), as a set of the same kind."""
        changes = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, np.ndarray) and value.ndim >= 1 and value.shape[0] == len(self):
                changes[f.name] = value[index]
        return dataclasses.replace(self, **changes)


def indices(name: str, value, m: int) -> np.ndarray:
    """Validate a (m,) array of non-negative pose indices."""
    value = np.asarray(value)
    if value.shape != (m,) or not np.issubdtype(value.dtype, np.integer):
        raise ValueError(f"{name} must be an integer array of shape ({m},), got {value.dtype} {value.shape}")
    if m and value.min() < 0:
        raise ValueError(f"{name} holds a negative pose index")
    return value.astype(np.intp, copy=False)


def scalars(name: str, value, m: int) -> np.ndarray:
    """Validate a (m,) float array (broadcasting a scalar)."""
    value = np.broadcast_to(np.asarray(value, dtype=float), (m,)).copy()
    if not np.all(np.isfinite(value)):
        raise ValueError(f"{name} must be finite")
    return value
