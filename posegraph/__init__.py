"""posegraph: SE(3) pose graphs on GTSAM, with the Lie algebra of Barfoot's identity sheet.

The public API (every name is imported on first use, so that ``posegraph.lie``,
numpy only, loads without GTSAM):

- ``load(path_or_name)`` -> ``PoseGraph``; ``write_g2o(graph, path)``;
- ``solve(graph, ...)`` -> ``Result`` (``factors=`` adds factor sets beside the edges);
- ``read_trajectory(path)`` / ``write_trajectory(trajectory, path)`` -> ``Trajectory``;
- ``smooth(trajectory, ...)`` -> ``SmoothResult``; ``evaluate(estimate, ground_truth, ...)``
  -> ``Errors`` (APE, RPE);
- ``marginals(graph, poses, chart, ids)`` -> (n, k, k) marginal covariances of the poses;
  ``joint_marginal(graph, poses, i, j, chart)`` -> the joint of two poses and the covariance of
  their relative pose;
- the rooms: ``lie``, ``graph``, ``io``, ``optimizer``, ``smoothing``, ``trajectory``,
  ``conventions``, ``identities``, ``plots``, ``bridge`` (GTSAM interop), ``uncertainty``, and
  the sheet's factors in the top-level package ``factors``.
"""

from __future__ import annotations

from importlib import import_module as _import_module

__version__ = "0.1.0"

_API = {
    "load": ("posegraph.io.datasets", "load"),
    "solve": ("posegraph.optimizer", "solve"),
    "write_g2o": ("posegraph.io.g2o", "write_g2o"),
    "read_trajectory": ("posegraph.io.trajectory", "read_trajectory"),
    "write_trajectory": ("posegraph.io.trajectory", "write_trajectory"),
    "smooth": ("posegraph.smoothing", "smooth"),
    "evaluate": ("posegraph.trajectory.metrics", "evaluate"),
    "marginals": ("posegraph.uncertainty", "marginals"),
    "joint_marginal": ("posegraph.uncertainty", "joint_marginal"),
    "PoseGraph": ("posegraph.graph.model", "PoseGraph"),
    "Trajectory": ("posegraph.trajectory.model", "Trajectory"),
    "Result": ("posegraph.optimizer.result", "Result"),
    "SmoothResult": ("posegraph.smoothing.smoother", "SmoothResult"),
    "SmoothOptions": ("posegraph.smoothing.smoother", "SmoothOptions"),
    "Errors": ("posegraph.trajectory.metrics", "Errors"),
    "InputError": ("posegraph.errors", "InputError"),
}
_ROOMS = (
    "lie",
    "graph",
    "io",
    "optimizer",
    "smoothing",
    "trajectory",
    "conventions",
    "identities",
    "plots",
    "bridge",
    "uncertainty",
)

__all__ = ["__version__", *_API, *_ROOMS]


def __getattr__(name: str):
    if name in _API:
        module, attribute = _API[name]
        value = getattr(_import_module(module), attribute)
    elif name in _ROOMS:
        value = _import_module(f"{__name__}.{name}")
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return list(__all__)
