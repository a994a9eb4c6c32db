"""Opening inputs: regular files only, read with a size cap, never blocking on open.

Every reader of fluidplan (scenario and ROS YAML, start and path CSVs, map
images, MovingAI maps, potentials, MovingAI ``.scen``) opens its file here, so
that one rule holds for all of them:

* only a regular file is read: a FIFO, a device (``/dev/zero``), a socket or a
  folder is refused with a message naming the file and what it is.  The file
  is opened with ``O_NONBLOCK``, so opening a FIFO nobody writes to does not
  hang, and judged by ``fstat`` of what was opened (not of the name, which may
  change between the two);
* a file larger than the reader's cap is refused before it is read, and a
  file that grows while it is read (or whose size the kernel does not know,
  as in ``/proc``) is read only up to the cap;
* ``-`` means standard input where a command allows it (``--starts -``),
  read with the same cap.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import stat
import sys
from pathlib import Path

__all__ = ["open_input", "read_input", "read_text", "check_input", "STDIN", "file_kind",
           "MiB", "GiB"]

MiB = 1 << 20
GiB = 1 << 30
#: The name that means standard input where a command allows it.
STDIN = "-"


def file_kind(mode: int) -> str:
    """What a non-regular file is, in words (for messages)."""
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _size(n: int) -> str:
    if n >= GiB:
        return f"{n / GiB:.3g} GiB"
    if n >= MiB:
        return f"{n / MiB:.3g} MiB"
    return f"{n} bytes"


def _open_error(exc: OSError, error_cls, what: str, path):
    if exc.errno == errno.ENOENT:
        return error_cls(f"{what} not found", path=path)
    if exc.errno == errno.EISDIR:
        return error_cls(f"{what} is a directory, not a file", path=path)
    if exc.errno == errno.ENXIO:            # a socket, or a device without its driver
        return error_cls(f"{what} is not a regular file; fluidplan reads only regular "
                         "files", path=path)
    return error_cls(f"cannot read {what}: {exc.strerror or exc}", path=path)


def check_input(path, error_cls, what: str, *, limit: int | None = None) -> os.stat_result:
    """``stat`` of an input that must be a regular file of at most ``limit`` bytes.

    For readers that hand a file name to a library; :func:`open_input` is
    safer where the reader can take an open file.
    """
    try:
        st = os.stat(path)
    except (OSError, ValueError) as exc:     # ValueError: a NUL in the name
        if isinstance(exc, ValueError):
            raise error_cls(f"the name of the {what} holds a NUL character",
                            path=path) from None
        raise _open_error(exc, error_cls, what, path) from None
    _check_stat(st, path, error_cls, what, limit)
    return st


def _check_stat(st, path, error_cls, what, limit) -> None:
    if stat.S_ISDIR(st.st_mode):
        raise error_cls(f"{what} is a directory, not a file", path=path)
    if not stat.S_ISREG(st.st_mode):
        raise error_cls(f"{what} is {file_kind(st.st_mode)}, not a regular file; fluidplan "
                        "reads only regular files", path=path)
    if limit is not None and st.st_size > limit:
        raise error_cls(f"{what} is {_size(st.st_size)}, more than the {_size(limit)} it "
                        "may be", path=path)


def open_input(path, error_cls, what: str, *, limit: int | None = None,
               allow_stdin: bool = False):
    """A binary file object of a regular input file (or stdin for ``-``); see the module."""
    if allow_stdin and str(path) == STDIN:
        return _CappedReader(sys.stdin.buffer, limit, error_cls, what, "<stdin>", close=False)
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except ValueError:
        raise error_cls(f"the name of the {what} holds a NUL character", path=path) from None
    except OSError as exc:
        raise _open_error(exc, error_cls, what, path) from None
    try:
        st = os.fstat(fd)
        _check_stat(st, path, error_cls, what, limit)
        if hasattr(os, "set_blocking"):
            os.set_blocking(fd, True)
        fh = os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise
    return fh if limit is None else _CappedReader(fh, limit, error_cls, what, path)


class _CappedReader(io.RawIOBase):
    """A file that refuses to give more than ``limit`` bytes in all (a growing file)."""

    def __init__(self, fh, limit, error_cls, what, path, *, close: bool = True) -> None:
        super().__init__()
        self._fh, self._limit, self._got = fh, limit, 0
        self._error = (error_cls, what, path)
        self._close = close
        self.name = str(path)

    def readable(self) -> bool:
        return True

    def seekable(self) -> bool:
        return self._fh.seekable()

    def seek(self, offset, whence=io.SEEK_SET):
        pos = self._fh.seek(offset, whence)
        self._got = pos
        return pos

    def tell(self):
        return self._fh.tell()

    def fileno(self) -> int:
        return self._fh.fileno()

    def readinto(self, buf) -> int:
        n = self._fh.readinto(buf)
        if n:
            self._got += n
            if self._limit is not None and self._got > self._limit:
                error_cls, what, path = self._error
                raise error_cls(f"{what} holds more than the {_size(self._limit)} it may be",
                                path=path)
        return n or 0

    def close(self) -> None:
        if not self.closed and self._close:
            with contextlib.suppress(OSError):
                self._fh.close()
        super().close()


def read_input(path, error_cls, what: str, *, limit: int, allow_stdin: bool = False) -> bytes:
    """All bytes of a regular input file (or stdin for ``-``), at most ``limit`` of them."""
    with open_input(path, error_cls, what, limit=limit, allow_stdin=allow_stdin) as fh:
        try:
            return _read_all(fh)
        except OSError as exc:
            raise error_cls(f"cannot read {what}: {exc.strerror or exc}", path=path) from None


def _read_all(fh) -> bytes:
    chunks = []
    while True:
        b = fh.read(1 << 20)
        if not b:
            return b"".join(chunks)
        chunks.append(b)


def read_text(path, error_cls, what: str, *, limit: int, allow_stdin: bool = False) -> str:
    """A UTF-8 text input (a byte-order mark is allowed and dropped), as :func:`read_input`."""
    raw = read_input(path, error_cls, what, limit=limit, allow_stdin=allow_stdin)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise error_cls(f"{what} is not UTF-8 text (byte {exc.start})",
                        path=Path(path)) from None
