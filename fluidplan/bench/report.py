"""Benchmark results as tables: plain text for the terminal, Markdown, and JSON.

A bench returns a :class:`Section`: a title, a few paragraphs, its tables,
the machine-readable ``rows`` behind them, and the targets (:class:`Target`)
it checks.  The renderers here know nothing about any particular bench.
"""

from __future__ import annotations

import datetime as _dt
import math
import os
import platform
import sys
from dataclasses import dataclass, field
from typing import Any

__all__ = ["Column", "Table", "Target", "Section", "machine_info", "render_text",
           "render_markdown", "section_json", "fmt_seconds", "fmt_ratio", "fmt_num"]


# -- number formats ----------------------------------------------------------------------------

def _bad(v) -> bool:
    return v is None or (isinstance(v, float) and not math.isfinite(v))


def fmt_seconds(v) -> str:
    if _bad(v):
        return "—"
    if v >= 100:
        return f"{v:.0f}"
    if v >= 10:
        return f"{v:.1f}"
    if v >= 0.1:
        return f"{v:.2f}"
    if v >= 0.001:
        return f"{v:.3f}"
    return f"{v:.1e}"


def fmt_ratio(v) -> str:
    if _bad(v):
        return "—"
    if v >= 100:
        return f"{v:.0f}x"
    if v >= 10:
        return f"{v:.1f}x"
    return f"{v:.2f}x"


def fmt_num(v, digits: int = 3) -> str:
    if _bad(v):
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if v == 0:
            return "0"
        if abs(v) >= 1e5 or abs(v) < 1e-3:
            return f"{v:.1e}"
        return f"{v:.{digits}g}"
    return str(v)


def fmt_sci(v) -> str:
    return "—" if _bad(v) else f"{v:.1e}"


def fmt_mb(v) -> str:
    return "—" if _bad(v) else f"{v:,.0f}"


def fmt_length_ratio(v) -> str:
    """A length ratio near 1 to four decimals (1.0018, where 3 figures would print 1)."""
    return "—" if _bad(v) else f"{v:.4f}"


def fmt_pct(v) -> str:
    return "—" if _bad(v) else f"{100 * v:.0f}%"


FORMATS = {"s": fmt_seconds, "x": fmt_ratio, "n": fmt_num, "e": fmt_sci, "mb": fmt_mb,
           "pct": fmt_pct, "r4": fmt_length_ratio,
           "str": lambda v: "—" if v is None else str(v)}


# -- structure -----------------------------------------------------------------------------------

@dataclass
class Column:
    key: str
    title: str
    fmt: str = "n"
    align: str = "right"

    def cell(self, row: dict) -> str:
        v = row.get(self.key)
        if isinstance(v, str):
            return v
        return FORMATS[self.fmt](v)


@dataclass
class Table:
    title: str
    columns: list[Column]
    rows: list[dict]
    notes: list[str] = field(default_factory=list)


@dataclass
class Target:
    """A goal from the issues, with the measured value and whether it is met."""

    name: str
    goal: str
    measured: str
    met: bool | None          # None: could not be measured (peer missing, quick run, ...)
    command: str = ""

    def as_dict(self) -> dict:
        return {"name": self.name, "goal": self.goal, "measured": self.measured,
                "met": self.met, "command": self.command}

    @property
    def verdict(self) -> str:
        return {True: "met", False: "missed", None: "not measured"}[self.met]


@dataclass
class Section:
    name: str
    title: str
    intro: list[str]
    tables: list[Table]
    rows: list[dict]
    targets: list[Target] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
    seconds: float = 0.0


# -- machine -----------------------------------------------------------------------------------

def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory_gb() -> float | None:
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30
    except (ValueError, OSError, AttributeError):
        return None


def _loadavg():
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except (OSError, AttributeError):
        return None


def machine_info() -> dict:
    """CPU count and model, memory, OS, Python, numpy/scipy/peer versions, and the date."""
    import numpy
    import scipy

    from .. import __version__
    from .peers import peer_status

    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        usable = os.cpu_count()
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).astimezone().isoformat(timespec="seconds"),
        "cpu_count": os.cpu_count(),
        "cpus_usable": usable,
        "cpu": _cpu_model(),
        "memory_gb": _memory_gb(),
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "implementation": sys.implementation.name,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "fluidplan": __version__,
        "peers": peer_status(),
        "load_average": _loadavg(),
        "threads": {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                               "MKL_NUM_THREADS") if k in os.environ},
    }


