"""Exit codes (SPEC.md) and the one place exceptions become them."""

from __future__ import annotations

from enum import IntEnum

from ..errors import ConvergenceError, FluidplanError, InputError

__all__ = ["ExitCode", "exit_code_for"]


class ExitCode(IntEnum):
    OK = 0              # done; every path reached its goal
    INTERNAL = 1        # a bug; traceback with --debug
    BAD_INPUT = 2       # bad usage or input; nothing written
    NOT_REACHED = 3     # plan/run finished, some start did not reach its goal
    NOT_CONVERGED = 4   # the solver (and its fallback) missed its tolerance
    SIGINT = 130        # interrupted (Ctrl-C)
    SIGTERM = 143       # terminated


def exit_code_for(exc: BaseException) -> ExitCode:
    """The exit code for an exception raised out of a command."""
    if isinstance(exc, InputError):
        return ExitCode.BAD_INPUT
    if isinstance(exc, ConvergenceError):
        return ExitCode.NOT_CONVERGED
    if isinstance(exc, FluidplanError):
        return ExitCode.BAD_INPUT
    return ExitCode.INTERNAL
