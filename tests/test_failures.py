"""What a failed or refused run leaves: nothing; and every refusal is one line before any work (issue 13).

Collisions of outputs with inputs and with each other, outputs that are not regular files or are
read-only, inputs that are not regular files, standard input, all-or-none commits with rollback, a full
disk, runs that fail (exit 1), the ground truth checked before smoothing; and ``posegraph.io.atomic``'s
own guarantees (temporary files never left, signals held back while files are created and renamed).
"""

from __future__ import annotations

import dataclasses
import errno
import json
import os
import shutil
import signal
import stat
import subprocess
from pathlib import Path

import numpy as np
import pytest

from posegraph.io import atomic
from posegraph.io.trajectory import Trajectory, write_trajectory
from posegraph.trajectory.motions import add_noise, handheld

from helpers import ENTRY, assert_one_line_error, cli

OLD = "old content\n"


@pytest.fixture(scope="module")
def tums(tmp_path_factory) -> Path:
    """in.tum (noisy), gt.tum (truth), far.tum (the truth 1000 s later), times.txt, tiny.g2o."""
    d = tmp_path_factory.mktemp("failures")
    t, truth = handheld(duration=3, rate=30, seed=11)
    write_trajectory(Trajectory(t, add_noise(truth, 0.01, np.radians(1.0), seed=12), "tum"), d / "in.tum")
    write_trajectory(Trajectory(t, truth, "tum"), d / "gt.tum")
    write_trajectory(Trajectory(t + 1000.0, truth, "tum"), d / "far.tum")
    (d / "times.txt").write_text("".join(f"{v!r}\n" for v in t))
    assert cli("optimize", "tinyGrid3D", "-q", "--max-iters", "1", "-o", str(d / "tiny.g2o")).returncode == 0
    return d


def listing(d: Path) -> dict[str, bytes | str]:
    """Every entry of a directory: a file's bytes, or what else it is (so that a test sees any change)."""
    out: dict[str, bytes | str] = {}
    for p in sorted(d.iterdir()):
        mode = p.lstat().st_mode
        out[p.name] = p.read_bytes() if stat.S_ISREG(mode) else stat.filemode(mode)
    return out


def olds(d: Path, *names: str) -> None:
    for name in names:
        (d / name).write_text(OLD)


# --------------------------------------------------------------- collisions ---


def _commands(tums: Path, d: Path) -> dict[str, list[str]]:
    """Each command with a copy of its input in d (in.g2o, in.tum) and every output flag's value."""
    shutil.copy(tums / "tiny.g2o", d / "in.g2o")
    shutil.copy(tums / "in.tum", d / "in.tum")
    return {
        "optimize": ["optimize", str(d / "in.g2o")],
        "smooth": ["smooth", str(d / "in.tum")],
        "conventions": ["conventions", "--graph", str(d / "in.g2o")],
    }


OUTPUT_FLAGS = {
    "optimize": ("--output", "--report", "--plot"),
    "smooth": ("--output", "--out-timestamps", "--report", "--plot"),
    "conventions": ("--report", "--plot"),
}
CASES = [(command, flag) for command, flags in OUTPUT_FLAGS.items() for flag in flags]


@pytest.mark.parametrize(("command", "flag"), CASES)
@pytest.mark.parametrize("how", ["same path", "symlink", "hard link", "relative path"])
def test_an_output_naming_the_input_is_refused_before_any_work(tums, tmp_path, command, flag, how):
    argv = _commands(tums, tmp_path)[command]
    src = tmp_path / ("in.tum" if command == "smooth" else "in.g2o")
    target = {"same path": src, "symlink": tmp_path / "link", "hard link": tmp_path / "hard"}.get(how)
    if how == "symlink":
        target.symlink_to(src.name)
    elif how == "hard link":
        os.link(src, target)
    elif how == "relative path":
        target = Path(os.path.relpath(src, Path.cwd()))
    extra = ["-o", str(tmp_path / "x.txt")] if flag == "--out-timestamps" else []
    before = listing(tmp_path)
    proc = cli(*argv, *extra, flag, str(target))
    assert_one_line_error(proc, f"{flag} {target}", "is the input", "never replaces an input")
    assert "iter" not in proc.stderr and proc.stdout == ""  # before any work
    assert listing(tmp_path) == before


