"""posegraph convert INPUT OUTPUT: a trajectory in another format (TUM, KITTI, EuRoC, g2o), nothing smoothed."""

from __future__ import annotations

import argparse
import os
import warnings

from .common import EXIT_OK, UsageError, add_force, check_files, outputs, say, show_outputs, usage_errors
from .trajectory_args import add_duplicates, add_timestamps

__all__ = ["HELP", "DESCRIPTION", "add_arguments", "run"]

HELP = "convert a trajectory between TUM, KITTI, EuRoC and g2o, losslessly (no smoothing)"
DESCRIPTION = (
    "Write a trajectory in another format, the poses as they are: every number as the input wrote it "
    "where the output has a place for it (TUM <-> EuRoC digit for digit, the times as exact decimals of "
    "EuRoC's nanoseconds and back), the others at full precision (they read back to the same doubles); "
    "a quaternion is made from a rotation matrix only for KITTI input, a matrix from a quaternion only for "
    "KITTI output. A 2D g2o file's poses go in the plane (z = 0, the rotation about z by theta). g2o "
    "output is VERTEX_SE3:QUAT lines numbered 0, 1, ... (no edges); the same format in and out writes the "
    "file as read (a g2o graph with its edges). What the output cannot hold (times in KITTI or g2o "
    "without --out-timestamps, EuRoC's velocity and bias columns, g2o edges, comments) is named in one "
    "warning line. Written atomically; the input is never replaced."
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags; the formats and duplicate policies are the library's."""
    from ..io.trajectory import FORMATS

    p.add_argument(
        "input",
        help="the trajectory: TUM (t tx ty tz qx qy qz qw), KITTI (12 numbers a line), EuRoC ground-truth "
        "CSV, or g2o vertices (3D or 2D; a bundled dataset name too); - reads standard input",
    )
    p.add_argument(
        "output", help="where to write it ('.gz' compresses); its extension names the format unless --out-format"
    )
    p.add_argument("--format", choices=FORMATS, help="the input's format (default: from the extension and content)")
    p.add_argument(
        "--out-format",
        choices=FORMATS,
        help="the output's format (default: from its extension: .tum, .kitti, .csv or .euroc, .g2o)",
    )
    add_timestamps(
        p,
        "also write the times there, one a line in seconds (for KITTI or g2o output, which hold none; "
        "--timestamps reads it)",
    )
    p.add_argument(
        "--rate",
        type=float,
        metavar="HZ",
        help="for KITTI or g2o input without --timestamps: pose i is at i / HZ seconds (default 10)",
    )
    add_duplicates(p, "in the input")
    add_force(p)


def run(args: argparse.Namespace) -> int:
    """Check flags and files, read, convert; write the outputs (all or none), say what was dropped."""
    from ..io.convert import convert
    from ..io.formats import TITLES
    from ..io.trajectory import encode_text

    real = _input_file(args.input)
    check_files(args, [("", args.input, real), ("--timestamps", args.timestamps, args.timestamps)], _outputs(args))
    out_format = _out_format(args)
    times = _read_times(args)
    traj = _read(args, real, times, out_format)
    _check_times_flags(args, traj, out_format)
    planar = " (2D: in the plane, z = 0)" if getattr(traj.graph, "dim", 3) == 2 else ""
    say(args, f"{traj.source}: {TITLES[traj.format]}{planar}, {len(traj):,} poses")
    if out_format == traj.format:
        say(args, f"note: {traj.source} is {TITLES[out_format]} already: written as read")
    with usage_errors({"out_format": "--out-format"}, source=traj.source):
        done = convert(traj, out_format, timestamps=bool(args.out_timestamps), time_text=getattr(times, "texts", None))
    if done.notes:
        say(args, "warning: convert: " + "; ".join(done.notes))
    with outputs(args, *_outputs(args)) as files:
        files.write(0, encode_text(done.text, args.output.endswith(".gz")))
        if args.out_timestamps:
            files.write(1, done.timestamps.encode("utf-8"))
    show_outputs(args, ("written", args.output), ("timestamps", args.out_timestamps))
    print(f"{traj.source} ({TITLES[traj.format]}) -> {args.output} ({TITLES[out_format]}): {len(traj):,} poses")
    return EXIT_OK


def _outputs(args: argparse.Namespace) -> tuple[tuple[str, str | None], ...]:
    """(flag, path or None) of every output, in the order they are written."""
    return (("output", args.output), ("--out-timestamps", args.out_timestamps))


def _input_file(name: str) -> str:
    """The file the input names: the path itself, or a bundled dataset's file (a name that is no path and
    no trajectory file's)."""
    from ..io.formats import format_from_name

    if name == "-" or os.path.lexists(name) or format_from_name(name) not in (None, "g2o"):
        return name
    from ..io import datasets

    return str(datasets.resolve(name))


def _out_format(args: argparse.Namespace) -> str:
    """--out-format, or the format the output's extension names."""
    from ..io.formats import EXTENSIONS, format_from_name

    fmt = args.out_format or format_from_name(args.output)
    if fmt is None:
        raise UsageError(
            f"output {args.output}: cannot tell the format from the name ({', '.join(EXTENSIONS)}): give --out-format"
        )
    return fmt


def _read_times(args: argparse.Namespace):
    """The --timestamps file as read (its times and their text), or None; for an input that its flag or
    name says carries its own times, the path (the reader refuses it, naming the input)."""
    from ..io.formats import TIMED_FORMATS, format_from_name
    from ..io.trajectory import read_timestamps

    if not args.timestamps or (args.format or format_from_name(args.input)) in TIMED_FORMATS:
        return args.timestamps
    return read_timestamps(args.timestamps)


def _read(args: argparse.Namespace, path: str, times, out_format: str):
    """The trajectory as the flags say; the note that times come from the index is kept for a target that
    holds times."""
    from ..errors import InputWarning
    from ..io.formats import TIMED_FORMATS
    from ..io.trajectory import read_trajectory

    rate = 10.0 if args.rate is None else args.rate
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", InputWarning)
        with usage_errors({"rate": "--rate", "duplicates": "--duplicates"}):
            traj = read_trajectory(
                path,
                args.format,
                timestamps=times,
                rate=rate,
                duplicates=args.duplicates,
                name=args.input if path != args.input else None,  # a dataset by its name
            )
    untimed = out_format not in TIMED_FORMATS and not args.out_timestamps  # made-up times are not written
    for w in caught:
        if not (untimed and issubclass(w.category, InputWarning) and "no timestamps file" in str(w.message)):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return traj


def _check_times_flags(args: argparse.Namespace, traj, out_format: str) -> None:
    """--rate only where times come from the index; --out-timestamps only beside a format without times."""
    from ..io.formats import TIMED_FORMATS, TITLES

    if args.rate is not None and (traj.format in TIMED_FORMATS or args.timestamps):
        where = "--timestamps gives them" if args.timestamps else f"{TITLES[traj.format]} lines carry them"
        raise UsageError(f"--rate is for KITTI and g2o input without --timestamps: the times are read ({where})")
    if args.out_timestamps and out_format in TIMED_FORMATS:
        raise UsageError(
            f"--out-timestamps is for KITTI and g2o output: {TITLES[out_format]} lines carry their own times"
        )
