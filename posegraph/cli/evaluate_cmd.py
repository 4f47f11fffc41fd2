"""posegraph evaluate EST [EST ...] --gt GT: APE and RPE of trajectories against a ground truth, as evo does."""

from __future__ import annotations

import argparse
import os
from typing import NamedTuple

from .common import EXIT_OK, UsageError, add_force, check_files, outputs, say, show_outputs
from .trajectory_args import (
    add_comparison,
    add_duplicates,
    add_ground_truth,
    add_plot_mode,
    add_rate,
    check_metric_settings,
    check_overlap,
    check_plot_mode,
    describe,
    evaluate_against,
    read,
)

__all__ = [
    "HELP",
    "DESCRIPTION",
    "SETTINGS",
    "STATS",
    "add_arguments",
    "rpe_title",
    "archive_names",
    "distinct",
    "run",
]

HELP = "APE and RPE of trajectories against a ground truth (TUM, KITTI, EuRoC, g2o)"
DESCRIPTION = (
    "Compare one or more estimated trajectories with a ground truth: poses matched by time, aligned "
    "(none, se3, sim3), then the absolute pose error (APE) of every matched pose and the relative pose "
    "error (RPE) of pose pairs D frames, seconds or metres apart, as evo_ape and evo_rpe compute them. "
    "Prints one row per estimate (translation in m, rotation in deg); writes a report, a plot and evo's "
    "result archives on request, all or none."
)
# the flags a report records
SETTINGS = (
    "format gt_format timestamps gt_timestamps rate duplicates align t_max_diff t_offset n_to_align align_origin "
    "rpe_delta rpe_unit all_pairs max_pair_gap rpe_pairs_from plot_mode"
).split()
STATS = ("rmse", "mean", "median", "std", "min", "max")  # the columns of each error in the table
_UNITS = {"frames": ("frame", "frames"), "seconds": ("s", "s"), "meters": ("m", "m")}


class _Run(NamedTuple):
    """One estimate: its label, the path given, the trajectory read, its errors."""

    label: str
    path: str
    trajectory: object
    errors: object


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags; formats, alignments, RPE units and pair choices are the library's."""
    from ..io.trajectory import FORMATS
    from ..trajectory.metrics import PAIRS_FROM, RPE_UNITS

    p.add_argument(
        "estimates",
        nargs="+",
        metavar="EST",
        help="estimated trajectories: TUM (t tx ty tz qx qy qz qw), KITTI (12 numbers a line), EuRoC CSV, "
        "or g2o vertices; - reads standard input",
    )
    add_ground_truth(p, "the ground truth (required), in any of the same formats", required=True)
    p.add_argument("--format", choices=FORMATS, help="the estimates' format (default: each one's, detected)")
    p.add_argument(
        "--timestamps",
        metavar="FILE",
        action="append",
        help="times of KITTI or g2o estimates, seconds, one a line: once (for every KITTI or g2o estimate), or "
        "once per estimate in their order (default: the index / --rate)",
    )
    add_rate(p)
    add_duplicates(p, "in every estimate and in --gt alike")
    add_comparison(p, "the step between the two poses of an RPE pair, in --rpe-unit (default 1)")
    p.add_argument(
        "--t-offset",
        type=float,
        default=0.0,
        metavar="S",
        help="added to every estimate's times before matching (default 0 s)",
    )
    p.add_argument(
        "--n-to-align",
        type=int,
        metavar="N",
        help="with --align se3 or sim3: align on the first N (>= 3) matched poses only (default: all)",
    )
    p.add_argument(
        "--align-origin",
        action="store_true",
        help="move each estimate so that its first matched pose is the truth's (instead of --align se3 / sim3)",
    )
    p.add_argument(
        "--rpe-unit",
        choices=RPE_UNITS,
        default="seconds",
        help="unit of --rpe-delta: frames (matched poses), seconds (default) or meters (path length)",
    )
    p.add_argument(
        "--all-pairs",
        action="store_true",
        help="a pair from every matched pose: frames (i, i+D); meters and seconds, the pose nearest D further "
        "on, within 10%% (default, as evo: frames and meters pairs one after another, each starting where the "
        "last ended; seconds, every pose with the first at least D later)",
    )
    p.add_argument(
        "--max-pair-gap",
        type=float,
        metavar="S",
        help="drop RPE pairs whose span holds a ground-truth gap (consecutive stamps) longer than S seconds, and "
        "count them (default: 10 times the ground truth's median interval; inf keeps every pair, as evo)",
    )
    p.add_argument(
        "--rpe-pairs-from",
        choices=PAIRS_FROM,
        default=PAIRS_FROM[0],
        help="the poses whose times or path length choose the RPE pairs: the reference (the matched ground "
        "truth; default) or the aligned estimate (evo's default, without its --pairs_from_reference)",
    )
    p.add_argument(
        "--plot",
        metavar="FILE.png",
        help="the trajectories in a plane (estimates aligned), APE and RPE over time, lines broken at gaps",
    )
    add_plot_mode(p)
    p.add_argument(
        "--report",
        metavar="FILE.json",
        help="files, settings, and per estimate every statistic, the dropped pairs, the alignment and scale, "
        "and the error of every pose and pair with its times",
    )
    p.add_argument(
        "--save-results",
        metavar="FILE.zip",
        help="evo's result archives (evo_res reads them): one estimate gives FILE.zip (APE, as evo_ape's "
        "--save_results) and FILE-rpe.zip; several give FILE-STEM-ape.zip and FILE-STEM-rpe.zip each, STEM "
        "the estimate's file name without its extension (-2, -3 added to a repeated one)",
    )
    add_force(p)


