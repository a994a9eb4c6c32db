"""``fluidplan``: the command group, and the one boundary from exceptions to exit codes."""

from __future__ import annotations

import contextlib
import os
import signal
import sys
import traceback

import click

from .. import __version__
from ..errors import FluidplanError
from ..io.atomic import cleanup_temporaries
from .console import isatty
from .exitcodes import ExitCode, exit_code_for

__all__ = ["cli", "main"]


class Terminated(BaseException):
    """Raised in the main thread on SIGTERM, so ``finally`` blocks clean up."""


def _on_sigterm(signum, frame):  # pragma: no cover - exercised via subprocess tests
    raise Terminated()


class LazyGroup(click.Group):
    """Imports a command's module only when that command runs (or help lists it).

    ``fluidplan plan`` need not load the renderer's or the benchmarks' imports,
    so start-up stays short for pipelines that call fluidplan many times.
    """

    COMMANDS = ("solve", "plan", "run", "render", "check", "bench")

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
      fluidplan check configs/demo.yaml

    Exit codes: 0 done, every path reached its goal; 2 bad usage or input;
    3 some start did not reach its goal; 4 the solver did not converge; 1 a bug.
    """


def _debug_requested(argv) -> bool:
    return "--debug" in argv or os.environ.get("FLUIDPLAN_DEBUG") == "1"


def main(argv=None) -> None:
    """Console entry point: run a command and exit with the SPEC's exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = _debug_requested(argv)
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    code: int = ExitCode.OK
    try:
        rv = _invoke(argv)
        code = int(rv) if isinstance(rv, int) else ExitCode.OK
    except click.exceptions.Exit as exc:
        code = exc.exit_code
    except click.exceptions.Abort:
        click.echo("fluidplan: interrupted", err=True)
        code = ExitCode.SIGINT
    except click.exceptions.NoArgsIsHelpError as exc:
        exc.show()                          # a bare ``fluidplan``: the help, as click does
        code = ExitCode.BAD_INPUT
    except click.UsageError as exc:
        click.echo(_usage_line(exc, argv), err=True)
        code = ExitCode.BAD_INPUT
    except click.ClickException as exc:
        click.echo(f"fluidplan: error: {exc.format_message()}", err=True)
        code = ExitCode.BAD_INPUT
    except KeyboardInterrupt:
        # on a terminal, first end the line the ``^C`` echo is on; in a pipe, one line only
        lead = "\n" if isatty(sys.stderr) else ""
        click.echo(f"{lead}fluidplan: interrupted (SIGINT); no partial output was left",
                   err=True)
        code = ExitCode.SIGINT
    except Terminated:
        click.echo("fluidplan: terminated (SIGTERM); no partial output was left", err=True)
        code = ExitCode.SIGTERM
    except FluidplanError as exc:
        if debug:
            traceback.print_exc()
        click.echo(f"fluidplan: error: {exc}", err=True)
        code = exit_code_for(exc)
    except MemoryError:
        if debug:
            traceback.print_exc()
        click.echo("fluidplan: error: out of memory (try a smaller map, or --max-memory to "
                   "be refused early)", err=True)
        code = ExitCode.BAD_INPUT
    except BrokenPipeError:
        # stdout closed early (e.g. piped into head): not an error of ours
        with contextlib.suppress(OSError):
            sys.stdout = open(os.devnull, "w")  # noqa: SIM115
        code = ExitCode.OK
    except Exception as exc:  # a bug: say so plainly
        if debug:
            traceback.print_exc()
        click.echo(f"fluidplan: internal error: {type(exc).__name__}: {exc}", err=True)
        if not debug:
            click.echo("fluidplan: this is a bug; run again with --debug for the traceback",
                       err=True)
        code = ExitCode.INTERNAL
    finally:
        cleanup_temporaries()
        signal.signal(signal.SIGTERM, previous)
    sys.exit(int(code))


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
    return f"{cmd}: error: {msg} (see '{cmd} --help')"


if __name__ == "__main__":  # pragma: no cover
    main()
