"""The one error hierarchy of fluidplan (standard library only).

The core and the I/O edge raise these; the CLI maps them to exit codes in one
place (:mod:`fluidplan.cli.exitcodes`).  Every message names what is at fault:
the file, and where it applies the line, the key path and the value.
"""

from __future__ import annotations

from typing import Any

__all__ = [
    "FluidplanError",
    "InputError",
    "MapError",
    "ScenarioError",
    "StartsError",
    "PotentialFileError",
    "ResourceError",
    "ModelError",
    "ConvergenceError",
]

_MISSING = object()


class FluidplanError(Exception):
    """Base class of every error fluidplan raises on purpose."""


class InputError(FluidplanError):
    """Bad usage or bad input (exit 2).

    Parameters
    ----------
    message:
        What is wrong, in plain words.
    path:
        The file at fault, if any.
    line:
        1-based line number in ``path``, if known.
    key:
        The key path at fault (``"robots[1].shape.length"``), if any.
    value:
        The offending value, if any; shown with ``repr``.
    """

    def __init__(
        self,
        message: str,
        *,
        path: Any = None,
        line: int | None = None,
        key: str | None = None,
        value: Any = _MISSING,
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        self.key = key
        self.value = value
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = ""
        if self.path is not None:
            where = self.path
            if self.line is not None:
                where += f":{self.line}"
            where += ": "
        elif self.line is not None:
            where = f"line {self.line}: "
        key = f"{self.key}: " if self.key else ""
        text = f"{where}{key}{self.message}"
        if self.value is not _MISSING:
            shown = repr(self.value)
            if len(shown) > 80:
                shown = shown[:77] + "..."
            text += f" (got {shown})"
        return text

    @property
    def has_value(self) -> bool:
        return self.value is not _MISSING

    def at(self, *, path: Any = None, line: int | None = None) -> InputError:
        """Fill in the file and line if they are not known yet; returns self."""
        if self.path is None and path is not None:
            self.path = str(path)
        if self.line is None and line is not None:
            self.line = line
        self.args = (self.__str__(),)
        return self


class MapError(InputError):
    """A map file that cannot be read, or that reads to an unusable map."""


class ScenarioError(InputError):
    """A scenario YAML that is malformed or inconsistent with its map."""


class StartsError(InputError):
    """A start list (CSV or ``--start``) that is malformed."""


class PotentialFileError(InputError):
    """A potential file that is truncated, foreign or does not fit the map."""


class ResourceError(InputError):
    """A job refused before it starts because it would not fit in memory."""


class ModelError(InputError):
    """A fluid model that violates the seed's assumptions (e.g. Eq. (2))."""


class ConvergenceError(FluidplanError):
    """A solver (and its fallback) did not reach the requested tolerance (exit 4)."""

    def __init__(self, message: str, *, residual: float, tol: float, solver: str,
                 path: Any = None) -> None:
        self.message = message
        self.residual = residual
        self.tol = tol
        self.solver = solver
        self.path = None if path is None else str(path)
        super().__init__(self.__str__())

    def __str__(self) -> str:
        where = f"{self.path}: " if self.path is not None else ""
        return (f"{where}{self.message}: solver {self.solver!r} reached relative residual "
                f"{self.residual:.3e}, tolerance {self.tol:.1e}")

    def at(self, *, path: Any = None, line: int | None = None) -> ConvergenceError:
        """Name the map that did not converge, if not known yet; returns self."""
        if self.path is None and path is not None:
            self.path = str(path)
        self.args = (self.__str__(),)
        return self
