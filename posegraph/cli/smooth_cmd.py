"""posegraph smooth INPUT -o OUTPUT: smooth a pose trajectory (TUM, KITTI, EuRoC, g2o), write it, report."""

from __future__ import annotations

import argparse
import math
import os
import sys

from . import signals
from .common import (
    EXIT_FAILED,
    EXIT_OK,
    UsageError,
    add_force,
    check_files,
    flag_names,
    outputs,
    progress_text,
    say,
    show_outputs,
    usage_errors,
)
from .trajectory_args import (
    add_comparison,
    add_duplicates,
    add_ground_truth,
    add_plot_mode,
    add_rate,
    add_timestamps,
    check_metric_settings,
    check_overlap,
    check_plot_mode,
    describe,
    evaluate_against,
    read,
)

__all__ = ["HELP", "DESCRIPTION", "OPTION_FLAGS", "SETTINGS", "add_arguments", "run"]

HELP = "smooth a pose trajectory (TUM, KITTI, EuRoC, g2o)"
DESCRIPTION = (
    "Smooth a noisy pose trajectory: keyframe states tied to every input pose by interpolation "
    "factors, a constant-velocity prior on consecutive keyframes, solved by posegraph's own "
    "Levenberg-Marquardt; noise levels estimated from the data unless given. The output is the smoothed "
    "trajectory at every input time (or every --resample-dt seconds), in the input's format, full "
    "precision, written atomically."
)
# SmoothOptions' fields, each set by the flag of its name
OPTION_FLAGS = flag_names(
    "keyframe_dt", "keyframe_every", "sigma_trans", "sigma_rot", "smoothness", "max_gap", "resample_dt", "max_iters"
)
# the flags a report records
SETTINGS = (
    "format out_format timestamps rate keyframe_dt keyframe_every relative sigma_trans sigma_rot smoothness max_gap "
    "duplicates resample_dt max_iters gt gt_format align t_max_diff rpe_delta plot_mode"
).split()


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags; the formats, duplicate policies and alignments are the library's."""
    from ..io.trajectory import FORMATS

    p.add_argument(
        "input",
        help="the trajectory: TUM (t tx ty tz qx qy qz qw), KITTI (12 numbers a line), "
        "EuRoC ground-truth CSV, or g2o vertices; - reads standard input",
    )
    p.add_argument("-o", "--output", help="where to write the smoothed trajectory ('.gz' compresses)")
    p.add_argument("--format", choices=FORMATS, help="the input's format (default: from the extension and content)")
    p.add_argument("--out-format", choices=FORMATS, help="the output's format (default: the input's)")
    add_timestamps(
        p,
        "also write the output's times there (for KITTI or g2o output; needed with --resample-dt)",
    )
    add_rate(p)
    kf = p.add_mutually_exclusive_group()
    kf.add_argument("--keyframe-dt", type=float, metavar="S", help="keyframes every S seconds")
    kf.add_argument(
        "--keyframe-every",
        type=int,
        metavar="N",
        help="a keyframe at every N-th input pose "
        "(default: from the data rate and the estimated smoothing time, about half of it)",
    )
    p.add_argument(
        "--relative",
        action="store_true",
        help="use consecutive input poses as relative measurements (odometry whose drift should not "
        "be pulled back to its own absolute poses); the first pose stays where it is",
    )
    p.add_argument(
        "--sigma-trans",
        type=float,
        metavar="M",
        help="measurement noise per axis, metres (default: estimated from the data)",
    )
    p.add_argument(
        "--sigma-rot",
        type=float,
        metavar="DEG",
        help="measurement noise per axis, degrees (default: estimated from the data)",
    )
    p.add_argument(
        "--smoothness",
        type=float,
        default=1.0,
        metavar="S",
        help="strength of the motion prior relative to the one estimated from the data "
        "(its information times S; default 1; above 1 smoother, below 1 closer to the input)",
    )
    p.add_argument(
        "--max-gap",
        type=float,
        metavar="S",
        help="longest gap in time bridged by the motion model; longer ones split the trajectory into "
        "pieces smoothed separately (default: the larger of 1 s and 20 sampling intervals)",
    )
    add_duplicates(p, "in the input and in --gt alike")
    p.add_argument(
        "--resample-dt", type=float, metavar="S", help="write the output every S seconds instead of at the input times"
    )
    p.add_argument("--max-iters", type=int, default=50, metavar="N", help="iteration limit per piece (default 50)")
    add_ground_truth(p, "ground truth: APE and RPE of input and output against it")
    add_comparison(p, "time between the two poses of an RPE pair, seconds (default 1)")
    p.add_argument("--plot", metavar="FILE.png", help="input, output and truth (plane and 3D views), error over time")
    add_plot_mode(p, " (else the input)")
    p.add_argument("--report", metavar="FILE.json", help="the numbers and the settings used, as JSON")
    add_force(p)


