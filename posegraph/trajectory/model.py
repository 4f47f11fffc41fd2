"""The trajectory model: timed poses ``T_world_body`` with what a writer needs for an exact round trip."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

__all__ = ["Trajectory", "SourceLines"]


@dataclass(frozen=True)
class SourceLines:
    """The text a trajectory was read from, kept so that a writer can copy lines byte for byte.

    Attributes:
        text: the decoded file exactly as read (byte-order mark and line ends included).
        starts: (L+1,) int64 offsets into ``text``: line k (0-based) is ``text[starts[k]:starts[k+1]]``,
            its line end included; ``text[:starts[0]]`` is the byte-order mark, if any.
    """

    text: str = field(repr=False)
    starts: np.ndarray = field(repr=False)

    @property
    def num_lines(self) -> int:
        return int(self.starts.shape[0]) - 1

    @property
    def bom(self) -> str:
        """The byte-order mark the text began with, or ''."""
        return self.text[: int(self.starts[0])]

    def line(self, k: int) -> str:
        """Line k (0-based) as read, its line end included."""
        return self.text[int(self.starts[k]) : int(self.starts[k + 1])]

    def end(self, k: int) -> str:
        """The line end of line k ('' for a last line without one)."""
        line = self.line(k)
        return line[len(line.rstrip("\r\n")) :]

    def lines(self, ks: list[int]) -> list[str]:
        """Lines ks (0-based) as read, line ends included."""
        s, text = self._starts, self.text
        return [text[s[k] : s[k + 1]] for k in ks]

    def ends(self, ks: list[int]) -> list[str]:
        """The line ends of lines ks (a text whose lines all end alike: without looking at each line)."""
        end = self._uniform_end
        if end is None:
            return [self.end(k) for k in ks]
        if self.text.endswith(end):
            return [end] * len(ks)
        last = self.num_lines - 1  # the last line has none
        return [("" if k == last else end) for k in ks]

    @cached_property
    def _starts(self) -> list[int]:
        return self.starts.tolist()

    @cached_property
    def _uniform_end(self) -> str | None:
        """LF or CRLF if every line ends so (the last may have none), else None."""
        text = self.text
        if "\r" not in text:
            return "\n"
        lf = text.count("\n")
        return "\r\n" if text.count("\r") == lf == text.count("\r\n") else None

    @property
    def newline(self) -> str:
        """The line end new lines get: the first line's, or LF."""
        return (self.end(0) if self.num_lines else "") or "\n"


@dataclass(frozen=True)
class Trajectory:
    """A timed sequence of poses, with what a writer needs for an exact round trip.

    Attributes:
        timestamps: (n,) seconds, strictly increasing.
        poses: (n, 4, 4) T_world_body.
        format: the format read ('tum', 'kitti', 'euroc', 'g2o'), the default one to write.
        source: where it came from, for messages.
        lines: (n,) 1-based line of each pose in the source (0: none).
        stamps_ns: (n,) int64 nanoseconds when the file has them (EuRoC), else None.
        params: (n, k) the pose numbers as read (TUM/EuRoC ``[tx ty tz qx qy qz qw]``,
            KITTI the 12 numbers; NaN rows where a pose was made, e.g. merged), or None.
        columns: (n, c) EuRoC columns after the quaternion, as read, or None.
        extra: the lines that are not poses (comments, the EuRoC header, blank lines), as read
            without their line ends, with their 1-based line numbers, (line, text).
        text_lines: the text read, or None: a writer of its format copies from it every kept line,
            and every pose's line (``lines``) that still reads as the trajectory's time, pose and
            columns, byte for byte; new lines get its first line's line end.
        graph: the g2o graph the poses came from (its edges and other lines are kept), or None.
        timed: False when the times were made from the index (KITTI or g2o without a side file).
        warnings: one-line messages about changes made while reading.
    """

    timestamps: np.ndarray
    poses: np.ndarray
    format: str
    source: str = "<memory>"
    lines: np.ndarray | None = field(default=None, repr=False)
    stamps_ns: np.ndarray | None = field(default=None, repr=False)
    params: np.ndarray | None = field(default=None, repr=False)
    columns: np.ndarray | None = field(default=None, repr=False)
    extra: tuple[tuple[int, str], ...] = ()
    text_lines: SourceLines | None = field(default=None, repr=False)
    graph: object | None = field(default=None, repr=False)
    timed: bool = True
    warnings: tuple[str, ...] = ()

    def __len__(self) -> int:
        return int(self.poses.shape[0])

    def line_of(self, k: int) -> int | None:
        """1-based source line of pose k, or None."""
        if self.lines is None or not 0 <= k < len(self.lines) or self.lines[k] <= 0:
            return None
        return int(self.lines[k])

    def with_poses(self, poses: np.ndarray) -> Trajectory:
        """The same trajectory (times, lines, kept lines and columns) with other poses."""
        poses = np.asarray(poses, dtype=float)
        if poses.shape != self.poses.shape:
            raise ValueError(f"poses must have shape {self.poses.shape}, got {poses.shape}")
        return replace(self, poses=poses)

    def resampled(self, timestamps: np.ndarray, poses: np.ndarray, stamps_ns: np.ndarray | None = None) -> Trajectory:
        """A trajectory at other times: kept comment lines go first (blank lines and per-pose extras,
        the lines and columns as read, are dropped); the text read is kept for its line end."""
        return Trajectory(
            timestamps=np.asarray(timestamps, dtype=float),
            poses=np.asarray(poses, dtype=float),
            format=self.format,
            source=self.source,
            lines=None,
            stamps_ns=stamps_ns,
            params=None,
            columns=None,
            extra=tuple((0, text) for _, text in self.extra if self.format != "g2o" and text.strip()),
            text_lines=self.text_lines,
            graph=None,
            timed=True,
        )