def run(args: argparse.Namespace) -> int:
    """Check flags and files, read the truth and every estimate, evaluate; write the outputs (all or none),
    print the table."""
    stamps = _timestamps(args)
    archives = archive_names(args.save_results, args.estimates) if args.save_results else []
    inputs = [("", path, path) for path in args.estimates]
    inputs += [("--timestamps", path, path) for path in dict.fromkeys(args.timestamps or ())]
    inputs += [("--gt", args.gt, args.gt), ("--gt-timestamps", args.gt_timestamps, args.gt_timestamps)]
    check_files(args, inputs, _outputs(args, archives))
    check_plot_mode(args)
    check_metric_settings(args)
    gt = read(args, args.gt, args.gt_format, args.gt_timestamps)
    say(args, f"{gt.source}: ground truth, {describe(gt)}")
    shared = len(args.timestamps or ()) == 1 < len(args.estimates)  # one file for the KITTI and g2o ones
    runs = []
    for label, path, times in zip(_labels(args.estimates), args.estimates, stamps):
        est = read(args, path, args.format, times, untimed_only=shared)
        check_overlap(args, est, gt, f"estimate {path}")
        errors = evaluate_against(args, est, gt, path)
        say(args, f"{est.source}: {describe(est)}; {_matching(errors)}")
        runs.append(_Run(label, path, est, errors))
    _check_archives(archives, runs)
    _write(args, gt, runs, archives)
    print(_table(args, runs))
    shown = [("report", args.report), ("plot", args.plot), *(("results", path) for _, _, path in archives)]
    show_outputs(args, *shown)
    return EXIT_OK


# ------------------------------------------------------------------ names ---


def distinct(names: list[str]) -> list[str]:
    """The names with a repeated one made unique: its second use gets '-2', its third '-3' (skipping
    names already taken)."""
    taken, out = set(names), []
    for k, name in enumerate(names):
        if name in names[:k]:
            n = 2
            while f"{name}-{n}" in taken:
                n += 1
            name = f"{name}-{n}"
            taken.add(name)
        out.append(name)
    return out


def _stem(path: str) -> str:
    """A file's name without '.gz' and its extension ('stdin' for -)."""
    if path == "-":
        return "stdin"
    name = os.path.basename(path)
    name = name[:-3] if name.lower().endswith(".gz") else name
    return os.path.splitext(name)[0] or name


def archive_names(target: str, estimates: list[str]) -> list[tuple[int, str, str]]:
    """(estimate index, 'ape' or 'rpe', path) of every --save-results archive: one estimate, FILE.zip (APE)
    and FILE-rpe.zip; several, FILE-STEM-ape.zip and FILE-STEM-rpe.zip (``distinct`` stems).
    UsageError unless ``target`` ends in .zip."""
    base, ext = os.path.splitext(target)
    if ext.lower() != ".zip" or not os.path.basename(base):
        raise UsageError(f"--save-results {target}: give a .zip file name (evo's result archive)")
    if len(estimates) == 1:
        return [(0, "ape", target), (0, "rpe", f"{base}-rpe{ext}")]
    stems = distinct([_stem(p) for p in estimates])
    return [(k, metric, f"{base}-{stem}-{metric}{ext}") for k, stem in enumerate(stems) for metric in ("ape", "rpe")]


def _labels(estimates: list[str]) -> list[str]:
    """How the table and the plot call each estimate: its file name, or the path given where two share one."""
    names = [os.path.basename(p) if p != "-" else "<stdin>" for p in estimates]
    if len(set(names)) < len(names):
        names = list(estimates)
    return distinct(names)


def rpe_title(delta: float, unit: str) -> str:
    """'RPE 1 s', 'RPE 1 frame', 'RPE 5 frames', 'RPE 2 m': the RPE's step and unit."""
    one, many = _UNITS[unit]
    return f"RPE {delta:g} {one if delta == 1 else many}"


# ------------------------------------------------------------------ flags ---


def _timestamps(args: argparse.Namespace) -> list[str | None]:
    """The timestamps file of each estimate: none, one for all, or one each."""
    given, n = args.timestamps or [], len(args.estimates)
    if len(given) > 1 and len(given) != n:
        raise UsageError(
            f"--timestamps given {len(given)} times for {n} estimate{'s' if n > 1 else ''}: "
            "give it once (for every estimate) or once per estimate"
        )
    return list(given) if len(given) == n else [given[0] if given else None] * n


