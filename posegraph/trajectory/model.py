"""The trajectory model: timed poses ``T_world_body`` with what a writer needs for an exact round trip."""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

__all__ = ["Trajectory"]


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
        extra: comment and header lines kept verbatim, (line, text).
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
        """A trajectory at other times: kept comment lines go first, per-pose extras are dropped."""
        return Trajectory(
            timestamps=np.asarray(timestamps, dtype=float),
            poses=np.asarray(poses, dtype=float),
            format=self.format,
            source=self.source,
            lines=None,
            stamps_ns=stamps_ns,
            params=None,
            columns=None,
            extra=tuple((0, text) for _, text in self.extra if self.format != "g2o"),
            graph=None,
            timed=True,
        )
