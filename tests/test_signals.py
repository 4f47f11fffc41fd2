"""SIGINT and SIGTERM at any moment of a run, in real processes: one line and exit 130 / 143 with nothing on
disk, or a completed run (exit 0, every output complete); never a traceback.

Every child starts with SIGINT and SIGTERM at their defaults (a non-interactive shell starts background jobs
with SIGINT ignored, which would make a test depend on how pytest was launched), is waited for until
posegraph's handlers are in place (SigCgt in /proc, so the delays count from posegraph's first instruction,
not from the interpreter's start-up), and is killed in a ``finally``.  Two kinds of trial:

- timed: 20 children (optimize and smooth, each with -o, --report and --plot), signalled after delays spread
  from 5 ms to 1.3 s, 4 at a time: whatever they hit (imports, reading, solving, plotting, writing, the
  end), the outcome must be one of the two above;
- placed: a signal raised by the child itself at a chosen point (inside ``import numpy``, in GTSAM's module
  initialisation as pybind11 reports it, right after a temporary file is created, between two renames of
  the commit, while a temporary file is removed, after the commit), each with its one expected outcome.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from posegraph.io.g2o import read_g2o
from posegraph.io.trajectory import Trajectory, read_trajectory, write_trajectory
from posegraph.trajectory.motions import add_noise, handheld

from helpers import ENTRY

pytestmark = pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs Linux's /proc")

PNG = b"\x89PNG\r\n\x1a\n"
SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _default_signals(ignore_sigint: bool = False) -> None:
    """In the child, before exec: SIGINT and SIGTERM at their defaults (or SIGINT ignored, as a background job
    of a script gets it)."""
    for s in SIGNALS:
        signal.signal(s, signal.SIG_DFL)
    if ignore_sigint:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _handlers_installed(pid: int) -> bool:
    """posegraph's SIGTERM handler is in place in process ``pid`` (Python catches SIGTERM only then)."""
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (signal.SIGTERM - 1) & 1)
    return False


@contextlib.contextmanager
def child(argv: list[str], ignore_sigint: bool = False) -> Iterator[subprocess.Popen]:
    """A child process with default signal dispositions; killed on the way out if it still runs."""
    proc = subprocess.Popen(
        argv,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: _default_signals(ignore_sigint),
    )
    try:
        yield proc
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.communicate()


@dataclass(frozen=True)
class Trial:
    """What one signalled run did."""

    label: str
    signum: int | None
    returncode: int
    stderr: str
    files: list[str]


def _timed(label: str, argv: list[str], out: Path, delay: float, signum: int) -> Trial:
    with child(argv) as proc:
        deadline = time.monotonic() + 30
        while not _handlers_installed(proc.pid):
            assert proc.poll() is None and time.monotonic() < deadline, "the child never installed its handlers"
            time.sleep(0.001)
        time.sleep(delay)
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=60)
    return Trial(f"{label} after {delay:.3f} s", signum, proc.returncode, err, sorted(os.listdir(out)))


def assert_clean_outcome(trial: Trial, command: str, complete) -> str:
    """Interrupted (its one line, nothing on disk) or completed (``complete(files)``); which one."""
    err = trial.stderr
    context = f"{trial.label}: exit {trial.returncode}, files {trial.files}\n{err}"
    for bad in ("Traceback", "Exception ignored", "Fatal Python error", "Error in sys"):
        assert bad not in err, context
    said = [line for line in err.splitlines() if "interrupted" in line]
    assert len(said) <= 1, context
    if trial.returncode == 0:
        complete(trial.files)
        if said:  # the signal came during or after the commit
            assert said[0] == f"posegraph {command}: interrupted after the outputs were written; they are complete"
        return "completed"
    expected = {signal.SIGINT: 130, signal.SIGTERM: 143}[trial.signum]
    assert trial.returncode == expected, context
    how = "" if trial.signum == signal.SIGINT else " by SIGTERM"
    assert said == [f"posegraph {command}: interrupted{how}; nothing written"], context
    assert err.rstrip("\n").splitlines()[-1] == said[0], context  # the last word
    assert trial.files == [], context  # no output, no temporary file
    return "interrupted"