def machine_lines(m: dict) -> list[str]:
    mem = f", {m['memory_gb']:.0f} GB RAM" if m.get("memory_gb") else ""
    peers = ", ".join(f"{k} {v}" for k, v in m["peers"].items())
    lines = [f"- date: {m['date']}",
            f"- machine: {m['cpu_count']} CPUs ({m['cpus_usable']} usable), {m['cpu']}{mem}, "
            f"{m['os']}",
            f"- software: Python {m['python']}, numpy {m['numpy']}, scipy {m['scipy']}, "
            f"fluidplan {m['fluidplan']}; peers: {peers}"]
    if m.get("load_average"):
        la = m["load_average"]
        lines.append(f"- load average when the run started (1/5/15 min): "
                     f"{la[0]} / {la[1]} / {la[2]}"
                     + (f"; at the end: {m['load_average_end'][0]}"
                        if m.get("load_average_end") else "")
                     + " (other work on a shared machine slows every row alike; "
                       "ratios are the figures to read)")
    return lines


# -- renderers ---------------------------------------------------------------------------------

def _text_table(t: Table) -> list[str]:
    head = [c.title for c in t.columns]
    body = [[c.cell(r) for c in t.columns] for r in t.rows]
    widths = [max([len(h)] + [len(b[i]) for b in body]) for i, h in enumerate(head)]

    def line(cells):
        out = []
        for c, v, wd in zip(t.columns, cells, widths, strict=True):
            out.append(v.ljust(wd) if c.align == "left" else v.rjust(wd))
        return "  ".join(out).rstrip()

    lines = [t.title, line(head), "  ".join("-" * wd for wd in widths)]
    lines += [line(b) for b in body]
    lines += [f"  note: {n}" for n in t.notes]
    return lines


def render_text(sections: list[Section], machine: dict | None = None) -> str:
    out: list[str] = []
    if machine:
        out += [ln[2:] for ln in machine_lines(machine)] + [""]
    for s in sections:
        out.append(f"== {s.title} ==")
        for t in s.tables:
            if t.rows:
                out += _text_table(t) + [""]
        if s.targets:
            out.append("targets:")
            for g in s.targets:
                out.append(f"  [{g.verdict}] {g.name}: {g.measured} (goal: {g.goal})")
            out.append("")
        out.append(f"({s.name}: {s.seconds:.0f} s)")
        out.append("")
    return "\n".join(out).rstrip() + "\n"


def _md_escape(v: str) -> str:
    return v.replace("|", "\\|")


def _md_table(t: Table, level: str = "###") -> list[str]:
    lines = [f"{level} {t.title}", ""]
    lines.append("| " + " | ".join(_md_escape(c.title) for c in t.columns) + " |")
    lines.append("| " + " | ".join("---:" if c.align == "right" else ":---"
                                   for c in t.columns) + " |")
    for r in t.rows:
        lines.append("| " + " | ".join(_md_escape(c.cell(r)) for c in t.columns) + " |")
    lines.append("")
    for n in t.notes:
        lines.append(f"- {n}")
    if t.notes:
        lines.append("")
    return lines


def targets_table(sections: list[Section]) -> Table:
    rows = []
    for s in sections:
        for g in s.targets:
            rows.append({"target": g.name, "goal": g.goal, "measured": g.measured,
                         "verdict": g.verdict.upper() if g.met is False else g.verdict,
                         "command": f"`{g.command}`" if g.command else ""})
    cols = [Column("target", "target", "str", "left"), Column("goal", "goal", "str", "left"),
            Column("measured", "measured", "str", "left"),
            Column("verdict", "verdict", "str", "left"),
            Column("command", "command", "str", "left")]
    return Table("Targets from the issues", cols, rows)


def render_markdown(sections: list[Section], machine: dict, *, command: str,
                    total_seconds: float | None = None, quick: bool = False) -> str:
    lines = ["# fluidplan benchmarks", ""]
    lines.append(f"Written by `{command}`"
                 + (f" in {total_seconds:.0f} s" if total_seconds is not None else "")
                 + ". Every ratio compares two measurements taken in the same run on the "
                   "same machine; absolute seconds on a shared machine are noisy, ratios "
                   "much less so. Re-run with `make bench`.")
    if quick:
        lines += ["", "**This is a --quick smoke run: tiny sizes, numbers mean nothing.**"]
    lines += ["", "## Machine", ""] + machine_lines(machine) + [""]
    tt = targets_table(sections)
    if tt.rows:
        lines += _md_table(tt, "##")
    for s in sections:
        lines += [f"## {s.title}", ""]
        for p in s.intro:
            lines += [p, ""]
        for t in s.tables:
            if t.rows:
                lines += _md_table(t)
        lines += [f"_{s.name} took {s.seconds:.0f} s._", ""]
    return "\n".join(lines).rstrip() + "\n"


def section_json(s: Section) -> dict:
    doc = {"bench": s.name, "title": s.title, "rows": s.rows,
           "targets": [g.as_dict() for g in s.targets], "seconds": s.seconds}
    doc.update(s.extra)
    return doc
