"""Progress bars: on stderr when it is a terminal (a pseudo-terminal here), never otherwise.

``plan``, ``run`` and ``batch`` run from the installed script with stderr on a
pty and stdout on a pipe; the bar must show there, and nothing at all on a
stderr that is a pipe or with ``-q``.  The ETA is checked on the bar itself,
with click's clock stepped (a real run may finish before any ETA is known).
"""

from __future__ import annotations

import io
import json
import os
import pty
import re
import subprocess
import types

import pytest

from fluidplan.cli.console import progress_bar
from tests.cli.failures import FLUIDPLAN, write

#: click's bar: ``label  [####----]  pos/length  percent``
BAR = re.compile(r"\[[#-]+\]\s+(\d+)/(\d+)\s+(\d+)%")


def on_pty(*args) -> tuple[int, str, str]:
    """Run fluidplan with stderr on a pseudo-terminal: (exit code, stdout, the terminal)."""
    master, slave = pty.openpty()
    p = subprocess.Popen([str(FLUIDPLAN), *map(str, args)], stdin=subprocess.DEVNULL,
                         stdout=subprocess.PIPE, stderr=slave)
    os.close(slave)
    seen = bytearray()
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:             # EIO: the child closed the terminal
            break
        if not chunk:
            break
        seen += chunk
    out = p.stdout.read().decode()
    p.stdout.close()
    code = p.wait()
    os.close(master)
    return code, out, seen.decode(errors="replace")


def piped(*args) -> tuple[int, str, str]:
    p = subprocess.run([str(FLUIDPLAN), *map(str, args)], stdin=subprocess.DEVNULL,
                       capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


@pytest.fixture()
def starts(room):
    """60 starts in the room's left half, all of which reach the goal at (35, 20)."""
    folder, _, _ = room
    rows = [f"{x},{y}" for x in range(2, 18, 3) for y in range(2, 28, 3)][:60]
    return write(folder / "starts.csv", "x,y\n" + "\n".join(rows) + "\n")


def last_bar(text: str):
    bars = BAR.findall(text)
    assert bars, repr(text)
    return tuple(int(v) for v in bars[-1])


def test_plan_shows_a_bar_on_a_terminal_only(room_potential, starts, tmp_path):
    n = len(starts.read_text().splitlines()) - 1
    code, out, tty = on_pty("plan", "--reuse", room_potential, "--starts", starts,
                            "-o", tmp_path / "t")
    assert code == 0, tty
    assert "planning" in tty and last_bar(tty) == (n, n, 100)
    assert "planning" not in out and "[#" not in out          # stdout stays clean
    code, out, err = piped("plan", "--reuse", room_potential, "--starts", starts,
                           "-o", tmp_path / "p")
    assert code == 0 and err == ""
    code, out, tty = on_pty("plan", "--reuse", room_potential, "--starts", starts,
                            "-o", tmp_path / "q", "-q")
    assert code == 0 and tty == "" and out == ""


def test_run_shows_the_planning_bar(room, starts, tmp_path):
    folder, _, _ = room
    scen = write(folder / "s.yaml", "version: 1\nmap: room.png\ngoal: [35, 20]\n"
                                    "starts: starts.csv\n")
    code, out, tty = on_pty("run", scen, "-o", tmp_path / "t")
    assert code == 0, tty
    assert "planning" in tty and BAR.search(tty)
    code, out, err = piped("run", scen, "-o", tmp_path / "p")
    assert code == 0 and err == ""


def test_batch_shows_a_bar_on_a_terminal_only(room, tmp_path):
    folder, _, _ = room
    scens = [write(folder / f"{k}.yaml", f"version: 1\nmap: room.png\ngoal: [35, 20]\n"
                                         f"robots: [{{name: r, start: [{x}, 5]}}]\n")
             for k, x in (("one", 3), ("two", 10), ("three", 25))]
    code, out, tty = on_pty("batch", *scens, "-o", tmp_path / "t")
    assert code == 0, tty
    assert "batch" in tty and last_bar(tty) == (3, 3, 100)
    assert "[#" not in out and out.splitlines()[-1].startswith("3 scenarios, exit 0")
    code, out, err = piped("batch", *scens, "-o", tmp_path / "p")
    assert code == 0 and err == ""
    code, out, tty = on_pty("batch", *scens, "-o", tmp_path / "q", "-q")
    assert code == 0 and tty == "" and out == ""
    code, out, tty = on_pty("batch", *scens, "-o", tmp_path / "j", "--json")
    assert code == 0 and tty == "" and json.loads(out)["exit_code"] == 0


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_the_bar_gives_an_eta(monkeypatch):
    """One step of four taking 10 s (click's clock stepped): the bar shows 30 s left."""
    import click._termui_impl as impl

    now = [1000.0]
    monkeypatch.setattr(impl, "time", types.SimpleNamespace(time=lambda: now[0]))
    term = _Terminal()
    with progress_bar(4, "batch", stream=term) as bar:
        assert bar.shown
        now[0] += 10.0
        bar.update(1)
        text = term.getvalue()
    assert re.search(r"1/4\s+25%\s+00:00:30", text), repr(text)


def test_no_bar_off_a_terminal_or_quiet():
    for stream, quiet in ((io.StringIO(), False), (_Terminal(), True)):
        with progress_bar(4, "batch", stream=stream, quiet=quiet) as bar:
            bar.update(4)
        assert stream.getvalue() == "" and not bar.shown


def test_rigid_robots_are_chunks_of_their_own():
    """Points and discs go in runs of the chunk size; a rigid robot alone, in order."""
    from fluidplan.cli.console import _chunks

    def robot(name, kind=None):
        shape = None if kind is None else types.SimpleNamespace(kind=kind)
        return types.SimpleNamespace(name=name, shape=shape)

    robots = [robot("p1"), robot("p2"), robot("d1", "circle"), robot("r1", "rectangle"),
              robot("p3"), robot("r2", "polygon"), robot("r3", "polygon"), robot("p4")]
    parts = [[rb.name for rb in part] for part in _chunks(robots, 2)]
    assert parts == [["p1", "p2"], ["d1"], ["r1"], ["p3"], ["r2"], ["r3"], ["p4"]]
    parts = [[rb.name for rb in part] for part in _chunks(robots, 3)]
    assert parts == [["p1", "p2", "d1"], ["r1"], ["p3"], ["r2"], ["r3"], ["p4"]]
