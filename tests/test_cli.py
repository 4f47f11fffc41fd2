"""The command line end to end, as a user runs it.

Most tests call ``posegraph.cli.main`` in this process (``cli``: exit code, stdout and stderr, as from a
process); the entry point itself, ``python -m posegraph`` and what a bare start imports run in a real
process (``entry``).  Signals: ``test_signals.py``; refusals and failed runs: ``test_failures.py``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from helpers import assert_one_line_error, cli, entry


def test_help_and_module_entry_point():
    proc = entry("--help")
    assert proc.returncode == 0
    for command in ("optimize", "info", "datasets", "identities", "conventions", "smooth"):
        assert command in proc.stdout
    proc = subprocess.run(
        [sys.executable, "-m", "posegraph", "optimize", "--help"], capture_output=True, text=True, check=False
    )
    assert proc.returncode == 0
    for flag in ("--backend", "--init", "--robust", "--max-iters", "--plot", "--report", "--quiet"):
        assert flag in proc.stdout
    assert "{posegraph,gtsam,gtsam-custom}" in proc.stdout and "'document'" in proc.stdout  # the old name, accepted
    proc = entry()
    assert proc.returncode == 2


def test_an_input_error_exits_2_through_the_entry_point(tmp_path):
    assert_one_line_error(entry("optimize", str(tmp_path / "nope.g2o"), "-o", str(tmp_path / "o.g2o")), "nope.g2o")
    assert list(tmp_path.iterdir()) == []


def test_startup_imports_argparse_level_things_only():
    """--help loads neither numpy nor GTSAM; optimize without --plot never loads matplotlib."""
    code = (
        "import sys\n"
        "from posegraph.cli import main\n"
        "try:\n"
        "    main(['--help'])\n"
        "except SystemExit as exc:\n"
        "    assert exc.code == 0\n"
        "heavy = sorted(m for m in ('numpy', 'gtsam', 'matplotlib') if m in sys.modules)\n"
        "assert not heavy, heavy\n"
        "assert main(['optimize', 'tinyGrid3D', '-q']) == 0\n"
        "assert 'gtsam' in sys.modules and 'matplotlib' not in sys.modules\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr


def test_the_entry_point_module_is_tiny_and_main_restores_the_handlers():
    """``import posegraph.cli`` (what the console script does before ``main``) loads the signal handling only,
    so that the handlers are in place before anything else; ``main`` called from Python puts the handlers
    it found back."""
    code = (
        "import signal, sys\n"
        "import posegraph.cli\n"
        "ours = sorted(m for m in sys.modules if m.startswith('posegraph'))\n"
        "assert ours == ['posegraph', 'posegraph.cli', 'posegraph.cli.signals'], ours\n"
        "assert 'argparse' not in sys.modules\n"
        "before = (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM), sys.unraisablehook)\n"
        "assert posegraph.cli.main(['datasets']) == 0\n"
        "assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM), sys.unraisablehook) == before\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    assert proc.returncode == 0, proc.stderr


def test_datasets_lists_the_bundled_graphs():
    proc = cli("datasets")
    assert proc.returncode == 0
    for name in ("sphere2500", "torus3D", "city10000", "675.700963"):
        assert name in proc.stdout


def test_optimize_writes_graph_report_and_plot(tmp_path):
    out, report, plot = tmp_path / "out.g2o", tmp_path / "r.json", tmp_path / "p.png"
    proc = cli("optimize", "smallGrid3D", "-o", str(out), "--report", str(report), "--plot", str(plot))
    assert proc.returncode == 0, proc.stderr
    assert "iter" in proc.stderr and "cost" in proc.stderr and "lambda" in proc.stderr  # progress
    assert "final cost" in proc.stdout and "125" in proc.stdout and "297" in proc.stdout  # the summary
    r = json.loads(report.read_text())
    for key in ("initial_cost", "final_cost", "iterations", "time_s", "backend", "init", "termination", "history"):
        assert key in r
    assert r["backend"] == "posegraph"
    assert r["final_cost"] == pytest.approx(517.925335, rel=1e-6)
    assert len(r["history"]) == r["iterations"] + 1
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and plot.stat().st_size > 20_000
    from posegraph.io.g2o import read_g2o
    from posegraph.optimizer import graph_cost

    back = read_g2o(out)
    assert back.num_vertices == 125 and back.num_edges == 297
    assert graph_cost(back) == pytest.approx(r["final_cost"], rel=1e-12)  # written at full precision
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.g2o", "p.png", "r.json"]  # no temporary files


def test_optimize_quiet_prints_only_the_summary(tmp_path):
    proc = cli("optimize", "tinyGrid3D", "-o", str(tmp_path / "o.g2o"), "--quiet")
    assert proc.returncode == 0
    assert proc.stderr == ""
    assert "final cost" in proc.stdout


def test_the_old_backend_name_is_accepted(tmp_path):
    report = tmp_path / "r.json"
    proc = cli("optimize", "tinyGrid3D", "--backend", "document", "--report", str(report), "-q")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(report.read_text())["backend"] == "posegraph"


def test_a_2d_graph_goes_to_gtsam(tmp_path):
    flat = tmp_path / "flat.g2o"
    flat.write_text(
        "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 2 0.1 0\n"
        "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\nEDGE_SE2 0 2 2 0 0 1 0 0 1 0 1\n"
    )
    report = tmp_path / "r.json"
    proc = cli("optimize", str(flat), "--report", str(report))
    assert proc.returncode == 0, proc.stderr
    assert "2D graph: using the gtsam backend" in proc.stderr
    assert json.loads(report.read_text())["backend"] == "gtsam"
    assert_one_line_error(cli("optimize", str(flat), "--backend", "gtsam-custom"), "--backend gtsam-custom", "3D")


@pytest.mark.parametrize("backend", ["gtsam", "gtsam-custom"])
def test_optimize_other_backends_and_robust(tmp_path, backend):
    out = str(tmp_path / "o.g2o")
    proc = cli("optimize", "tinyGrid3D", "-o", out, "--backend", backend, "--robust", "huber:1", "-q")
    assert proc.returncode == 0, proc.stderr


def test_missing_file_is_a_one_line_error(tmp_path):
    proc = cli("optimize", str(tmp_path / "nope.g2o"), "-o", str(tmp_path / "o.g2o"))
    assert_one_line_error(proc, "nope.g2o")
    assert not (tmp_path / "o.g2o").exists()


def test_malformed_g2o_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.g2o"
    bad.write_text(
        "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"
        "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n"
        "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0\n"  # one number short
    )
    proc = cli("optimize", str(bad), "-o", str(tmp_path / "o.g2o"))
    assert_one_line_error(proc, "bad.g2o:3")
    assert not (tmp_path / "o.g2o").exists()
    proc = cli("info", str(bad))
    assert_one_line_error(proc, "bad.g2o:3")


@pytest.mark.parametrize("where", ["missing-dir", "is-a-dir", "read-only"])
def test_unwritable_output_is_refused_before_work(tmp_path, where):
    if where == "missing-dir":
        target = tmp_path / "no" / "such" / "out.g2o"
    elif where == "is-a-dir":
        target = tmp_path
    else:
        if os.geteuid() == 0:
            pytest.skip("root can write into a read-only directory")
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o500)
        target = ro / "out.g2o"
    proc = cli("optimize", "tinyGrid3D", "-o", str(target))
    assert_one_line_error(proc, "--output")
    assert "iter" not in proc.stderr  # refused before optimising
    if where == "missing-dir":
        assert not (tmp_path / "no").exists()


def test_bad_flag_values(tmp_path):
    proc = cli("optimize", "tinyGrid3D", "-o", str(tmp_path / "o.g2o"), "--robust", "tukey:2")
    assert_one_line_error(proc, "--robust")
    proc = cli("optimize", "tinyGrid3D", "-o", str(tmp_path / "o.g2o"), "--optimizer", "gnc")
    assert_one_line_error(proc, "--optimizer", "gtsam backend")
    proc = cli("optimize", "tinyGrid3D", "--backend", "gtsam", "--optimizer", "gnc", "--robust", "huber:1")
    assert_one_line_error(proc, "--optimizer gnc", "robust")
    proc = cli("optimize", "tinyGrid3D", "--backend", "ceres")
    assert proc.returncode == 2 and "invalid choice" in proc.stderr
    assert_one_line_error(cli("optimize", "tinyGrid3D", "--max-iters", "0"), "--max-iters must be at least 1")
    assert_one_line_error(cli("optimize", "tinyGrid3D", "--rel-tol", "nan"), "--rel-tol must be a number >= 0")
    assert not (tmp_path / "o.g2o").exists()


def test_info_and_identities():
    proc = cli("info", "CSAIL")
    assert proc.returncode == 0
    assert "connected components" in proc.stdout and "1045" in proc.stdout
    assert "composed" in proc.stdout
    proc = cli("identities")
    assert proc.returncode == 0
    assert "so3.algebra.uvv" in proc.stdout and "misprinted" in proc.stdout


def test_vertices_without_edges_and_a_zero_cost_graph(tmp_path):
    only = tmp_path / "only.g2o"
    only.write_text("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n")
    assert_one_line_error(cli("optimize", str(only), "-o", str(tmp_path / "o.g2o")), "no edges")
    perfect = tmp_path / "perfect.g2o"
    perfect.write_text(
        "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n"
        "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1\n"
    )
    proc = cli("optimize", str(perfect), "-o", str(tmp_path / "p.g2o"), "--report", str(tmp_path / "p.json"))
    assert proc.returncode == 0, proc.stderr
    assert "cost below tolerance" in proc.stdout
    proc = cli("conventions", "--graph", str(perfect), "-q")
    assert proc.returncode == 0 and "Traceback" not in proc.stderr


def test_outputs_through_a_symlink_replace_its_target(tmp_path):
    from posegraph.io.atomic import write_json

    real = tmp_path / "real.json"
    real.write_text("{}")
    link = tmp_path / "link.json"
    link.symlink_to(real)
    write_json(link, {"x": float("inf"), "y": 1.5})
    assert link.is_symlink()
    assert json.loads(real.read_text()) == {"x": None, "y": 1.5}
