"""The layout: the dependency direction (posegraph.lie numpy only, factors without GTSAM, a lazy
top-level package), no import cycles in posegraph and factors, and the public surface
(``dir(posegraph)``, every public module's ``__all__``)."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGES = ("posegraph", "factors")
API = ("load", "solve", "write_g2o", "read_trajectory", "write_trajectory", "smooth", "evaluate")
API_TYPES = ("PoseGraph", "Trajectory", "Result")


def run_python(code: str) -> str:
    """Run code in a fresh interpreter; its stdout, after asserting that it succeeded."""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


# Blocks gtsam and matplotlib (an import of either raises ImportError) and defines loaded(prefix).
BLOCKED = (
    "import sys\n"
    "sys.modules['gtsam'] = None\n"
    "sys.modules['matplotlib'] = None\n"
    "def loaded(prefix):\n"
    "    return [m for m, v in sys.modules.items() if v is not None and m.split('.')[0] == prefix]\n"
)


# ------------------------------------------------------ dependency direction ---


def test_lie_imports_without_gtsam() -> None:
    code = BLOCKED + (
        "import posegraph.lie as lie\n"
        "from posegraph.lie import so3, se3, series\n"
        "assert not loaded('gtsam') and not loaded('matplotlib')\n"
        "print(se3.exp([0, 0, 0, 0, 0, 0]).shape)\n"
    )
    assert run_python(code) == "(4, 4)"


def test_factors_import_without_gtsam() -> None:
    code = BLOCKED + (
        "import numpy as np\n"
        "import factors\n"
        "from factors import BetweenFactors\n"
        "assert not loaded('gtsam') and not loaded('matplotlib')\n"
        "f = BetweenFactors(i=[0], j=[1], measured=np.eye(4)[None], sqrt_information=np.eye(6)[None])\n"
        "print(f.costs(np.stack([np.eye(4)] * 2)).tolist())\n"
    )
    assert run_python(code) == "[0.0]"


def test_import_posegraph_is_lazy() -> None:
    """``import posegraph`` loads none of its rooms, no numpy, no gtsam: names load on first use."""
    code = (
        "import sys\n"
        "import posegraph\n"
        "heavy = [m for m in sys.modules if m.split('.')[0] in ('numpy', 'gtsam', 'matplotlib', 'factors')]\n"
        "rooms = [m for m in sys.modules if m.startswith('posegraph.')]\n"
        "assert not heavy and not rooms, (heavy, rooms)\n"
        "posegraph.lie\n"
        "assert 'posegraph.lie' in sys.modules and 'gtsam' not in sys.modules\n"
        "print(posegraph.__version__)\n"
    )
    assert run_python(code) == importlib.import_module("posegraph").__version__


# --------------------------------------------------------------- import cycles ---


def package_dirs() -> dict[str, Path]:
    """The source directory of each package, where it is imported from (found without importing it)."""
    dirs = {}
    for name in PACKAGES:
        spec = importlib.util.find_spec(name)
        assert spec is not None and spec.submodule_search_locations, name
        dirs[name] = Path(next(iter(spec.submodule_search_locations)))
    return dirs


def module_files(package: str, root: Path) -> dict[str, Path]:
    """Every module of a package: dotted name -> file (a package is its ``__init__.py``)."""
    modules = {}
    for path in sorted(root.rglob("*.py")):
        parts = (package, *path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        modules[".".join(parts)] = path
    return modules


def _is_type_checking(node: ast.AST) -> bool:
    test = getattr(node, "test", None)
    return isinstance(node, ast.If) and (
        (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING")
        or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")
    )


def _imports(tree: ast.AST):
    """Every import statement, at module level or inside functions and classes, except those
    under ``if TYPE_CHECKING:`` (they do not run)."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        children = list(ast.iter_child_nodes(node))
        if _is_type_checking(node):
            children = [c for c in children if c not in node.body]
        stack.extend(children)


