"""``fluidplan``: the command group, and the one boundary from exceptions to exit codes."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import threading
import traceback

import click

from .. import __version__
from ..errors import FluidplanError, ResourceError
from ..io.atomic import TERMINATING_SIGNALS, cleanup_temporaries, forget_signals, note_signal
from .console import error_line, isatty, one_line
from .exitcodes import ExitCode, exit_code_for

__all__ = ["cli", "main"]


class Terminated(BaseException):
    """Raised in the main thread on SIGTERM (SIGHUP, SIGUSR1, SIGALRM, ... -- every signal
    of :data:`~fluidplan.io.atomic.TERMINATING_SIGNALS` but SIGINT, which Python raises
    as ``KeyboardInterrupt``), so ``finally`` blocks clean up."""

    def __init__(self, signum: int = signal.SIGTERM) -> None:
        super().__init__(signum)
        self.signum = int(signum)

    @property
    def name(self) -> str:
        try:
            return signal.Signals(self.signum).name
        except ValueError:
            return f"signal {self.signum}"


def _on_signal(signum, frame):  # pragma: no cover - exercised via subprocess tests
    note_signal(signum)         # in case the exception lands where it is swallowed
    raise Terminated(signum)


def _on_sigint(signum, frame):  # pragma: no cover - exercised via subprocess tests
    note_signal(signum)
    raise KeyboardInterrupt


def _install_handlers() -> dict:
    """Handlers for the terminating signals; returns the previous ones (to restore).

    SIGINT keeps raising ``KeyboardInterrupt`` (unless it was ignored), and every
    handler records its signal first (:func:`~fluidplan.io.atomic.note_signal`).
    SIGXFSZ (a file past ``ulimit -f``) is ignored instead, so that the write
    fails with EFBIG and is reported as the output it could not write.  Only
    the main thread may set handlers; elsewhere (a worker thread) none is set.
    """
    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for sig in TERMINATING_SIGNALS:
        if sig == signal.SIGINT:
            if signal.getsignal(sig) is not signal.default_int_handler:
                continue                    # ignored (nohup, a background job): stays
            handler = _on_sigint
        elif sig == getattr(signal, "SIGXFSZ", None):
            handler = signal.SIG_IGN
        else:
            handler = _on_signal
        try:
            previous[sig] = signal.signal(sig, handler)
        except (OSError, ValueError):
            continue
    return previous


class LazyGroup(click.Group):
    """Imports a command's module only when that command runs (or help lists it).

    ``fluidplan plan`` need not load the renderer's or the benchmarks' imports,
    so start-up stays short for pipelines that call fluidplan many times.
    """

    COMMANDS = ("solve", "plan", "run", "batch", "render", "check", "bench")

    def list_commands(self, ctx):
        return list(self.COMMANDS)

    def get_command(self, ctx, name):
        if name not in self.COMMANDS:
            return None
        import importlib

        return importlib.import_module(f"{__package__}.{name}").command


@click.group(cls=LazyGroup,
             context_settings={"help_option_names": ["-h", "--help"], "max_content_width": 100})
@click.version_option(__version__, prog_name="fluidplan")
@click.option("--debug", is_flag=True, help="Show the traceback of any error.")
def cli(debug: bool) -> None:
    """Batch path planning for mobile robots with the fluid model (Li & Bui, 1998).

    One solve of Poisson's equation on the free space gives a potential with no
    local minimum but the goal; descending it from any free cell reaches the goal,
    so one solve serves any number of robots.

    \b
    Examples:
      fluidplan solve map.png --goal 120,40 -o potential.npz
      fluidplan plan --reuse potential.npz --starts starts.csv -o out/
      fluidplan run configs/demo.yaml -o out/
      fluidplan batch a.yaml b.yaml -o out/ --jobs 2
      fluidplan check configs/demo.yaml

    Exit codes: 0 done, every path reached its goal; 2 bad usage or input;
    3 some start did not reach its goal; 4 the solver did not converge; 1 a bug.
    """


def _debug_requested(argv) -> bool:
    return "--debug" in argv or os.environ.get("FLUIDPLAN_DEBUG") == "1"


def main(argv=None) -> None:
    """Console entry point: run a command and exit with the SPEC's exit code.

    Every line it prints on stderr passes :func:`~fluidplan.cli.console.one_line`:
    one line, escaped, of bounded length, whatever file name or value it quotes.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = _debug_requested(argv)
    previous = _install_handlers()
    code: int = ExitCode.OK
    try:
        _check_address_space()
        rv = _invoke(argv)
        code = int(rv) if isinstance(rv, int) else ExitCode.OK
    except click.exceptions.Exit as exc:
        code = exc.exit_code
    except click.exceptions.Abort:
        error_line("fluidplan: interrupted")
        code = ExitCode.SIGINT
    except click.exceptions.NoArgsIsHelpError as exc:
        exc.show()                          # a bare ``fluidplan``: the help, as click does
        code = ExitCode.BAD_INPUT
    except click.UsageError as exc:
        error_line(_usage_line(exc, argv))
        code = ExitCode.BAD_INPUT
    except click.ClickException as exc:
        error_line(f"fluidplan: error: {exc.format_message()}")
        code = ExitCode.BAD_INPUT
    except KeyboardInterrupt:
        # on a terminal, first end the line the ``^C`` echo is on; in a pipe, one line only
        lead = "\n" if isatty(sys.stderr) else ""
        with contextlib.suppress(OSError, ValueError):
            click.echo(lead, err=True, nl=False)
        error_line("fluidplan: interrupted (SIGINT); no partial output was left")
        code = ExitCode.SIGINT
    except Terminated as exc:
        error_line(f"fluidplan: terminated ({exc.name}); no partial output was left")
        code = 128 + exc.signum
    except FluidplanError as exc:
        if debug:
            traceback.print_exc()
        error_line(f"fluidplan: error: {exc}")
        code = exit_code_for(exc)
    except MemoryError:
        if debug:
            traceback.print_exc()
        error_line("fluidplan: error: out of memory (try a smaller map, or --max-memory to "
                   "be refused early)")
        code = ExitCode.BAD_INPUT
    except BrokenPipeError:
        # stdout closed early (e.g. piped into head): not an error of ours
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        code = ExitCode.OK
    except ImportError as exc:
        if debug:
            traceback.print_exc()
        error_line(_import_error_line(exc))
        code = ExitCode.BAD_INPUT if _out_of_memory(exc) else ExitCode.INTERNAL
    except OSError as exc:      # the file system or the machine refused: not a bug of ours
        if debug:
            traceback.print_exc()
        error_line(f"fluidplan: error: {_os_error_text(exc)}")
        code = ExitCode.BAD_INPUT
    except Exception as exc:  # a bug: say so plainly
        if debug:
            traceback.print_exc()
        error_line(f"fluidplan: internal error: {type(exc).__name__}: {exc}")
        if not debug:
            error_line("fluidplan: this is a bug; run again with --debug for the traceback")
        code = ExitCode.INTERNAL
    finally:
        cleanup_temporaries()
        forget_signals()
        for sig, handler in previous.items():
            with contextlib.suppress(OSError, ValueError, TypeError):
                signal.signal(sig, handler)
    sys.exit(int(code))


