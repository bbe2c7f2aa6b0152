"""Writing an output never harms anything but that output, for every output option, through a real ``smc``.

One table, ``OUTPUTS``, lists every output option of every command (a new
option is one more line), and ``CHECKS`` what each must survive: written onto
a symbolic link (the link is kept, its target replaced), into a FIFO and a
character device (written in place, never replaced), to ``/dev/stdout``; an
unknown suffix and a read-only file refused before any work. Then: a full disk and a closed pipe are one line and status 1, Ctrl-C
at any moment is status 130 without a traceback, and a long run interrupted
keeps what it measured.
"""

from __future__ import annotations

import json
import os
import signal
import stat
import subprocess
import sys
import threading
import time
import weakref
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
COFFEE = str(ROOT / "tasks" / "office" / "coffee.ltl")
SMC = str(Path(sys.executable).with_name("smc"))


@dataclass(frozen=True)
class Output:
    """An output option: the command writing it to ``{out}`` (a name ending in ``suffix``)."""

    name: str
    args: tuple[str, ...]
    suffix: str
    directory: bool = False  # a bundle directory, not a file


OUTPUTS = [
    Output("compile -o", ("compile", COFFEE, "-o", "{out}"), ".json"),
    Output("compile -o (DOT)", ("compile", COFFEE, "--emit", "dfa", "-o", "{out}"), ".dot"),
    Output("viz -o (DOT)", ("viz", COFFEE, "-o", "{out}"), ".dot"),
    Output("viz -o (SVG of an env)", ("viz", "--env", "office", "-o", "{out}"), ".svg"),
    Output("run --record", ("run", COFFEE, "--episodes", "1", "--record", "{out}"), ".svg"),
    Output("run --curve", ("run", COFFEE, "--episodes", "1", "--learn", "200", "--curve", "{out}"), ".csv"),
    Output("run --save-q", ("run", COFFEE, "--episodes", "1", "--learn", "200", "--save-q", "{out}"), ".npy"),
    Output("train -o", ("train", "--env", "four-rooms", "--method", "value-iteration", "-o", "{out}"), ".wvf",
           directory=True),
]


def smc(*args: str, cwd: Path, **kwargs: object) -> subprocess.CompletedProcess:
    return subprocess.run([SMC, *args], cwd=cwd, capture_output=True, timeout=300, check=False, **kwargs)  # type: ignore[call-overload]


def _args(output: Output, target: str) -> list[str]:
    return [a.replace("{out}", target) for a in output.args]


def _read_fifo(fifo: Path, into: list[bytes]) -> threading.Thread:
    reader = threading.Thread(target=lambda: into.append(fifo.read_bytes()), daemon=True)
    reader.start()
    return reader


def _device(folder: Path) -> Path | None:
    """A character device to write onto: a private copy of /dev/null where we may make one, else /dev/null.

    None for root without mknod: root must not risk the real /dev/null.
    """
    device = folder / "null"
    try:
        os.mknod(device, 0o666 | stat.S_IFCHR, os.makedev(1, 3))
    except OSError:
        return None if os.geteuid() == 0 else Path("/dev/null")  # a user cannot replace /dev/null
    return device


def _onto_link(output: Output, folder: Path) -> None:
    real = folder / "real" / f"target{output.suffix}"
    real.parent.mkdir(parents=True)
    if output.directory:  # an existing bundle, replaced through a link to it
        assert smc(*_args(output, str(real)), cwd=folder).returncode == 0
        before = (real / "manifest.json").stat().st_mtime_ns
    else:
        real.write_text("old")
    link = folder / f"link{output.suffix}"
    link.symlink_to(real)
    done = smc(*_args(output, str(link)), cwd=folder)
    assert done.returncode == 0, done.stderr
    assert link.is_symlink() and link.resolve() == real, "the link is kept"
    if output.directory:
        assert (real / "manifest.json").stat().st_mtime_ns != before, "its target was replaced"
    else:
        assert real.read_bytes() not in (b"", b"old"), "its target was replaced"
    assert sorted(p.name for p in real.parent.iterdir()) == [real.name], "nothing left beside the target"


def _into_fifo(output: Output, folder: Path) -> None:
    folder.mkdir(parents=True)
    fifo = folder / f"pipe{output.suffix}"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = _read_fifo(fifo, received)
    done = smc(*_args(output, str(fifo)), cwd=folder)
    reader.join(timeout=60)
    assert done.returncode == 0, done.stderr
    assert stat.S_ISFIFO(os.stat(fifo).st_mode), "the FIFO is still a FIFO"
    assert received and received[0], "the output went through the FIFO"
    assert sorted(p.name for p in folder.iterdir()) == [fifo.name]


