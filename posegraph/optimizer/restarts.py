"""GNC restarts: the chordal guess over the edges GNC kept, and GNC again from it, while the TLS cost falls.

Every inner solve of GNC starts from its start poses (GTSAM's way, ``gnc``).  When those are bent, by the
false edges a robust start kept (its rotation stage decides by rotations alone) or by the file's drift,
GNC can end in a local minimum that rejects the false edges but also true ones in the bent part, and is
a local minimum of least squares over the edges it kept as well (torus3D with 30% false closures: 144
true rejected, the true edges' cost 9.8x the outlier-free optimum).  The chordal guess over the kept
edges alone carries no bend; from it GNC (mu0 over the kept edges, ``gnc.run``'s ``start_weights``)
gives the true edges back.

A round: the chordal guess over the kept edges and the known inliers (``robust_start.kept_chordal``);
GNC from it only when its TLS cost is below the best result's (a gate, not a proof: a result at the
least-squares optimum of its kept edges mostly costs less than a guess over them, and then a GNC run would
gain nothing), and kept when GNC ends below the best.  The rounds stop at the first that does not lower
the cost, or after ``MAX_ROUNDS``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from factors import BetweenFactors, FactorSet
from posegraph.graph import PoseGraph

from .gnc import GncParams, run, tls_cost
from .params import LMParams
from .problem import edge_r2
from .result import Iteration, ProgressCallback, Result
from .robust_start import kept_chordal

__all__ = ["MAX_ROUNDS", "restart"]

MAX_ROUNDS = 5


def restart(
    graph: PoseGraph,
    edges: BetweenFactors,
    result: Result,
    gauge: np.ndarray,
    known: np.ndarray,
    gnc: GncParams,
    lm_params: LMParams,
    factors: Sequence[FactorSet],
    progress: ProgressCallback | None,
    notes: list[str],
) -> Result:
    """The best of ``result`` (a GNC result on ``graph``'s ``edges``) and the restarts from it (see the module
    docstring); the history holds the rounds kept, ``robust.restarts`` counts the GNC runs restarted and
    ``robust.inner_iterations`` counts the iterations of all of them; a note per round.  ``progress`` sees
    every round's stages as they run, numbered on from the history, those of a round then not kept too
    (its note says so).  A Ctrl-C returns the best result so far, marked ``interrupted``."""
    c2 = gnc.c2(graph.dim)
    best, history, elapsed = result, list(result.history), result.time_s
    inner, rounds = result.robust.inner_iterations or 0, 0
    while rounds < MAX_ROUNDS and best.termination != "interrupted":
        kept = best.robust.weights >= 0.5
        kept[known] = True
        try:
            poses = kept_chordal(graph, gauge, kept)
            finite = bool(np.isfinite(poses).all())
            guess_cost = tls_cost(edge_r2(graph, poses), c2, known, factors, poses) if finite else np.inf
        except KeyboardInterrupt:
            best = replace(best, termination="interrupted")
            break
        except (RuntimeError, np.linalg.LinAlgError) as exc:  # as _gnc_start: the result stands, with a note
            notes.append(
                f"GNC restart: the chordal guess over the kept edges failed ({' '.join(str(exc).split())[:120]})"
            )
            break
        if not guess_cost < best.final_cost:
            break
        offset, shift = len(history), elapsed

        def shifted(it: Iteration, offset=offset, shift=shift) -> None:
            progress(replace(it, iteration=it.iteration + offset, time_s=it.time_s + shift))

        trial = run(edges, poses, gauge, known, gnc, lm_params, factors, shifted if progress else None, kept * 1.0)
        rounds += 1
        inner += trial.robust.inner_iterations or 0
        elapsed += trial.time_s
        better = trial.final_cost < best.final_cost and trial.termination != "interrupted"
        notes.append(
            f"GNC restart {rounds} from the chordal guess over the {int(kept.sum())} kept edges (TLS cost "
            f"{guess_cost:.6g}): {trial.final_cost:.10g} against {best.final_cost:.10g}"
            + (", kept" if better else ", not kept")
        )
        if trial.termination == "interrupted":
            best = replace(best, termination="interrupted")
            break
        if not better:
            break
        history += [replace(it, iteration=it.iteration + offset, time_s=it.time_s + shift) for it in trial.history]
        best = trial
    if not rounds:
        return best  # the result, or the result marked interrupted
    out = Result.from_history(best.poses, history, best.termination, elapsed, best.backend)
    return replace(out, robust=replace(best.robust, inner_iterations=inner, restarts=rounds))
