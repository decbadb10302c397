"""Termination: SIGTERM, SIGHUP and Ctrl-C leave no staged file; SIGKILL's leftovers are cleaned later.

The slow tests run the real ``trispline`` command on a grid whose STEP write takes
a few seconds, signal it once its ``.part`` file exists, and look at the folder.
The fast ones do the same in-process with a writer that signals its own process.
"""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from trispline_cad import files, outputs
from trispline_cad.cli import main
from trispline_cad.outputs import STALE_PART_SECONDS, atomic_output
from trispline_cad.termination import Terminated, handle_termination, run_isolated

CLI = [sys.executable, "-c", "import sys; from trispline_cad.cli import main; sys.exit(main())"]


def _grid(folder: pathlib.Path, cells: int) -> pathlib.Path:
    x = np.linspace(0.0, 1.0, cells + 1)
    y = np.linspace(0.0, 1.0, cells + 1)
    path = folder / "grid.npz"
    np.savez(path, x=x, y=y, z=np.sin(3 * x[:, None]) * np.cos(2 * y[None, :]))
    return path


def _parts(folder: pathlib.Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


def _hidden(folder: pathlib.Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def _start_and_wait_for_part(tmp_path: pathlib.Path) -> tuple[subprocess.Popen, pathlib.Path]:
    """``trispline build`` of an 80×80-cell exact shell (its STEP write takes seconds), once its
    ``.part`` file exists."""
    grid = _grid(tmp_path, 80)
    out = tmp_path / "out"
    out.mkdir()
    process = subprocess.Popen(
        CLI + ["build", str(grid), "-o", str(out / "out.step"), "--surface", "exact", "--grid", "data"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 240
    while not _parts(out):
        if process.poll() is not None:
            pytest.fail(
                f"the command ended (status {process.returncode}) before its part file appeared: "
                f"{process.stderr.read()}"
            )
        if time.monotonic() > deadline:
            process.kill()
            pytest.fail("no part file appeared")
        time.sleep(0.005)
    time.sleep(0.2)  # inside the writer
    return process, out


@pytest.mark.slow
@pytest.mark.parametrize("name, status", [("SIGTERM", 143), ("SIGHUP", 129), ("SIGINT", 130)])
def test_signal_during_step_write_leaves_nothing(tmp_path, name, status):
    process, out = _start_and_wait_for_part(tmp_path)
    assert process.poll() is None, "the write ended before the signal; use a bigger grid"
    process.send_signal(getattr(signal, name))
    try:
        _, err = process.communicate(timeout=60)  # promptly: not after the whole write
    except subprocess.TimeoutExpired:
        process.kill()
        raise
    assert process.returncode == status, err
    assert list(out.iterdir()) == [], "a staged or partial file was left behind"


@pytest.mark.slow
def test_sigkill_leftover_is_removed_by_the_next_write(tmp_path):
    process, out = _start_and_wait_for_part(tmp_path)
    process.kill()  # as the OOM killer would: no handler runs
    process.wait(60)
    (left,) = _parts(out)
    assert f".{outputs._host()}-{process.pid}." in left
    old = time.time() - STALE_PART_SECONDS - 1
    os.utime(out / left, (old, old))
    with atomic_output(out / "other.txt") as tmp:
        tmp.write_text("x")
    assert _parts(out) == []
    assert sorted(p.name for p in out.iterdir()) == ["other.txt"]


def _dead_pid() -> int:
    child = subprocess.Popen([sys.executable, "-c", "pass"])
    child.wait()
    return child.pid


def test_stale_parts_only_of_dead_writers_of_this_host(tmp_path):
    host, dead, old = outputs._host(), _dead_pid(), time.time() - STALE_PART_SECONDS - 1
    names = {
        f".a.step.{host}-{dead}.abc_12.part": False,  # dead and old: removed
        f"..a.step.1234abcd.step.{host}-{dead}.x9.part": False,  # the CLI's staged name, too
        f".a.step.{host}-{os.getppid()}.abc.part": True,  # a live writer
        f".a.step.otherhost-{dead}.abc.part": True,  # another machine's writer
        f".a.step.{host}-{dead}.young.part": True,  # too young
        f"a.step.{host}-{dead}.abc.part": True,  # not one of ours (not hidden)
        f".a.step.{host}-{dead}.abc.step": True,  # not a part file
        f".a.step.{host}-{dead}.0a1b2c3d.staged.step": False,  # a CLI output staged by a killed run
    }
    for name in names:
        (tmp_path / name).write_text("partial")
        if "young" not in name:
            os.utime(tmp_path / name, (old, old))
    with atomic_output(tmp_path / "b.txt") as tmp:
        assert f".b.txt.{host}-{os.getpid()}." in tmp.name
        tmp.write_text("new")
    kept = {p.name for p in tmp_path.iterdir()}
    assert kept == {name for name, keep in names.items() if keep} | {"b.txt"}


def test_sigterm_in_process_unwinds_and_restores_handlers(tmp_path):
    before = signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGHUP)
    with pytest.raises(Terminated) as caught, handle_termination():
        assert signal.getsignal(signal.SIGTERM) not in (before[0], signal.SIG_DFL)
        with atomic_output(tmp_path / "x.step") as tmp:
            tmp.write_text("partial")
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
    assert caught.value.status == 143
    assert list(tmp_path.iterdir()) == []
    assert (signal.getsignal(signal.SIGTERM), signal.getsignal(signal.SIGHUP)) == before


def _signalling_writer(signum):
    def write(obj, tmp, **options):
        tmp.write_bytes(b"partial")
        os.kill(os.getpid(), signum)
        time.sleep(5)
        raise AssertionError("the signal did not interrupt the writer")

    return write


@pytest.mark.parametrize("name, status", [("SIGTERM", 143), ("SIGHUP", 129)])
def test_cli_signal_in_writer_exits_with_128_plus_signum(tmp_path, monkeypatch, capsys, name, status):
    grid = _grid(tmp_path, 4)
    out = tmp_path / "out"
    out.mkdir()
    writer = files.WRITERS[".stl"]
    monkeypatch.setitem(files.WRITERS, ".stl", writer._replace(write=_signalling_writer(getattr(signal, name))))
    before = signal.getsignal(signal.SIGTERM)
    assert main(["build", str(grid), "-o", str(out / "m.stl"), "--preview", str(out / "p.png")]) == status
    assert f"terminated by {name}" in capsys.readouterr().err
    assert list(out.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) == before


def test_run_isolated_forks_only_under_handle_termination(tmp_path):
    mark = tmp_path / "pid"
    run_isolated(lambda: mark.write_text(str(os.getpid())))
    assert mark.read_text() == str(os.getpid())
    with handle_termination():
        run_isolated(lambda: mark.write_text(str(os.getpid())))
    assert mark.read_text() != str(os.getpid())


def test_run_isolated_reports_the_childs_error():
    def fail(kind):
        def function():
            raise kind("the writer failed: disk full")

        return function

    with handle_termination():
        for kind, expected in ((ValueError, ValueError), (OSError, OSError), (KeyError, RuntimeError)):
            with pytest.raises(expected, match="disk full"):
                run_isolated(fail(kind))


def test_run_isolated_kills_the_child_on_an_interrupt(tmp_path):
    """Ctrl-C while the child writes: the parent does not wait for it, the child is gone."""
    pid_file = tmp_path / "child"

    def slow():
        pid_file.write_text(str(os.getpid()))
        time.sleep(60)

    previous = signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(KeyboardInterrupt))
    try:
        with handle_termination():
            signal.setitimer(signal.ITIMER_REAL, 1.0)
            start = time.monotonic()
            with pytest.raises(KeyboardInterrupt):
                run_isolated(slow)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    assert time.monotonic() - start < 30
    child = int(pid_file.read_text())
    with pytest.raises(ProcessLookupError):
        os.kill(child, 0)
