"""posegraph.io.covariances: .npz (arrays ids, cov, chart) and .json written atomically and read back
bit for bit; malformed files refused with one InputError naming the file (and the line for JSON)."""

from __future__ import annotations

import json
import os
import warnings

import numpy as np
import pytest

import posegraph
from posegraph.errors import InputError
from posegraph.io.covariances import (
    covariance_format,
    encode_covariances,
    read_covariances,
    write_covariances,
)


def sample(n: int = 5, k: int = 6, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    g = rng.normal(size=(n, k, k)) / 3.0
    cov = g @ np.swapaxes(g, 1, 2)
    cov[0] = 0.0  # a gauge pose
    cov[-1] *= 1e-17  # tiny numbers survive too
    return np.arange(n, dtype=np.int64) * 3 + 7, cov


@pytest.mark.parametrize("suffix", [".npz", ".json"])
@pytest.mark.parametrize("k", [6, 3])
def test_round_trip_is_bit_for_bit(tmp_path, suffix, k):
    ids, cov = sample(k=k)
    path = tmp_path / f"cov{suffix}"
    write_covariances(path, ids, cov, "gtsam")
    back = read_covariances(path)
    np.testing.assert_array_equal(back.ids, ids)
    assert back.ids.dtype == np.int64 and back.cov.dtype == np.float64
    assert back.cov.tobytes() == cov.tobytes() and back.chart == "gtsam"
    assert sorted(os.listdir(tmp_path)) == [path.name]  # no temporary file left


def test_npz_holds_ids_cov_and_a_string_chart(tmp_path):
    ids, cov = sample()
    path = tmp_path / "cov.npz"
    write_covariances(path, ids, cov, "barfoot")
    with np.load(path, allow_pickle=False) as data:  # no pickles needed
        assert sorted(data.files) == ["chart", "cov", "ids"]
        assert data["chart"].item() == "barfoot" and data["chart"].shape == ()
        np.testing.assert_array_equal(data["cov"], cov)


def test_json_is_plain_and_readable(tmp_path):
    ids, cov = sample()
    path = tmp_path / "cov.json"
    write_covariances(path, ids, cov, "sophus")
    text = path.read_text()
    data = json.loads(text)
    assert data["chart"] == "sophus" and data["ids"] == ids.tolist()
    assert np.array(data["cov"]).tobytes() == cov.tobytes()
    assert len(text.splitlines()) == 4 + len(ids) + 2  # one pose's matrix per line
    empty = tmp_path / "empty.json"
    write_covariances(empty, np.zeros(0, dtype=int), np.zeros((0, 6, 6)), "gtsam")
    assert json.loads(empty.read_text())["cov"] == [] and read_covariances(empty).cov.shape == (0, 6, 6)


def test_marginals_of_a_graph_to_a_file_and_back(tmp_path):
    """What the CLI's --covariances writes: a graph's marginals, ids in vertex order, the chart's name."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        graph = posegraph.load("tinyGrid3D")
    cov = posegraph.marginals(graph, graph.poses, chart="gtsam")
    for suffix in (".npz", ".json"):
        path = tmp_path / f"tiny{suffix}"
        path.write_bytes(encode_covariances(path, graph.ids, cov, "gtsam"))
        back = read_covariances(path)
        np.testing.assert_array_equal(back.ids, graph.ids)
        np.testing.assert_array_equal(back.cov, cov)


def test_a_failed_write_leaves_the_old_file(tmp_path):
    ids, cov = sample()
    path = tmp_path / "cov.json"
    write_covariances(path, ids, cov, "gtsam")
    before = path.read_bytes()
    bad = cov.copy()
    bad[2, 1, 1] = np.nan
    with pytest.raises(ValueError, match="not finite"):
        write_covariances(path, ids, bad, "gtsam")
    assert path.read_bytes() == before and sorted(os.listdir(tmp_path)) == ["cov.json"]


def test_bad_arguments_are_value_errors(tmp_path):
    ids, cov = sample()
    with pytest.raises(ValueError, match=r"must end in \.npz or \.json"):
        covariance_format(tmp_path / "cov.txt")
    assert covariance_format("A.NPZ") == "npz" and covariance_format("a.json") == "json"
    with pytest.raises(ValueError, match="shape"):
        encode_covariances("a.npz", ids, cov[:-1], "gtsam")
    with pytest.raises(ValueError, match="integer"):
        encode_covariances("a.npz", ids.astype(float), cov, "gtsam")
    with pytest.raises(ValueError, match="chart"):
        encode_covariances("a.json", ids, cov, "")


@pytest.mark.parametrize(
    "name, content, fragment, line",
    [
        ("broken.json", '{\n  "chart": "gtsam",\n  "ids": [1,\n', "not valid JSON", 4),
        ("keys.json", '{"chart": "gtsam", "ids": [1]}', '"chart", "ids" and "cov"', None),
        ("floatids.json", '{"chart": "gtsam", "ids": [1.5], "cov": [[[1.0]]]}', "list of integers", None),
        ("strings.json", '{"chart": "gtsam", "ids": [1], "cov": [[["1"]]]}', "square matrices of numbers", None),
        ("shape.json", '{"chart": "gtsam", "ids": [1, 2], "cov": [[[1.0]]]}', "shape", None),
        ("chart.json", '{"chart": 3, "ids": [], "cov": []}', "chart", None),
        ("text.npz", "not a zip file", "not a readable .npz file", None),
    ],
)
def test_malformed_files_are_one_input_error(tmp_path, name, content, fragment, line):
    path = tmp_path / name
    path.write_text(content)
    with pytest.raises(InputError, match=fragment) as info:
        read_covariances(path)
    assert info.value.path == str(path) and info.value.line == line


def test_npz_without_an_array_and_missing_files(tmp_path):
    path = tmp_path / "partial.npz"
    np.savez(path, ids=np.arange(2), cov=np.zeros((2, 6, 6)))
    with pytest.raises(InputError, match="no array named chart"):
        read_covariances(path)
    with pytest.raises(InputError, match="no such file"):
        read_covariances(tmp_path / "missing.npz")
    (tmp_path / "dir.json").mkdir()
    with pytest.raises(InputError, match="is a directory"):
        read_covariances(tmp_path / "dir.json")
