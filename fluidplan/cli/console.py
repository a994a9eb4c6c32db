"""The console: progress on stderr (terminals only), results on stdout.

Everything fluidplan prints passes through here:

* :func:`result` writes results to stdout.  A reader that went away (a
  pipe into ``head``) is not an error: the rest of stdout is dropped and the
  run goes on.  Any other failure to write (a full device, an I/O error) is
  an :class:`~fluidplan.errors.InputError` (exit 2): the commands print their
  results before they commit their files, so then no output is written.
* :func:`warn` and :func:`error_line` write one line to stderr each.
  :func:`one_line` makes any text one line: control characters (a newline
  in a file name, the ESC of a terminal escape, a NUL) are shown as escapes,
  and a text longer than :data:`MESSAGE_LIMIT` keeps its start and end.
"""

from __future__ import annotations

import contextlib
import json
import os
import sys
import time

import click

from ..errors import InputError

__all__ = ["Progress", "emit_json", "isatty", "one_line", "result", "warn", "error_line",
           "plan_with_progress", "MESSAGE_LIMIT"]

#: The longest message line fluidplan prints on stderr (characters).
MESSAGE_LIMIT = 400
_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def one_line(text: str, limit: int | None = MESSAGE_LIMIT) -> str:
    """``text`` on one line, control and other unprintable characters escaped, at most
    ``limit`` characters (the middle elided)."""
    text = str(text)
    if not text.isprintable():
        text = "".join(ch if ch.isprintable() else _escape(ch) for ch in text)
    if limit is not None and len(text) > limit:
        cut = len(text) - limit + 30
        head = (limit - 30) * 2 // 3
        text = f"{text[:head]} [... {cut} characters ...] {text[head + cut:]}"
    return text


def _escape(ch: str) -> str:
    if ch in _ESCAPES:
        return _ESCAPES[ch]
    o = ord(ch)
    return f"\\x{o:02x}" if o < 0x100 else (f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}")


def warn(text: str) -> None:
    """One warning line on stderr."""
    error_line(f"fluidplan: warning: {text}")


def error_line(text: str) -> None:
    """One line on stderr, made safe by :func:`one_line`; a closed stderr is ignored."""
    with contextlib.suppress(OSError, ValueError):
        click.echo(one_line(text), err=True)


def result(text: str, *, nl: bool = True, escape: bool = True) -> None:
    """Results on stdout (see the module); ``escape=False`` for text already safe (JSON)."""
    if escape:
        text = "\n".join(one_line(line, None) for line in text.split("\n"))
    try:
        click.echo(text, nl=nl)
    except BrokenPipeError:
        _drop_stdout()
    except OSError as exc:
        _drop_stdout()
        raise InputError(f"cannot write the results to standard output: "
                         f"{exc.strerror or exc}") from None
    except ValueError:          # stdout was closed
        _drop_stdout()


def _drop_stdout() -> None:
    """Send the rest of stdout nowhere (the reader is gone, or stdout cannot be written)."""
    with contextlib.suppress(OSError):
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115


class Progress:
    """A one-line progress display on stderr, only when stderr is a terminal.

    Never shown with ``-q`` or when stderr is a pipe or file.  Updates at
    most ten times a second; :meth:`done` clears the line.
    """

    def __init__(self, label: str, *, quiet: bool = False, stream=None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = not quiet and isatty(self.stream)
        self.label = label
        self._last = 0.0
        self._shown = False
        self._t0 = time.perf_counter()

    def __call__(self, iteration: int, residual: float) -> None:
        self._show(lambda: f"iteration {iteration}, residual {residual:.2e}")

    def count(self, done: int, total: int, unit: str = "starts") -> None:
        """``label: done / total unit, t s``; the last count is always shown."""
        self._show(lambda: f"{done:,} / {total:,} {unit}", force=done >= total)

    def _show(self, text, *, force: bool = False) -> None:
        """``label: text(), t s`` on the line, at most ten times a second."""
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1 and not force:
            return
        self._last = now
        self.stream.write(f"\r{self.label}: {text()}, {now - self._t0:.1f} s ")
        self.stream.flush()
        self._shown = True

    def done(self) -> None:
        if self._shown:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._shown = False


#: Starts planned between two progress updates (the planner's own batch size).
PLAN_CHUNK = 4096


def plan_with_progress(planner, robots, *, quiet: bool = True, chunk: int = PLAN_CHUNK):
    """``planner.plan(robots)``, in chunks with a progress line on a terminal.

    Every robot's shape is checked against the solution before the first chunk
    is planned, so a missing one is refused before any work.  The planner keeps
    its tracing state between chunks; the paths are the same as in one call.
    """
    robots = list(robots)
    planner.check(robots)
    progress = Progress("planning", quiet=quiet)
    if len(robots) <= chunk or not progress.enabled:
        return planner.plan(robots)
    paths = []
    try:
        for lo in range(0, len(robots), chunk):
            paths.extend(planner.plan(robots[lo:lo + chunk]))
            progress.count(len(paths), len(robots))
    finally:
        progress.done()
    return paths


def isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


#: The version of every ``--json`` document's layout (SPEC.md, Version 2 additions).
SCHEMA_VERSION = 2


def emit_json(doc: dict) -> None:
    """One JSON document on stdout, with its ``schema_version`` and ``angle_unit``.

    The angle unit follows the document's ``frame``: radians in the world frame
    (REP-103), degrees in the grid frame.
    """
    doc = {"schema_version": SCHEMA_VERSION,
           "angle_unit": "radians" if doc.get("frame") == "world" else "degrees", **doc}
    result(json.dumps(doc, sort_keys=True, indent=2, allow_nan=False, default=_default),
           escape=False)


def _default(o):
    """numpy values as JSON numbers and lists (as in potential files); anything else as text."""
    from ..io.potential_npz import json_default

    try:
        return json_default(o)
    except TypeError:
        return str(o)
