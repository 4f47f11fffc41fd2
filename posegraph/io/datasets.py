"""The bundled benchmark pose graphs, and GTSAM's example data, by name.

``resolve("sphere2500")`` gives the path of a bundled file; ``load`` reads it
into a PoseGraph; ``list_datasets()`` lists what is bundled (with
``include_gtsam=True`` also the pose graphs among the example files of the
GTSAM wheel, ``gtsam/Data``).  A name is looked up in this order:

0. ``-``: standard input (returned as it is; ``load("-")`` reads ``sys.stdin.buffer``,
   labelled ``<stdin>``), never a dataset name;
1. an existing path: a regular file, or anything else that exists (a directory,
   ``/dev/null``, a FIFO) unless it is also a dataset name, so that reading it says
   "is a directory" or "not a regular file" (``posegraph.io.text``) instead of
   "no such file or dataset";
2. a bundled dataset, with or without ``.g2o`` (``sphere2500``, ``sphere2500.g2o``);
3. ``gtsam:NAME``, or a NAME that is not bundled: ``gtsam/Data/NAME`` with the
   extensions GTSAM's ``findExampleDataFile`` tries (``""``, ``.g2o``, ``.txt``,
   ``.graph``), e.g. ``pose3example``, ``gtsam:sphere2500`` (the TORO file
   ``sphere2500.txt``, read as GTSAM reads it).

The bundled files are gzip-compressed g2o files in the repository's
``datasets/`` folder (see its README for provenance, licence and reference
costs); a wheel carries them as ``posegraph/_datasets``.  Reference costs are
GTSAM's ``0.5 sum e^T Omega e`` at the best solution reached with GTSAM 4.3.0
(the bar to reach, not necessarily the global optimum).
"""

from __future__ import annotations

import importlib.util
import os
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError
from ..graph import PoseGraph
from .text import STDIN

__all__ = ["Dataset", "DATASETS", "data_dir", "gtsam_data_dir", "resolve", "list_datasets", "load", "info"]

_SE_SYNC = "SE-Sync repository (david-m-rosen/SE-Sync), data/ folder"


@dataclass(frozen=True)
class Dataset:
    """A named pose graph: file, dimension, size, reference cost (None if unknown) and source."""

    name: str
    file: str
    dim: int | None
    vertices: int | None
    edges: int | None
    reference_cost: float | None
    source: str
    sha256: str | None = None  # of the uncompressed file
    note: str = ""

    @property
    def path(self) -> Path:
        """Where the file is (bundled data, or GTSAM's example data for ``gtsam:`` names)."""
        if self.name.startswith("gtsam:"):
            return gtsam_data_dir() / self.file
        return data_dir() / self.file


def _bundled(name, dim, vertices, edges, cost, sha, note=""):
    return Dataset(name, f"{name}.g2o.gz", dim, vertices, edges, cost, _SE_SYNC, sha, note)


DATASETS: dict[str, Dataset] = {
    d.name: d
    for d in (
        _bundled(
            "tinyGrid3D", 3, 9, 11, 9.31390953, "c341eb0d09f7556b337be5a62b9354384885333a25fa718fd699fafb19620493"
        ),
        _bundled(
            "smallGrid3D", 3, 125, 297, 517.925335, "9ea56c2ad1ebcc322560eb2f8d83cb3a60f99e2e2acc35e097b1162cdbafd649"
        ),
        _bundled(
            "parking-garage",
            3,
            1661,
            6275,
            0.634192401,
            "3ac0a31bfb601d7455d451e2546655cb5dececf51a7823f57c8a7e0fe1ca6527",
            "very small residuals at the optimum",
        ),
        _bundled(
            "sphere2500",
            3,
            2500,
            4949,
            675.700963,
            "104ab57593394f24351d9f692f3b923f8b98fff1eb638c64356cf5049e06cf3c",
            "anisotropic rotation information",
        ),
        _bundled(
            "torus3D",
            3,
            5000,
            9048,
            12117.6369,
            "1ef8831023b372188d33ca63ce0da079d51df89364df71f2bce1c5c7c69ed5ec",
            "from its odometry guess plain LM stops in a local minimum (29953.80)",
        ),
        _bundled(
            "intel", 2, 1728, 2512, 22.5021165, "3e0724c048e0ba524be9dd268a8b78e19a2497043143584cbb61310638b15c4b"
        ),
        _bundled(
            "CSAIL",
            2,
            1045,
            1172,
            20.2754417,
            "66d99ac857a9849d814d214a9ebd0d4876d5d40f0a37be9330c1ff6e6e9daaa6",
            "no VERTEX lines: initial poses composed from the edges",
        ),
        _bundled(
            "manhattan",
            2,
            3500,
            5453,
            1774.52054,
            "6ae8d30971720c1af24a00c4b2dd5c5ddafbbbe488bfc771145c47decbffb248",
            "no VERTEX lines: initial poses composed from the edges",
        ),
        _bundled("MIT", 2, 808, 827, 385.122372, "e5922be0d0689c7a5bc04c58adf3a8e697e240bdd7691cc4218470eaf92956eb"),
        _bundled(
            "city10000", 2, 10000, 20687, 255.993725, "df5988994339e990be198a36e7f640e31a5a1b26df3ed400363fafc49d5ca630"
        ),
    )
}

