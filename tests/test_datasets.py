"""posegraph.datasets: the bundled graphs by name and path, their registry and README, GTSAM's examples."""

from __future__ import annotations

import gzip
import hashlib
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from posegraph.errors import InputError, InputWarning
from posegraph.graph import PoseGraph
from posegraph.io import datasets

from helpers import quiet

ROOT = Path(__file__).resolve().parents[1]
SHARED_README = ROOT.parent / "shared" / "datasets" / "README.md"


def readme_table(path: Path, header: str) -> dict[str, list[str]]:
    """Rows of the markdown table whose header starts with ``header``, by first column."""
    rows, inside = {}, False
    for text in path.read_text().splitlines():
        if text.startswith(header):
            inside = True
            continue
        if inside:
            if not text.startswith("|"):
                break
            cells = [c.strip() for c in text.strip("|").split("|")]
            if not set(cells[0]) <= {"-"}:
                rows[cells[0].removesuffix(".g2o")] = cells
    return rows


def test_registry_matches_the_bundled_readme() -> None:
    table = readme_table(ROOT / "datasets" / "README.md", "| name |")
    assert list(table) == list(datasets.DATASETS)
    for name, cells in table.items():
        entry = datasets.DATASETS[name]
        assert cells[1] == f"{entry.dim}D"
        assert int(cells[2]) == entry.vertices and int(cells[3]) == entry.edges
        assert float(cells[4]) == entry.reference_cost


@pytest.mark.skipif(not SHARED_README.is_file(), reason="the shared dataset notes are not on this machine")
def test_reference_costs_are_the_shared_readmes() -> None:
    table = readme_table(SHARED_README, "| file | best cost reached |")
    assert set(table) == set(datasets.DATASETS)
    for name, cells in table.items():
        assert float(cells[1]) == datasets.DATASETS[name].reference_cost


@pytest.mark.parametrize("name", list(datasets.DATASETS))
def test_every_bundled_file_is_intact_and_loads_by_name(name: str) -> None:
    entry = datasets.info(name)
    data = gzip.decompress(entry.path.read_bytes())
    assert hashlib.sha256(data).hexdigest() == entry.sha256
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        graph = datasets.load(name)
    assert isinstance(graph, PoseGraph) and graph.source == name
    assert (graph.dim, graph.num_vertices, graph.num_edges) == (entry.dim, entry.vertices, entry.edges)
    no_vertex_lines = b"VERTEX" not in data
    assert bool(graph.initialised_from_edges) == no_vertex_lines
    messages = [str(w.message) for w in caught if issubclass(w.category, InputWarning)]
    assert bool(messages) == no_vertex_lines  # the composed guess is announced, nothing else is said
    assert graph.components().max() == 0


def test_resolve_by_name_path_and_gtsam_name(tmp_path: Path) -> None:
    bundled = datasets.resolve("sphere2500")
    assert bundled.name == "sphere2500.g2o.gz" and bundled.is_file()
    assert datasets.resolve("sphere2500.g2o") == bundled
    assert datasets.resolve(str(bundled)) == bundled and datasets.resolve(bundled) == bundled
    copy = tmp_path / "sphere2500"  # a path wins over a name
    copy.write_bytes(b"# nothing\n")
    assert datasets.resolve(copy) == copy
    assert datasets.resolve("gtsam:sphere2500").name == "sphere2500.txt"
    assert datasets.resolve("pose3example").name == "pose3example.txt"
    assert datasets.resolve("gtsam:w100_30").name == "w100_30.g2o"
    with pytest.raises(InputError, match=r"no-such-graph: no such file or dataset; bundled: tinyGrid3D, "):
        datasets.resolve("no-such-graph")
    with pytest.raises(InputError):
        datasets.resolve("gtsam:../../etc/passwd")


def test_list_datasets() -> None:
    names = [d.name for d in datasets.list_datasets()]
    assert names == list(datasets.DATASETS)
    assert all(d.path.is_file() for d in datasets.list_datasets())
    with_gtsam = {d.name: d for d in datasets.list_datasets(include_gtsam=True)}
    assert {"gtsam:pose3example", "gtsam:sphere2500", "gtsam:pose2example"} <= set(with_gtsam)
    assert with_gtsam["gtsam:sphere2500"].dim == 3 and with_gtsam["gtsam:pose2example"].dim == 2
    assert not any(name.startswith("gtsam:") and name[6:] in ("VO_calibration", "HS21") for name in with_gtsam)


