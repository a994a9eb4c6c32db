"""The console: progress on stderr (terminals only), results on stdout."""

from __future__ import annotations

import json
import sys
import time

import click

__all__ = ["Progress", "emit_json", "isatty"]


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
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self._last < 0.1:
            return
        self._last = now
        self.stream.write(f"\r{self.label}: iteration {iteration}, residual {residual:.2e}, "
                          f"{now - self._t0:.1f} s ")
        self.stream.flush()
        self._shown = True

    def done(self) -> None:
        if self._shown:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._shown = False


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
    click.echo(json.dumps(doc, sort_keys=True, indent=2, allow_nan=False, default=_default))


def _default(o):
    """numpy values as JSON numbers and lists (as in potential files); anything else as text."""
    from ..io.potential_npz import json_default

    try:
        return json_default(o)
    except TypeError:
        return str(o)
