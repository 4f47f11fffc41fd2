"""posegraph optimize --covariances FILE --chart NAME: every pose's marginal, written with the graph."""

from __future__ import annotations

import numpy as np
import pytest

import posegraph
from posegraph.io.covariances import read_covariances

from helpers import assert_one_line_error, cli


@pytest.mark.parametrize("suffix, chart", [(".npz", "gtsam"), (".json", "barfoot")])
def test_covariances_file_holds_the_marginals_of_the_result(tmp_path, suffix, chart) -> None:
    out, cov_path = tmp_path / "out.g2o", tmp_path / f"cov{suffix}"
    run = cli("optimize", "smallGrid3D", "-o", str(out), "--covariances", str(cov_path), "--chart", chart, "-q")
    assert run.returncode == 0, run.stderr
    graph = posegraph.load(out)
    ids, cov, written_chart = read_covariances(cov_path)
    assert written_chart == chart and np.array_equal(ids, graph.ids)
    np.testing.assert_allclose(cov, posegraph.marginals(graph, graph.poses, chart=chart), rtol=1e-9, atol=1e-15)
    assert np.all(cov[0] == 0)  # the gauge pose


def test_a_covariances_file_of_unknown_kind_is_refused_before_any_work(tmp_path) -> None:
    run = cli("optimize", "smallGrid3D", "-o", str(tmp_path / "o.g2o"), "--covariances", str(tmp_path / "c.txt"))
    assert_one_line_error(run, "--covariances")
    assert not list(tmp_path.iterdir())
