"""Time per between factor: batched evaluation vs the GTSAM adapter vs GTSAM's built-in factor.

On one random graph of m edges (default 10,000) over n = m poses, each figure is
the median of R runs of a full linearisation (whitened residual and both
Jacobians for every edge):

- batched: ``BetweenFactors.linearize`` (numpy over all m at once);
- adapter: ``NonlinearFactorGraph.linearize`` of the m ``gtsam.CustomFactor``s;
- built-in: ``NonlinearFactorGraph.linearize`` of m ``gtsam.BetweenFactorPose3``.

    python scripts/bench_factors.py [--m M] [--repeat R]
"""

from __future__ import annotations

import argparse
import timeit

import gtsam
import numpy as np

from factors import BetweenFactors, InterpolationFactors
from posegraph.bridge import custom_factors
from posegraph.lie import charts, se3


def median_seconds(fn, repeat: int) -> float:
    return float(np.median(timeit.repeat(fn, repeat=repeat, number=1)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--m", type=int, default=10_000, help="number of edges (default 10,000)")
    parser.add_argument("--repeat", type=int, default=7, help="runs per figure (median)")
    args = parser.parse_args()
    m = args.m
    rng = np.random.default_rng(0)
    xi = np.concatenate([rng.normal(scale=3, size=(m, 3)), rng.normal(size=(m, 3))], axis=1)
    poses = se3.exp(xi)
    i = np.arange(m)
    j = rng.permutation(m)
    z = se3.inverse(poses[i]) @ poses[j] @ se3.exp(rng.normal(scale=0.05, size=(m, 6)))
    sqrt_info = np.broadcast_to(np.diag([10.0] * 3 + [100.0] * 3), (m, 6, 6)).copy()
    between = BetweenFactors(i=i, j=j, measured=z, sqrt_information=sqrt_info)
    interp = InterpolationFactors(i1=i, i2=j, alpha=rng.uniform(0, 1, m), measured=z, sqrt_information=sqrt_info)

    values = gtsam.Values()
    for k in range(m):
        values.insert(k, gtsam.Pose3(poses[k]))
    builtin = gtsam.NonlinearFactorGraph()
    model_info = charts.swap_matrix(sqrt_info[0].T @ sqrt_info[0])
    for k in range(m):
        builtin.add(
            gtsam.BetweenFactorPose3(
                int(i[k]), int(j[k]), gtsam.Pose3(z[k]), gtsam.noiseModel.Gaussian.Information(model_info)
            )
        )
    adapter = gtsam.NonlinearFactorGraph()
    for f in custom_factors(between):
        adapter.add(f)

    rows = {
        "batched between (numpy)": median_seconds(lambda: between.linearize(poses), args.repeat),
        "batched interpolation (numpy)": median_seconds(lambda: interp.linearize(poses), args.repeat),
        "adapter (gtsam.CustomFactor)": median_seconds(lambda: adapter.linearize(values), max(3, args.repeat // 2)),
        "built-in BetweenFactorPose3": median_seconds(lambda: builtin.linearize(values), args.repeat),
    }
    builtin_s = rows["built-in BetweenFactorPose3"]
    print(f"linearisation of m = {m:,} factors (residual + Jacobians), median of {args.repeat}")
    print(f"{'path':<31} {'total ms':>9} {'us/factor':>10} {'vs built-in':>12}")
    for name, s in rows.items():
        print(f"{name:<31} {s * 1e3:9.1f} {s / m * 1e6:10.2f} {s / builtin_s:11.2f}x")
    target = rows["batched between (numpy)"] / m * 1e6
    print(f"batched between: {target:.2f} us per factor (target < 2 us)")


if __name__ == "__main__":
    main()
