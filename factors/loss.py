"""Robust losses on the whitened residual norm, applied as GTSAM's robust noise models do
(``posegraph.bridge.robust_estimator`` gives GTSAM's own).

For a factor with whitened residual ``r`` and ``s = |r|``, the cost is
``loss(s)`` (``s^2 / 2`` without a robust loss) and the linearised system is
scaled by ``sqrt(weight(s))`` (GTSAM's ``Robust::WhitenSystem``, block
reweighting), so that one Gauss-Newton step is one step of iteratively
reweighted least squares.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Huber", "Cauchy", "RobustLoss", "parse_loss"]


@dataclass(frozen=True)
class Huber:
    """Huber: s^2/2 for s <= k, k s - k^2/2 beyond; weight min(1, k/s)."""

    k: float

    def loss(self, s: np.ndarray) -> np.ndarray:
        s = np.abs(s)
        return np.where(s <= self.k, 0.5 * s * s, self.k * s - 0.5 * self.k * self.k)

    def weight(self, s: np.ndarray) -> np.ndarray:
        s = np.abs(s)
        return np.where(s <= self.k, 1.0, self.k / np.maximum(s, self.k))


@dataclass(frozen=True)
class Cauchy:
    """Cauchy (Lorentzian): k^2/2 log(1 + s^2/k^2); weight k^2 / (k^2 + s^2)."""

    k: float

    def loss(self, s: np.ndarray) -> np.ndarray:
        return 0.5 * self.k * self.k * np.log1p((s / self.k) ** 2)

    def weight(self, s: np.ndarray) -> np.ndarray:
        return self.k * self.k / (self.k * self.k + s * s)


RobustLoss = Huber | Cauchy


def parse_loss(text: str) -> RobustLoss | None:
    """'huber:K', 'cauchy:K' or 'none' -> a loss (or None)."""
    name, _, value = text.strip().lower().partition(":")
    if name == "none" and not value:
        return None
    kinds = {"huber": Huber, "cauchy": Cauchy}
    if name not in kinds:
        raise ValueError(f"unknown robust loss {text!r}: expected huber:K, cauchy:K or none")
    try:
        k = float(value)
    except ValueError:
        raise ValueError(f"robust loss {text!r} needs a threshold K > 0, as in {name}:1.345") from None
    if not (k > 0 and np.isfinite(k)):
        raise ValueError(f"robust loss {text!r}: K must be a positive number")
    return kinds[name](k)
