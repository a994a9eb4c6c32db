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

__all__ = ["Progress", "emit_json", "json_text", "isatty", "one_line", "result", "warn",
           "error_line", "plan_with_progress", "progress_bar", "MESSAGE_LIMIT"]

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


class _NoBar:
    """What :func:`progress_bar` yields when no bar is shown: updates do nothing."""

    shown = False

    def update(self, n_steps: int = 1, current_item=None) -> None:
        pass

    def clear(self) -> None:
        pass


class _Bar:
    """click's progress bar, and a way to print a line of stderr without breaking it."""

    shown = True

    def __init__(self, bar, stream) -> None:
        self._bar, self._stream = bar, stream

    def update(self, n_steps: int = 1, current_item=None) -> None:
        self._bar.update(n_steps, current_item)

    def clear(self) -> None:
        """Clear the bar's line (the next update draws it again), e.g. before a warning."""
        self._stream.write("\r\033[K")
        self._stream.flush()


@contextlib.contextmanager
def progress_bar(length: int, label: str, *, quiet: bool = False, stream=None):
    """A progress bar with position, percentage and ETA (click's ``progressbar``) on stderr,
    only when stderr is a terminal and not ``quiet``: otherwise nothing at all is written
    (click would print the label once on a pipe).  Yields an object with ``update(n)``
    and ``clear()``."""
    stream = stream or sys.stderr
    if quiet or length <= 0 or not isatty(stream):
        yield _NoBar()
        return
    with click.progressbar(length=length, label=label, file=stream, show_eta=True,
                           show_pos=True, show_percent=True) as bar:
        yield _Bar(bar, stream)


#: Starts planned between two updates of the planning bar: about a twentieth of them, but
#: at least PLAN_MIN_CHUNK and at most PLAN_CHUNK.  The planner works on many starts at once;
#: in chunks of 500 a plan of 4000 starts on configs/demo.yaml took ~15% longer (shortest)
#: than in one call, in chunks of 20 three times as long, so a plan of up to 512 starts
#: is one chunk (the bar goes from 0 to done).
PLAN_CHUNK = 4096
PLAN_MIN_CHUNK = 512
PLAN_STEPS = 20


def plan_with_progress(planner, robots, *, quiet: bool = True, chunk: int | None = None):
    """``planner.plan(robots)``, in chunks with a progress bar (and ETA) on a terminal.

    Every robot's shape is checked against the solution before the first chunk
    is planned, so a missing one is refused before any work.  The planner keeps
    its tracing state between chunks; the paths are the same as in one call.
    ``chunk``: starts per chunk (default: see :data:`PLAN_CHUNK`).
    """
    robots = list(robots)
    planner.check(robots)
    if len(robots) < 2 or quiet or not isatty(sys.stderr):
        return planner.plan(robots)
    if chunk is None:
        chunk = min(PLAN_CHUNK, max(PLAN_MIN_CHUNK, -(-len(robots) // PLAN_STEPS)))
    paths = []
    with progress_bar(len(robots), "planning") as bar:
        for part in _chunks(robots, chunk):
            done = planner.plan(part)
            paths.extend(done)
            bar.update(len(done))
    return paths


def _chunks(robots, size: int):
    """Runs of at most ``size`` consecutive robots; a rigid (not disc) robot is planned one
    by one anyway (a search of its own, seconds each), so it is a chunk of its own."""
    run: list = []
    for rb in robots:
        if rb.shape is not None and rb.shape.kind != "circle":
            if run:
                yield run
                run = []
            yield [rb]
        else:
            run.append(rb)
            if len(run) == size:
                yield run
                run = []
    if run:
        yield run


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
    result(json_text(doc), escape=False)


def json_text(doc: dict) -> str:
    """The text of a JSON document as :func:`emit_json` prints it (``batch.json`` too)."""
    doc = {"schema_version": SCHEMA_VERSION,
           "angle_unit": "radians" if doc.get("frame") == "world" else "degrees", **doc}
    return json.dumps(doc, sort_keys=True, indent=2, allow_nan=False, default=_default)


def _default(o):
    """numpy values as JSON numbers and lists (as in potential files); anything else as text."""
    from ..io.potential_npz import json_default

    try:
        return json_default(o)
    except TypeError:
        return str(o)
