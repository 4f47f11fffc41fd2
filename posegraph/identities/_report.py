"""Running the records of the identity sheet and printing the outcome as one table."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from posegraph.io.tables import table

from ._registry import Identity, Result, records

_HEADERS = ("id", "kind", "max residual", "tol", "result")


def evaluate(record: Identity, seed: int = 0) -> Result:
    """Run one record's check (and its printed-form check) with a generator seeded by ``seed``."""
    exponent = None
    if record.kind == "approximation":
        fit = record.fit(np.random.default_rng(seed))
        residual, exponent = fit.deviation, fit.worst_exponent
    else:
        residual = record.check(np.random.default_rng(seed))
    printed = record.printed_check(np.random.default_rng(seed)) if record.printed_check else None
    return Result(
        id=record.id,
        section=record.section,
        printed=record.printed,
        correction=record.correction,
        max_residual=residual,
        tolerance=record.tolerance,
        passed=bool(residual <= record.tolerance),
        kind=record.kind,
        order=record.order,
        exponent=exponent,
        printed_residual=printed,
    )


def run_all(seed: int = 0) -> list[Result]:
    """Check every line of the sheet; one Result per registry record, in sheet order."""
    return [evaluate(record, seed) for record in records()]


def _fmt(x: float | None) -> str:
    """A residual as printed: 1.2e-16, ``ill-typed`` for inf, ``-`` for none."""
    if x is None:
        return "-"
    if np.isinf(x):
        return "ill-typed"
    return f"{x:.1e}"


def _cells(r: Result) -> tuple[str, str, str, str, str]:
    """The table row of one result: id, kind, residual (or fitted exponent), tolerance, pass/FAIL."""
    kind = f"approx(order {r.order})" if r.kind == "approximation" else r.kind
    if r.kind == "approximation":
        value = f"h^{r.exponent:.3f}" if r.exponent is not None and np.isfinite(r.exponent) else "unmeasured"
        value += f" (dev {_fmt(r.max_residual)})"
    else:
        value = _fmt(r.max_residual)
    return r.id, kind, value, f"{r.tolerance:.0e}", "pass" if r.passed else "FAIL"


def format_table(results: Sequence[Result]) -> str:
    """The results as an aligned text table: id, kind, residual (or fitted exponent), tolerance, pass/FAIL.

    The rows come from ``posegraph.io.tables.table``; a ``[section]`` line opens each section, the
    true form follows each misprinted line, and the last line reads ``p/n passed, k corrected lines``.
    """
    header, rule, *rows = table(_HEADERS, [_cells(r) for r in results], align="<<<<<").splitlines()
    lines = [header, rule]
    section = None
    for r, row in zip(results, rows, strict=True):
        if r.section != section:
            section = r.section
            lines.append(f"[{section}]")
        lines.append(row)
        if r.correction:
            lines.append(f"    misprinted (printed form: {_fmt(r.printed_residual)}); true: {r.correction}")
    passed = sum(r.passed for r in results)
    lines.append(f"{passed}/{len(results)} passed, {sum(r.correction is not None for r in results)} corrected lines")
    return "\n".join(lines)