def _outputs(args: argparse.Namespace, archives: list[tuple[int, str, str]]) -> tuple[tuple[str, str | None], ...]:
    """(flag, path or None) of every output, in the order they are written."""
    return (
        ("--report", args.report),
        ("--plot", args.plot),
        *(("--save-results", path) for _, _, path in archives),
    )


def _check_archives(archives: list[tuple[int, str, str]], runs: list[_Run]) -> None:
    """An RPE archive needs pairs (evo writes none without): refused before anything is written."""
    for k, metric, path in archives:
        if metric == "rpe" and runs[k].errors.rpe_trans.count == 0:
            raise UsageError(
                f"--save-results {path}: {runs[k].path} has no RPE pair to write (a smaller --rpe-delta, or "
                "--max-pair-gap inf?)"
            )


# ---------------------------------------------------------------- results ---


def _matching(e) -> str:
    """The progress line's tail: poses matched, pairs, the alignment."""
    scale = f", scale {e.scale:.6g}" if e.settings.get("align") == "sim3" else ""
    dropped = f" ({e.dropped_pairs} dropped)" if e.dropped_pairs else ""
    return f"{e.ape_trans.count} poses matched, {e.rpe_trans.count} RPE pairs{dropped}{scale}"


def _table(args: argparse.Namespace, runs: list[_Run]) -> str:
    """Four rows per estimate (APE and RPE, translation in m and rotation in deg): the count of matched poses
    or pairs, the pairs dropped at gaps, and the statistics."""
    from ..io.tables import table

    rpe = rpe_title(args.rpe_delta, args.rpe_unit)
    errors = (("APE", "m", "ape_trans"), ("APE", "deg", "ape_rot"), (rpe, "m", "rpe_trans"), (rpe, "deg", "rpe_rot"))
    headers = ["estimate", "error", "unit", "count", "dropped", *STATS]
    rows = []
    for r in runs:
        e = r.errors
        for name, unit, field in errors:
            stats = getattr(e, field)
            dropped = e.dropped_pairs if name == rpe else ""
            rows.append([r.label, name, unit, stats.count, dropped, *(f"{getattr(stats, k):.4g}" for k in STATS)])
    return table(headers, rows, align="<<<" + ">" * (len(headers) - 3))


def _report(args: argparse.Namespace, gt, runs: list[_Run]) -> dict:
    """The JSON report: the files, the settings, and per estimate what evo's --save_results holds."""
    settings = {k: getattr(args, k) for k in SETTINGS}
    if settings.get("max_pair_gap") == float("inf"):
        settings["max_pair_gap"] = "inf"  # JSON has no infinity; None (null) is the default rule
    settings["rpe"] = rpe_title(args.rpe_delta, args.rpe_unit)
    return {
        "ground_truth": {"file": args.gt, "format": gt.format, "poses": len(gt), "warnings": list(gt.warnings)},
        "settings": settings,
        "estimates": [_estimate_report(r) for r in runs],
    }


def _estimate_report(r: _Run) -> dict:
    """One estimate's part of the report: the file, the statistics, the dropped pairs, the alignment and
    scale, the settings applied, every matched pose's APE and every pair's RPE with their times."""
    e, traj = r.errors, r.trajectory
    return {
        "name": r.label,
        "file": r.path,
        "format": traj.format,
        "poses": len(traj),
        "warnings": list(traj.warnings),
        **e.to_dict(),
        "per_pose": e.per_pose(),
        "per_pair": e.per_pair(),
    }


# ----------------------------------------------------------------- output ---


def _write(args: argparse.Namespace, gt, runs: list[_Run], archives: list[tuple[int, str, str]]) -> None:
    """The report, the plot and the archives: all or none."""
    from ..io.atomic import json_bytes

    with outputs(args, *_outputs(args, archives)) as files:
        if args.report:
            files.write(0, json_bytes(_report(args, gt, runs)))
        if args.plot:
            with files.writing(1) as plot:
                _plot(args, plot, gt, runs)
        if archives:
            from ..io.evo_results import evo_result_bytes

            for n, (k, metric, _) in enumerate(archives):
                data = evo_result_bytes(runs[k].errors, metric, est_name=runs[k].path, ref_name=args.gt)
                files.write(2 + n, data)


def _plot(args: argparse.Namespace, path: str, gt, runs: list[_Run]) -> None:
    """The plot: the truth over the matched span, every estimate; titled by the files' base names."""
    from ..plots.evaluation import plot_evaluation

    lo = min(float(r.errors.gt_times[0]) for r in runs)
    hi = max(float(r.errors.gt_times[-1]) for r in runs)
    keep = (gt.timestamps >= lo) & (gt.timestamps <= hi)
    names = ", ".join(r.label for r in runs) if len(runs) <= 3 else f"{len(runs)} estimates"
    plot_evaluation(
        path,
        [(r.label, r.errors) for r in runs],
        (gt.timestamps[keep], gt.poses[keep]),
        rpe_label=rpe_title(args.rpe_delta, args.rpe_unit),
        plane=args.plot_mode or "auto",
        title=f"{names} against {os.path.basename(gt.source)} (align {args.align})",
    )
