"""Atomic output: write to a temporary file beside the target, then rename.

A reader never sees a half-written ``.npz``, ``.csv`` or ``.png``: either the
old file (or none) or the complete new one.  What else this module keeps:

* **Temporaries never outlive their run.**  They are removed on any failure
  and on every signal the CLI catches (it turns them into exceptions, so the
  ``finally`` blocks here run).  Their names say who made them --
  ``.<target>.fluidplan-<host>-<pid>-<random>.tmp`` -- so the temporaries of a
  run that was killed (SIGKILL, a power cut) are removed by the next run that
  writes into the same folder, once their process is gone.
* **A run's outputs are committed as one unit** (:func:`output_batch`): the
  renames wait until every output is complete, and happen while the run
  holds an exclusive ``flock`` on each output folder, so two runs writing
  into one folder at once leave the complete set of one of them, never
  ``paths.csv`` of one beside ``summary.csv`` of the other.
* **A failed run leaves no folder it created** (an empty ``-o OUTDIR``).
* **Special files are written through, never renamed over.**  A target that
  is (or is a symbolic link to) a FIFO, a terminal, or ``/dev/null`` (``/dev/zero``,
  ``/dev/full``) receives the bytes, staged in an unnamed temporary file until
  the commit (a FIFO's open waits for its reader, as with any Unix tool); a
  symbolic link to a regular file keeps the link and replaces
  the file it points to; a socket, a block device or any other device is
  refused before any work, as is a directory.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import os
import re
import shutil
import signal
import socket
import stat
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from ..errors import InputError

__all__ = ["atomic_write", "live_temporaries", "cleanup_temporaries", "ensure_parent",
           "output_batch", "preflight_outputs", "TERMINATING_SIGNALS", "output_target",
           "remove_stale_temporaries", "note_signal", "forget_signals"]

#: The signals the CLI turns into a clean exit (their default would end the process
#: without running ``finally``); held off while a temporary is created and registered.
TERMINATING_SIGNALS = tuple(getattr(signal, n) for n in (
    "SIGINT", "SIGTERM", "SIGHUP", "SIGQUIT", "SIGUSR1", "SIGUSR2", "SIGALRM", "SIGVTALRM",
    "SIGPROF", "SIGXCPU", "SIGXFSZ") if hasattr(signal, n))

_LIVE: set[str] = set()
#: The terminating signals the CLI's handlers saw in this run, oldest first (:func:`note_signal`).
_SIGNALLED: list[int] = []
#: How often (seconds) the open of a FIFO that has no reader yet is tried again.
_FIFO_POLL = 0.02
#: Open :func:`output_batch` blocks, innermost last.
_BATCHES: list[_Batch] = []
#: Folders this process created for outputs not committed yet, in creation order.
_CREATED: list[Path] = []
#: Folders already swept for stale temporaries in this process.
_SWEPT: set[str] = set()


def _host_tag() -> str:
    return hashlib.sha256(socket.gethostname().encode("utf-8", "replace")).hexdigest()[:6]


_HOST = _host_tag()
_TEMP_NAME = re.compile(r"\..*\.fluidplan-([0-9a-f]{6})-([0-9]+)-[A-Za-z0-9_]+\.tmp", re.ASCII)
#: How much of the target's name a temporary's name repeats (names are at most 255 bytes).
_NAME_KEPT = 96


@dataclass
class _Staged:
    """One output waiting for its commit: a temporary beside the target, or for a target
    written through (a FIFO, a terminal, /dev/null), an unnamed temporary file."""

    target: Path
    tmp: str | None = None
    through: object = None      # an open unnamed file, for a written-through target


@dataclass
class _Batch:
    staged: list[_Staged]


def live_temporaries() -> set[str]:
    """Temporary files currently being written (for tests and signal handlers)."""
    return set(_LIVE)


def cleanup_temporaries() -> None:
    """Remove every temporary file still open, and every folder created for outputs that
    were never committed (last resort on a fatal signal, and at every exit)."""
    for p in list(_LIVE):
        with contextlib.suppress(OSError):
            os.unlink(p)
        _LIVE.discard(p)
    _remove_created()


def _remove_created(keep_from: int = 0) -> None:
    """Remove the folders created since ``_CREATED[keep_from]`` that are still empty."""
    while len(_CREATED) > keep_from:
        d = _CREATED.pop()
        with contextlib.suppress(OSError):
            d.rmdir()


# -- targets ----------------------------------------------------------------------------------

#: Character devices written through: (major, minor) of /dev/null, /dev/zero, /dev/full.
_SINK_DEVICES = {(1, 3), (1, 5), (1, 7)}


def output_target(path) -> tuple[Path, bool]:
    """``(where to write, written through?)`` for an output path, or :class:`InputError`.

    A symbolic link is followed: the file it names is replaced, the link kept.
    A FIFO, a terminal and the null devices are written through; a directory,
    a socket, a block device and other devices are refused.
    """
    path = Path(path)
    try:
        st = os.stat(path)                  # through links, magic ones (/dev/stdout) too
    except FileNotFoundError:
        return _link_target(path), False    # a new file (or the one a dangling link names)
    except ValueError:
        raise InputError("an output file name must not hold a NUL character",
                         path=path) from None
    except OSError as exc:
        if exc.errno == errno.ENOTDIR:
            return path, False          # ensure_parent names the file that is not a folder
        raise InputError(f"cannot write output: {exc.strerror or exc}", path=path) from None
    mode = st.st_mode
    if stat.S_ISREG(mode):
        return _link_target(path), False
    if stat.S_ISDIR(mode):
        raise InputError("output path is a directory", path=path)
    if stat.S_ISFIFO(mode):
        return path, True
    if stat.S_ISCHR(mode):
        if (os.major(st.st_rdev), os.minor(st.st_rdev)) in _SINK_DEVICES or _is_terminal(
                st.st_rdev):
            return path, True
        raise InputError("output path is a character device; fluidplan writes regular files, "
                         "FIFOs, terminals and /dev/null only", path=path)
    kind = "a block device" if stat.S_ISBLK(mode) else (
        "a socket" if stat.S_ISSOCK(mode) else "not a regular file")
    raise InputError(f"output path is {kind}; fluidplan writes regular files, FIFOs, "
                     "terminals and /dev/null only", path=path)


def _link_target(path: Path) -> Path:
    """The file a symbolic link names (replaced in place of the link), else ``path``."""
    return Path(os.path.realpath(path)) if os.path.islink(path) else path


def _is_terminal(rdev: int) -> bool:
    """A terminal device, by its major number (Linux: ttys 4, tty/console/ptmx 5, ptys
    136-143).  Judged from ``stat`` alone: a device is never opened to find out."""
    major = os.major(rdev)
    return major in (4, 5) or 136 <= major <= 143


def ensure_parent(path: Path) -> None:
    """Create the folder of ``path`` if needed, or raise a clear error.

    Folders created here are removed again if their outputs are never
    committed (:func:`cleanup_temporaries`, :func:`output_batch`).
    """
    parent = path.parent
    missing = []
    d = parent
    while not os.path.lexists(d) and d != d.parent:    # os.path: never raises
        missing.append(d)
        d = d.parent
    if not os.path.isdir(d):
        raise InputError("output folder is not a directory", path=d)
    for d in reversed(missing):
        try:
            d.mkdir()
        except FileExistsError:
            if not d.is_dir():
                raise InputError("output folder is not a directory", path=d) from None
            continue
        except OSError as exc:
            raise InputError(f"cannot create output folder: {exc.strerror or exc}",
                             path=d) from None
        _CREATED.append(d)


def preflight_outputs(targets) -> None:
    """Refuse, before any work, output paths that cannot be written.

    A target that is a directory, a socket or a device other than a terminal
    or the null devices, a folder that is a file, or a folder we may not
    write to is an :class:`InputError` naming it.  An existing folder is
    probed with a real temporary file (permission bits do not stop root, a
    read-only mount does); a folder still to be created is judged by its
    nearest existing ancestor, and nothing is created here.
    """
    for target in targets:
        if target is None:
            continue
        real, through = output_target(target)
        if through:
            if not os.access(real, os.W_OK):
                raise InputError("cannot write output: permission denied", path=target)
            continue
        parent = real.parent
        if os.path.isdir(parent):
            fd, probe = _mkstemp(real)
            os.close(fd)
            with contextlib.suppress(OSError):
                os.unlink(probe)
            continue
        ancestor = parent
        while not os.path.lexists(ancestor) and ancestor != ancestor.parent:
            ancestor = ancestor.parent
        if not os.path.isdir(ancestor):
            raise InputError("output folder is not a directory", path=ancestor)
        if not os.access(ancestor, os.W_OK | os.X_OK):
            raise InputError("cannot create output folder: permission denied", path=parent)


# -- temporaries -------------------------------------------------------------------------------

def _mkstemp(target: Path) -> tuple[int, str]:
    """``mkstemp`` beside ``target`` with a name that says whose it is (see the module)."""
    kept = os.fsencode(target.name)[:_NAME_KEPT].decode(errors="ignore")   # <= 255 bytes
    prefix = f".{kept}.fluidplan-{_HOST}-{os.getpid()}-"
    try:
        return tempfile.mkstemp(prefix=prefix, suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}", path=target) from None


def remove_stale_temporaries(folder: Path) -> list[str]:
    """Remove the temporaries in ``folder`` left by fluidplan runs on this host that are no
    longer running (killed by SIGKILL, a crash, a power cut); returns their names.

    Only names of this module's pattern are looked at, and only when the
    process that made them is gone, so a run in progress is never disturbed.
    """
    removed = []
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for e in entries:
        m = _TEMP_NAME.fullmatch(e.name)
        if m is None or m.group(1) != _HOST or not _process_gone(int(m.group(2))):
            continue
        with contextlib.suppress(OSError):
            if e.is_file(follow_symlinks=False):
                os.unlink(e.path)
                removed.append(e.name)
    return removed


def _process_gone(pid: int) -> bool:
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except (PermissionError, OverflowError, OSError):
        return False                # alive (another user's), or not a pid we can judge
    return False


def _tracked_temporary(path: Path) -> tuple[int, str]:
    """``mkstemp`` beside ``path``, registered in :data:`_LIVE` before any signal lands.

    The signals the CLI handles are held off between creating the file and
    registering it, so an interrupt can never leave a temporary nobody knows
    to remove.  The folder is swept of stale temporaries first, once a run.
    """
    key = str(path.parent)
    if key not in _SWEPT:
        _SWEPT.add(key)
        remove_stale_temporaries(path.parent)
    block = getattr(signal, "pthread_sigmask", None)
    old = block(signal.SIG_BLOCK, TERMINATING_SIGNALS) if block else None
    try:
        fd, tmp = _mkstemp(path)
        _LIVE.add(tmp)
    finally:
        if block:
            block(signal.SIG_SETMASK, old)
    return fd, tmp


# -- batches -------------------------------------------------------------------------------------

@contextlib.contextmanager
def output_batch():
    """Commit every :func:`atomic_write` inside the block together, when it succeeds.

    The renames are deferred to the end of the block: if it raises (a bad
    input found late, a failed write, a signal), every temporary is removed,
    every target keeps its old content and every folder created for them is
    removed -- a later pipeline step never sees new ``paths.csv`` beside an
    old ``overlay.png``.  The commit holds a lock on each output folder (see
    the module).  Nested batches commit with the outermost.
    """
    batch = _Batch([])
    _BATCHES.append(batch)
    created = len(_CREATED)
    ok = False
    try:
        yield
        ok = True
    finally:
        _BATCHES.pop()                 # blocks nest strictly: this one is the last
        if ok and _BATCHES:
            _BATCHES[-1].staged.extend(batch.staged)
        elif ok:
            try:
                _commit(batch.staged)
            except BaseException:
                _remove_created(created)
                raise
            if not _BATCHES:
                del _CREATED[created:]  # committed: the folders hold outputs now
        else:
            _discard(batch.staged)
            _remove_created(created)


def _discard(staged) -> None:
    for s in staged:
        if s.tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(s.tmp)
            _LIVE.discard(s.tmp)
        if s.through is not None:
            with contextlib.suppress(OSError):
                s.through.close()


def _commit(staged: list[_Staged]) -> None:
    """Write through to the special targets, then rename the rest under the folder locks.

    The writes through come first, and outside the locks (they rename nothing, and a
    FIFO may wait for its reader): they are the ones that can still fail (a full
    device, a reader gone), and then no regular target has changed.
    """
    todo = sorted(staged, key=lambda s: s.through is None)
    done = 0
    try:
        while done < len(todo) and todo[done].through is not None:
            _write_through(todo[done])
            done += 1
        with _folder_locks({s.target.parent for s in todo[done:]}):
            for s in todo[done:]:
                os.replace(s.tmp, s.target)
                _LIVE.discard(s.tmp)
                done += 1
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}",
                         path=todo[done].target) from None
    finally:
        _discard(todo[done:])


@contextlib.contextmanager
def _folder_locks(folders):
    """An exclusive ``flock`` on each folder (in a fixed order: no deadlock between runs);
    where the file system has no locks, none."""
    fds = []
    try:
        keyed: dict[tuple[int, int], int] = {}
        for d in folders:
            try:
                fd = os.open(d, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
            except OSError:
                continue
            st = os.fstat(fd)
            if (st.st_dev, st.st_ino) in keyed:     # one folder by two names: one lock
                os.close(fd)
                continue
            keyed[(st.st_dev, st.st_ino)] = fd
            fds.append(fd)
        for key in sorted(keyed):
            _flock(keyed[key])
        yield
    finally:
        for fd in fds:
            with contextlib.suppress(OSError):
                os.close(fd)        # closing releases the lock


def _flock(fd: int) -> None:
    try:
        import fcntl
    except ImportError:             # not on this platform
        return
    with contextlib.suppress(OSError):
        fcntl.flock(fd, fcntl.LOCK_EX)


def note_signal(signum: int) -> None:
    """Record that a terminating signal arrived; the CLI's handler calls this, then raises.

    The exception a handler raises is lost when the signal lands in code that
    swallows exceptions (a weakref callback of the import machinery, a
    ``__del__``), and the run goes on.  The one wait here with no end of its
    own, the open of a FIFO nobody reads yet, checks this record and signals the
    process again, so the handler raises where the exception unwinds the run.
    """
    _SIGNALLED.append(int(signum))


def forget_signals() -> None:
    """Clear what :func:`note_signal` recorded (at the end of a CLI run)."""
    _SIGNALLED.clear()


def _open_through(target: str) -> int:
    """Open a write-through target.  A FIFO is opened as every Unix tool opens one, waiting
    for a reader, but by polling a non-blocking open so that a terminating signal always
    ends the wait: one whose exception was lost (:func:`note_signal`) is raised again."""
    flags = os.O_WRONLY | getattr(os, "O_NOCTTY", 0)
    nonblock = getattr(os, "O_NONBLOCK", 0)
    try:
        fifo = stat.S_ISFIFO(os.stat(target).st_mode)
    except OSError:
        fifo = False
    if not (fifo and nonblock):
        return os.open(target, flags)
    while True:
        if _SIGNALLED:
            os.kill(os.getpid(), _SIGNALLED[-1])   # its handler raises, here this time
        try:
            fd = os.open(target, flags | nonblock)
        except OSError as exc:
            if exc.errno != errno.ENXIO:            # ENXIO: no reader yet
                raise
            time.sleep(_FIFO_POLL)
            continue
        os.set_blocking(fd, True)
        return fd


def _write_through(s: _Staged) -> None:
    """Copy the staged bytes into a FIFO, a terminal or a null device.

    A FIFO's open waits for a reader (a signal still ends the wait, and the
    run, cleanly: :func:`_open_through`).
    """
    fd = _open_through(s.target)
    try:
        src = s.through
        src.seek(0)
        with os.fdopen(fd, "wb", closefd=False) as out:
            shutil.copyfileobj(src, out, 1 << 20)
    finally:
        os.close(fd)
        with contextlib.suppress(OSError):
            s.through.close()


# -- writing -------------------------------------------------------------------------------------

def _commit_one(staged: _Staged) -> None:
    if _BATCHES:
        _BATCHES[-1].staged.append(staged)   # written when the batch commits
    else:
        _commit([staged])


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "wb"):
    """Yield a file object; on success it replaces ``path`` atomically (see the module)."""
    path = Path(path)
    target, through = output_target(path)
    if through:
        yield from _through(path, target, mode)
        return
    created = len(_CREATED)
    ensure_parent(target)
    fd, tmp = _tracked_temporary(target)
    ok = False
    try:
        with os.fdopen(fd, mode, **_text_args(mode)) as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        # mkstemp makes 0600; give the file the permissions a plain open() would
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        ok = True
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}", path=path) from None
    finally:
        if not ok:
            _LIVE.discard(tmp)
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            if not _BATCHES:
                _remove_created(created)
    try:
        _commit_one(_Staged(target, tmp=tmp))
    except BaseException:
        if not _BATCHES:
            _remove_created(created)
        raise
    if not _BATCHES:
        del _CREATED[created:]


def _through(path: Path, target: Path, mode: str):
    """The body of :func:`atomic_write` for a target written through."""
    tmp = tempfile.TemporaryFile()          # unnamed: nothing to clean up, even on SIGKILL
    ok = False
    try:
        wrapped = tmp if "b" in mode else _text(tmp)
        yield wrapped
        wrapped.flush()
        if wrapped is not tmp:
            wrapped.detach()
        ok = True
    except OSError as exc:
        raise InputError(f"cannot write output: {exc.strerror or exc}", path=path) from None
    finally:
        if not ok:
            tmp.close()
    _commit_one(_Staged(target, through=tmp))


def _text_args(mode: str) -> dict:
    return {} if "b" in mode else {"newline": "", "encoding": "utf-8"}


def _text(fh):
    import io

    return io.TextIOWrapper(fh, **_text_args("w"))
