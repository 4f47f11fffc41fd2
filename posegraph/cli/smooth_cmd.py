"""posegraph smooth INPUT -o OUTPUT: smooth a pose trajectory (TUM, KITTI, EuRoC, g2o), write it, report."""

from __future__ import annotations

import argparse
import math
import sys

from .common import EXIT_FAILED, EXIT_OK, UsageError, add_quiet, require_writable, say, table

FORMATS = ("tum", "kitti", "euroc", "g2o")


def add_parser(sub, name: str) -> None:
    p = sub.add_parser(
        name,
        help="smooth a pose trajectory (TUM, KITTI, EuRoC, g2o)",
        description="Smooth a noisy pose trajectory: keyframe states tied to every input pose by interpolation "
        "factors, a constant-velocity prior on consecutive keyframes, solved by posegraph's own "
        "Levenberg-Marquardt; noise levels estimated from the data unless given. The output is the smoothed "
        "trajectory at every input time (or every --resample-dt seconds), in the input's format, full "
        "precision, written atomically.",
    )
    p.add_argument("input", help="the trajectory: TUM (t tx ty tz qx qy qz qw), KITTI (12 numbers a line), "
                                 "EuRoC ground-truth CSV, or g2o vertices")  # fmt: skip
    p.add_argument("-o", "--output", help="where to write the smoothed trajectory ('.gz' compresses)")
    p.add_argument("--format", choices=FORMATS, help="the input's format (default: from the extension and content)")
    p.add_argument("--out-format", choices=FORMATS, help="the output's format (default: the input's)")
    p.add_argument("--timestamps", metavar="FILE",
                   help="times of a KITTI or g2o input, seconds, one a line (default: the index / --rate)")
    p.add_argument("--out-timestamps", metavar="FILE",
                   help="also write the output's times there (for KITTI or g2o output; needed with --resample-dt)")
    p.add_argument("--rate", type=float, default=10.0, metavar="HZ",
                   help="for KITTI or g2o without a timestamps file: pose i is at i / HZ seconds (default 10)")
    kf = p.add_mutually_exclusive_group()
    kf.add_argument("--keyframe-dt", type=float, metavar="S", help="keyframes every S seconds")
    kf.add_argument("--keyframe-every", type=int, metavar="N", help="a keyframe at every N-th input pose "
                    "(default: from the data rate and the estimated smoothing time, about half of it)")
    p.add_argument("--relative", action="store_true",
                   help="use consecutive input poses as relative measurements (odometry whose drift should not "
                        "be pulled back to its own absolute poses); the first pose stays where it is")  # fmt: skip
    p.add_argument("--sigma-trans", type=float, metavar="M",
                   help="measurement noise per axis, metres (default: estimated from the data)")
    p.add_argument("--sigma-rot", type=float, metavar="DEG",
                   help="measurement noise per axis, degrees (default: estimated from the data)")
    p.add_argument("--smoothness", type=float, default=1.0, metavar="S",
                   help="strength of the motion prior relative to the one estimated from the data "
                        "(its information times S; default 1; above 1 smoother, below 1 closer to the input)")
    p.add_argument("--max-gap", type=float, metavar="S",
                   help="longest gap in time bridged by the motion model; longer ones split the trajectory into "
                        "pieces smoothed separately (default: the larger of 1 s and 20 sampling intervals)")
    p.add_argument("--duplicates", choices=["error", "merge", "drop-later"], default="error",
                   help="poses sharing a timestamp: refuse (default, naming the lines), average them, or keep "
                        "the first")  # fmt: skip
    p.add_argument("--resample-dt", type=float, metavar="S",
                   help="write the output every S seconds instead of at the input times")
    p.add_argument("--max-iters", type=int, default=50, metavar="N", help="iteration limit per piece (default 50)")
    p.add_argument("--gt", metavar="FILE", help="ground truth: APE and RPE of input and output against it")
    p.add_argument("--gt-format", choices=FORMATS, help="the ground truth's format (default: detected)")
    p.add_argument("--gt-timestamps", metavar="FILE", help="times of a KITTI or g2o ground truth")
    p.add_argument("--align", choices=["none", "se3", "sim3"], default="none",
                   help="align each trajectory to the truth before comparing: none (default), se3 (rigid, "
                        "gtsam.Pose3.Align), sim3 (with scale, gtsam.Similarity3.Align)")  # fmt: skip
    p.add_argument("--t-max-diff", type=float, default=0.01, metavar="S",
                   help="largest time difference of a matched pose pair (default 0.01 s)")
    p.add_argument("--rpe-delta", type=float, default=1.0, metavar="S",
                   help="time between the two poses of an RPE pair (default 1 s)")
    p.add_argument("--plot", metavar="FILE.png", help="input, output and truth (top and 3D views), error over time")
    p.add_argument("--report", metavar="FILE.json", help="the numbers and the settings used, as JSON")
    add_quiet(p)


