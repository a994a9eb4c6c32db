"""Atomic output: write to a temporary file beside the target, then rename.

A reader never sees a half-written ``.npz``, ``.csv`` or ``.png``: either the
old file (or none) or the complete new one.  Temporary files of an
interrupted write are removed, including on SIGINT/SIGTERM (the CLI turns
those into exceptions, so the ``finally`` below runs).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from ..errors import InputError

__all__ = ["atomic_write", "live_temporaries", "cleanup_temporaries", "ensure_parent"]

_LIVE: set[str] = set()


def live_temporaries() -> set[str]:
    """Temporary files currently being written (for tests and signal handlers)."""
    return set(_LIVE)


def cleanup_temporaries() -> None:
    """Remove every temporary file still open (last resort on a fatal signal)."""
    for p in list(_LIVE):
        with contextlib.suppress(OSError):
            os.unlink(p)
        _LIVE.discard(p)


def ensure_parent(path: Path) -> None:
    """Create the folder of ``path`` if needed, or raise a clear error."""
    parent = path.parent
    if parent.exists() and not parent.is_dir():
        raise InputError("output folder is not a directory", path=parent)
    try:
        parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create output folder: {exc.strerror or exc}",
                         path=parent) from None


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "wb"):
    """Yield a file object; on success it replaces ``path`` atomically."""
    path = Path(path)
    if path.is_dir():
        raise InputError("output path is a directory", path=path)
    ensure_parent(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}", path=path) from None
    _LIVE.add(tmp)
    ok = False
    try:
        with os.fdopen(fd, mode, **({} if "b" in mode else {"newline": "",
                                                          "encoding": "utf-8"})) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp makes 0600; give the file the permissions a plain open() would
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, path)
        ok = True
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}", path=path) from None
    finally:
        _LIVE.discard(tmp)
        if not ok:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