def _check_flags(args: argparse.Namespace) -> None:
    """What only the command line can get wrong: flags that need another, and the metrics' settings."""
    if args.gt is None:
        for flag, used in (
            ("--gt-format", args.gt_format),
            ("--gt-timestamps", args.gt_timestamps),
            ("--align", args.align != "none"),
        ):
            if used:
                raise UsageError(f"{flag} needs --gt FILE")
    if args.output is None and args.out_timestamps:
        raise UsageError("--out-timestamps needs --output")
    check_plot_mode(args)
    check_metric_settings(args)


def _options(args: argparse.Namespace):
    """SmoothOptions from the flags (the library checks them; its messages name the field, here the flag)."""
    from ..smoothing import SmoothOptions

    with usage_errors(OPTION_FLAGS):
        return SmoothOptions(
            keyframe_dt=args.keyframe_dt,
            keyframe_every=args.keyframe_every,
            relative=args.relative,
            sigma_trans=args.sigma_trans,
            sigma_rot=None if args.sigma_rot is None else math.radians(args.sigma_rot),
            smoothness=args.smoothness,
            max_gap=args.max_gap,
            resample_dt=args.resample_dt,
            max_iters=args.max_iters,
        )


def run(args: argparse.Namespace) -> int:
    """Check flags and files, read, smooth, evaluate; write all outputs (or none, if it failed), summarise."""
    from ..smoothing import smooth

    inputs = [("", args.input), ("--timestamps", args.timestamps), ("--gt", args.gt)]
    inputs.append(("--gt-timestamps", args.gt_timestamps))
    check_files(args, [(flag, path, path) for flag, path in inputs], _outputs(args))
    _check_flags(args)
    options = _options(args)
    traj = read(args, args.input, args.format, args.timestamps)
    out_format = args.out_format or traj.format
    _check_output_times(args, traj, out_format)
    gt = read(args, args.gt, args.gt_format, args.gt_timestamps) if args.gt else None
    if gt is not None:
        check_overlap(args, traj, gt)
    say(args, f"{traj.source}: {describe(traj)}")

    def progress(piece: int, pieces: int, it) -> None:
        signals.checkpoint()
        if pieces <= 10 or not it.iteration:
            say(args, progress_text(it, f"piece {piece + 1}/{pieces}: " if pieces > 1 else "smoothing: "))

    with usage_errors(OPTION_FLAGS, source=traj.source):
        result = smooth(traj, options, progress=progress)
    signals.checkpoint()
    _say_settings(args, result)
    out = result.trajectory
    metrics = _evaluate(args, traj, out, gt) if gt is not None else None
    if not result.ok:
        _summary(traj, result, metrics)
        print(f"posegraph smooth: {traj.source}: {_failure(result)}; nothing written", file=sys.stderr)
        return EXIT_FAILED
    _write(args, traj, result, out_format, metrics, gt)
    _summary(traj, result, metrics)
    labels = ("written", "timestamps", "report", "plot")
    show_outputs(args, *((label, path) for label, (_, path) in zip(labels, _outputs(args))))
    return EXIT_OK


def _outputs(args: argparse.Namespace) -> tuple[tuple[str, str | None], ...]:
    """(flag, path or None) of every output, in the order they are written."""
    return (
        ("--output", args.output),
        ("--out-timestamps", args.out_timestamps),
        ("--report", args.report),
        ("--plot", args.plot),
    )


def _failure(result) -> str:
    """Why a smoothing run failed, naming the pieces."""
    bad = [
        k + 1
        for k, p in enumerate(result.pieces)
        if p.result is not None
        and not (math.isfinite(p.result.final_cost) and p.result.final_cost <= p.result.initial_cost)
    ]
    if not bad:
        return "the optimisation failed (a piece did not leave its start, or an output pose is not finite)"
    which = f"piece {bad[0]}" if len(bad) == 1 else f"pieces {', '.join(map(str, bad))}"
    return f"the optimisation failed ({which} of {len(result.pieces)}: the cost did not go down)"


def _check_output_times(args: argparse.Namespace, traj, out_format: str) -> None:
    """An output format without times: refused for resampled output unless --out-timestamps, else a note."""
    from ..io.trajectory import TIMED_FORMATS

    if not args.output or out_format in TIMED_FORMATS or args.out_timestamps:
        return
    if args.resample_dt:
        raise UsageError(
            f"--resample-dt with {out_format} output makes new times that {out_format} cannot hold: "
            "add --out-timestamps FILE"
        )
    if traj.timed and traj.format in TIMED_FORMATS:
        say(
            args,
            f"note: {out_format} holds no times; the output's are those of the input "
            "(--out-timestamps FILE writes them)",
        )


