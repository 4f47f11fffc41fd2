"""A PoseGraph as a GTSAM factor graph, and GTSAM's cost of it.

Keys are the file's vertex ids (as ``gtsam.readG2o`` uses them).  Each edge
becomes ``BetweenFactorPose3`` / ``BetweenFactorPose2`` with a Gaussian noise
model made from the information matrix reordered into GTSAM's tangent order:
3D ``Omega_gtsam = P Omega P`` with ``P`` the swap of the two 3-blocks
(ours ``[rho, phi]``, GTSAM's ``[omega, v]``); 2D unchanged (both
``[x, y, theta]``).  No gauge prior is added.  The cost is GTSAM's
``graph.error(values) = 0.5 sum_k e_k^T Omega_k e_k``.
"""

from __future__ import annotations

import gtsam
import numpy as np

from posegraph.graph import PoseGraph
from posegraph.lie.charts import swap_matrix

from .factors import robust_estimator

__all__ = ["to_gtsam", "to_values", "from_values", "gtsam_information", "gtsam_cost"]


def gtsam_information(graph: PoseGraph) -> np.ndarray:
    """(m, k, k) information matrices in GTSAM's tangent order."""
    if graph.dim == 3:
        return swap_matrix(graph.information)
    return np.asarray(graph.information)


def _pose2s(t: np.ndarray) -> list[gtsam.Pose2]:
    """gtsam.Pose2 of each homogeneous matrix (m, 3, 3), the angle ``atan2(R[1, 0], R[0, 0])``."""
    x, y, theta = t[:, 0, 2].tolist(), t[:, 1, 2].tolist(), np.arctan2(t[:, 1, 0], t[:, 0, 0]).tolist()
    return [gtsam.Pose2(a, b, c) for a, b, c in zip(x, y, theta)]


def to_values(graph: PoseGraph, vertices: np.ndarray | None = None) -> gtsam.Values:
    """The vertex poses (all, or the vertex indices given) as gtsam.Values keyed by vertex id."""
    values = gtsam.Values()
    index = slice(None) if vertices is None else np.asarray(vertices, dtype=np.intp)
    keys = np.asarray(graph.ids)[index].tolist()
    poses = graph.poses[index]
    if graph.dim == 3:
        for key, t in zip(keys, poses):
            values.insert(key, gtsam.Pose3(t))
    else:
        for key, pose in zip(keys, _pose2s(poses)):
            values.insert(key, pose)
    return values


def from_values(graph: PoseGraph, values: gtsam.Values) -> np.ndarray:
    """Poses (n, d+1, d+1) of the graph's vertices read from gtsam.Values keyed by vertex id."""
    keys = np.asarray(graph.ids).tolist()
    at = values.atPose3 if graph.dim == 3 else values.atPose2
    return np.stack([at(key).matrix() for key in keys]) if keys else np.zeros_like(graph.poses)


def _noise_models(information: np.ndarray, estimator) -> list[gtsam.noiseModel.Base]:
    """A noise model per edge from its information (m, k, k), one shared model per distinct matrix."""
    made: dict[bytes, gtsam.noiseModel.Base] = {}
    models = []
    for w in information:
        model = made.get(key := w.tobytes())
        if model is None:
            model = gtsam.noiseModel.Gaussian.Information(w)
            model = made[key] = model if estimator is None else gtsam.noiseModel.Robust.Create(estimator, model)
        models.append(model)
    return models


def to_gtsam(graph: PoseGraph, loss=None) -> tuple[gtsam.NonlinearFactorGraph, gtsam.Values]:
    """(factor graph of BetweenFactors, initial values) for the graph; no gauge prior.

    ``loss`` (a ``factors.loss`` robust loss, or None) wraps every noise model in GTSAM's robust model.
    """
    factors = gtsam.NonlinearFactorGraph()
    ids = np.asarray(graph.ids)
    keys_i = ids[graph.edge_i].tolist()
    keys_j = ids[graph.edge_j].tolist()
    info = gtsam_information(graph)
    estimator = None if loss is None else robust_estimator(loss)
    models = _noise_models(info, estimator)
    if graph.dim == 3:
        for a, b, z, model in zip(keys_i, keys_j, graph.measured, models):
            factors.add(gtsam.BetweenFactorPose3(a, b, gtsam.Pose3(z), model))
    else:
        for a, b, z, model in zip(keys_i, keys_j, _pose2s(graph.measured), models):
            factors.add(gtsam.BetweenFactorPose2(a, b, z, model))
    return factors, to_values(graph)


def gtsam_cost(graph: PoseGraph) -> float:
    """GTSAM's cost of the graph at its poses: 0.5 sum_k e_k^T Omega_k e_k."""
    factors, values = to_gtsam(graph)
    return float(factors.error(values))