def import_edges(module: str, path: Path, known: set[str]) -> set[str]:
    """The modules of ``known`` that ``module`` (its source at path) imports.

    ``import a.b`` is an edge to ``a.b``; ``from p import x`` to ``p.x`` when that is a module, else
    to ``p`` (the package's ``__init__``); relative imports are resolved against the module's package.
    """
    is_package = path.name == "__init__.py"
    package = module if is_package else module.rpartition(".")[0]
    edges = set()
    for node in _imports(ast.parse(path.read_text(encoding="utf-8"), filename=str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        else:
            if node.level:
                base = package.split(".")
                if node.level - 1 >= len(base):
                    raise ValueError(f"{path}: relative import beyond the top-level package")
                base = base[: len(base) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module
            targets = [f"{source}.{a.name}" if f"{source}.{a.name}" in known else source for a in node.names]
        edges.update(t for t in targets if t in known and t != module)
    return edges


def import_graph(dirs: dict[str, Path]) -> dict[str, set[str]]:
    modules = {}
    for package, root in dirs.items():
        modules.update(module_files(package, root))
    known = set(modules)
    return {m: import_edges(m, path, known) for m, path in modules.items()}


def find_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One cycle ``[a, b, ..., a]`` in each strongly connected component that has one (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[set[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1 or v in graph.get(v, ()):
                components.append(component)

    for v in sorted(graph):
        if v not in index:
            connect(v)
    return [_cycle_in(graph, component) for component in components]


def _cycle_in(graph: dict[str, set[str]], component: set[str]) -> list[str]:
    """A shortest cycle through the component's first module (breadth-first back to it)."""
    start = min(component)
    parent: dict[str, str] = {}
    frontier = [start]
    while frontier:
        following = []
        for v in frontier:
            for w in sorted(graph.get(v, ()) & component):
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(parent[path[-1]])
                    return [start, *reversed(path[:-1]), start]
                if w not in parent:
                    parent[w] = v
                    following.append(w)
        frontier = following
    raise AssertionError(f"no cycle in {sorted(component)}")


def test_cycle_finder_on_small_graphs(tmp_path: Path) -> None:
    """The checker below can fail: it finds the cycles of small graphs, and those of a small package
    written to disk (relative, function-level and from-package imports, an edge into an __init__)."""
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a", "d"}, "d": set(), "e": {"e"}, "f": {"a"}}
    assert find_cycles(graph) == [["a", "b", "c", "a"], ["e", "e"]]
    assert find_cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .sub import thing\n")
    (pkg / "sub" / "__init__.py").write_text("from .helper import thing\n")
    (pkg / "sub" / "helper.py").write_text("def thing():\n    from pkg import other\n    return other\n")
    (pkg / "other.py").write_text("import os\nfrom . import sub as _sub\n")
    (pkg / "leaf.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import sub\n")
    graph = import_graph({"pkg": pkg})
    assert graph == {
        "pkg": {"pkg.sub"},
        "pkg.sub": {"pkg.sub.helper"},
        "pkg.sub.helper": {"pkg.other"},  # a module, so the edge goes to it, not to pkg's __init__
        "pkg.other": {"pkg.sub"},
        "pkg.leaf": set(),
    }
    assert find_cycles(graph) == [["pkg.other", "pkg.sub", "pkg.sub.helper", "pkg.other"]]
    (pkg / "sub" / "helper.py").write_text("def thing():\n    from pkg import thing\n")  # a name: pkg's __init__
    assert find_cycles(import_graph({"pkg": pkg})) == [["pkg", "pkg.sub", "pkg.sub.helper", "pkg"]]


def test_no_import_cycles() -> None:
    graph = import_graph(package_dirs())
    assert any(t.startswith("posegraph.lie") for t in graph["factors.between"])  # the walk sees the edges
    cycles = find_cycles(graph)
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(c) for c in cycles)


# ------------------------------------------------------------- public surface ---


def test_dir_posegraph_is_its_public_api() -> None:
    import posegraph

    names = dir(posegraph)
    assert sorted(names) == sorted(posegraph.__all__) and len(set(names)) == len(names)
    assert set(API + API_TYPES) <= set(names)
    assert [n for n in names if n.startswith("_")] == ["__version__"]
    for name in API:
        assert callable(getattr(posegraph, name)), name
    for name in API_TYPES:
        assert isinstance(getattr(posegraph, name), type), name


def public_modules() -> list[str]:
    """Every public module of posegraph and factors: each package, and each .py file whose name and
    folders do not start with ``_``."""
    names = []
    for package, root in package_dirs().items():
        for name, path in module_files(package, root).items():
            private = [p for p in path.relative_to(root).parts if p.startswith("_") and p != "__init__.py"]
            if not private:
                names.append(name)
    return sorted(names)


@pytest.mark.parametrize("module", public_modules())
def test_public_module_defines_all(module: str) -> None:
    """Every public module says what it exports (``__all__``), and every name it lists exists."""
    mod = importlib.import_module(module)
    assert hasattr(mod, "__all__"), f"{module} defines no __all__"
    names = list(mod.__all__)
    assert all(isinstance(n, str) for n in names) and len(set(names)) == len(names), names
    missing = [n for n in names if not hasattr(mod, n)]
    assert not missing, f"{module}.__all__ lists names it does not define: {missing}"


def test_no_test_file_imports_another() -> None:
    """Shared test code lives in tests/helpers.py, never in a test module another one imports."""
    tests = Path(__file__).resolve().parent
    offenders = []
    for path in sorted(tests.glob("test_*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else []
            if isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            offenders += [f"{path.name}: {n}" for n in names if n.split(".")[0].startswith("test_")]
    assert not offenders, offenders