def _say_settings(args: argparse.Namespace, result) -> None:
    """The noise levels, the motion prior and the keyframes used."""
    n = result.noise
    how = {k: ("estimated" if k in n.estimated else "given") for k in ("sigma_trans", "sigma_rot")}
    what = "per increment" if n.relative else "per pose"
    say(
        args,
        f"noise {what}: sigma_trans {n.sigma_trans:.4g} m ({how['sigma_trans']}), sigma_rot "
        f"{math.degrees(n.sigma_rot):.4g} deg ({how['sigma_rot']}); motion prior (body acceleration PSD, "
        f"estimated, x{args.smoothness:g}): translation [{', '.join(f'{v:.3g}' for v in n.q_psd[:3])}] "
        f"(m/s^2)^2/Hz, rotation [{', '.join(f'{v:.3g}' for v in n.q_psd[3:])}] (rad/s^2)^2/Hz",
    )
    every = f"every {result.keyframe_every} poses, " if result.keyframe_every else ""
    say(
        args,
        f"keyframes: {result.num_keyframes} ({every}{result.keyframe_spacing:.4g} s apart) in "
        f"{len(result.pieces)} piece{'s' if len(result.pieces) > 1 else ''}",
    )
    for note in result.notes:
        if "motion prior refined" in note:
            say(args, note)


def _report(args: argparse.Namespace, traj, result, out_format: str, metrics: dict | None) -> dict:
    """The JSON report: files, settings, the result, warnings and metrics."""
    settings = {k: getattr(args, k) for k in SETTINGS}
    settings["sigma_rot_unit"] = "deg"
    report = {
        "input": str(args.input),
        "format": traj.format,
        "output": args.output,
        "out_format": out_format,
        "settings": settings,
        **result.to_dict(),
        "warnings": list(traj.warnings),
    }
    if metrics is not None:
        report["metrics"] = {label: e.to_dict() for label, e in metrics.items()}
        report["metrics"].update(align=args.align, ground_truth=str(args.gt), rpe_delta_s=args.rpe_delta)
    return report


def _write(args: argparse.Namespace, traj, result, out_format: str, metrics: dict | None, gt) -> None:
    """The output, its times, the report and the plot: all or none."""
    from ..io.atomic import json_bytes
    from ..io.trajectory import encode_trajectory, format_timestamps

    out = result.trajectory
    with outputs(args, *_outputs(args)) as files:
        if args.output:
            files.write(0, encode_trajectory(out, out_format, args.output.endswith(".gz")))
        if args.out_timestamps:
            files.write(1, format_timestamps(out).encode("utf-8"))
        if args.report:
            files.write(2, json_bytes(_report(args, traj, result, out_format, metrics)))
        if args.plot:
            with files.writing(3) as plot:
                _plot(args, plot, traj, out, metrics, gt)


def _plot(args: argparse.Namespace, path: str, traj, out, metrics: dict | None, gt) -> None:
    """The plot: titled by the input's base name, in the --plot-mode plane."""
    from ..plots.trajectory import plot_smoothing

    name, plane = os.path.basename(traj.source), args.plot_mode or "auto"
    if metrics is None:
        plot_smoothing(path, (traj.timestamps, traj.poses), (out.timestamps, out.poses), title=name, plane=plane)
        return
    plot_smoothing(
        path,
        (metrics["input"].times, metrics["input"].aligned),
        (metrics["smoothed"].times, metrics["smoothed"].aligned),
        _matched_truth(out, gt, args.t_max_diff),
        metrics,
        title=f"{name} (align {args.align})",
        plane=plane,
    )


def _summary(traj, result, metrics: dict | None) -> None:
    """The result table, and the error table against the truth."""
    from ..io.tables import table

    costs = result.to_dict()
    reasons = sorted({p["termination"] for p in costs["pieces"]})
    print(
        table(
            [
                "poses in",
                "poses out",
                "keyframes",
                "pieces",
                "start cost",
                "final cost",
                "iterations",
                "time s",
                "termination",
            ],
            [
                [
                    len(traj),
                    len(result.trajectory),
                    result.num_keyframes,
                    len(result.pieces),
                    costs["initial_cost"],
                    costs["final_cost"],
                    costs["iterations"],
                    round(result.time_s, 3),
                    "; ".join(reasons),
                ]
            ],
        )
    )
    if metrics is None:
        return
    rows = []
    for label, e in metrics.items():
        for what, s, scale, unit in (
            ("APE trans", e.ape_trans, 100, "cm"),
            ("APE rot", e.ape_rot, 1, "deg"),
            ("RPE trans", e.rpe_trans, 100, "cm"),
            ("RPE rot", e.rpe_rot, 1, "deg"),
        ):
            rows.append(
                [label, f"{what} [{unit}]", s.rmse * scale, s.mean * scale, s.median * scale, s.max * scale, s.count]
            )
    print()
    print(table(["trajectory", "error", "rmse", "mean", "median", "max", "pairs"], rows))


def _evaluate(args: argparse.Namespace, traj, out, gt) -> dict:
    """APE and RPE of the input and the output against the truth."""
    return {label: evaluate_against(args, tr, gt, label) for label, tr in (("input", traj), ("smoothed", out))}


def _matched_truth(out, gt, t_max_diff: float):
    """The truth's poses matched to the output's times (for the plot), or None."""
    from ..trajectory.metrics import associate

    _, i_gt = associate(out.timestamps, gt.timestamps, t_max_diff)
    if i_gt.size == 0:
        return None
    return gt.timestamps[i_gt], gt.poses[i_gt]
