"""SE(3) kernels of the peers, converted to posegraph's conventions, for scripts/bench_lie_peers.py.

posegraph's conventions (Barfoot's identity sheet): twists ``xi = [rho, phi]``
(translation part first), ``T = exp(xi^)`` as 4x4, ``J`` the *left* Jacobian
with blocks ``[[J(phi), Q(xi)], [0, J(phi)]]``, the right Jacobian ``J(-xi)``.
``P`` below is the swap of the two 3-blocks.

Each library is a ``Library`` with per-sample functions (one twist or one
pose, in posegraph's convention; ``None`` where the library does not offer
that function) and, for the throughput table, batched ``exp``/``log`` over
``(N, 6)`` twists / ``(N, 4, 4)`` poses where the library batches, per-element
loops where it does not.

How each peer's function maps onto ours:

- jaxlie (``jaxlie.SE3``, float64 via ``jax_enable_x64``): tangent
  ``[v, omega]`` = ours; ``exp`` = ``SE3.exp(xi).as_matrix()``; ``log`` =
  ``SE3.from_matrix(T).log()``; ``jlog()`` of ``T`` is ``J_r(log T)^-1``, so
  ``J(xi)^-1 = jlog(exp(-xi))`` and ``J(xi) = inv(jlog(exp(-xi)))`` (jaxlie
  has no Jacobian of exp); ``Q`` = upper-right block of that ``J``.
- Sophus (sophuspy): tangent ``[upsilon, omega]`` = ours; ``SE3.exp``,
  ``SE3(T).log()``; sophuspy exposes no Jacobians.
- pytransform3d: exponential coordinates ``S theta = [omega theta, v theta]``
  = ``P xi``; ``transform_from_exponential_coordinates``,
  ``exponential_coordinates_from_transform``; ``left_jacobian_SE3`` and
  ``left_jacobian_SE3_inv`` are left Jacobians in ``[omega, v]`` order, so
  ``J = P J_pt(P xi) P``.  Its batched exp/log (``pytransform3d.trajectories``)
  use other formulas and are a library of their own here.
- GTSAM ``Pose3``: tangent ``[omega, v]``; ``Expmap``, ``Logmap``;
  ``ExpmapDerivative(x)`` is the *right* Jacobian in GTSAM's order, so
  ``J(xi) = P ExpmapDerivative(-P xi) P``, and likewise
  ``J(xi)^-1 = P LogmapDerivative(-P xi) P``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

SWAP = np.array([3, 4, 5, 0, 1, 2])

Fn = Callable[[np.ndarray], np.ndarray] | None


def swap6(m: np.ndarray) -> np.ndarray:
    """P m P for a 6x6 matrix (or P v for a 6-vector)."""
    m = np.asarray(m)
    return m[SWAP] if m.ndim == 1 else m[SWAP][:, SWAP]


@dataclass
class Library:
    """One library's SE(3) kernels in posegraph's conventions."""

    name: str
    version: str
    exp: Fn = None  # xi (6,) -> T (4, 4)
    log: Fn = None  # T (4, 4) -> xi (6,)
    left_jacobian: Fn = None  # xi (6,) -> J (6, 6)
    left_jacobian_inv: Fn = None  # xi (6,) -> J^-1 (6, 6)
    q_matrix: Fn = None  # xi (6,) -> Q (3, 3)
    # throughput: name -> (callable on the prepared input, how: "batched" or "loop")
    batch_exp: Fn = None  # (N, 6) -> anything
    batch_log: Fn = None  # (N, 4, 4) -> anything
    batched: bool = True
    prepare: Callable[[np.ndarray, np.ndarray], tuple] = lambda xi, t: (xi, t)
    block: Callable = lambda out: out
    notes: dict = field(default_factory=dict)

    def function(self, key: str) -> Fn:
        return getattr(self, key)


def _version(dist: str) -> str:
    from importlib import metadata

    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "?"


def posegraph() -> Library:
    from posegraph.lie import se3

    return Library(
        name="posegraph",
        version=_version("posegraph"),
        exp=lambda xi: se3.exp(xi),
        log=lambda t: se3.log(t),
        left_jacobian=lambda xi: se3.left_jacobian(xi),
        left_jacobian_inv=lambda xi: se3.left_jacobian_inv(xi),
        q_matrix=lambda xi: se3.q_matrix(xi),
        batch_exp=se3.exp,
        batch_log=se3.log,
    )


def jaxlie() -> Library:
    import jax

    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp
    import jaxlie as jl

    exp_m = jax.jit(lambda x: jl.SE3.exp(x).as_matrix())
    log_m = jax.jit(lambda t: jl.SE3.from_matrix(t).log())
    jlog_at = jax.jit(lambda x: jl.SE3.exp(x).jlog())
    exp_native = jax.jit(lambda x: jl.SE3.exp(x).wxyz_xyz)
    log_native = jax.jit(lambda p: jl.SE3(p).log())

    def jinv(xi):
        return np.asarray(jlog_at(jnp.asarray(-xi)))

    def jac(xi):
        return np.linalg.inv(jinv(xi))

    lib = Library(
        name="jaxlie",
        version=_version("jaxlie") + f" (jax {_version('jax')}, float64)",
        exp=lambda xi: np.asarray(exp_m(jnp.asarray(xi))),
        log=lambda t: np.asarray(log_m(jnp.asarray(t))),
        left_jacobian=jac,
        left_jacobian_inv=jinv,
        q_matrix=lambda xi: jac(xi)[:3, 3:],
        batch_exp=exp_m,
        batch_log=log_m,
        prepare=lambda xi, t: (jnp.asarray(xi), jnp.asarray(t)),
        block=lambda out: out.block_until_ready(),
        notes={
            "left_jacobian": "inv(jlog(exp(-xi)))",
            "left_jacobian_inv": "jlog(exp(-xi))",
            "q_matrix": "block of inv(jlog(exp(-xi)))",
        },
    )
    lib.native = (exp_native, log_native)  # type: ignore[attr-defined]
    return lib


def sophus() -> Library:
    import sophuspy as sp

    def batch_exp(xi):
        return [sp.SE3.exp(x).matrix() for x in xi]

    def batch_log(t):
        return [sp.SE3(m).log() for m in t]

    return Library(
        name="Sophus",
        version=_version("sophuspy") + " (sophuspy)",
        exp=lambda xi: sp.SE3.exp(np.asarray(xi, dtype=float)).matrix(),
        log=lambda t: np.ravel(sp.SE3(np.asarray(t, dtype=float)).log()),
        batch_exp=batch_exp,
        batch_log=batch_log,
        batched=False,
    )


def pytransform3d() -> Library:
    """pytransform3d.transformations: one element per call (its batched functions are another row)."""
    import pytransform3d.transformations as pt

    exp = lambda xi: pt.transform_from_exponential_coordinates(swap6(xi))  # noqa: E731
    log = lambda t: swap6(pt.exponential_coordinates_from_transform(t))  # noqa: E731
    return Library(
        name="pytransform3d",
        version=_version("pytransform3d"),
        exp=exp,
        log=log,
        left_jacobian=lambda xi: swap6(pt.left_jacobian_SE3(swap6(xi))),
        left_jacobian_inv=lambda xi: swap6(pt.left_jacobian_SE3_inv(swap6(xi))),
        q_matrix=lambda xi: swap6(pt.left_jacobian_SE3(swap6(xi)))[:3, 3:],
        batch_exp=lambda xi: [exp(x) for x in xi],
        batch_log=lambda t: [log(m) for m in t],
        batched=False,
        notes={"q_matrix": "block of left_jacobian_SE3"},
    )


def pytransform3d_batched() -> Library:
    """pytransform3d.trajectories: its batched exp and log (other formulas than the one-element ones)."""
    import pytransform3d.trajectories as ptr

    return Library(
        name="pytransform3d (batched)",
        version=_version("pytransform3d"),
        exp=lambda xi: ptr.transforms_from_exponential_coordinates(np.asarray(xi)[None, SWAP])[0],
        log=lambda t: ptr.exponential_coordinates_from_transforms(np.asarray(t)[None])[0][SWAP],
        batch_exp=lambda xi: ptr.transforms_from_exponential_coordinates(xi[:, SWAP]),
        batch_log=ptr.exponential_coordinates_from_transforms,
        notes={
            "exp": "trajectories.transforms_from_exponential_coordinates",
            "log": "trajectories.exponential_coordinates_from_transforms",
        },
    )


def gtsam_pose3() -> Library:
    import gtsam

    Pose3 = gtsam.Pose3

    def jac(xi):
        return swap6(Pose3.ExpmapDerivative(swap6(-np.asarray(xi, dtype=float))))

    def batch_exp(xi):
        return [Pose3.Expmap(x).matrix() for x in xi]

    def batch_log(t):
        return [Pose3.Logmap(Pose3(m)) for m in t]

    return Library(
        name="GTSAM Pose3",
        version=_version("gtsam"),
        exp=lambda xi: Pose3.Expmap(swap6(np.asarray(xi, dtype=float))).matrix(),
        log=lambda t: swap6(Pose3.Logmap(Pose3(np.asarray(t, dtype=float)))),
        left_jacobian=jac,
        left_jacobian_inv=lambda xi: swap6(Pose3.LogmapDerivative(swap6(-np.asarray(xi, dtype=float)))),
        q_matrix=lambda xi: jac(xi)[:3, 3:],
        batch_exp=lambda xi: batch_exp(xi[:, SWAP]),
        batch_log=batch_log,
        batched=False,
        notes={
            "left_jacobian": "P ExpmapDerivative(-P xi) P",
            "left_jacobian_inv": "P LogmapDerivative(-P xi) P",
            "q_matrix": "block of P ExpmapDerivative(-P xi) P",
        },
    )


FACTORIES = {
    "posegraph": posegraph,
    "jaxlie": jaxlie,
    "Sophus": sophus,
    "pytransform3d": pytransform3d,
    "pytransform3d (batched)": pytransform3d_batched,
    "GTSAM Pose3": gtsam_pose3,
}


# A library that cannot share the benchmark's interpreter (sophuspy under numpy 2 crashes):
# it runs in a child process of another interpreter (scripts/peers/lie_child.py) on the very
# inputs of the accuracy grid, and its answers are looked up here.

PROBES = {
    "Sophus": "import numpy, sophuspy; sophuspy.SE3.exp(numpy.zeros(6)).matrix(); sophuspy.SE3(numpy.eye(4)).log()",
}


def probe(name: str, python: str) -> tuple[bool, str]:
    """Whether library ``name`` works under interpreter ``python`` (in a child: a crash is an answer)."""
    import subprocess

    code = PROBES.get(name)
    if code is None:
        return True, ""
    try:
        proc = subprocess.run([python, "-c", code], capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"cannot run {python}: {exc}"
    if proc.returncode == 0:
        return True, ""
    if proc.returncode < 0:
        return False, f"crashes (signal {-proc.returncode}) on its first call with a numpy array"
    lines = [x for x in proc.stderr.strip().splitlines() if x.strip()]
    return False, lines[-1] if lines else f"exit code {proc.returncode}"


def remote(
    name: str,
    python: str,
    xi: np.ndarray,
    t: np.ndarray,
    xi_speed: np.ndarray,
    t_speed: np.ndarray,
    repeat: int,
    tmpdir: str,
) -> Library:
    """Library ``name`` evaluated by ``python`` on the inputs ``xi`` (k, 6), ``t`` (k, 4, 4), answers looked up."""
    import json
    import subprocess
    from pathlib import Path

    src, dst = str(Path(tmpdir) / f"{name}-in.npz"), str(Path(tmpdir) / f"{name}-out.npz")
    np.savez(src, xi=xi, t=t, xi_speed=xi_speed, t_speed=t_speed)
    child = Path(__file__).resolve().parent / "lie_child.py"
    job = {"library": name, "npz": src, "out": dst, "repeat": repeat}
    proc = subprocess.run([python, str(child), json.dumps(job)], capture_output=True, text=True, timeout=3600)
    if proc.returncode != 0:
        raise RuntimeError(f"{name} under {python}: " + (proc.stderr.strip().splitlines() or ["failed"])[-1])
    info = json.loads(proc.stdout.strip().splitlines()[-1])
    with np.load(dst) as f:
        exp_out, log_out = f["exp"], f["log"]
    exp_table = {np.ascontiguousarray(x, dtype=float).tobytes(): v for x, v in zip(xi, exp_out)}
    log_table = {np.ascontiguousarray(m, dtype=float).tobytes(): v for m, v in zip(t, log_out)}
    lib = Library(
        name=name,
        version=f"{info['version']} (numpy {info['numpy']}, in a separate interpreter)",
        exp=lambda x: exp_table[np.ascontiguousarray(x, dtype=float).tobytes()],
        log=lambda m: log_table[np.ascontiguousarray(m, dtype=float).tobytes()],
        batched=False,
    )
    lib.remote_speed = info  # type: ignore[attr-defined]
    return lib
