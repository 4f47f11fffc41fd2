"""Start-up time of the command line: ``posegraph --help`` and each command's ``--help``, whole processes.

Each command runs ``--warmup`` times uncounted, then ``--runs`` times; the median wall time is printed
with the minimum and maximum.  Target: ``posegraph --help`` under 0.3 s (it imports argparse and the
command table only, no numpy).

    python scripts/bench_startup.py [--runs 5]
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import time

TARGET_S = 0.3


def wall_times(command: list[str], runs: int, warmup: int) -> list[float]:
    """Wall seconds of ``runs`` runs of ``command`` (after ``warmup`` uncounted ones)."""
    out = []
    for k in range(warmup + runs):
        start = time.perf_counter()
        subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        if k >= warmup:
            out.append(time.perf_counter() - start)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--warmup", type=int, default=1)
    args = parser.parse_args()
    entry = shutil.which("posegraph")
    base = [entry] if entry else [sys.executable, "-m", "posegraph"]
    cases = [[]] + [[name] for name in ("optimize", "smooth", "info", "datasets", "identities", "conventions")]
    print(f"{'command':<32} {'median s':>9} {'min s':>7} {'max s':>7}")
    verdict = True
    for case in cases:
        times = wall_times(base + case + ["--help"], args.runs, args.warmup)
        label = " ".join(["posegraph", *case, "--help"])
        print(f"{label:<32} {statistics.median(times):9.3f} {min(times):7.3f} {max(times):7.3f}")
        if not case:
            verdict = statistics.median(times) < TARGET_S
    print(f"posegraph --help under {TARGET_S} s: {'yes' if verdict else 'NO'}")
    return 0 if verdict else 1


if __name__ == "__main__":
    sys.exit(main())