@pytest.mark.parametrize(("command", "flag"), [c for c in CASES if c[1] not in ("--output", "--report")])
def test_two_outputs_naming_one_file_are_refused(tums, tmp_path, command, flag):
    argv = _commands(tums, tmp_path)[command]
    first = "--report"
    extra = ["-o", str(tmp_path / "x.txt")] if flag == "--out-timestamps" else []
    (tmp_path / "r.json").write_text(OLD)
    os.symlink("r.json", tmp_path / "alias.json")
    before = listing(tmp_path)
    for second in (tmp_path / "r.json", tmp_path / "alias.json", tmp_path / "sub" / ".." / "r.json"):
        (tmp_path / "sub").mkdir(exist_ok=True)
        proc = cli(*argv, *extra, first, str(tmp_path / "r.json"), flag, str(second))
        assert_one_line_error(proc, "the same file as", flag, "--report")
        (tmp_path / "sub").rmdir()
        assert listing(tmp_path) == before


def test_report_equal_to_output_and_the_smoothing_side_files(tums, tmp_path):
    olds(tmp_path, "o.g2o", "t.txt")
    before = listing(tmp_path)
    out = str(tmp_path / "o.g2o")
    assert_one_line_error(
        cli("optimize", "tinyGrid3D", "-o", out, "--report", out), "--report", "same file as --output"
    )
    src = str(tums / "in.tum")
    times = str(tmp_path / "t.txt")
    argv = ["smooth", src, "-o", str(tmp_path / "o.txt"), "--out-format", "kitti"]
    assert_one_line_error(cli(*argv, "--out-timestamps", times, "--plot", times), "--plot", "same file as")
    assert_one_line_error(cli("smooth", src, "--gt", str(tums / "gt.tum"), "--report", str(tums / "gt.tum")), "--gt")
    kitti = ["smooth", str(tmp_path / "o.g2o"), "--format", "kitti", "--timestamps", times, "--plot", times]
    assert_one_line_error(cli(*kitti), "--plot", "is the input --timestamps")
    assert listing(tmp_path) == before


def test_a_bundled_dataset_is_an_input_too(tmp_path):
    from posegraph.io.datasets import resolve

    bundled = resolve("tinyGrid3D")
    proc = cli("optimize", "tinyGrid3D", "--report", str(bundled))
    assert_one_line_error(proc, "is the input tinyGrid3D")


# ---------------------------------------------------- outputs that are refused ---


def _special_targets(tmp_path: Path) -> dict[str, Path]:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    (tmp_path / "dir").mkdir()
    return {"a FIFO": fifo, "a character device": Path("/dev/null"), "a directory": tmp_path / "dir"}


@pytest.mark.parametrize(("command", "flag"), CASES)
def test_a_fifo_a_device_or_a_directory_is_never_replaced(tums, tmp_path, command, flag):
    work = tmp_path / "work"
    work.mkdir()
    argv = _commands(tums, work)[command]
    extra = ["-o", str(work / "x.txt")] if flag == "--out-timestamps" else []
    for kind, target in _special_targets(tmp_path).items():
        proc = cli(*argv, *extra, flag, str(target))
        reason = "is a directory" if kind == "a directory" else f"not a regular file ({kind})"
        assert_one_line_error(proc, f"{flag} {target}", reason)
    assert stat.S_ISFIFO((tmp_path / "fifo").lstat().st_mode) and (tmp_path / "dir").is_dir()
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


