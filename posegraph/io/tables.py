"""Tables, printed in one place for the whole project: plain text (commands, identity checks, benchmark
scripts) and Markdown (the benchmark reports in docs/)."""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["table", "markdown_table"]


def table(headers: Sequence[str], rows: Sequence[Sequence[object]], align: str | None = None) -> str:
    """An aligned plain-text table; ``align`` holds '<' or '>' per column (default: text left, numbers right)."""
    cells = [[str(h) for h in headers]] + [[_cell(v) for v in row] for row in rows]
    widths = [max(len(r[k]) for r in cells) for k in range(len(headers))]
    if align is None:
        align = "".join(">" if rows and isinstance(rows[0][k], (int, float)) else "<" for k in range(len(headers)))
    lines = []
    for n, row in enumerate(cells):
        lines.append("  ".join(f"{v:{a}{w}}" for v, a, w in zip(row, align, widths)).rstrip())
        if n == 0:
            lines.append("  ".join("-" * w for w in widths))
    return "\n".join(lines)


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[object]], align: str | None = None) -> str:
    """A Markdown table; ``align`` holds '<' or '>' per column (default: the first left, the rest right)."""
    align = align or "<" + ">" * (len(headers) - 1)
    rule = ["---:" if a == ">" else "---" for a in align]
    lines = ["| " + " | ".join(str(h) for h in headers) + " |", "|" + "|".join(rule) + "|"]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines)


def _cell(v: object) -> str:
    if isinstance(v, float):
        return f"{v:.10g}"
    return "" if v is None else str(v)
