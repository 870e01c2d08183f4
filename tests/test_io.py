"""Atomic output (stickslip._io): what a user's path can be besides a plain new file."""

from __future__ import annotations

import os
import threading

import pytest

from stickslip._io import atomic_write_text
from stickslip.errors import InputError


def test_a_new_file_gets_the_text_and_no_temporary_file_is_left(tmp_path):
    target = tmp_path / "out.csv"
    atomic_write_text(target, "a,b\n1,2\n")
    assert target.read_text() == "a,b\n1,2\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_a_symbolic_link_is_followed_and_kept(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    atomic_write_text(link, "new\n")
    assert link.is_symlink() and os.readlink(link) == str(real)
    assert real.read_text() == "new\n"


def test_a_pipe_is_written_directly_and_not_replaced_by_a_file(tmp_path):
    """Writing to /dev/stdout (here a named pipe) must not rename a file over it: the pipe
    stays a pipe and the reader receives the text."""
    fifo = tmp_path / "stream"
    os.mkfifo(fifo)
    received: list[str] = []
    reader = threading.Thread(target=lambda: received.append(fifo.read_text()))
    reader.start()
    atomic_write_text(fifo, "through the pipe\n")
    reader.join(timeout=10)
    assert received == ["through the pipe\n"]
    assert fifo.is_fifo()


def test_a_directory_or_a_missing_directory_is_a_clear_error(tmp_path):
    with pytest.raises(InputError, match="is a directory"):
        atomic_write_text(tmp_path, "x")
    with pytest.raises(InputError, match="does not exist"):
        atomic_write_text(tmp_path / "nowhere" / "out.csv", "x")