def _onto_device(output: Output, folder: Path) -> None:
    folder.mkdir(parents=True)
    device = _device(folder)
    if device is None:
        return
    done = smc(*_args(output, str(device)), cwd=folder)
    assert done.returncode == 0, done.stderr
    assert stat.S_ISCHR(os.stat(device).st_mode), "the device is still a device"


def _to_stdout(output: Output, folder: Path) -> None:
    folder.mkdir(parents=True)
    done = smc(*_args(output, "/dev/stdout"), cwd=folder)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip(), "the output arrived on standard output"


def _unknown_suffix(output: Output, folder: Path) -> None:
    folder.mkdir(parents=True)
    done = smc(*_args(output, str(folder / "out.foo")), cwd=folder)
    assert done.returncode == 2 and b"does not write .foo files" in done.stderr, done.stderr
    assert list(folder.iterdir()) == []


def _onto_read_only(output: Output, folder: Path) -> None:
    folder.mkdir(parents=True)
    target = folder / f"kept{output.suffix}"
    target.write_text("mine")
    target.chmod(0o444)
    done = smc(*_args(output, str(target)), cwd=folder)
    if os.geteuid() == 0:  # permissions do not stop root: only check nothing but the target changed
        assert sorted(p.name for p in folder.iterdir()) == [target.name]
        return
    assert done.returncode == 2 and b"read-only" in done.stderr, done.stderr
    assert target.read_text() == "mine"


#: What every output option must survive; each check is one smc process.
CHECKS: dict[str, Callable[[Output, Path], None]] = {
    "onto a symbolic link": _onto_link,
    "into a FIFO": _into_fifo,
    "onto a device": _onto_device,
    "to /dev/stdout": _to_stdout,
    "with an unknown suffix": _unknown_suffix,
    "onto a read-only file": _onto_read_only,
}
MATRIX = [(o, check) for o in OUTPUTS for check in CHECKS if not (o.directory and check != "onto a symbolic link")
          and not (check == "to /dev/stdout" and o.suffix == ".npy")]


@pytest.fixture(scope="module")
def failures(tmp_path_factory: pytest.TempPathFactory) -> dict[tuple[str, str], str]:
    """Every (option, check) pair, run side by side; the failure of each, or nothing."""
    root = tmp_path_factory.mktemp("outputs")

    def attempt(index: int, output: Output, check: str) -> str:
        try:
            CHECKS[check](output, root / f"case-{index}")
        except AssertionError as error:
            return str(error) or "assertion failed"
        return ""

    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 1)) as pool:
        futures = {(o.name, c): pool.submit(attempt, i, o, c) for i, (o, c) in enumerate(MATRIX)}
        return {key: future.result() for key, future in futures.items()}


@pytest.mark.parametrize(("output", "check"), MATRIX, ids=[f"{o.name} {c}" for o, c in MATRIX])
def test_an_output_harms_nothing_but_itself(output: Output, check: str, failures: dict[tuple[str, str], str]) -> None:
    assert failures[output.name, check] == ""


# -- a full disk, a closed pipe ------------------------------------------------------------


def _one_error_line(stderr: bytes) -> str:
    text = stderr.decode()
    assert "Traceback" not in text and "Exception ignored" not in text, text
    (line,) = text.splitlines()
    assert line.startswith("smc: error: "), line
    return line


@pytest.mark.parametrize("args", [["compile", COFFEE], ["envs", "--json"], ["check", COFFEE]], ids=" ".join)
def test_stdout_on_a_full_disk_is_one_line_and_status_1(args: list[str], tmp_path: Path) -> None:
    with open("/dev/full", "wb") as full:
        done = subprocess.run([SMC, *args], stdout=full, stderr=subprocess.PIPE, timeout=120, check=False, cwd=tmp_path)
    assert done.returncode == 1
    assert "No space left on device" in _one_error_line(done.stderr)


def test_a_closed_pipe_is_one_line_and_status_1(tmp_path: Path) -> None:
    # Like `| head -1`: the reader goes away while smc still has output to write.
    big = " & ".join(f"F p{i}" for i in range(7))
    pipeline = f"set -o pipefail; {SMC} compile -e '{big}' --emit dfa --format dot | head -1"
    done = subprocess.run(["bash", "-c", pipeline], capture_output=True, timeout=120, check=False, cwd=tmp_path)
    assert done.stdout.decode().startswith("digraph")
    assert done.returncode == 1
    assert "Broken pipe" in _one_error_line(done.stderr)


# -- Ctrl-C ------------------------------------------------------------------------------