#: The address space (``ulimit -v``) below which fluidplan does not start: numpy, SciPy,
#: Pillow and PyYAML with one BLAS thread map about 260 MiB before any map is read.  Under
#: less, some libraries fail in ways no caller can catch (OpenBLAS loops or exits in its
#: loader), so the run is refused here, first.
MIN_ADDRESS_SPACE = 512 * 2**20


def _check_address_space() -> None:
    """Under an address-space limit: one BLAS thread (each thread maps a 32 MiB buffer when
    the library loads) unless asked otherwise, and a clear refusal when the limit is too
    small to load the libraries at all."""
    from ..system import address_space_limit

    limit = address_space_limit()
    if limit is None:
        return
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    if limit < MIN_ADDRESS_SPACE:
        raise ResourceError(f"the address-space limit (ulimit -v) is {limit / 2**20:.0f} MiB; "
                            f"fluidplan needs at least {MIN_ADDRESS_SPACE / 2**20:.0f} MiB to "
                            "load numpy, SciPy and Pillow")


def _out_of_memory(exc: ImportError) -> bool:
    """An import that failed for want of memory (a small ``ulimit -v``), not a bad install."""
    text = str(exc).lower()
    return any(k in text for k in ("cannot allocate memory", "failed to map segment",
                                   "out of memory", "memoryerror"))


def _import_error_line(exc: ImportError) -> str:
    what = exc.name or "a module"
    if _out_of_memory(exc):
        return (f"fluidplan: error: cannot load {what}: not enough memory ({exc}); raise the "
                "address-space limit (ulimit -v) or free memory")
    return f"fluidplan: internal error: cannot import {what}: {exc} (is fluidplan installed?)"


def _os_error_text(exc: OSError) -> str:
    where = f"{exc.filename}: " if exc.filename is not None else ""
    return f"{where}{exc.strerror or exc}"


def _invoke(argv):
    """``cli.main(standalone_mode=False)`` without its ``KeyboardInterrupt`` handling.

    click turns Ctrl-C into :class:`click.Abort` after printing a blank line on
    stderr; we want the interrupt itself (exit 130, one line), so we make the
    context and invoke the group the way ``click.Command.main`` does.
    """
    with cli.make_context("fluidplan", argv) as ctx:
        return cli.invoke(ctx)


def _usage_line(exc: click.UsageError, argv) -> str:
    """A usage error in one line: ``fluidplan solve: error: ... (see ... --help)``."""
    if exc.ctx is not None:
        cmd = exc.ctx.command_path
    else:   # some parser errors carry no context: name the subcommand from argv
        sub = next((a for a in argv if a in cli.commands), None)
        cmd = f"fluidplan {sub}" if sub else "fluidplan"
    msg = " ".join(exc.format_message().split())
    return f"{cmd}: error: {one_line(msg)} (see '{cmd} --help')"


if __name__ == "__main__":  # pragma: no cover
    main()
