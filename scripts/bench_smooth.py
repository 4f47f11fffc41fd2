"""Trajectory smoothing against GTSAM's white-noise-on-acceleration smoother, side by side in one run.

Trajectories with known ground truth (``posegraph.trajectory.motions``: a hand-held
camera, a car; 30-200 Hz), white noise added (0.5-2 cm per axis on positions,
0.5-2 degrees per axis on rotations).  For each:

- input: the noisy poses' APE against the truth (no alignment: same frame);
- GTSAM WNOA: GTSAM 4.3's Gaussian-process smoother, one ``StateData``
  (pose, body velocity) per input pose, a ``PriorFactorPose3`` on each with the
  TRUE noise sigmas, ``WnoaMotionFactorPose3`` between consecutive states,
  GTSAM's Levenberg-Marquardt (default parameters), velocities started from
  finite differences.  Its PSD ``Q`` (isotropic: one value for the three
  rotation axes, one for the three translation axes) is tuned against the
  ground truth: a search over each value (factors of 10^0.5, then 10^0.25)
  for the least translation, then rotation, APE -- the best this baseline can
  do, with knowledge no user has;
- posegraph smooth: ``smooth(trajectory)`` with every default, noise levels
  estimated from the data.

Times are medians of ``--repeat`` runs of the whole call (the baseline's graph
building included); peak memory is the maximum resident set size of a child
process that runs only that method.  Then:

- clean trajectories (the truth written as a TUM file with 4 decimals, as
  TUM's ground truth is, and exact): smoothing must not move them further
  from the truth than the noise it estimates (the noise floor);
- 100,000 poses (a hand-held camera, 200 Hz, 500 s): ``posegraph smooth`` on the
  command line, file in and file out, time and peak memory (targets: under
  60 s and 2 GiB), beside the GTSAM baseline on the same poses (which needs a
  stack larger than the default 8 MiB there: it is run with the largest allowed).

    python scripts/bench_smooth.py [--repeat R] [--quick] [--skip-large]
    python scripts/bench_smooth.py --million    # 1,000,000 poses on the command line (targets 60 s, 4 GiB)
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

from posegraph.io.tables import table as plain_table

HERE = os.path.dirname(os.path.abspath(__file__))

CASES = [
    # motion, rate Hz, duration s, sigma_trans m, sigma_rot deg, seed
    ("handheld", 30, 60, 0.005, 0.5, 1),
    ("handheld", 30, 60, 0.02, 2.0, 2),
    ("handheld", 100, 60, 0.01, 1.0, 3),
    ("handheld", 200, 60, 0.005, 2.0, 4),
    ("handheld", 200, 60, 0.02, 0.5, 5),
    ("car", 30, 60, 0.01, 1.0, 6),
    ("car", 100, 60, 0.005, 0.5, 7),
    ("car", 100, 60, 0.02, 2.0, 8),
    ("car", 200, 60, 0.01, 1.0, 9),
]
LARGE = ("handheld", 200, 500, 0.01, 1.0, 10)  # 100,001 poses
MILLION = ("handheld", 200, 5000, 0.01, 1.0, 10)  # 1,000,001 poses
MILLION_TARGET = (60.0, 4096.0)  # s, MB: posegraph smooth on the command line
_P = np.array([3, 4, 5, 0, 1, 2])  # [rho, phi] <-> GTSAM's [omega, v]


def make_case(case) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t (n,), truth (n, 4, 4), noisy (n, 4, 4)) of a case, deterministic."""
    from posegraph.trajectory.motions import MOTIONS, add_noise

    motion, rate, duration, st, sr_deg, seed = case
    t, truth = MOTIONS[motion](duration=duration, rate=rate, seed=seed)
    noisy = add_noise(truth, st, np.radians(sr_deg), seed=1000 + seed) if st > 0 or sr_deg > 0 else truth
    return t, truth, noisy


def ape(est: np.ndarray, gt: np.ndarray) -> tuple[float, float]:
    """(translation APE RMSE m, rotation APE RMSE deg), no alignment."""
    from posegraph.lie import so3

    dt = np.linalg.norm(est[:, :3, 3] - gt[:, :3, 3], axis=1)
    dr = np.linalg.norm(so3.log(np.swapaxes(gt[:, :3, :3], 1, 2) @ est[:, :3, :3]), axis=1)
    return float(np.sqrt(np.mean(dt**2))), float(np.degrees(np.sqrt(np.mean(dr**2))))


