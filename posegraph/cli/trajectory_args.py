"""The trajectory flags that ``smooth`` and ``evaluate`` share, and what they do: a trajectory read as
the flags say, the ground truth checked against an estimate's times, the comparison's settings as
``posegraph.trajectory.metrics.evaluate`` takes them, the plane of the plot.

Nothing heavy at import: the flags take their choices from the library inside the functions that add them.
"""

from __future__ import annotations

import argparse

from .common import UsageError, flag_names, usage_errors

__all__ = [
    "METRIC_FLAGS",
    "add_rate",
    "add_timestamps",
    "add_duplicates",
    "add_ground_truth",
    "add_comparison",
    "add_plot_mode",
    "read",
    "describe",
    "check_overlap",
    "metric_settings",
    "check_metric_settings",
    "check_plot_mode",
    "evaluate_against",
]

# evaluate's parameters -> the flag that sets each (the library's messages name the parameter first)
METRIC_FLAGS = {
    **flag_names("align", "t_max_diff", "rpe_delta", "t_offset", "n_to_align", "align_origin", "rpe_unit", "all_pairs"),
    "max_pair_gap": "--max-pair-gap",
    "pairs_from": "--rpe-pairs-from",
}
_METRIC_ARGS = {name: flag[2:].replace("-", "_") for name, flag in METRIC_FLAGS.items()}  # parameter -> args field


def add_rate(p: argparse.ArgumentParser) -> None:
    """--rate HZ: the times of a file without any."""
    p.add_argument(
        "--rate",
        type=float,
        default=10.0,
        metavar="HZ",
        help="for KITTI or g2o without a timestamps file: pose i is at i / HZ seconds (default 10)",
    )


def add_timestamps(p: argparse.ArgumentParser, out_help: str) -> None:
    """--timestamps (the input's times, for formats without them) and --out-timestamps (``out_help``)."""
    p.add_argument(
        "--timestamps",
        metavar="FILE",
        help="times of a KITTI or g2o input, seconds, one a line (default: the index / --rate)",
    )
    p.add_argument("--out-timestamps", metavar="FILE", help=out_help)


def add_duplicates(p: argparse.ArgumentParser, where: str) -> None:
    """--duplicates POLICY, for every file read (``where`` names them)."""
    from ..io.trajectory import DUPLICATES

    p.add_argument(
        "--duplicates",
        choices=DUPLICATES,
        default=DUPLICATES[0],
        help=f"poses sharing a timestamp, {where}: refuse (default, naming the lines), average them, or keep the first",
    )


def add_ground_truth(p: argparse.ArgumentParser, help: str, required: bool = False) -> None:
    """--gt FILE, --gt-format F, --gt-timestamps FILE."""
    from ..io.trajectory import FORMATS

    p.add_argument("--gt", metavar="FILE", required=required, help=help)
    p.add_argument("--gt-format", choices=FORMATS, help="the ground truth's format (default: detected)")
    p.add_argument("--gt-timestamps", metavar="FILE", help="times of a KITTI or g2o ground truth")


def add_comparison(p: argparse.ArgumentParser, rpe_help: str) -> None:
    """--align, --t-max-diff, --rpe-delta (its help: ``rpe_help``)."""
    from ..trajectory.metrics import ALIGNMENTS

    p.add_argument(
        "--align",
        choices=ALIGNMENTS,
        default=ALIGNMENTS[0],
        help="align each trajectory to the truth before comparing, on the matched positions (Umeyama, as evo): "
        "none (default), se3 (rigid), sim3 (with scale, for monocular estimates)",
    )
    p.add_argument(
        "--t-max-diff",
        type=float,
        default=0.01,
        metavar="S",
        help="largest time difference of a matched pose pair (default 0.01 s)",
    )
    p.add_argument("--rpe-delta", type=float, default=1.0, metavar="D", help=rpe_help)


def add_plot_mode(p: argparse.ArgumentParser, fallback: str = "") -> None:
    """--plot-mode xy|xz|yz|auto: the plane of the plot's trajectory view."""
    from ..plots.planes import PLOT_MODES

    p.add_argument(
        "--plot-mode",
        choices=PLOT_MODES,
        help="the plane of the plot's trajectory view: xy, xz, yz, or auto (default: the two axes the ground "
        f"truth{fallback} spreads most along; x-z for a car in KITTI's camera frame, x right, y down, z forward)",
    )