def test_every_gtsam_example_loads_or_is_refused_clearly() -> None:
    """Strict: the TORO-order .graph files are refused, as by gtsam.readG2o; the default (clip) reads
    them with a warning that names TORO's order."""
    loaded = refused = 0
    for entry in datasets.list_datasets(include_gtsam=True):
        if not entry.name.startswith("gtsam:"):
            continue
        try:
            graph = quiet(datasets.load, entry.name, information="strict")
        except InputError as err:
            assert "\n" not in str(err) and str(err).startswith(entry.name)
            refused += 1
            if "TORO" in str(err):
                with pytest.warns(InputWarning, match="TORO's order"):
                    assert datasets.load(entry.name).repaired.size
        else:
            assert graph.dim == entry.dim
            loaded += 1
    assert loaded >= 20 and refused >= 3


def test_gtsam_sphere2500_toro_file_is_the_same_graph_as_the_g2o_one() -> None:
    """Same measurements (up to the file's 6 digits); the composed guess starts at the identity."""
    toro = quiet(datasets.load, "gtsam:sphere2500")
    g2o = datasets.load("sphere2500")
    assert toro.num_edges == g2o.num_edges

    def by_pair(graph):
        i, j = graph.ids[graph.edge_i], graph.ids[graph.edge_j]
        order = np.lexsort((j, i))
        return np.stack([i, j], axis=1)[order], graph.measured[order]

    (pairs_t, z_t), (pairs_g, z_g) = by_pair(toro), by_pair(g2o)
    assert np.array_equal(pairs_t, pairs_g)
    assert abs(z_t - z_g).max() < 1e-4


def test_datasets_dir_is_data_not_a_package() -> None:
    assert not (ROOT / "datasets" / "__init__.py").exists()
    assert (datasets.data_dir() / "README.md").is_file()
    code = "import importlib.util, sys; print(importlib.util.find_spec('datasets'))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd="/")
    assert "posegraph" not in out.stdout and str(ROOT) not in out.stdout


@pytest.mark.skipif(os.environ.get("POSEGRAPH_TEST_WHEEL") != "1", reason="set POSEGRAPH_TEST_WHEEL=1 (slow)")
def test_wheel_carries_the_datasets(tmp_path: Path) -> None:
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", str(ROOT), "-w", str(tmp_path)],
        check=True,
        capture_output=True,
    )
    import zipfile

    (wheel,) = tmp_path.glob("posegraph-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    for entry in datasets.DATASETS.values():
        assert f"posegraph/_datasets/{entry.file}" in names
    assert "posegraph/_datasets/README.md" in names
    assert not any(n.startswith("datasets/") for n in names)


# ------------------------------------------- paths that are not regular files ---


def test_a_directory_is_a_directory_not_a_missing_dataset(tmp_path: Path) -> None:
    assert datasets.resolve(tmp_path) == tmp_path
    with pytest.raises(InputError, match=r"is a directory, not a g2o file") as info:
        datasets.load(tmp_path)
    assert str(info.value) == f"{tmp_path}: is a directory, not a g2o file"
    (tmp_path / "sphere2500").mkdir()  # a directory does not hide a dataset of its name
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)
        assert datasets.resolve("sphere2500") == datasets.DATASETS["sphere2500"].path
    finally:
        os.chdir(cwd)


def test_dev_null_and_a_fifo_are_not_regular_files(tmp_path: Path) -> None:
    import threading

    with pytest.raises(InputError, match=r"^/dev/null: not a regular file \(a character device\), not a g2o file$"):
        datasets.load("/dev/null")
    fifo = tmp_path / "graph.g2o"
    os.mkfifo(fifo)
    outcome = []

    def read() -> None:
        try:
            datasets.load(fifo)
        except InputError as err:
            outcome.append(str(err))

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    reader.join(timeout=10)
    if reader.is_alive():  # blocked in open(): give it a writer, so that it ends, then fail
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        pytest.fail("reading a FIFO blocked")
    assert outcome == [f"{fifo}: not a regular file (a FIFO), not a g2o file"]
    from posegraph.io.text import load_text

    with pytest.raises(InputError, match=r"not a regular file .*, not a trajectory file"):
        load_text(str(fifo), kind="trajectory file")


def test_dash_reads_standard_input(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import io

    data = datasets.resolve("tinyGrid3D").read_bytes()  # gzip-compressed: recognised on stdin too
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(data)))
    assert datasets.resolve("-") == Path("-")  # never looked up as a dataset name
    graph = datasets.load("-")
    assert graph.source == "<stdin>" and graph.num_vertices == 9
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b"VERTEX_SE3:QUAT 0 0 0 0 0 0 0\n")))
    with pytest.raises(InputError, match=r"^<stdin>:1: VERTEX_SE3:QUAT needs 8 fields"):
        datasets.load("-")
    (tmp_path / "-").write_bytes(gzip.decompress(data))  # a file named "-": as ./-
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)
        assert datasets.load("./-").num_vertices == 9
    finally:
        os.chdir(cwd)
