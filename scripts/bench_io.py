"""Read speed of posegraph.io.read_g2o against gtsam.readG2o, on the same files, in one run.

For each file: the median of R runs of each reader (interleaved, after one
warm-up run of each), and the ratio ours / GTSAM (the target is at most 1.5).
Files are plain g2o; by default city10000.g2o and torus3D.g2o, taken from
``../shared/datasets`` if present, else decompressed from the bundled copies.

    python scripts/bench_io.py [--repeat R] [FILE ...]
"""

from __future__ import annotations

import argparse
import gzip
import tempfile
import time
import warnings
from pathlib import Path

import gtsam
import numpy as np

from posegraph.io import datasets, read_g2o

DEFAULT = ("city10000", "torus3D")
SHARED = Path(__file__).resolve().parents[2] / "shared" / "datasets"


def plain_file(name: str, scratch: Path) -> Path:
    """A plain (uncompressed) g2o file for a dataset name or path."""
    if Path(name).is_file() and not name.endswith(".gz"):
        return Path(name)
    shared = SHARED / f"{name}.g2o"
    if shared.is_file():
        return shared
    out = scratch / f"{name}.g2o"
    out.write_bytes(gzip.decompress(datasets.resolve(name).read_bytes()))
    return out


def is_3d(path: Path) -> bool:
    with open(path, "rb") as handle:
        head = handle.read(4096)
    return any(tag in head for tag in (b"VERTEX_SE3", b"EDGE_SE3", b"VERTEX3 ", b"EDGE3 "))


def bench(path: Path, repeat: int) -> tuple[float, float]:
    three_d = is_3d(path)
    ours_t, gtsam_t = [], []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        read_g2o(path)
        gtsam.readG2o(str(path), three_d)
        for _ in range(repeat):
            t0 = time.perf_counter()
            read_g2o(path)
            t1 = time.perf_counter()
            gtsam.readG2o(str(path), three_d)
            t2 = time.perf_counter()
            ours_t.append(t1 - t0)
            gtsam_t.append(t2 - t1)
    return float(np.median(ours_t)), float(np.median(gtsam_t))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*", default=list(DEFAULT), help="dataset names or plain g2o paths")
    parser.add_argument("--repeat", type=int, default=9, help="runs per reader (median)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as scratch:
        print(f"{'file':24s} {'posegraph':>12s} {'gtsam.readG2o':>14s} {'ratio':>7s}")
        for name in args.files:
            path = plain_file(name, Path(scratch))
            ours, theirs = bench(path, args.repeat)
            print(f"{path.name:24s} {ours * 1e3:10.1f} ms {theirs * 1e3:11.1f} ms {ours / theirs:7.2f}")


if __name__ == "__main__":
    main()
