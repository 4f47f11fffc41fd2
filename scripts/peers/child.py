"""Child process of scripts/bench_peers.py: one solve by one peer, its peak memory, its poses.

    python scripts/peers/child.py '{"peer": "g2o", "npz": "in.npz", "out": "out.npz", "dataset": "sphere2500"}'

Reads the problem arrays from ``npz`` (see ``peers.solvers``), imports the
peer's library, records the resident set size so far (``base_mib``: the
interpreter, numpy, the library and the data), runs the solve, writes the
optimised poses to ``out`` and prints one JSON line: iterations, times,
the peer's own final cost, ``peak_mib`` (maximum resident set size of this
process, from VmHWM).  Runs under any interpreter that has numpy and the peer's library;
``posegraph`` and ``gtsam`` also need posegraph.
"""

from __future__ import annotations

import json
import resource
import sys
import warnings
from pathlib import Path

_IMPORTS = {
    "g2o": "g2opy",
    "ceres": "pyceres",
    "mrob": "mrob",
    "gtsam": "gtsam",
    "posegraph": "posegraph.optimizer",
    "posegraph-file": "posegraph.optimizer",
}


def _rss_mib() -> float:
    """Peak resident set size of this process so far, MiB.

    From ``VmHWM`` of /proc/self/status: ``getrusage``'s ``ru_maxrss`` survives
    ``exec`` and so starts at the parent's size when the parent is the larger
    (Linux keeps the maximum over the pre-exec copy of the parent's memory).
    """
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    here = Path(__file__).resolve().parent
    sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != here]
    sys.path.insert(0, str(here.parent))
    warnings.simplefilter("ignore")
    import importlib

    import numpy as np

    from peers import solvers

    job = json.loads(sys.argv[1])
    importlib.import_module(_IMPORTS[job["peer"]])
    with np.load(job["npz"]) as f:
        data = {k: f[k] for k in f.files}
    base = _rss_mib()
    out = solvers.run(job["peer"], data, job.get("max_iters", solvers.MAX_ITERS), job.get("dataset"))
    peak = _rss_mib()
    np.save(job["out"], out.pop("poses"))
    out.update(peak_mib=peak, base_mib=base)
    print(json.dumps(out))


if __name__ == "__main__":
    main()
