"""Every Python snippet of the README runs, and prints what the README shows after it."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
_BLOCK = re.compile(r"```python\n(.*?)```\n(?:\s*```text\n(.*?)```)?", re.S)


def snippets() -> list[tuple[str, str | None]]:
    """(code, the output shown after it, or None) for each ```python block of the README."""
    return [(m.group(1), m.group(2)) for m in _BLOCK.finditer(README.read_text(encoding="utf-8"))]


def test_the_readme_has_the_library_snippets() -> None:
    code = "\n".join(c for c, _ in snippets())
    for call in (
        "posegraph.load(",
        "posegraph.solve(",
        "factors=[",
        "posegraph.write_g2o(",
        "posegraph.smooth(",
        "posegraph.evaluate(",
        "posegraph.read_trajectory(",
        "posegraph.write_trajectory(",
    ):
        assert call in code, call


@pytest.mark.parametrize("index", range(len(snippets())))
def test_snippet_runs_and_prints_what_the_readme_shows(index: int, tmp_path, monkeypatch, capsys) -> None:
    code, shown = snippets()[index]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"README.md snippet {index + 1}", "exec"), {"__name__": "__main__"})
    if shown is not None:
        assert capsys.readouterr().out == shown
