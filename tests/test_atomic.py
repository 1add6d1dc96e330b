"""Atomic writes: the old file or the complete new one, never half, and nothing left behind."""

from __future__ import annotations

import os
import stat
import threading
from pathlib import Path

import pytest

import dhkin
from dhkin import _atomic
from dhkin._atomic import atomic_write_bytes


def test_a_failed_write_keeps_the_old_file_and_leaves_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    target = tmp_path / "a.txt"
    target.write_bytes(b"old")

    def full(fd: int) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(_atomic.os, "fsync", full)
    with pytest.raises(OSError, match="No space left on device") as info:
        atomic_write_bytes(target, b"new")
    assert info.value.filename == str(target)  # the user's file, not the temporary one
    assert target.read_bytes() == b"old" and sorted(os.listdir(tmp_path)) == ["a.txt"]


def test_an_interrupt_mid_write_leaves_no_temporary(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def interrupted(fd: int, data: bytes) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(_atomic, "_write_all", interrupted)
    with pytest.raises(KeyboardInterrupt):
        atomic_write_bytes(tmp_path / "b.txt", b"x")
    assert os.listdir(tmp_path) == []


def test_no_file_is_started_after_an_interrupt(tmp_path: Path) -> None:
    _atomic.INTERRUPTED.set()
    try:
        with pytest.raises(KeyboardInterrupt):
            atomic_write_bytes(tmp_path / "c.txt", b"x")
    finally:
        _atomic.INTERRUPTED.clear()
    assert os.listdir(tmp_path) == []


def test_a_pipe_or_device_is_written_to_not_replaced(tmp_path: Path) -> None:
    """Renaming onto a FIFO (or /dev/stdout, /dev/full: what the old code did) replaces the
    node instead of writing to it."""
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    received = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_bytes()))
    reader.start()
    atomic_write_bytes(fifo, b"through the pipe")
    reader.join(timeout=10)
    assert received == [b"through the pipe"]
    assert stat.S_ISFIFO(os.stat(fifo).st_mode) and sorted(os.listdir(tmp_path)) == ["fifo"]
    with pytest.raises(OSError, match="No space left on device"):
        atomic_write_bytes("/dev/full", b"x")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)


def test_a_symlink_is_followed_and_kept(tmp_path: Path) -> None:
    real = tmp_path / "real.txt"
    real.write_bytes(b"old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    atomic_write_bytes(link, b"new")
    assert link.is_symlink() and real.read_bytes() == b"new"


@pytest.mark.parametrize(
    ("name", "match"),
    [
        ("a_file/sub.txt", "path: got .*expected a file in an existing folder"),
        ("missing/sub.txt", "path: got .*expected a file in an existing folder"),
        ("x" * 5000, "path: got .*expected a path the system accepts"),
        (".", "path: got .*expected a file path, not a folder"),
    ],
)
def test_bad_targets_are_bad_input(tmp_path: Path, name: str, match: str) -> None:
    (tmp_path / "a_file").write_text("x")
    with pytest.raises(dhkin.InvalidInputError, match=match):
        atomic_write_bytes(tmp_path / name, b"x")
