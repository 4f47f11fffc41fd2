"""The sheet's factors inside any GTSAM graph: one ``gtsam.CustomFactor`` per factor.

The error vector is the sheet's residual ``e`` (order ``[rho, phi]``) with a
square-root-information noise model in that order (wrapped in GTSAM's robust
model when the set has a loss), so the factor's GTSAM error equals the
batched cost.  Jacobians are moved to GTSAM's chart (right perturbation,
``[omega, v]``): ``H_gtsam = H_left Ad(T) P``.  Where a factor touches one
pose twice (interpolated-between factors sharing a state), the blocks add.
"""

from __future__ import annotations

from collections.abc import Callable

import gtsam
import numpy as np

from factors.base import FactorSet
from factors.loss import Cauchy, Huber, RobustLoss
from posegraph.lie.charts import left_to_gtsam_jacobian

__all__ = ["robust_estimator", "noise_model", "custom_factors"]


def robust_estimator(loss: RobustLoss) -> gtsam.noiseModel.mEstimator.Base:
    """GTSAM's m-estimator for a ``factors.loss`` robust loss (same loss, same weight)."""
    kinds = {Huber: gtsam.noiseModel.mEstimator.Huber, Cauchy: gtsam.noiseModel.mEstimator.Cauchy}
    return kinds[type(loss)].Create(loss.k)


def noise_model(sqrt_information: np.ndarray, loss=None) -> gtsam.noiseModel.Base:
    """GTSAM noise model with R = sqrt_information (6, 6), robust if ``loss`` is given."""
    model = gtsam.noiseModel.Gaussian.SqrtInformation(np.ascontiguousarray(sqrt_information))
    return model if loss is None else gtsam.noiseModel.Robust.Create(robust_estimator(loss), model)


def custom_factors(factors: FactorSet, key_of: Callable[[int], int] | None = None) -> list:
    """One ``gtsam.CustomFactor`` per factor; ``key_of`` maps a pose index to a GTSAM key (default: itself)."""
    key_of = key_of or int
    out = []
    for f in range(len(factors)):
        one = factors.take(slice(f, f + 1))
        index_keys = [int(k) for k in one.keys[0]]
        unique = list(dict.fromkeys(index_keys))  # repeated keys merge, first occurrence order
        slot = [unique.index(k) for k in index_keys]
        gtsam_keys = [key_of(k) for k in unique]
        out.append(
            gtsam.CustomFactor(
                noise_model(one.sqrt_information[0], one.loss),
                gtsam_keys,
                _error_function(one, gtsam_keys, slot, len(unique)),
            )
        )
    return out


def _error_function(one: FactorSet, gtsam_keys: list[int], slot: list[int], n_unique: int):
    def error(this: gtsam.CustomFactor, values: gtsam.Values, jacobians) -> np.ndarray:
        unique_poses = np.stack([values.atPose3(k).matrix() for k in gtsam_keys])
        touched = unique_poses[slot][None]
        e, h = one._local(touched, jacobians=jacobians is not None)
        if jacobians is not None:
            blocks = np.zeros((n_unique, 6, 6))
            np.add.at(blocks, slot, h[0])
            converted = left_to_gtsam_jacobian(blocks, unique_poses)
            for k in range(n_unique):
                jacobians[k] = np.array(converted[k], order="F")
        return e[0]

    return error