@pytest.fixture(scope="module")
def trajectory(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("signals") / "in.tum"
    t, truth = handheld(duration=4, rate=50, seed=7)
    write_trajectory(Trajectory(t, add_noise(truth, 0.01, np.radians(1.0), seed=8), "tum"), path)
    return path


def _optimize_argv(out: Path, *extra: str) -> list[str]:
    return [*ENTRY, "optimize", "tinyGrid3D", "-o", str(out / "out.g2o"), "--report", str(out / "r.json"), *extra]


def _smooth_argv(src: Path, out: Path) -> list[str]:
    files = ["-o", str(out / "out.tum"), "--report", str(out / "r.json"), "--plot", str(out / "p.png")]
    return [*ENTRY, "smooth", str(src), *files]


def _optimize_complete(out: Path, plot: bool = True):
    def check(files: list[str]) -> None:
        assert files == sorted(["out.g2o", "r.json"] + (["p.png"] if plot else [])), files
        assert read_g2o(out / "out.g2o").num_vertices == 9
        assert json.loads((out / "r.json").read_text())["final_cost"] > 0
        if plot:
            assert (out / "p.png").read_bytes()[:8] == PNG

    return check


def _smooth_complete(out: Path):
    def check(files: list[str]) -> None:
        assert files == ["out.tum", "p.png", "r.json"], files
        assert len(read_trajectory(out / "out.tum")) == 201
        assert json.loads((out / "r.json").read_text())["poses_out"] == 201
        assert (out / "p.png").read_bytes()[:8] == PNG

    return check


def test_twenty_signals_at_spread_delays_interrupt_cleanly_or_complete(tmp_path, trajectory):
    delays = np.geomspace(0.005, 1.3, 10)
    jobs = []
    for k, delay in enumerate(delays):
        for command in ("optimize", "smooth"):
            out = tmp_path / f"{command}{k}"
            out.mkdir()
            signum = SIGNALS[(k + (command == "smooth")) % 2]
            if command == "optimize":
                argv, complete = _optimize_argv(out, "--plot", str(out / "p.png")), _optimize_complete(out)
            else:
                argv, complete = _smooth_argv(trajectory, out), _smooth_complete(out)
            jobs.append((command, argv, out, float(delay), signum, complete))
    with ThreadPoolExecutor(max_workers=4) as pool:
        trials = list(pool.map(lambda j: (_timed(j[0], j[1], j[2], j[3], j[4]), j), jobs))
    outcomes = [assert_clean_outcome(trial, job[0], job[5]) for trial, job in trials]
    codes = sorted(trial.returncode for trial, _ in trials)
    assert len(codes) == 20 and 130 in codes and 143 in codes, codes  # both signals interrupted something
    assert outcomes.count("interrupted") >= 10, codes  # the delays are spread over the runs, mostly inside them


# ------------------------------------------------------------ placed signals ---

# Each snippet runs in the child before posegraph's entry point, and arranges for a signal at one point.
_AFTER_NTH_TEMP = """
_open = os.open
_count = [0]
def _open_then_signal(path, flags, *args, **kwargs):
    fd = _open(path, flags, *args, **kwargs)
    if flags & os.O_EXCL and str(path).endswith(".tmp"):
        _count[0] += 1
        if _count[0] == {n}:
            signal.raise_signal(signal.{sig})
    return fd
os.open = _open_then_signal
"""
_AFTER_FIRST_RENAME = """
_replace = os.replace
def _replace_then_signal(src, dst):
    _replace(src, dst)
    if not str(dst).endswith(".tmp"):
        os.replace = _replace
        signal.raise_signal(signal.{sig})
os.replace = _replace_then_signal
"""
_WHILE_REMOVING = """
_unlink = os.unlink
def _unlink_after_signal(path, *args, **kwargs):
    if str(path).endswith(".tmp") and _count[0] >= 3:  # after the first signal (not a probe's removal)
        os.unlink = _unlink
        signal.raise_signal(signal.SIGTERM)  # a second signal, while the first is being cleaned up after
    return _unlink(path, *args, **kwargs)
os.unlink = _unlink_after_signal
"""
_IN_IMPORT = """
import importlib.abc
class _SignalOnImport(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == {module!r}:
            sys.meta_path.remove(self)
            {action}
        return None
sys.meta_path.insert(0, _SignalOnImport())
"""
# pybind11 catches a KeyboardInterrupt raised inside a module's initialisation and raises ImportError instead
_PYBIND_INIT = """try:
                signal.raise_signal(signal.SIGINT)
            except KeyboardInterrupt:
                raise ImportError("initialization failed") from None"""
_CALL_THEN_SIGNAL = """
import {module} as _m
_real = _m.{name}
def _signal_then_call(*args, **kwargs):
    if {when}:
        signal.raise_signal(signal.{sig})
    return _real(*args, **kwargs)
_m.{name} = _signal_then_call
"""
_CHILD = """import os, signal, sys
{inject}
sys.argv = ["posegraph", *{args!r}]
from posegraph.cli import main
sys.exit(main())
"""

PLACED = {
    # name: (snippet, optimize's extra flags, signal, expected outcome)
    "inside import numpy": (
        _IN_IMPORT.format(module="numpy.linalg", action="signal.raise_signal(signal.SIGINT)"),
        (),
        signal.SIGINT,
        "interrupted",
    ),
    "inside GTSAM's module initialisation (pybind11: ImportError)": (
        _IN_IMPORT.format(module="gtsam.gtsam", action=_PYBIND_INIT),
        (),
        signal.SIGINT,
        "interrupted",
    ),
    "right after the first probe file is created": (
        _AFTER_NTH_TEMP.format(n=1, sig="SIGTERM"),
        (),
        signal.SIGTERM,
        "interrupted",
    ),
    "right after the first temporary output is created": (
        _AFTER_NTH_TEMP.format(n=3, sig="SIGINT"),
        (),
        signal.SIGINT,
        "interrupted",
    ),
    "right after the plot's own temporary file is created": (
        _AFTER_NTH_TEMP.format(n=7, sig="SIGINT"),
        ("--plot", "{out}/p.png"),
        signal.SIGINT,
        "interrupted",
    ),
    "a second signal while a temporary file is removed": (
        _AFTER_NTH_TEMP.format(n=3, sig="SIGINT") + _WHILE_REMOVING,
        (),
        signal.SIGINT,
        "interrupted",
    ),
    "in the solver's second iteration": (
        _CALL_THEN_SIGNAL.format(
            module="posegraph.cli.common", name="progress_text", when="args[0].iteration == 2", sig="SIGTERM"
        ),
        (),
        signal.SIGTERM,
        "interrupted",
    ),
    "while the report is encoded": (
        _CALL_THEN_SIGNAL.format(module="posegraph.io.atomic", name="json_bytes", when="True", sig="SIGTERM"),
        (),
        signal.SIGTERM,
        "interrupted",
    ),
    "between the two renames of the commit": (
        _AFTER_FIRST_RENAME.format(sig="SIGTERM"),
        (),
        signal.SIGTERM,
        "completed",
    ),
    "after the commit, while the summary is printed": (
        _CALL_THEN_SIGNAL.format(module="posegraph.io.tables", name="table", when="True", sig="SIGINT"),
        (),
        signal.SIGINT,
        "completed",
    ),
}


def _placed(name: str, root: Path) -> tuple[Trial, str, Path, bool]:
    snippet, extra, signum, expected = PLACED[name]
    out = root / f"case{list(PLACED).index(name)}"
    out.mkdir()
    args = _optimize_argv(out, *(e.format(out=out) for e in extra))[len(ENTRY) :]
    code = _CHILD.format(inject=snippet, args=args)
    with child([sys.executable, "-c", code]) as proc:
        _, err = proc.communicate(timeout=60)
    return Trial(name, signum, proc.returncode, err, sorted(os.listdir(out))), expected, out, bool(extra)


def test_signals_at_chosen_points_each_have_their_one_outcome(tmp_path):
    with ThreadPoolExecutor(max_workers=4) as pool:
        results = list(pool.map(lambda name: _placed(name, tmp_path), PLACED))
    for trial, expected, out, plot in results:
        got = assert_clean_outcome(trial, "optimize", _optimize_complete(out, plot))
        assert got == expected, f"{trial.label}: {got}, expected {expected}\n{trial.stderr}"
        if expected == "completed":  # the signal came during or after the commit: said so
            assert "they are complete" in trial.stderr, trial.stderr


def test_a_sigint_ignored_by_the_parent_stays_ignored(tmp_path):
    """posegraph keeps an inherited SIG_IGN (as ``nohup`` and background jobs of scripts rely on): the run
    completes; SIGTERM still interrupts."""
    with child(_optimize_argv(tmp_path), ignore_sigint=True) as proc:
        while not _handlers_installed(proc.pid):
            assert proc.poll() is None
            time.sleep(0.001)
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    assert proc.returncode == 0 and "Traceback" not in err, err
    assert sorted(os.listdir(tmp_path)) == ["out.g2o", "r.json"]
