"""Progress on stderr (terminals only) and results on stdout."""

from __future__ import annotations

import json
import sys
import time

import click

__all__ = ["Progress", "emit_json", "parse_size"]


class Progress:
    """A one-line progress display on stderr, only when stderr is a terminal.

    Never shown with ``-q`` or when stderr is a pipe or file.  Updates at
    most ten times a second; :meth:`done` clears the line.
    """

    def __init__(self, label: str, *, quiet: bool = False, stream=None) -> None:
        self.stream = stream or sys.stderr
        self.enabled = not quiet and _isatty(self.stream)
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


def _isatty(stream) -> bool:
    try:
        return stream.isatty()
    except (AttributeError, ValueError):
        return False


def emit_json(doc) -> None:
    click.echo(json.dumps(doc, sort_keys=True, indent=2, allow_nan=False, default=_default))


def _default(o):
    """numpy values as JSON numbers and lists (as in potential files); anything else as text."""
    from ..io.store import json_default

    try:
        return json_default(o)
    except TypeError:
        return str(o)


_UNITS = {"": 1, "B": 1, "K": 1 << 10, "KB": 1 << 10, "M": 1 << 20, "MB": 1 << 20,
          "G": 1 << 30, "GB": 1 << 30, "T": 1 << 40, "TB": 1 << 40}


def parse_size(text: str) -> int:
    """``"4G"`` -> bytes; raises ``click.BadParameter``."""
    t = text.strip().upper().replace("IB", "B")
    num = t.rstrip("KMGTB")
    unit = t[len(num):]
    try:
        value = float(num)
    except ValueError:
        raise click.BadParameter(f"{text!r} is not a size like 4G or 500M",
                                 param_hint="--max-memory") from None
    if unit not in _UNITS or value <= 0:
        raise click.BadParameter(f"{text!r} is not a size like 4G or 500M",
                                 param_hint="--max-memory")
    return int(value * _UNITS[unit])