@pytest.mark.parametrize("delay", [0.15, 0.4, 0.9, 2.0])
def test_ctrl_c_at_any_moment_exits_130_quietly(delay: float, tmp_path: Path) -> None:
    # From the first imports to the episodes: no moment gives a traceback.
    process = subprocess.Popen([SMC, "run", COFFEE, "--episodes", "100000"], cwd=tmp_path,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(delay)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=120)
    assert process.returncode in (130, -signal.SIGINT), err  # -2: before Python had started
    assert b"Traceback" not in err and len(err.decode().strip().splitlines()) <= 16, err


def _swallowed_ctrl_c() -> None:
    """Ctrl-C arriving while the garbage collector runs a weak-reference callback: Python only prints it."""
    from smc.cli.interrupts import interrupt

    class Node:
        pass

    node = Node()
    keep = weakref.ref(node, lambda _: interrupt(signal.SIGINT, None))  # noqa: F841 (the callback needs it alive)
    ignored: list[type[BaseException] | None] = []
    hook, sys.unraisablehook = sys.unraisablehook, lambda report: ignored.append(report.exc_type)
    try:
        del node  # Python reports the KeyboardInterrupt as "ignored", and the program goes on
    finally:
        sys.unraisablehook = hook
    assert ignored == [KeyboardInterrupt]


def test_a_swallowed_ctrl_c_still_stops_long_work(monkeypatch: pytest.MonkeyPatch) -> None:
    from smc.cli import interrupts
    from smc.cli.common import interruptible

    monkeypatch.setattr(interrupts, "_CTRL_C", [False])
    with interruptible() as interrupted:
        assert not interrupted[0]
    _swallowed_ctrl_c()
    with interruptible() as interrupted:
        assert interrupted[0]


def test_a_swallowed_ctrl_c_prints_no_traceback(monkeypatch: pytest.MonkeyPatch,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    # Python prints what a weak-reference callback raises (the import system's
    # module-lock callbacks too, where Ctrl-C once landed in CI); smc's hook
    # drops a recorded Ctrl-C there and prints anything else as Python would.
    from smc.cli import interrupts

    class Node:
        pass

    def swallow(callback: Callable[[object], None]) -> None:
        node = Node()
        keep = weakref.ref(node, callback)  # noqa: F841 (the callback needs it alive)
        del node

    def fail(_: object) -> None:
        raise ValueError("a real bug")

    monkeypatch.setattr(interrupts, "_CTRL_C", [False])
    monkeypatch.setattr(sys, "unraisablehook", interrupts.unraisable)
    swallow(lambda _: interrupts.interrupt(signal.SIGINT, None))
    assert interrupts.interrupt_requested() and capsys.readouterr().err == ""
    swallow(fail)
    assert "ValueError: a real bug" in capsys.readouterr().err


def test_a_command_that_ran_on_after_a_swallowed_ctrl_c_exits_130(monkeypatch: pytest.MonkeyPatch,
                                                                  capfd: pytest.CaptureFixture[str]) -> None:
    from smc.cli import entry, interrupts
    from smc.cli.main import cli

    monkeypatch.setattr(interrupts, "_CTRL_C", [False])
    monkeypatch.setattr(cli, "main", lambda **_: _swallowed_ctrl_c())  # finishes as if nothing happened
    monkeypatch.setattr(sys, "unraisablehook", sys.unraisablehook)  # restored after: the entry installs its own
    previous = signal.getsignal(signal.SIGINT)
    try:
        with pytest.raises(SystemExit) as done:
            entry.main(["envs"])
    finally:
        signal.signal(signal.SIGINT, previous)
    assert done.value.code == 130
    assert capfd.readouterr().err.strip() == "smc: interrupted"
    assert sys.unraisablehook is interrupts.unraisable


def test_ctrl_c_keeps_what_a_trillion_episodes_measured(tmp_path: Path) -> None:
    process = subprocess.Popen([SMC, "run", COFFEE, "--episodes", "1000000000000", "--json"], cwd=tmp_path,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    time.sleep(6)  # some episodes run (memory stays bounded: they are counted, not kept)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    report = json.loads(out)
    assert report["summary"]["episodes"] >= 1 and 0.0 <= report["summary"]["success_rate"] <= 1.0
    assert b"interrupted after" in err and b"of 1,000,000,000,000 episodes" in err and b"Traceback" not in err


def test_ctrl_c_keeps_the_learning_curve_so_far(tmp_path: Path) -> None:
    curve = tmp_path / "curve.csv"
    process = subprocess.Popen(
        [SMC, "run", COFFEE, "--episodes", "1", "--learn", "1000000000", "--eval-every", "100000", "--curve", str(curve)],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    time.sleep(8)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    rows = curve.read_text().splitlines()
    assert rows[0] == "method,steps,mean_return,success_rate" and len(rows) >= 3  # before learning, and at the stop
    assert b"learning steps" in err and b"Traceback" not in err
