"""Shared measuring tools: wall time, peak memory, whole-process runs, test maps."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["PeakMemory", "measure", "run_process", "ProcessResult", "fluidplan_exe",
           "centre_cell", "save_map_png", "growth_exponent", "Log", "workdir", "summary_stats",
           "checkout_dir"]


# -- data of the source checkout ----------------------------------------------------------------

#: Where a source checkout would hold this package (``fluidplan/bench/common.py``): the
#: checkout when the package runs from one (a clone, an editable install), an unrelated
#: folder of site-packages for an installed wheel.
PACKAGE_ROOT = Path(__file__).resolve().parents[2]


def checkout_dir(*parts: str) -> Path | None:
    """A folder of the source checkout (``benchmarks/movingai``, ...): beside the package
    when it runs from a checkout, else in the current directory (a checkout an installed
    wheel is run in); ``None`` when neither holds it (an installed wheel carries no
    benchmark data)."""
    for root in (PACKAGE_ROOT, Path.cwd()):
        folder = root.joinpath(*parts)
        if folder.is_dir():
            return folder
    return None


# -- memory ---------------------------------------------------------------------------------------

def _status_kb(key: str) -> int | None:
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1])
    except OSError:
        return None
    return None


def _release_free_memory() -> None:
    """Collect garbage and hand freed heap back to the OS (glibc), so that the resident
    set before a measurement is not padded by memory an earlier one freed."""
    import gc

    gc.collect()
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


class PeakMemory:
    """Peak resident memory *added* by a block of code, in MB.

    On Linux the kernel's high-water mark is reset first (``/proc/self/clear_refs``)
    and read back after; elsewhere ``tracemalloc`` (numpy reports to it) is used.
    ``mb`` is ``None`` when neither works.
    """

    def __init__(self) -> None:
        self.mb: float | None = None
        self._mode = None

    def __enter__(self):
        _release_free_memory()
        try:
            with open("/proc/self/clear_refs", "w", encoding="ascii") as fh:
                fh.write("5")
            self._base = _status_kb("VmRSS")
            if self._base is not None:
                self._mode = "proc"
                return self
        except OSError:
            pass
        import tracemalloc

        tracemalloc.start()
        self._mode = "tracemalloc"
        return self

    def __exit__(self, *exc):
        if self._mode == "proc":
            peak = _status_kb("VmHWM")
            self.mb = None if peak is None else max(peak - self._base, 0) / 1024.0
        elif self._mode == "tracemalloc":
            import tracemalloc

            _, peak = tracemalloc.get_traced_memory()
            tracemalloc.stop()
            self.mb = peak / 2**20
        return False


def measure(fn: Callable[[], object], *, repeat: int = 1, budget: float = 0.0,
            memory: bool = True):
    """Run ``fn`` and return ``(result, best_seconds, peak_mb)``.

    Repeats up to ``repeat`` times while the total stays under ``budget``
    seconds and reports the fastest run (the least disturbed by other load);
    memory is taken from the first run.
    """
    best = math.inf
    result = None
    peak = None
    spent = 0.0
    for i in range(max(repeat, 1)):
        if memory and i == 0:
            with PeakMemory() as pm:
                t0 = time.perf_counter()
                result = fn()
                dt = time.perf_counter() - t0
            peak = pm.mb
        else:
            t0 = time.perf_counter()
            result = fn()
            dt = time.perf_counter() - t0
        best = min(best, dt)
        spent += dt
        if spent + dt > budget:
            break
    return result, best, peak


# -- whole processes ------------------------------------------------------------------------------

def fluidplan_exe() -> list[str]:
    """The command that runs fluidplan: the installed script beside this Python, else
    ``python -m fluidplan.cli.main``."""
    script = Path(sys.executable).with_name("fluidplan")
    if script.exists():
        return [str(script)]
    found = shutil.which("fluidplan")
    if found:
        return [found]
    return [sys.executable, "-m", "fluidplan.cli.main"]


@dataclass
class ProcessResult:
    code: int
    seconds: float
    max_rss_mb: float | None
    stdout: str
    stderr: str

    def json(self) -> dict:
        try:
            return json.loads(self.stdout)
        except ValueError:
            return {}


#: Runs the command and reports its wall time, peak RSS and exit status to a file.  The
#: measured process is forked from this small launcher, not from the (possibly large)
#: bench process: Linux carries a parent's RSS high-water mark into a forked child's
#: ``ru_maxrss`` even across exec, which would report the bench's memory as the child's.
_LAUNCHER = (
    "import os, subprocess, sys, time\n"
    "t0 = time.perf_counter()\n"
    "p = subprocess.Popen(sys.argv[2:])\n"
    "_, status, usage = os.wait4(p.pid, 0)\n"
    "dt = time.perf_counter() - t0\n"
    "with open(sys.argv[1], 'w') as fh:\n"
    "    fh.write(f'{dt!r} {usage.ru_maxrss} {os.waitstatus_to_exitcode(status)}')\n"
)


def run_process(args: list[str], *, timeout: float | None = None) -> ProcessResult:
    """Run a command to completion: its wall time and its own peak RSS (``wait4``).

    The time is taken around the command itself inside a tiny launcher, so the
    launcher's start-up is not counted.
    """
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err, \
            tempfile.TemporaryDirectory(prefix="fluidplan-bench-run-") as tmp:
        report = Path(tmp) / "rusage"
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "-c", _LAUNCHER, str(report), *args],
                                stdout=out, stderr=err, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, 9)
            proc.wait()
        wall = time.perf_counter() - t0
        code, seconds, rss = -9, wall, None
        try:
            dt, maxrss, status = report.read_text().split()
            seconds, code = float(dt), int(status)
            scale = 1024.0 if sys.platform != "darwin" else 1024.0 * 1024.0
            rss = int(maxrss) / scale
        except (OSError, ValueError):
            pass
        out.seek(0)
        err.seek(0)
        return ProcessResult(code, seconds, rss, out.read().decode("utf-8", "replace"),
                             err.read().decode("utf-8", "replace"))


class workdir:
    """A temporary folder for maps, potentials and outputs, removed afterwards."""

    def __enter__(self) -> Path:
        self._tmp = tempfile.TemporaryDirectory(prefix="fluidplan-bench-")
        return Path(self._tmp.name)

    def __exit__(self, *exc):
        self._tmp.cleanup()
        return False


# -- maps -----------------------------------------------------------------------------------------

def centre_cell(free: np.ndarray) -> tuple[int, int]:
    """The free cell nearest the centre of the map, as ``(row, col)``."""
    rows, cols = np.nonzero(free)
    h, w = free.shape
    k = int(np.argmin((rows - (h - 1) / 2) ** 2 + (cols - (w - 1) / 2) ** 2))
    return int(rows[k]), int(cols[k])


def save_map_png(path: Path, free: np.ndarray) -> None:
    from PIL import Image

    Image.fromarray(np.where(free, 255, 0).astype(np.uint8), "L").save(path)


# -- statistics -----------------------------------------------------------------------------------

def growth_exponent(n1: float, t1: float, n2: float, t2: float) -> float | None:
    """``k`` in ``t ∝ N^k`` between two measurements."""
    if not all(v and v > 0 and math.isfinite(v) for v in (n1, t1, n2, t2)) or n1 == n2:
        return None
    return math.log(t2 / t1) / math.log(n2 / n1)


def summary_stats(values) -> dict:
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"median": None, "p95": None, "max": None, "mean": None, "n": 0}
    return {"median": float(np.median(v)), "p95": float(np.percentile(v, 95)),
            "max": float(v.max()), "mean": float(v.mean()), "n": int(v.size)}


# -- progress ----------------------------------------------------------------------------------

class Log:
    """One line per step on stderr (never stdout); silent when ``quiet``."""

    def __init__(self, quiet: bool = False, stream=None) -> None:
        self.quiet = quiet
        self.stream = stream or sys.stderr
        self.t0 = time.perf_counter()

    def __call__(self, msg: str) -> None:
        if not self.quiet:
            self.stream.write(f"[{time.perf_counter() - self.t0:6.1f} s] {msg}\n")
            self.stream.flush()