def wnoa(t: np.ndarray, z: np.ndarray, sigma_trans: float, sigma_rot: float, q_trans: float, q_rot: float):
    """GTSAM's WNOA smoother (see the module notes): smoothed poses (n, 4, 4) and LM iterations."""
    import gtsam

    n = t.size
    noise = gtsam.noiseModel.Diagonal.Sigmas(np.array([sigma_rot] * 3 + [sigma_trans] * 3))
    q = np.array([q_rot] * 3 + [q_trans] * 3)
    states = [gtsam.StateData(gtsam.symbol("x", k), gtsam.symbol("v", k), float(t[k])) for k in range(n)]
    graph = gtsam.NonlinearFactorGraph()
    values = gtsam.Values()
    poses = [gtsam.Pose3(m) for m in z]
    for k in range(n):
        graph.add(gtsam.PriorFactorPose3(states[k].pose, poses[k], noise))
        if k:
            graph.add(gtsam.WnoaMotionFactorPose3(states[k - 1], states[k], q))
        a, b = max(k - 1, 0), min(k + 1, n - 1)
        values.insert(states[k].pose, poses[k])
        values.insert(states[k].velocity, gtsam.Pose3.Logmap(poses[a].between(poses[b])) / (t[b] - t[a]))
    optimizer = gtsam.LevenbergMarquardtOptimizer(graph, values, gtsam.LevenbergMarquardtParams())
    result = optimizer.optimize()
    out = np.stack([result.atPose3(s.pose).matrix() for s in states])
    return out, optimizer.iterations()


def tune_wnoa(case) -> dict:
    """The baseline's PSDs tuned against the truth: least translation APE over q_trans, then rotation over q_rot."""
    t, truth, z = make_case(case)
    st, sr = case[3], np.radians(case[4])
    # a start from the truth's own body-acceleration spread
    from posegraph.lie import se3

    u = se3.log(se3.inverse(truth[:-1]) @ truth[1:]) / np.diff(t)[:, None]
    a = np.diff(u, axis=0) / np.diff(t)[1:, None]
    dt = float(np.median(np.diff(t)))
    q0 = np.mean(a**2, axis=0) * dt
    q_t, q_r = float(q0[:3].mean()), float(q0[3:].mean())
    cache = {}

    def run(qt, qr):
        key = (round(np.log10(qt), 4), round(np.log10(qr), 4))
        if key not in cache:
            cache[key] = ape(wnoa(t, z, st, sr, qt, qr)[0], truth)
        return cache[key]

    for steps in (10.0 ** np.arange(-3, 3.01, 0.5), 10.0 ** np.arange(-0.5, 0.51, 0.25)):
        q_t = min((run(q_t * s, q_r)[0], q_t * s) for s in steps)[1]
        q_r = min((run(q_t, q_r * s)[1], q_r * s) for s in steps)[1]
    return {"q_trans": q_t, "q_rot": q_r, "runs": len(cache)}


# ------------------------------------------------------------------ children ---