@pytest.mark.parametrize("command", OUTPUT_FLAGS)
def test_a_read_only_output_is_refused_unless_force(tums, tmp_path, command):
    work = tmp_path / "work"
    work.mkdir()
    argv = _commands(tums, work)[command]
    target = tmp_path / "r.json"
    target.write_text(OLD)
    target.chmod(0o444)
    proc = cli(*argv, "--report", str(target), "-q")
    assert_one_line_error(proc, f"--report {target}", "is read-only", "--force")
    assert target.read_text() == OLD
    proc = cli(*argv, "--report", str(target), "-q", "--force")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(target.read_text()) and stat.S_IMODE(target.stat().st_mode) == 0o444  # its mode kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json", "work"]


def test_writing_to_standard_output_is_refused(tmp_path):
    assert_one_line_error(cli("optimize", "tinyGrid3D", "-o", "-"), "--output -", "standard output")


# ----------------------------------------------------- inputs that are refused ---


@pytest.mark.parametrize("command", ["optimize", "info", "smooth", "conventions"])
def test_an_input_that_is_a_directory_or_not_a_regular_file(tmp_path, command):
    argv = {"conventions": ["conventions", "--graph"]}.get(command, [command])
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    for path, reason in (
        (tmp_path, "is a directory"),
        ("/dev/null", "not a regular file"),
        (fifo, "not a regular file"),
    ):
        proc = cli(*argv, str(path))  # a FIFO is refused before it is opened: this never blocks
        assert_one_line_error(proc, f"{path}: {reason}")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fifo"]


def test_smoothing_side_inputs_are_checked_too(tums, tmp_path):
    src = str(tums / "in.tum")
    assert_one_line_error(cli("smooth", src, "--gt", str(tmp_path)), f"{tmp_path}: is a directory")
    assert_one_line_error(cli("smooth", src, "--timestamps", "/dev/null"), "/dev/null: not a regular file")


def test_dash_reads_standard_input_and_an_output_may_not_be_that_file(tums, tmp_path):
    text = (tums / "tiny.g2o").read_bytes()
    out = tmp_path / "o.g2o"
    proc = subprocess.run([*ENTRY, "optimize", "-", "-o", str(out), "-q"], input=text, capture_output=True)
    assert proc.returncode == 0, proc.stderr
    assert out.read_bytes().count(b"VERTEX_SE3:QUAT") == 9
    src = tmp_path / "in.g2o"
    src.write_bytes(text)
    with open(src, "rb") as stdin:  # posegraph optimize - -o in.g2o < in.g2o
        proc = subprocess.run([*ENTRY, "optimize", "-", "-o", str(src)], stdin=stdin, capture_output=True)
    assert_one_line_error(_text(proc), "--output", "is the input (standard input)")
    assert src.read_bytes() == text
    proc = subprocess.run([*ENTRY, "smooth", "-", "--gt", "-"], input=b"", capture_output=True)
    assert_one_line_error(_text(proc), "both read standard input")
    traj = (tums / "in.tum").read_bytes()
    proc = subprocess.run([*ENTRY, "smooth", "-", "-q", "-o", str(tmp_path / "o.tum")], input=traj, capture_output=True)
    assert proc.returncode == 0, proc.stderr


