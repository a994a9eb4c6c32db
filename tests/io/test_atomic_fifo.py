"""Writing through a FIFO: the wait for its reader always ends on a terminating signal."""

from __future__ import annotations

import os
import signal
import threading

import pytest

from fluidplan.io import atomic

pytestmark = pytest.mark.skipif(not hasattr(os, "mkfifo") or not hasattr(signal, "SIGUSR1"),
                                reason="needs FIFOs and SIGUSR1")


class _Stop(BaseException):
    pass


class _Hung(BaseException):
    pass


@pytest.fixture
def handlers():
    """SIGUSR1 raises _Stop, as the CLI's handlers raise ``Terminated``; SIGALRM guards the
    test against waiting for ever (it fails instead)."""
    def stop(signum, frame):
        raise _Stop

    def hung(signum, frame):
        raise _Hung

    old = signal.signal(signal.SIGUSR1, stop), signal.signal(signal.SIGALRM, hung)
    signal.alarm(60)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGUSR1, old[0])
        signal.signal(signal.SIGALRM, old[1])
        atomic.forget_signals()


def test_a_signal_whose_exception_was_lost_still_ends_the_wait_for_a_reader(tmp_path, handlers):
    """The handler's exception was swallowed where the signal landed (a weakref callback of
    the import machinery, as seen in a run): the open of a FIFO nobody reads raises it again
    instead of waiting for a reader, and nothing is written."""
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    atomic.note_signal(signal.SIGUSR1)          # delivered, its exception lost
    with pytest.raises(_Stop), atomic.atomic_write(pipe) as f:
        f.write(b"never read")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe"]


def test_a_fifo_is_written_once_its_reader_comes(tmp_path, handlers):
    """The polling open still waits for the reader, then writes every byte."""
    pipe = tmp_path / "pipe"
    os.mkfifo(pipe)
    payload = bytes(range(256)) * 4096           # more than a pipe's buffer
    got = []

    def read():
        with open(pipe, "rb") as f:
            got.append(f.read())

    reader = threading.Timer(0.2, read)          # after the writer started waiting
    reader.start()
    with atomic.atomic_write(pipe) as f:
        f.write(payload)
    reader.join()
    assert got == [payload]
