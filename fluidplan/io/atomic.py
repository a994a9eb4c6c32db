"""Atomic output: write to a temporary file beside the target, then rename.

A reader never sees a half-written ``.npz``, ``.csv`` or ``.png``: either the
old file (or none) or the complete new one.  Temporary files of an
interrupted write are removed, including on SIGINT/SIGTERM (the CLI turns
those into exceptions, so the ``finally`` below runs).
"""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
from pathlib import Path

from ..errors import InputError

__all__ = ["atomic_write", "live_temporaries", "cleanup_temporaries", "ensure_parent",
           "output_batch", "preflight_outputs"]

_LIVE: set[str] = set()
#: Open :func:`output_batch` blocks, innermost last: each a list of (temporary, target).
_BATCHES: list[list[tuple[str, Path]]] = []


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


def preflight_outputs(targets) -> None:
    """Refuse, before any work, output paths that cannot be written.

    A target that is a directory, a folder that is a file, or a folder we may
    not write to is an :class:`InputError` naming it.  An existing folder is
    probed with a real temporary file (permission bits do not stop root, a
    read-only mount does); a folder still to be created is judged by its
    nearest existing ancestor, and nothing is created here.
    """
    for target in targets:
        if target is None:
            continue
        path = Path(target)
        if path.is_dir():
            raise InputError("output path is a directory", path=path)
        parent = path.parent
        if parent.is_dir():
            try:
                fd, probe = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp",
                                             dir=parent)
            except OSError as exc:
                raise InputError(f"cannot write output: {exc.strerror or exc}",
                                 path=path) from None
            os.close(fd)
            with contextlib.suppress(OSError):
                os.unlink(probe)
            continue
        ancestor = parent
        while not ancestor.exists() and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not ancestor.is_dir():
            raise InputError("output folder is not a directory", path=ancestor)
        if not os.access(ancestor, os.W_OK | os.X_OK):
            raise InputError("cannot create output folder: permission denied", path=parent)


@contextlib.contextmanager
def output_batch():
    """Commit every :func:`atomic_write` inside the block together, when it succeeds.

    The renames are deferred to the end of the block: if it raises (a bad
    input found late, a failed write, SIGINT/SIGTERM), every temporary is
    removed and every target keeps its old content -- a later pipeline step
    never sees new ``paths.csv`` beside an old ``overlay.png``.  Nested
    batches commit with the outermost.
    """
    staged: list[tuple[str, Path]] = []
    _BATCHES.append(staged)
    ok = False
    try:
        yield
        ok = True
    finally:
        _BATCHES.pop()                 # blocks nest strictly: this one is the last
        if ok and _BATCHES:
            _BATCHES[-1].extend(staged)
        elif ok:
            _commit(staged)
        else:
            _discard(staged)


def _discard(staged) -> None:
    for tmp, _ in staged:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        _LIVE.discard(tmp)


def _commit(staged) -> None:
    done = 0
    try:
        for tmp, target in staged:
            os.replace(tmp, target)
            _LIVE.discard(tmp)
            done += 1
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}",
                         path=staged[done][1]) from None
    finally:
        _discard(staged[done:])


def _tracked_temporary(path: Path) -> tuple[int, str]:
    """``mkstemp`` beside ``path``, registered in :data:`_LIVE` before any signal lands.

    SIGINT/SIGTERM are held off between creating the file and registering it,
    so an interrupt can never leave a temporary nobody knows to remove.
    """
    block = getattr(signal, "pthread_sigmask", None)
    held = {signal.SIGINT, signal.SIGTERM}
    old = block(signal.SIG_BLOCK, held) if block else None
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        _LIVE.add(tmp)
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}", path=path) from None
    finally:
        if block:
            block(signal.SIG_SETMASK, old)
    return fd, tmp


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "wb"):
    """Yield a file object; on success it replaces ``path`` atomically."""
    path = Path(path)
    if path.is_dir():
        raise InputError("output path is a directory", path=path)
    ensure_parent(path)
    fd, tmp = _tracked_temporary(path)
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
        if _BATCHES:
            _BATCHES[-1].append((tmp, path))   # renamed when the batch commits
        else:
            os.replace(tmp, path)
        ok = True
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}", path=path) from None
    finally:
        if not (ok and _BATCHES):
            _LIVE.discard(tmp)
        if not ok:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