def _text(proc: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    return subprocess.CompletedProcess(proc.args, proc.returncode, proc.stdout.decode(), proc.stderr.decode())


# ---------------------------------------------------------- all or none ---


def _optimize_into(d: Path) -> list[str]:
    return ["optimize", "tinyGrid3D", "-q", "-o", str(d / "o.g2o"), "--report", str(d / "r.json")]


@pytest.mark.parametrize("failing", ["o.g2o", "r.json"])
def test_a_rename_that_fails_rolls_back_the_ones_done(tmp_path, monkeypatch, failing):
    olds(tmp_path, "o.g2o", "r.json")
    before = listing(tmp_path)
    real = os.replace

    def replace(src, dst):
        if os.path.basename(dst) == failing:
            raise PermissionError(errno.EPERM, "Operation not permitted", dst)
        real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    proc = cli(*_optimize_into(tmp_path))
    monkeypatch.undo()
    flag = "--output" if failing == "o.g2o" else "--report"
    assert_one_line_error(proc, f"{flag} {tmp_path / failing}", "cannot be replaced", "nothing written")
    assert listing(tmp_path) == before  # the first target put back, no temporary or backup file


def test_an_immutable_target_is_refused_and_nothing_changes(tmp_path):
    """chattr +i, for real where it works (root on ext4, xfs, tmpfs...); else skipped (see the mocked test)."""
    olds(tmp_path, "o.g2o", "r.json")
    chattr = shutil.which("chattr")
    if chattr is None or subprocess.run([chattr, "+i", str(tmp_path / "r.json")], capture_output=True).returncode:
        pytest.skip("chattr +i is not available here")
    try:
        before = listing(tmp_path)
        assert_one_line_error(cli(*_optimize_into(tmp_path)), "--report", "is read-only", "--force")
        proc = cli(*_optimize_into(tmp_path), "--force")
        assert_one_line_error(proc, "--report", "cannot be replaced", "not permitted", "nothing written")
        assert listing(tmp_path) == before
    finally:
        subprocess.run([chattr, "-i", str(tmp_path / "r.json")], check=True)


def test_every_target_is_checked_again_before_the_first_rename(tmp_path, monkeypatch):
    """A target that turned into a FIFO while the outputs were written: nothing is renamed at all."""
    olds(tmp_path, "o.g2o")
    from posegraph.io import g2o

    real = g2o.encode_g2o

    def encode_then_swap(*args, **kwargs):
        os.mkfifo(tmp_path / "r.json")
        return real(*args, **kwargs)

    monkeypatch.setattr(g2o, "encode_g2o", encode_then_swap)
    proc = cli(*_optimize_into(tmp_path))
    assert_one_line_error(proc, "--report", "not a regular file (a FIFO)", "nothing written")
    assert (tmp_path / "o.g2o").read_text() == OLD and sorted(p.name for p in tmp_path.iterdir()) == ["o.g2o", "r.json"]


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="tells the files apart by /proc/self/fd")
def test_a_full_disk_is_one_line_and_leaves_nothing(tmp_path, monkeypatch):
    """ENOSPC from a write into this directory (a mocked os.write; a 64 KiB tmpfs behaves the same)."""
    olds(tmp_path, "o.g2o")
    before = listing(tmp_path)
    real = os.write

    def write(fd, data):
        if os.readlink(f"/proc/self/fd/{fd}").startswith(str(tmp_path)):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(fd, data)

    monkeypatch.setattr(os, "write", write)
    proc = cli(*_optimize_into(tmp_path))
    monkeypatch.undo()
    assert_one_line_error(proc, f"--output {tmp_path / 'o.g2o'}: no space left writing it; nothing written")
    assert listing(tmp_path) == before


def test_a_full_disk_while_the_plot_is_drawn(tmp_path, monkeypatch):
    import posegraph.plots as plots

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(plots, "plot_optimization", full)
    proc = cli(*_optimize_into(tmp_path), "--plot", str(tmp_path / "p.png"))
    assert_one_line_error(proc, "--plot", "no space left writing it")
    assert list(tmp_path.iterdir()) == []


def test_a_bug_is_not_swallowed(tmp_path, monkeypatch):
    """An unexpected exception (not an input, output or usage error) keeps its traceback (exit 1)."""
    from posegraph.io import g2o

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(g2o, "encode_g2o", broken)
    with pytest.raises(ZeroDivisionError):
        cli(*_optimize_into(tmp_path))
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------- failed runs write nothing ---