def _positive(flag: str, value, integer: bool = False) -> None:
    if value is None:
        return
    if not (math.isfinite(value) and value > 0) or (integer and value < 1):
        raise UsageError(f"{flag} must be a positive {'whole ' if integer else ''}number")


def _check_args(args: argparse.Namespace) -> None:
    for flag, value in (("--keyframe-dt", args.keyframe_dt), ("--sigma-trans", args.sigma_trans),
                        ("--sigma-rot", args.sigma_rot), ("--smoothness", args.smoothness),
                        ("--max-gap", args.max_gap), ("--resample-dt", args.resample_dt), ("--rate", args.rate),
                        ("--t-max-diff", args.t_max_diff), ("--rpe-delta", args.rpe_delta)):  # fmt: skip
        _positive(flag, value)
    _positive("--keyframe-every", args.keyframe_every, integer=True)
    _positive("--max-iters", args.max_iters, integer=True)
    if args.gt is None:
        for flag, used in (("--gt-format", args.gt_format), ("--gt-timestamps", args.gt_timestamps),
                           ("--align", args.align != "none")):  # fmt: skip
            if used:
                raise UsageError(f"{flag} needs --gt FILE")
    if args.output is None and args.out_timestamps:
        raise UsageError("--out-timestamps needs --output")


