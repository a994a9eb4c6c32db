"""``fluidplan batch SCENARIO... -o OUTDIR``: run many scenarios, locally or on a Dask cluster.

Each scenario runs as ``fluidplan run`` would (:func:`fluidplan.cli.run.run_scenario`)
into ``OUTDIR/<scenario file stem>/``, its outputs committed together or not at
all; ``OUTDIR/batch.json`` lists every scenario with its exit code, counts,
outputs and paths.  A scenario that fails does not stop the others.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import click

from ..errors import FluidplanError, InputError
from ..io.atomic import atomic_write, output_batch, preflight_outputs
from .console import emit_json, error_line, json_text, progress_bar, result, warn
from .exitcodes import ExitCode, exit_code_for
from .inputs import refuse_overwrite_inputs
from .options import (
    DEFAULT_FAIL_ON,
    clearance_option,
    debug_option,
    fail_on_option,
    goal_tolerance_option,
    json_option,
    max_memory_option,
    quiet_option,
    robot_radius_option,
    spacing_option,
)
from .planning import status_counts

__all__ = ["command", "run_one", "worst_exit"]

EPILOG = """\b
Examples:
  fluidplan batch site-a.yaml site-b.yaml site-c.yaml -o out/
  fluidplan batch scenarios/*.yaml -o out/ --jobs 4 --fail-on unreachable
  fluidplan batch scenarios/*.yaml -o out/ --dask tcp://scheduler:8786 --json | jq .exit_code
"""

#: How bad an exit code is, for the batch's exit code (the worst of its scenarios'):
#: a bug (1), then bad input (2), a solver that missed its tolerance (4), unreached (3), done.
SEVERITY = {ExitCode.OK: 0, ExitCode.NOT_REACHED: 1, ExitCode.NOT_CONVERGED: 2,
            ExitCode.BAD_INPUT: 3, ExitCode.INTERNAL: 4}
#: The extra that brings ``--dask``'s library.
DASK_EXTRA = "pip install 'fluidplan[dask]'"


def worst_exit(codes) -> int:
    """The batch's exit code: the worst of ``codes`` (1 over 2 over 4 over 3 over 0)."""
    return max(codes, key=lambda c: SEVERITY.get(c, len(SEVERITY)), default=int(ExitCode.OK))


# One scenario at a time in a process: the outputs' commit (fluidplan.io.atomic) keeps
# per-process state, and a Dask worker runs its tasks in threads.
_LOCK = threading.Lock()


def run_one(job: dict) -> dict:
    """Run one scenario as ``fluidplan run`` would; its entry of ``batch.json``.

    Never raises for a scenario that fails (a bad file, no convergence, a bug):
    the entry carries its exit code and the error message.  Runs in this
    process, a pool's worker or a Dask worker alike (``job`` is plain data).
    """
    from .run import run_scenario

    t0 = time.perf_counter()
    entry = {"scenario": job["scenario"], "name": job["name"], "output": job["output"],
             "error": None, "warnings": []}
    try:
        with _LOCK:
            report = run_scenario(job["path"], job["outdir"], quiet=True,
                                  notice=entry["warnings"].append, **job["options"])
    except FluidplanError as exc:
        return {**entry, "exit_code": int(exit_code_for(exc)), "error": str(exc),
                "counts": None, "compute_seconds": time.perf_counter() - t0}
    except MemoryError:
        return {**entry, "exit_code": int(ExitCode.BAD_INPUT), "error": "out of memory",
                "counts": None, "compute_seconds": time.perf_counter() - t0}
    except OSError as exc:   # the file system refused: as run reports it
        from .main import _os_error_text

        return {**entry, "exit_code": int(ExitCode.BAD_INPUT),
                "error": _os_error_text(exc), "counts": None,
                "compute_seconds": time.perf_counter() - t0}
    except Exception as exc:  # a bug: the others still run
        return {**entry, "exit_code": int(ExitCode.INTERNAL),
                "error": f"internal error: {type(exc).__name__}: {exc}", "counts": None,
                "compute_seconds": time.perf_counter() - t0}
    doc = report.document(t0)
    entry["warnings"].extend(report.warnings())
    for key in ("scenario", "output"):      # as given to the batch, not the workers' paths
        doc.pop(key, None)
    doc["outputs"] = {k: str(Path(job["output"]) / Path(v).name)
                      for k, v in doc["outputs"].items()}
    return {**entry, **doc}


def _jobs(scenarios, outdir: str, options: dict, *, absolute: bool) -> list[dict]:
    """One plain-data job per scenario; an exit-2 error, before any work, when two scenarios
    would write into the same folder (the same file stem)."""
    seen: dict[str, str] = {}
    jobs = []
    for scen in scenarios:
        stem = Path(scen).stem
        if stem in ("", ".", ".."):
            raise InputError("a scenario's file stem names no folder of OUTDIR", path=scen)
        key = stem.casefold()               # one folder on a case-insensitive file system
        if key in seen:
            raise InputError(f"two scenarios would write into {Path(outdir) / stem}: "
                             f"{seen[key]} and {scen} have the same file stem; rename one",
                             path=scen)
        seen[key] = scen
        out = str(Path(outdir) / stem)
        jobs.append({"scenario": scen, "name": stem, "output": out,
                     "path": os.path.abspath(scen) if absolute else scen,
                     "outdir": os.path.abspath(out) if absolute else out,
                     "options": options})
    return jobs


def _in_process(jobs, done):
    for job in jobs:
        done(job, run_one(job))


#: In a pool's worker: whether a scenario is running (see :func:`_worker_signal`).
_RUNNING = False


def _pool_run(job: dict) -> dict:
    """:func:`run_one` in a pool's worker, marked as running for the signal handler.

    A signal that unwound the scenario ends the worker once its temporaries are
    gone: back in the pool's loop it would wait for a queue lock that a worker
    stopped between scenarios may have held when it exited."""
    global _RUNNING
    from ..io.atomic import cleanup_temporaries
    from .main import Terminated

    _RUNNING = True
    try:
        return run_one(job)
    except (Terminated, KeyboardInterrupt) as exc:
        cleanup_temporaries()
        os._exit(128 + getattr(exc, "signum", 2))
    finally:
        _RUNNING = False


def _worker_signal(signum, frame):  # pragma: no cover - runs in the pool's workers
    """A terminating signal in a pool's worker: inside a scenario, an exception that unwinds
    it (its temporaries are removed, as the CLI does); between scenarios, a quiet exit (the
    batch is stopping: no traceback of multiprocessing's on the terminal)."""
    if _RUNNING:
        from ..io.atomic import note_signal
        from .main import Terminated

        note_signal(signum)         # in case the exception lands where it is swallowed
        raise Terminated(signum)
    os._exit(128 + signum)


def _worker_init() -> None:
    import signal

    from ..io.atomic import TERMINATING_SIGNALS

    for sig in TERMINATING_SIGNALS:
        if sig == getattr(signal, "SIGXFSZ", None):
            handler = signal.SIG_IGN    # a file past ulimit -f fails with EFBIG instead
        elif signal.getsignal(sig) == signal.SIG_IGN:
            continue                    # ignored by the batch's caller: ignored here too
        else:
            handler = _worker_signal
        try:
            signal.signal(sig, handler)
        except (OSError, ValueError):
            continue


def _process_pool(jobs, done, n: int) -> None:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    pool = ProcessPoolExecutor(max_workers=min(n, len(jobs)), initializer=_worker_init,
                               mp_context=multiprocessing.get_context("spawn"))
    try:
        futures = {pool.submit(_pool_run, job): job for job in jobs}
        for fut in as_completed(futures):
            done(futures[fut], _result(fut, "the worker process"))
    except BaseException:
        # stopped (a signal, Ctrl-C): the workers stop too, removing their temporaries
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def _dask(jobs, done, address: str) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise InputError(f"--dask needs dask.distributed, which is not installed: "
                         f"{DASK_EXTRA}") from None
    try:
        client = Client(address)
    except (OSError, TimeoutError, ValueError) as exc:
        raise InputError(f"cannot reach the Dask scheduler at {address!r}: {exc}") from None
    try:
        futures = {client.submit(run_one, job, pure=False): job for job in jobs}
        try:
            for fut in as_completed(list(futures)):
                done(futures[fut], _result(fut, "the Dask task"))
        except BaseException:
            client.cancel(list(futures))
            raise
    finally:
        client.close()


def _result(fut, what: str) -> dict | None:
    """A finished future's entry; None when the task itself failed (the caller says so)."""
    try:
        return fut.result()
    except Exception as exc:      # a worker that died (killed, out of memory)
        return {"error": f"{what} failed: {type(exc).__name__}: {exc}"}


@click.command("batch", epilog=EPILOG)
@click.argument("scenarios", nargs=-1, required=True, metavar="SCENARIO...",
                type=click.Path(dir_okay=False, path_type=str))
@click.option("-o", "--output", "outdir", required=True,
              type=click.Path(file_okay=False, path_type=str),
              help="Folder for batch.json and one folder per scenario, named after its "
                   "file stem.")
@click.option("--jobs", "-j", type=click.IntRange(min=1), default=None, metavar="N",
              help="Run N scenarios at once in a local process pool. Default: 1, in this "
                   "process.")
@click.option("--dask", "dask_address", default=None, metavar="ADDRESS",
              help="Send each scenario to the running Dask scheduler at ADDRESS "
                   "(e.g. tcp://host:8786); needs the extra fluidplan[dask], and workers "
                   "that see the scenarios and OUTDIR at the same paths.")
@robot_radius_option
@goal_tolerance_option
@clearance_option
@spacing_option
@fail_on_option
@max_memory_option
@json_option
@quiet_option
@debug_option
def command(scenarios, outdir, jobs, dask_address, robot_radius, goal_tolerance, clearance,
            spacing, fail_on, max_memory, as_json, quiet):
    """Run every SCENARIO as 'fluidplan run' would, each into OUTDIR/<file stem>/.

    OUTDIR/batch.json lists every scenario with its exit code, counts (paths
    per status), outputs, paths and compute_seconds; --json prints the same
    document.  A scenario that fails (a bad file) is reported there and on
    stderr, and the others still run.  Two scenarios with the same file stem
    are refused before any work.  The options of run apply to every scenario
    (--max-memory to each one).

    Exit code: the worst over all scenarios, 2 over 4 over 3 over 0 (1, a
    bug, over all).
    """
    t0 = time.perf_counter()
    if jobs is not None and dask_address is not None:
        raise click.UsageError("--jobs and --dask are mutually exclusive: --jobs runs a local "
                               "pool, --dask the cluster's workers")
    if dask_address is not None:
        try:
            import dask.distributed  # noqa: F401
        except ImportError:
            raise InputError(f"--dask needs dask.distributed, which is not installed: "
                             f"{DASK_EXTRA}") from None
    options = {"robot_radius": robot_radius, "goal_tolerance": goal_tolerance,
               "clearance": clearance, "spacing": spacing,
               "fail_on": fail_on, "max_memory": max_memory}
    work = _jobs(scenarios, outdir, options, absolute=dask_address is not None)
    summary = Path(outdir) / "batch.json"
    refuse_overwrite_inputs([summary], [s for s in scenarios if os.path.exists(s)])
    preflight_outputs([summary])

    entries: dict[str, dict] = {}
    with progress_bar(len(work), "batch", quiet=quiet or as_json) as bar:
        def done(job, entry):
            if entry is None or "exit_code" not in entry:
                entry = {"scenario": job["scenario"], "name": job["name"],
                         "output": job["output"], "warnings": [], "counts": None,
                         "exit_code": int(ExitCode.INTERNAL), "compute_seconds": None,
                         **(entry or {"error": "the scenario's task failed"})}
            entries[job["name"]] = entry
            lines = [] if quiet else entry["warnings"]
            if entry["error"] is not None or lines:
                bar.clear()                 # the line below the bar; the update redraws it
            if entry["error"] is not None:
                error_line(f"fluidplan: error: {job['name']}: {entry['error']}")
            for line in lines:
                warn(f"{job['name']}: {line}")
            bar.update(1)

        if dask_address is not None:
            _dask(work, done, dask_address)
        elif jobs is not None and jobs > 1 and len(work) > 1:
            _process_pool(work, done, jobs)
        else:
            _in_process(work, done)

    ordered = [entries[job["name"]] for job in work]
    doc = _document(ordered, outdir, fail_on, jobs, dask_address, t0)
    with output_batch():        # stdout first: a stdout that cannot be written leaves no file
        if as_json:
            emit_json(doc)
        elif not quiet:
            for e in ordered:
                result(_line(e))
            result(f"{len(ordered)} scenarios, exit {doc['exit_code']}; wrote {summary}")
        with atomic_write(summary, "w") as fh:
            fh.write(json_text(doc) + "\n")
    return doc["exit_code"]


def _document(entries, outdir, fail_on, jobs, dask_address, t0) -> dict:
    """``batch.json``: every scenario's entry, and the counts and exit code over all."""
    counts = status_counts([])
    for e in entries:
        for k, v in (e.get("counts") or {}).items():
            counts[k] = counts.get(k, 0) + v
    frames = {e["frame"] for e in entries if e.get("frame")}
    units = {e["angle_unit"] for e in entries if e.get("angle_unit")}
    return {"scenarios": entries, "output": str(outdir),
            "exit_code": worst_exit([e["exit_code"] for e in entries]),
            "counts": counts, "total": sum(counts.values()),
            "reached": counts.get("reached", 0),
            "failed_scenarios": sum(1 for e in entries if e["error"] is not None),
            "fail_on": sorted(fail_on or DEFAULT_FAIL_ON),
            "frame": frames.pop() if len(frames) == 1 else ("mixed" if frames else None),
            "angle_unit": units.pop() if len(units) == 1 else ("mixed" if units else None),
            "runner": ("dask" if dask_address is not None else
                       "processes" if jobs is not None and jobs > 1 else "in-process"),
            "jobs": jobs, "dask": dask_address,
            "compute_seconds": time.perf_counter() - t0}


def _line(e: dict) -> str:
    """One scenario's line of the summary on stdout."""
    if e["error"] is not None:
        return f"{e['name']}: exit {e['exit_code']}: {e['error']}"
    detail = ", ".join(f"{v} {k}" for k, v in sorted(e["counts"].items()) if v)
    return (f"{e['name']}: exit {e['exit_code']}, {e['total']} paths: {detail}; "
            f"wrote {e['output']}")