def child(job: dict) -> dict:
    """One method on one case, timed; run in its own process (peak memory is its own)."""
    import warnings

    warnings.simplefilter("ignore")
    case = tuple(job["case"])
    t, truth, z = make_case(case)
    times, out = [], {}
    for _ in range(job.get("repeat", 1)):
        if job["kind"] == "wnoa":
            t0 = time.perf_counter()
            poses, iters = wnoa(t, z, case[3], np.radians(case[4]), job["q_trans"], job["q_rot"])
            times.append(time.perf_counter() - t0)
            out["iterations"] = iters
        elif job["kind"] == "smooth":
            from posegraph.io.trajectory import Trajectory
            from posegraph.smoothing import smooth

            t0 = time.perf_counter()
            r = smooth(Trajectory(t, z, "tum"))
            times.append(time.perf_counter() - t0)
            poses = r.trajectory.poses
            out.update(
                iterations=max(p.result.iterations for p in r.pieces if p.result),
                keyframe_every=r.keyframe_every,
                sigma_trans=r.noise.sigma_trans,
                sigma_rot_deg=float(np.degrees(r.noise.sigma_rot)),
            )
        elif job["kind"] == "tune":
            return tune_wnoa(case)
        else:
            raise ValueError(job["kind"])
    out["ape_trans"], out["ape_rot"] = ape(poses, truth)
    out["time"] = float(np.median(times))
    out["peak_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def _big_stack() -> None:
    """In the child: the main thread's stack as large as allowed (GTSAM's elimination recurses)."""
    _, hard = resource.getrlimit(resource.RLIMIT_STACK)
    resource.setrlimit(resource.RLIMIT_STACK, (hard, hard))


def run_child(job: dict, allow_failure: bool = False, big_stack: bool = False) -> dict:
    """A child's result; a failed child raises, or with ``allow_failure`` gives {'failed': why}."""
    proc = subprocess.run(
        [sys.executable, os.path.abspath(__file__), "--child", json.dumps(job)],
        capture_output=True,
        text=True,
        preexec_fn=_big_stack if big_stack else None,
    )
    if proc.returncode != 0:
        why = f"signal {-proc.returncode}" if proc.returncode < 0 else f"exit {proc.returncode}"
        if allow_failure:
            return {"failed": f"{why}: {proc.stderr.strip().splitlines()[-1] if proc.stderr.strip() else 'no message'}"}
        raise RuntimeError(f"{job['kind']} child failed ({why}): {proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def run_measured(cmd: list[str]) -> tuple[float, float, subprocess.CompletedProcess]:
    """(wall s, peak MB, process) of a command, measured by a wrapper that has it as its only child."""
    wrapper = (
        "import resource, subprocess, sys, time, json; t0 = time.perf_counter(); "
        "p = subprocess.run(sys.argv[1:], capture_output=True, text=True); "
        "print(json.dumps([time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024,"
        " p.returncode, p.stdout, p.stderr]))"
    )
    proc = subprocess.run([sys.executable, "-c", wrapper, *cmd], capture_output=True, text=True)
    wall, peak, code, out, err = json.loads(proc.stdout)
    return wall, peak, subprocess.CompletedProcess(cmd, code, out, err)


# ------------------------------------------------------------------ report ---


def table(headers: list[str], rows: list[list[object]]) -> str:
    """The project's table, the first column left and the others right."""
    return plain_table(headers, rows, "<" + ">" * (len(headers) - 1))


def name(case) -> str:
    motion, rate, _, st, sr, _ = case
    return f"{motion} {rate} Hz {st * 100:g} cm {sr:g} deg"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="timed runs per figure (median)")
    ap.add_argument("--quick", action="store_true", help="three cases only")
    ap.add_argument("--skip-large", action="store_true", help="skip the 100,000-pose run")
    ap.add_argument("--million", action="store_true", help="only the 1,000,000-pose command-line run")
    ap.add_argument("--child", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        print(json.dumps(child(json.loads(args.child))))
        return 0

    if args.million:
        return report_million(million_case())
    cases = [CASES[0], CASES[3], CASES[6]] if args.quick else CASES
    rows, wins, faster = [], 0, 0
    for case in cases:
        t, truth, z = make_case(case)
        a_in = ape(z, truth)
        tuned = run_child({"kind": "tune", "case": case})
        base = run_child({"kind": "wnoa", "case": case, "repeat": args.repeat, **tuned})
        ours = run_child({"kind": "smooth", "case": case, "repeat": args.repeat})
        win = ours["ape_trans"] < base["ape_trans"] and ours["ape_rot"] < base["ape_rot"]
        wins += win
        faster += ours["time"] <= base["time"]
        rows.append(
            [
                name(case),
                t.size,
                f"{100 * a_in[0]:.3f}",
                f"{a_in[1]:.3f}",
                f"{100 * base['ape_trans']:.3f}",
                f"{base['ape_rot']:.3f}",
                f"{base['time']:.2f}",
                f"{base['peak_mb']:.0f}",
                f"{100 * ours['ape_trans']:.3f}",
                f"{ours['ape_rot']:.3f}",
                f"{ours['time']:.2f}",
                f"{ours['peak_mb']:.0f}",
                "yes" if win else "NO",
            ]
        )
        print(f"done: {name(case)}", file=sys.stderr, flush=True)
    print(
        "APE RMSE against the truth (translation cm, rotation deg), time s (median of "
        f"{args.repeat}), peak memory MB (own process)\n"
    )
    print(
        table(
            [
                "case",
                "poses",
                "input cm",
                "input deg",
                "WNOA cm",
                "WNOA deg",
                "WNOA s",
                "WNOA MB",
                "smooth cm",
                "smooth deg",
                "smooth s",
                "smooth MB",
                "both lower",
            ],
            rows,
        )
    )

    print("\nClean trajectories (no noise added): APE against the exact truth and the estimated noise floor\n")
    clean_rows, clean_ok = [], 0
    for motion, rate, decimals in [("handheld", 100, 4), ("car", 30, 4), ("handheld", 100, None)]:
        res = clean_case(motion, rate, decimals)
        ok = res["out"][0] <= res["in"][0] + res["floor"][0] and res["out"][1] <= res["in"][1] + res["floor"][1]
        clean_ok += ok
        label = f"{motion} {rate} Hz, " + (f"TUM {decimals} decimals" if decimals else "exact")
        clean_rows.append(
            [
                label,
                f"{1000 * res['in'][0]:.4f}",
                f"{res['in'][1]:.5f}",
                f"{1000 * res['out'][0]:.4f}",
                f"{res['out'][1]:.5f}",
                f"{1000 * res['floor'][0]:.4f}",
                f"{res['floor'][1]:.5f}",
                "yes" if ok else "NO",
            ]
        )
    print(
        table(
            ["trajectory", "input mm", "input deg", "smooth mm", "smooth deg", "floor mm", "floor deg", "within floor"],
            clean_rows,
        )
    )

    large = None
    if not args.skip_large:
        large = large_case()
        print("\n100,000 poses (hand-held, 200 Hz, 500 s, 1 cm, 1 deg)\n")
        w = large["wnoa"]
        wnoa_row = (
            [
                "GTSAM WNOA (tuned, in-process call, unlimited stack)",
                large["n"],
                f"{100 * w['ape_trans']:.3f}",
                f"{w['ape_rot']:.3f}",
                f"{w['time']:.2f}",
                f"{w['peak_mb']:.0f}",
            ]
            if "failed" not in w
            else ["GTSAM WNOA (tuned, in-process call, unlimited stack)", large["n"], "failed", w["failed"], "", ""]
        )
        print(
            table(
                ["method", "poses", "APE cm", "APE deg", "time s", "peak MB"],
                [
                    ["input", large["n"], f"{100 * large['in'][0]:.3f}", f"{large['in'][1]:.3f}", "", ""],
                    wnoa_row,
                    [
                        "posegraph smooth (command line, files)",
                        large["n"],
                        f"{100 * large['cli']['ape'][0]:.3f}",
                        f"{large['cli']['ape'][1]:.3f}",
                        f"{large['cli']['time']:.2f}",
                        f"{large['cli']['peak_mb']:.0f}",
                    ],
                ],
            )
        )

    print("\nSummary:")
    print(
        f"- posegraph smooth has lower translation AND rotation APE than the tuned GTSAM WNOA baseline on "
        f"{wins} of {len(cases)} trajectories, and takes no more time on {faster} of {len(cases)}."
    )
    print(f"- clean trajectories within the noise floor: {clean_ok} of {len(clean_rows)}.")
    if large:
        ok = large["cli"]["time"] < 60 and large["cli"]["peak_mb"] < 2048
        print(
            f"- 100,000 poses: {large['cli']['time']:.1f} s and {large['cli']['peak_mb']:.0f} MB peak on the command "
            f"line ({'within' if ok else 'OUTSIDE'} 60 s and 2 GiB)."
        )
    return 0


def report_million(res: dict) -> int:
    """The 1,000,000-pose run's table and its verdict against MILLION_TARGET."""
    cli = res["cli"]
    print(f"\n{res['n']:,} poses (hand-held, 200 Hz, 5,000 s, 1 cm, 1 deg)\n")
    print(
        table(
            ["method", "poses", "APE cm", "APE deg", "time s", "peak MB"],
            [
                ["input", res["n"], f"{100 * res['in'][0]:.3f}", f"{res['in'][1]:.3f}", "", ""],
                [
                    "posegraph smooth (command line, files)",
                    res["n"],
                    f"{100 * cli['ape'][0]:.3f}",
                    f"{cli['ape'][1]:.3f}",
                    f"{cli['time']:.2f}",
                    f"{cli['peak_mb']:.0f}",
                ],
            ],
        )
    )
    ok = cli["time"] < MILLION_TARGET[0] and cli["peak_mb"] < MILLION_TARGET[1]
    print(
        f"- {res['n']:,} poses: {cli['time']:.1f} s and {cli['peak_mb']:.0f} MB peak on the command line "
        f"({'within' if ok else 'OUTSIDE'} {MILLION_TARGET[0]:g} s and {MILLION_TARGET[1] / 1024:g} GiB)."
    )
    return 0 if ok else 1


def clean_case(motion: str, rate: int, decimals: int | None) -> dict:
    """A truth (optionally rounded as a TUM file would be) smoothed with the defaults."""
    import warnings

    from posegraph.io.trajectory import Trajectory, parse_trajectory
    from posegraph.smoothing import smooth

    case = (motion, rate, 60, 0.0, 0.0, 11)
    t, truth, _ = make_case(case)
    traj = Trajectory(t, truth, "tum")
    if decimals is not None:
        from posegraph.lie import rotations as rot

        q = rot.matrix_to_quaternion(truth[:, :3, :3])
        text = "".join(
            f"{a:.6f} " + " ".join(f"{v:.{decimals}f}" for v in row) + "\n"
            for a, row in zip(t, np.concatenate([truth[:, :3, 3], q], axis=1))
        )
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            traj = parse_trajectory(text, "tum")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = smooth(traj)
    return {
        "in": ape(traj.poses, truth),
        "out": ape(r.trajectory.poses, truth),
        "floor": (r.noise.sigma_trans, float(np.degrees(r.noise.sigma_rot))),
    }


def large_case() -> dict:
    t, truth, z = make_case(LARGE)
    small = (LARGE[0], LARGE[1], 60, LARGE[3], LARGE[4], LARGE[5])
    tuned = run_child({"kind": "tune", "case": small})
    # with the default 8 MiB stack GTSAM's WNOA smoother dies of a stack overflow (SIGSEGV) on these
    # 100,001 states (80,001 pass); it is given the largest stack allowed
    wnoa_res = run_child({"kind": "wnoa", "case": LARGE, "repeat": 1, **tuned}, allow_failure=True, big_stack=True)
    return {"n": t.size, "in": ape(z, truth), "wnoa": wnoa_res, "cli": cli_run(t, truth, z)}


def cli_run(t: np.ndarray, truth: np.ndarray, z: np.ndarray) -> dict:
    """``posegraph smooth IN -o OUT -q`` on the noisy poses z written as TUM: wall s, peak MB, APE of the output."""
    from posegraph.io.trajectory import Trajectory, read_trajectory, write_trajectory

    script = os.path.join(os.path.dirname(sys.executable), "posegraph")
    entry = [script] if os.path.exists(script) else [sys.executable, "-m", "posegraph"]
    with tempfile.TemporaryDirectory() as tmp:
        src, dst = os.path.join(tmp, "in.tum"), os.path.join(tmp, "out.tum")
        write_trajectory(Trajectory(t, z, "tum"), src)
        wall, peak, proc = run_measured([*entry, "smooth", src, "-o", dst, "-q"])
        if proc.returncode != 0:
            raise RuntimeError(proc.stderr)
        out = read_trajectory(dst)
    return {"time": wall, "peak_mb": peak, "ape": ape(out.poses, truth)}


def million_case() -> dict:
    """1,000,001 poses (the large case run for 5,000 s) through the command line only: GTSAM's WNOA
    smoother is not run at this size (it needs hours here)."""
    t, truth, z = make_case(MILLION)
    return {"n": t.size, "in": ape(z, truth), "cli": cli_run(t, truth, z)}


if __name__ == "__main__":
    sys.exit(main())