def run(args: argparse.Namespace) -> int:
    from ..io.atomic import atomic_outputs, json_bytes, write_bytes
    from ..io.trajectory import encode_trajectory, format_timestamps, read_trajectory
    from ..smoothing import SmoothOptions, smooth

    for flag, path in (("--output", args.output), ("--out-timestamps", args.out_timestamps), ("--plot", args.plot),
                       ("--report", args.report)):  # fmt: skip
        require_writable(flag, path)
    _check_args(args)
    traj = read_trajectory(args.input, args.format, timestamps=args.timestamps, rate=args.rate,
                           duplicates=args.duplicates)  # fmt: skip
    out_format = args.out_format or traj.format
    if args.output and out_format in ("kitti", "g2o") and args.resample_dt and not args.out_timestamps:
        raise UsageError(f"--resample-dt with {out_format} output makes new times that {out_format} cannot hold: "
                         "add --out-timestamps FILE")
    gt = None
    if args.gt:
        gt = read_trajectory(args.gt, args.gt_format, timestamps=args.gt_timestamps, rate=args.rate,
                             duplicates=args.duplicates)  # fmt: skip
    if len(traj) < 3:
        raise UsageError(f"{traj.source}: {len(traj)} poses: smoothing needs at least 3")
    duration = float(traj.timestamps[-1] - traj.timestamps[0])
    rate = (len(traj) - 1) / duration if duration > 0 else float("nan")
    say(args, f"{traj.source}: {traj.format}, {len(traj)} poses over {duration:.6g} s ({rate:.4g} Hz)")

    options = SmoothOptions(
        keyframe_dt=args.keyframe_dt, keyframe_every=args.keyframe_every, relative=args.relative,
        sigma_trans=args.sigma_trans, sigma_rot=None if args.sigma_rot is None else math.radians(args.sigma_rot),
        smoothness=args.smoothness, max_gap=args.max_gap, resample_dt=args.resample_dt, max_iters=args.max_iters,
    )  # fmt: skip

    def progress(piece: int, pieces: int, it) -> None:
        if pieces > 10 and it.iteration:
            return
        if it.iteration == 0:
            head = f"piece {piece + 1}/{pieces}" if pieces > 1 else "smoothing"
            say(args, f"{head}: {'iter':>5} {'cost':>18} {'lambda':>9} {'time s':>8}")
        pad = " " * (len(f"piece {piece + 1}/{pieces}") if pieces > 1 else len("smoothing"))
        say(args, f"{pad}  {it.iteration:>5} {it.cost:18.10g} {it.lambda_:9.1e} {it.time_s:8.2f}")

    try:
        result = smooth(traj, options, progress=progress)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    n = result.noise
    how = {k: ("estimated" if k in n.estimated else "given") for k in ("sigma_trans", "sigma_rot")}
    what = "per increment" if n.relative else "per pose"
    say(args, f"noise {what}: sigma_trans {n.sigma_trans:.4g} m ({how['sigma_trans']}), sigma_rot "
              f"{math.degrees(n.sigma_rot):.4g} deg ({how['sigma_rot']}); motion prior (body acceleration PSD, "
              f"estimated, x{args.smoothness:g}): translation [{', '.join(f'{v:.3g}' for v in n.q_psd[:3])}] "
              f"(m/s^2)^2/Hz, rotation [{', '.join(f'{v:.3g}' for v in n.q_psd[3:])}] (rad/s^2)^2/Hz")  # fmt: skip
    every = f"every {result.keyframe_every} poses, " if result.keyframe_every else ""
    say(args, f"keyframes: {result.num_keyframes} ({every}{result.keyframe_spacing:.4g} s apart) in "
              f"{len(result.pieces)} piece{'s' if len(result.pieces) > 1 else ''}")  # fmt: skip
    for note in result.notes:
        if "motion prior refined" in note:
            say(args, note)

    out = result.trajectory
    if args.output and out_format in ("kitti", "g2o") and not args.out_timestamps and traj.timed \
            and traj.format in ("tum", "euroc"):
        say(args, f"note: {out_format} holds no times; the output's are those of the input "
                  "(--out-timestamps FILE writes them)")  # fmt: skip
    metrics = _evaluate(args, traj, out, gt) if gt is not None else None
    report = None
    if args.report:
        report = {"input": str(args.input), "format": traj.format, "output": args.output, "out_format": out_format,
                  "settings": _settings(args), **result.to_dict(), "warnings": list(traj.warnings)}  # fmt: skip
        if metrics is not None:
            report["metrics"] = {label: e.to_dict() for label, e in metrics.items()}
            report["metrics"].update(align=args.align, ground_truth=str(args.gt), rpe_delta_s=args.rpe_delta)
    with atomic_outputs(args.output, args.out_timestamps, args.report, args.plot) as (o, ts, rep, plot):  # all or none
        if o:
            write_bytes(o, encode_trajectory(out, out_format, args.output.endswith(".gz")))
        if ts:
            write_bytes(ts, format_timestamps(out).encode("utf-8"))
        if rep:
            write_bytes(rep, json_bytes(report))
        if plot:
            from ..plots.trajectory import plot_smoothing

            if metrics is not None:
                plot_smoothing(plot, (metrics["input"].times, metrics["input"].aligned),
                               (metrics["smoothed"].times, metrics["smoothed"].aligned),
                               _matched_truth(out, gt, args.t_max_diff), metrics,
                               title=f"{traj.source} (align {args.align})")  # fmt: skip
            else:
                plot_smoothing(plot, (traj.timestamps, traj.poses), (out.timestamps, out.poses), title=traj.source)

    costs = result.to_dict()
    reasons = sorted({p["termination"] for p in costs["pieces"]})
    print(table(["poses in", "poses out", "keyframes", "pieces", "start cost", "final cost", "iterations", "time s",
                 "termination"],
                [[len(traj), len(out), result.num_keyframes, len(result.pieces), costs["initial_cost"],
                  costs["final_cost"], costs["iterations"], round(result.time_s, 3),
                  reasons[0] if len(reasons) == 1 else "; ".join(reasons)]]))  # fmt: skip
    if metrics is not None:
        rows = []
        for label, e in metrics.items():
            for what_, s, scale, unit in (("APE trans", e.ape_trans, 100, "cm"), ("APE rot", e.ape_rot, 1, "deg"),
                                          ("RPE trans", e.rpe_trans, 100, "cm"), ("RPE rot", e.rpe_rot, 1, "deg")):
                rows.append([label, f"{what_} [{unit}]", s.rmse * scale, s.mean * scale, s.median * scale,
                             s.max * scale, s.count])  # fmt: skip
        print()
        print(table(["trajectory", "error", "rmse", "mean", "median", "max", "pairs"], rows))
    for flag, path in (("written", args.output), ("timestamps", args.out_timestamps), ("report", args.report),
                       ("plot", args.plot)):  # fmt: skip
        if path:
            say(args, f"{flag}: {path}")
    if not result.ok:
        print("posegraph smooth: the optimisation failed (a piece's cost did not go down); see the report",
              file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK


def _evaluate(args, traj, out, gt) -> dict:
    from ..trajectory.metrics import evaluate

    metrics = {}
    for label, tr in (("input", traj), ("smoothed", out)):
        try:
            metrics[label] = evaluate(tr, gt, align=args.align, t_max_diff=args.t_max_diff, rpe_delta=args.rpe_delta)
        except ValueError as exc:
            raise UsageError(f"--gt {args.gt}: {label}: {exc}") from None
    return metrics


def _matched_truth(out, gt, t_max_diff):
    from ..trajectory.metrics import associate

    _, i_gt = associate(out.timestamps, gt.timestamps, t_max_diff)
    if i_gt.size == 0:
        return None
    return gt.timestamps[i_gt], gt.poses[i_gt]


def _settings(args: argparse.Namespace) -> dict:
    keys = ("format", "out_format", "timestamps", "rate", "keyframe_dt", "keyframe_every", "relative", "sigma_trans",
            "sigma_rot", "smoothness", "max_gap", "duplicates", "resample_dt", "max_iters", "gt", "gt_format",
            "align", "t_max_diff", "rpe_delta")  # fmt: skip
    out = {k: getattr(args, k) for k in keys}
    out["sigma_rot_unit"] = "deg"
    return out