def test_optimize_that_does_not_reduce_the_cost_writes_nothing(tmp_path, monkeypatch):
    import posegraph.optimizer as optimizer

    real = optimizer.solve

    def no_better(*args, **kwargs):
        r = real(*args, **kwargs)
        return dataclasses.replace(r, final_cost=r.initial_cost, termination="max iterations")

    monkeypatch.setattr(optimizer, "solve", no_better)
    olds(tmp_path, "o.g2o")
    before = listing(tmp_path)
    proc = cli(*_optimize_into(tmp_path), "--plot", str(tmp_path / "p.png"))
    assert proc.returncode == 1
    assert "did not reduce the cost; nothing written" in proc.stderr and "Traceback" not in proc.stderr
    assert "final cost" in proc.stdout  # the summary still says what happened
    assert listing(tmp_path) == before


def test_optimize_onto_its_own_input_is_refused(tmp_path, tums):
    shutil.copy(tums / "tiny.g2o", tmp_path / "in.g2o")
    before = listing(tmp_path)
    assert_one_line_error(cli("optimize", str(tmp_path / "in.g2o"), "-o", str(tmp_path / "in.g2o")), "is the input")
    assert listing(tmp_path) == before


def test_smooth_that_fails_writes_nothing_and_mentions_no_report(tums, tmp_path, monkeypatch):
    from posegraph.smoothing.smoother import SmoothResult

    monkeypatch.setattr(SmoothResult, "ok", property(lambda self: False))
    shutil.copy(tums / "in.tum", tmp_path / "in.tum")
    before = listing(tmp_path)
    proc = cli("smooth", str(tmp_path / "in.tum"), "-o", str(tmp_path / "in.tum"))
    assert_one_line_error(proc, "is the input")  # refused up front
    for extra in ([], ["--report", str(tmp_path / "r.json"), "--plot", str(tmp_path / "p.png")]):
        proc = cli("smooth", str(tmp_path / "in.tum"), "-o", str(tmp_path / "o.tum"), *extra)
        assert proc.returncode == 1, proc.stderr
        last = proc.stderr.splitlines()[-1]
        assert last.startswith(f"posegraph smooth: {tmp_path / 'in.tum'}: the optimisation failed") and last.endswith(
            "; nothing written"
        )
        assert "report" not in proc.stderr.lower()
        assert listing(tmp_path) == before


def test_a_conventions_check_that_fails_writes_no_report(tmp_path, monkeypatch):
    from posegraph.conventions.checks import JacobianChecks

    monkeypatch.setattr(JacobianChecks, "passed", property(lambda self: False))
    proc = cli("conventions", "--report", str(tmp_path / "r.json"))
    assert proc.returncode == 1 and "a Jacobian check failed; nothing written" in proc.stderr
    assert list(tmp_path.iterdir()) == []


def test_too_few_poses_is_one_line_naming_the_file(tmp_path):
    short = tmp_path / "short.tum"
    t, truth = handheld(duration=0.5, rate=10, seed=1)
    write_trajectory(Trajectory(t[:5], truth[:5], "tum"), short)
    proc = cli("smooth", str(short), "-o", str(tmp_path / "o.tum"))
    assert_one_line_error(proc, f"{short}:")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["short.tum"]


def test_ground_truth_without_common_times_is_refused_before_smoothing(tums, tmp_path):
    far = tums / "far.tum"
    proc = cli("smooth", str(tums / "in.tum"), "-o", str(tmp_path / "o.tum"), "--gt", str(far))
    assert_one_line_error(proc, f"{far}: no pose within --t-max-diff 0.01 s of the input's times", "time bases")
    assert "iter" not in proc.stderr and "smoothing" not in proc.stderr  # before any work
    shifted = tmp_path / "shifted.tum"  # one pose in common: still too few to compare
    shifted.write_text(
        "".join(
            f"{float(line.split()[0]) + 2.99:.6f} {line.split(None, 1)[1]}"
            for line in (tums / "gt.tum").read_text().splitlines(keepends=True)
        )
    )
    proc = cli("smooth", str(tums / "in.tum"), "--gt", str(shifted), "--t-max-diff", "0.02")
    assert_one_line_error(proc, "only 1 pose within --t-max-diff 0.02 s", "needs 2")
    shifted.unlink()
    proc = cli("smooth", str(tums / "in.tum"), "--gt", str(tums / "gt.tum"), "-q")
    assert proc.returncode == 0, proc.stderr
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------- posegraph.io.atomic itself ---


