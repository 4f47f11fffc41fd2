"""The formulas table: every cell's claim computed against the library (or its documented formula), the
Markdown in docs/conventions.md equal to the command's, and Ceres' half-angle tangent seen in Ceres itself."""

from __future__ import annotations

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from posegraph.conventions import formulas as F
from posegraph.conventions import libraries

from helpers import cli

DOC = Path(__file__).resolve().parent.parent / "docs" / "conventions.md"


@pytest.mark.parametrize("cell", F.CELLS, ids=[f"{c.row}|{c.library}" for c in F.CELLS])
def test_every_cell_holds(cell):
    verdict = cell.check()
    assert verdict.error < F.FORMULA_TOL, (cell.formula, verdict)
    lib = libraries.library(cell.library)
    assert verdict.against == lib.against
    if cell.library == "GTSAM":  # gtsam is a dependency: its cells always run against the library
        assert verdict.against.startswith("gtsam ")


def test_the_table_is_complete_and_a_wrong_model_fails_its_cell(monkeypatch):
    assert {(c.row, c.library) for c in F.CELLS} == {(r, n) for r in F.ROWS for n in F.LIBRARY_NAMES}
    assert F.LIBRARY_NAMES == ("sheet", "GTSAM", "Sophus", "manif", "jaxlie", "Ceres", "g2o")
    from posegraph.conventions import charts

    gtsam_chart = charts.ALL_CHARTS["gtsam"]
    wrong = replace(gtsam_chart, side="left")  # the wrong side: the checks must see it
    monkeypatch.setitem(charts.ALL_CHARTS, "gtsam", wrong)
    for row in ("perturbation", "retraction", "log Jacobian", "between Jacobians"):
        assert F.cell(row, "GTSAM").check().error > 1e-3, row


def test_the_docs_table_is_the_commands_output():
    proc = cli("conventions", "--formulas", "--markdown")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == F.markdown_table()
    doc = DOC.read_text(encoding="utf-8")
    block = re.search(r"<!-- formulas:begin -->\n(.*?)<!-- formulas:end -->", doc, re.S)
    assert block is not None, "docs/conventions.md lost its formulas block"
    assert block.group(1) == proc.stdout
    assert "## Experiments: the wrong side and the wrong order" in doc


def test_ceres_plus_turns_by_twice_the_tangent():
    """Ceres' own QuaternionManifold (pyceres): PlusJacobian at the identity is [0; 1] (not [0; 1/2]), and
    one Plus step of tangent delta turns the quaternion by 2 |delta|: the tangent is half the angle."""
    pytest.importorskip("pyceres")
    identity = np.array([0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(libraries.ceres_plus_jacobian(identity), np.vstack([np.zeros(3), np.eye(3)]), atol=0)
    target = np.array([np.sin(0.3), 0.0, 0.0, np.cos(0.3)])
    delta, moved = libraries.ceres_plus_step(identity, target)
    angle = 2 * np.arctan2(np.linalg.norm(moved[:3]), moved[3])
    assert angle == pytest.approx(2 * np.linalg.norm(delta), rel=1e-12)


def test_formulas_text_reports_every_cell(tmp_path):
    report = tmp_path / "f.json"
    proc = cli("conventions", "--formulas", "--report", str(report))
    assert proc.returncode == 0, proc.stderr
    assert f"{len(F.CELLS)} cells checked" in proc.stdout and proc.stdout.count("check: ") == len(F.CELLS)
    import json

    cells = json.loads(report.read_text())["formulas"]
    assert len(cells) == len(F.CELLS) and all(c["max_error"] < F.FORMULA_TOL for c in cells)
