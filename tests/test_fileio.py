"""Atomic writes never rename over what is not a regular file, and directories are written whole."""

from __future__ import annotations

import os
import stat
import threading
from pathlib import Path

import pytest

from smc.errors import InputError
from smc.fileio import atomic_directory, atomic_writer, read_bytes


def test_a_fifo_is_written_into_not_replaced(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    received: list[bytes] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    with atomic_writer(fifo) as handle:
        handle.write("through the pipe\n")
    reader.join(timeout=10)
    assert received == [b"through the pipe\n"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode), "the FIFO is still a FIFO"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"], "no temporary file left"


def test_a_symlink_is_written_through(tmp_path: Path) -> None:
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    with atomic_writer(link) as handle:
        handle.write("new")
    assert link.is_symlink() and real.read_text() == "new"


def test_a_directory_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="is a directory"):
        with atomic_writer(tmp_path) as handle:
            handle.write("x")


def test_a_directory_is_written_whole_and_replaced_only_when_allowed(tmp_path: Path) -> None:
    target = atomic_directory(tmp_path / "d", {"a": b"1", "b": b"2"}, replaceable=lambda p: True)
    assert sorted(p.name for p in target.iterdir()) == ["a", "b"]
    atomic_directory(target, {"c": b"3"}, replaceable=lambda p: (p / "a").is_file())
    assert sorted(p.name for p in target.iterdir()) == ["c"]
    with pytest.raises(InputError, match="not a thing"):
        atomic_directory(target, {"d": b"4"}, replaceable=lambda p: (p / "a").is_file(), what="thing")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"], "nothing left behind"


def test_regular_reads_refuse_a_fifo_or_device_unread(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)  # no writer: opening it to read would block for ever
    refusals: list[str] = []

    def read(path: Path) -> None:
        try:
            read_bytes(path, regular=True)
        except InputError as error:
            refusals.append(error.message)

    for path in (fifo, Path("/dev/zero")):
        reader = threading.Thread(target=read, args=(path,), daemon=True)  # a read that blocks fails, not hangs
        reader.start()
        reader.join(timeout=10)
    assert refusals == ["is not a regular file (a FIFO, device or socket)"] * 2
    (tmp_path / "file").write_bytes(b"text")
    assert read_bytes(tmp_path / "file", regular=True) == b"text"
    with pytest.raises(InputError, match="is a directory"):
        read_bytes(tmp_path, regular=True)
