"""Child process of scripts/bench_lie_peers.py: one library's exp/log on given inputs, and its throughput.

    python scripts/peers/lie_child.py '{"library": "Sophus", "npz": "in.npz", "out": "out.npz", "repeat": 3}'

For a library that cannot share the benchmark's interpreter (sophuspy 1.2.0
crashes under numpy 2; run this with an interpreter that has numpy<2).  The
input ``npz`` holds ``xi`` (k, 6) and ``t`` (k, 4, 4) for accuracy, and
``xi_speed`` (m, 6), ``t_speed`` (m, 4, 4) for throughput, all in posegraph's
conventions; ``out`` receives ``exp`` (k, 4, 4) and ``log`` (k, 6) (NaN where
the library refused an input); one JSON line reports the seconds per element
of the throughput loops (median of ``repeat``).  Only numpy and the library
are imported.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path


def main() -> None:
    here = Path(__file__).resolve().parent
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != here]
    sys.path.insert(0, str(here.parent))
    import numpy as np

    from peers import lie

    job = json.loads(sys.argv[1])
    lib = lie.FACTORIES[job["library"]]()
    with np.load(job["npz"]) as f:
        data = {k: f[k] for k in f.files}
    exp = np.full((len(data["xi"]), 4, 4), np.nan)
    log = np.full((len(data["t"]), 6), np.nan)
    refused = []
    for k, xi in enumerate(data["xi"]):
        try:
            exp[k] = lib.exp(xi)
        except Exception as exc:
            refused.append(f"exp: {type(exc).__name__}: {exc}".splitlines()[0][:120])
    for k, t in enumerate(data["t"]):
        try:
            log[k] = lib.log(t)
        except Exception as exc:
            refused.append(f"log: {type(exc).__name__}: {exc}".splitlines()[0][:120])
    np.savez(job["out"], exp=exp, log=log)
    speed = {}
    for key, fn, arg in (("exp", lib.batch_exp, data["xi_speed"]), ("log", lib.batch_log, data["t_speed"])):
        fn(arg[:10])
        runs = []
        for _ in range(job.get("repeat", 3)):
            start = time.perf_counter()
            fn(arg)
            runs.append(time.perf_counter() - start)
        speed[key] = float(np.median(runs)) / len(arg)
    print(
        json.dumps(
            {
                "version": lib.version,
                "numpy": np.__version__,
                "per_element": speed,
                "elements": len(data["xi_speed"]),
                "refused": refused[:3],
            }
        )
    )


if __name__ == "__main__":
    main()