def read(args: argparse.Namespace, path: str, fmt: str | None, timestamps: str | None, untimed_only: bool = False):
    """A trajectory as the flags say (--rate, --duplicates).  ``untimed_only``: ``timestamps`` is a file shared
    by several inputs, used only when this one's format (``fmt``, else detected) carries no times (KITTI, g2o)."""
    from ..io.trajectory import read_trajectory

    source, name = path, None
    if timestamps is not None and untimed_only:
        from ..io.text import load_text
        from ..io.trajectory import TIMED_FORMATS, detect_format

        text, name = load_text(path, None, "trajectory file")
        source = text.encode("utf-8")  # read once: standard input too
        if (fmt or detect_format(name, text)) in TIMED_FORMATS:
            timestamps = None
    with usage_errors({"rate": "--rate", "duplicates": "--duplicates"}):
        return read_trajectory(
            source, fmt, timestamps=timestamps, rate=args.rate, duplicates=args.duplicates, name=name
        )


def describe(traj) -> str:
    """'tum, 901 poses over 15 s (60 Hz)': a trajectory's format, size, duration and mean rate."""
    duration = float(traj.timestamps[-1] - traj.timestamps[0])
    rate = (len(traj) - 1) / duration if duration > 0 else float("nan")
    return f"{traj.format}, {len(traj)} poses over {duration:.6g} s ({rate:.4g} Hz)"


def check_overlap(args: argparse.Namespace, traj, gt, what: str = "input") -> None:
    """Refuse a ground truth with too few poses at the times of ``traj`` (``what`` names it), within
    --t-max-diff after --t-offset: an InputError naming --gt, with both time ranges."""
    from ..errors import InputError
    from ..trajectory.metrics import associate

    offset = getattr(args, "t_offset", 0.0) or 0.0
    need = 2 if args.align == "none" else 3
    matched = associate(traj.timestamps, gt.timestamps, args.t_max_diff, offset)[0].size
    if matched >= need:
        return
    count = "no pose" if matched == 0 else f"only {matched} pose{'s' if matched > 1 else ''}"
    needs = f"; the comparison needs {need}" + (f" (--align {args.align})" if need == 3 else "") if matched else ""
    shifted = f" after --t-offset {offset:g} s" if offset else ""
    raise InputError(
        args.gt,
        None,
        f"{count} within --t-max-diff {args.t_max_diff:g} s of the {what}'s times (ground truth "
        f"{gt.timestamps[0]:.15g} .. {gt.timestamps[-1]:.15g} s, {what.split()[0]} "
        f"{traj.timestamps[0] + offset:.15g} .. "
        f"{traj.timestamps[-1] + offset:.15g} s{shifted}){needs}; different time bases? raise --t-max-diff",
    )


def metric_settings(args: argparse.Namespace) -> dict:
    """The keyword arguments of ``evaluate`` (and ``check_settings``) from the flags a command has."""
    return {name: getattr(args, field) for name, field in _METRIC_ARGS.items() if hasattr(args, field)}


def check_metric_settings(args: argparse.Namespace) -> None:
    """The comparison's settings as ``check_settings`` judges them: a bad one is a UsageError naming its flag."""
    from ..trajectory.metrics import check_settings

    with usage_errors(METRIC_FLAGS):
        check_settings(**metric_settings(args))


def check_plot_mode(args: argparse.Namespace) -> None:
    """--plot-mode needs --plot."""
    if args.plot_mode is not None and not args.plot:
        raise UsageError("--plot-mode needs --plot FILE.png")


def evaluate_against(args: argparse.Namespace, traj, gt, label: str):
    """``evaluate(traj, gt)`` with the flags' settings; a ValueError becomes one line naming --gt and ``label``."""
    from ..trajectory.metrics import evaluate

    with usage_errors(f"--gt {args.gt}: {label}"):
        return evaluate(traj, gt, **metric_settings(args))