def test_signals_are_held_back_while_files_are_created_and_renamed():
    got: list[int] = []
    old = signal.signal(signal.SIGTERM, lambda s, f: got.append(s))
    try:
        with atomic.signals_deferred():
            signal.raise_signal(signal.SIGTERM)
            with atomic.signals_deferred():  # nested: one block
                signal.raise_signal(signal.SIGTERM)
            assert got == []
        assert got == [signal.SIGTERM]  # delivered once, after the block
        with pytest.raises(KeyboardInterrupt), atomic.signals_deferred():  # Python's own Ctrl-C, after the block
            signal.raise_signal(signal.SIGINT)
            got.append(0)
        assert got == [signal.SIGTERM, 0] and signal.getsignal(signal.SIGTERM) is not atomic.signals_deferred
    finally:
        signal.signal(signal.SIGTERM, old)


def test_a_signal_right_after_a_temporary_file_is_created_leaves_nothing(tmp_path, monkeypatch):
    real = os.open

    def open_then_interrupt(path, flags, *args, **kwargs):
        fd = real(path, flags, *args, **kwargs)
        if flags & os.O_EXCL:
            signal.raise_signal(signal.SIGINT)
        return fd

    monkeypatch.setattr(os, "open", open_then_interrupt)
    for write in (
        lambda: atomic.write_bytes(tmp_path / "a.txt", b"x"),
        lambda: atomic.OutputSet([tmp_path / "b.txt", tmp_path / "c.txt"]).__enter__(),
    ):
        with pytest.raises(KeyboardInterrupt):
            write()
        assert list(tmp_path.iterdir()) == []
    monkeypatch.undo()
    assert atomic.remove_leftovers() == []  # nothing was left for the last resort either


def test_outputs_all_or_none_in_the_library(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.write_text(OLD)
    with pytest.raises(RuntimeError), atomic.OutputSet([a, b]) as out:
        out.write(0, b"new a")
        raise RuntimeError("the block fails")
    assert listing(tmp_path) == {"a": OLD.encode()}
    with atomic.OutputSet([a, None, b], names=["A", "-", "B"]) as out:
        out.write(0, b"new a")
        out.write(2, b"new b")
        assert out.temps[1] is None and not out.committed
    assert out.committed and listing(tmp_path) == {"a": b"new a", "b": b"new b"}
    with pytest.raises(ValueError, match="same file"):
        atomic.OutputSet([a, tmp_path / "." / "a"])
    os.mkfifo(tmp_path / "f")
    with pytest.raises(atomic.OutputError, match="not a regular file"):
        atomic.write_bytes(tmp_path / "f", b"x")
    assert stat.S_ISFIFO((tmp_path / "f").lstat().st_mode)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a", "b", "f"]


def test_a_reader_that_goes_away_is_no_traceback():
    """``posegraph datasets --gtsam | head -1``: stdout's pipe closed before the table is printed."""
    proc = subprocess.Popen([*ENTRY, "datasets", "--gtsam"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()
    try:
        err = proc.communicate(timeout=60)[1].decode()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 141 and err == "", err


def test_a_link_into_a_missing_directory_names_that_directory(tmp_path) -> None:
    link = tmp_path / "out.g2o"
    link.symlink_to(tmp_path / "nodir" / "x.g2o")
    run = cli("optimize", "tinyGrid3D", "-o", str(link))
    assert_one_line_error(run, f"directory {tmp_path / 'nodir'} does not exist")
