"""Order fits: an approximation ``A ~ B`` of order k is judged by the exponent of its error.

The residual at perturbation size h must fall like h^(k+1); the fit is the
per-sample slope of log10(residual) against log10(h) over :data:`STEPS`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Errors = Callable[[float], np.ndarray]
"""Per-sample residuals (n,) of an approximation at perturbation size h."""

ORDER_TOLERANCE = 0.01
"""Largest accepted deviation of a fitted error exponent from order + 1."""
STEPS = (1e-2, 1e-3, 1e-4, 1e-5)
"""Perturbation sizes h of the order fits."""
NOISE_FLOOR = 1e-12
"""Residuals below this (about 1e4 eps) are rounding, not truncation error, and are left out of order fits."""


@dataclass(frozen=True)
class OrderFit:
    """The fitted error exponents of an approximation (residual ~ h^exponent)."""

    order: int
    deviation: float  # max |exponent - (order + 1)| over the measured samples
    worst_exponent: float  # the exponent farthest from order + 1
    measured: int  # samples with at least two residuals above the noise floor
    samples: int


def fit_order(errors: Errors, order: int) -> OrderFit:
    """Fit log(residual) against log(h) over STEPS per sample, ignoring residuals below NOISE_FLOOR.

    A sample whose residuals all sit below the floor (e.g. an approximation that
    is exact at phi = 0) is not measurable and does not count; if fewer than half
    the samples are measurable the deviation is inf.
    """
    x = np.log10(np.asarray(STEPS))
    r = np.stack([np.asarray(errors(h), dtype=float) for h in STEPS])  # (steps, samples)
    if not np.all(np.isfinite(r)):
        return OrderFit(order, float("inf"), float("nan"), 0, r.shape[1])
    m = r > NOISE_FLOOR
    y = np.log10(np.where(m, r, 1.0))
    k = m.sum(0)
    sx, sy = (m * x[:, None]).sum(0), (m * y).sum(0)
    sxx, sxy = (m * x[:, None] ** 2).sum(0), (m * x[:, None] * y).sum(0)
    ok = k >= 2
    with np.errstate(invalid="ignore", divide="ignore"):
        slope = (k * sxy - sx * sy) / (k * sxx - sx * sx)
    if ok.sum() < 0.5 * r.shape[1]:
        return OrderFit(order, float("inf"), float("nan"), int(ok.sum()), r.shape[1])
    dev = np.abs(slope[ok] - (order + 1))
    worst = int(np.argmax(dev))
    return OrderFit(order, float(dev[worst]), float(slope[ok][worst]), int(ok.sum()), r.shape[1])