_GTSAM_EXTENSIONS = ("", ".g2o", ".txt", ".graph")
_POSE_TAGS = {
    "VERTEX_SE3:QUAT": 3,
    "EDGE_SE3:QUAT": 3,
    "VERTEX3": 3,
    "EDGE3": 3,
    "VERTEX_SE2": 2,
    "EDGE_SE2": 2,
    "VERTEX2": 2,
    "EDGE2": 2,
}


def data_dir() -> Path:
    """The folder of the bundled files: ``posegraph/_datasets`` (wheel, or a link in a
    checkout) or, failing that, the checkout's ``datasets/``."""
    package = Path(__file__).resolve().parent.parent
    for candidate in (package / "_datasets", package.parent / "datasets"):
        if (candidate / "README.md").is_file():
            return candidate
    return package / "_datasets"


def gtsam_data_dir() -> Path:
    """GTSAM's example data folder (``gtsam/Data`` in the wheel), found without importing gtsam."""
    spec = importlib.util.find_spec("gtsam")
    if spec is None or not spec.submodule_search_locations:
        return Path("gtsam-is-not-installed")
    return Path(next(iter(spec.submodule_search_locations))) / "Data"


def _gtsam_file(name: str) -> Path | None:
    root = gtsam_data_dir()
    if "/" in name or "\\" in name or name.startswith("."):
        return None
    for ext in _GTSAM_EXTENSIONS:
        candidate = root / (name + ext)
        if candidate.is_file():
            return candidate
    return None


def resolve(name_or_path: str | os.PathLike) -> Path:
    """The file of a dataset name or path (see the module notes); InputError if there is none."""
    text = os.fspath(name_or_path)
    path = Path(text)
    if text == STDIN or path.is_file():  # is_file: os.stat, which never opens (nor blocks on) a FIFO
        return path
    key = text[:-4] if text.endswith(".g2o") else text
    if key not in DATASETS and os.path.lexists(text):  # a directory, a device, a FIFO, a dangling link
        return path
    if key in DATASETS:
        bundled = DATASETS[key].path
        if bundled.is_file():
            return bundled
        raise InputError(text, None, f"bundled dataset file {bundled} is missing (broken install?)")
    gtsam_name = text[len("gtsam:") :] if text.startswith("gtsam:") else text
    found = _gtsam_file(gtsam_name)
    if found is not None:
        return found
    names = ", ".join(DATASETS)
    raise InputError(
        text,
        None,
        f"no such file or dataset; bundled: {names}; "
        "GTSAM examples as gtsam:NAME (see posegraph.io.datasets.list_datasets)",
    )


def info(name: str) -> Dataset:
    """The registry entry of a bundled dataset (with or without .g2o), or of ``gtsam:NAME``."""
    key = name[:-4] if name.endswith(".g2o") else name
    if key in DATASETS:
        return DATASETS[key]
    for entry in _gtsam_datasets():
        if entry.name == name or entry.name == f"gtsam:{name}":
            return entry
    raise InputError(name, None, f"no such dataset; bundled: {', '.join(DATASETS)}")


def _sniff_dim(path: Path) -> int | None:
    """2 or 3 if the file's first tagged lines are pose-graph tags, else None."""
    try:
        with open(path, "rb") as handle:
            head = handle.read(4096).decode("utf-8", "replace")
    except OSError:
        return None
    for line in head.splitlines()[:50]:
        tag = line.split(None, 1)[0] if line.strip() else ""
        if tag in _POSE_TAGS:
            return _POSE_TAGS[tag]
    return None


def _gtsam_datasets() -> list[Dataset]:
    root = gtsam_data_dir()
    if not root.is_dir():
        return []
    out = []
    for path in sorted(root.iterdir(), key=lambda p: p.name.lower()):
        if not path.is_file() or path.suffix not in (".g2o", ".txt", ".graph"):
            continue
        dim = _sniff_dim(path)
        if dim is not None:
            out.append(
                Dataset(f"gtsam:{path.stem}", path.name, dim, None, None, None, "GTSAM wheel example data (gtsam/Data)")
            )
    return out


def list_datasets(include_gtsam: bool = False) -> list[Dataset]:
    """The bundled datasets (and, if asked, GTSAM's example pose graphs), in registry order."""
    out = list(DATASETS.values())
    if include_gtsam:
        out.extend(_gtsam_datasets())
    return out


def load(name_or_path: str | os.PathLike, **kwargs) -> PoseGraph:
    """Read a dataset by name or path (``-``: standard input) into a PoseGraph (keywords go to ``read_g2o``)."""
    from .g2o import read_g2o

    label = os.fspath(name_or_path)
    if label == STDIN:
        return read_g2o(STDIN, name=kwargs.pop("name", "<stdin>"), **kwargs)
    path = resolve(name_or_path)
    return read_g2o(path, name=kwargs.pop("name", label if not os.path.lexists(label) else str(path)), **kwargs)
