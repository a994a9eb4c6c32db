"""The command group: internal errors and usage errors, each one line."""

from __future__ import annotations

import pytest

from tests.cli.failures import (
    assert_untouched,
    one_line_error,
    scenario,
    seed_outputs,
)


def test_internal_error_is_exit_1_with_a_hint(cli, room, monkeypatch):
    import fluidplan.overlay as overlay

    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")

    def bug(*a, **k):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(overlay, "render_overlay", bug)
    out = folder / "out"
    old = seed_outputs(out)
    r = cli("run", scen, "-o", out)
    assert r.code == 1 and "Traceback" not in r.err
    assert r.err.splitlines() == ["fluidplan: internal error: ZeroDivisionError: a bug",
                                  "fluidplan: this is a bug; run again with --debug for the "
                                  "traceback"]
    assert_untouched(out, old)
    r = cli("--debug", "run", scen, "-o", out)
    assert r.code == 1 and "Traceback" in r.err and "ZeroDivisionError" in r.err
    assert_untouched(out, old)


def test_usage_errors_are_one_line(cli, room):
    folder, png, _ = room
    for args, text in ((("solve", "--frobnicate"), "--frobnicate"),
                       (("bogus",), "No such command 'bogus'"),
                       (("plan", "--reuse"), "'--reuse' requires an argument"),
                       (("solve", png, "--goal", "35,20", "--tol", "5"), "--tol"),
                       (("solve", png, "--goal", "35,20", "--solver", "magic"), "'magic'"),
                       (("plan", "--reuse", "p.npz", "--method", "teleport"), "'teleport'")):
        one_line_error(cli(*args), 2, text, "--help")


# -- issue 14: every message one line, escaped, bounded ------------------------------------------

def test_one_line_escapes_and_bounds():
    from fluidplan.cli.console import MESSAGE_LIMIT, one_line

    assert one_line("a\nb\r\tc\x00d\x1b[31m\u202e\u2028é") == \
        "a\\nb\\r\\tc\\x00d\\x1b[31m\\u202e\\u2028é"
    long = "x" * 300 + "MIDDLE" + "y" * 3000 + "END"
    got = one_line(long)
    assert len(got) <= MESSAGE_LIMIT and got.startswith("x" * 100) and got.endswith("yEND")
    assert "characters ...]" in got
    assert one_line("plain", None) == "plain"


FORGED = [
    ("newline", "a\nfluidplan: error: forged.yaml", "a\\nfluidplan: error: forged.yaml"),
    ("escape", "\x1b]0;pwned\x07.yaml", "\\x1b]0;pwned\\x07.yaml"),
    ("bidi", "gnp.\u202eyaml", "gnp.\\u202eyaml"),
    ("long", "d/" * 2000 + "s.yaml", "[... "),
]


@pytest.mark.parametrize("case,name,shown", FORGED)
def test_a_hostile_file_name_gives_one_escaped_bounded_line(cli, tmp_path, case, name, shown):
    from fluidplan.cli.console import MESSAGE_LIMIT

    for args in (("check", tmp_path / name), ("run", tmp_path / name, "-o", tmp_path / "o"),
                 ("solve", tmp_path / name, "--goal", "1,1", "-o", tmp_path / "p.npz"),
                 ("plan", "--reuse", tmp_path / name, "--start", "1,1", "-o", tmp_path / "o")):
        r = cli(*args)
        line = one_line_error(r, 2, shown)
        assert "\x1b" not in r.err and "\u202e" not in r.err
        assert len(line) <= MESSAGE_LIMIT + 40


def test_a_header_full_of_nuls_and_kilobytes_is_one_short_line(cli, room, room_potential):
    from fluidplan.cli.console import MESSAGE_LIMIT

    folder, _, _ = room
    (folder / "env.csv").write_bytes(b"\x00".join(b"VAR%d=%s" % (i, b"v" * 40)
                                                  for i in range(100)) + b"\n1,2\n")
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "env.csv", "-o",
            folder / "o")
    line = one_line_error(r, 2, "env.csv")
    assert len(line) <= MESSAGE_LIMIT and "\x00" not in line


def test_usage_errors_and_warnings_are_escaped_too(cli, room, room_potential):
    folder, _, _ = room
    r = cli("plan", "--reuse", room_potential, "--start", "1\n2\x1b", "-o", folder / "o")
    one_line_error(r, 2, "--start", "\\x1b")
    bad = folder / "w\nfluidplan: error: forged.csv"
    bad.write_text("path_id,step,x,y,theta,col,row,phi,speed,time\n"
                   "p,0,20,5,0,20,5,1,1,0\np,1,30,5,0,30,5,1,1,1\n")    # col 20: a wall
    r = cli("render", room_potential, "--paths", bad, "-o", folder / "r.png")
    assert r.code == 0 and r.err.count("\n") == 1 and "w\\nfluidplan" in r.err, r.err


# -- issue 14: signals -----------------------------------------------------------------------

def _blocked_plan(pot, out, pipe, *extra):
    """``plan`` into ``out`` whose overlay is a FIFO nobody reads: the process stops at its
    commit (the open of the FIFO waits for a reader, as with any Unix tool) with paths.csv
    and summary.csv staged as temporaries in ``out``.  Returns it once they are there."""
    import subprocess
    import time

    from tests.cli.failures import FLUIDPLAN, default_signals, temporaries

    proc = subprocess.Popen([str(FLUIDPLAN), "plan", "--reuse", str(pot), "--start", "3,3",
                             "-o", str(out), "--overlay", str(pipe), "-q", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            preexec_fn=default_signals)
    while len(temporaries(out)) < 2:              # what we wait for, not a time
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    return proc


@pytest.mark.parametrize("name", ["SIGHUP", "SIGUSR1", "SIGUSR2", "SIGALRM", "SIGQUIT",
                                  "SIGTERM", "SIGINT"])
def test_a_terminating_signal_leaves_no_temporary(room, room_potential, name):
    """Every catchable signal whose default would end the process: 128 + its number, one
    line, every temporary removed and the earlier outputs untouched."""
    import signal

    from tests.cli.failures import fifo, temporaries

    folder, _, _ = room
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    proc = _blocked_plan(room_potential, out, fifo(folder / "pipe"))
    sig = getattr(signal, name)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate()
    assert proc.returncode == 128 + sig, stderr
    text = "interrupted (SIGINT)" if name == "SIGINT" else f"terminated ({name})"
    assert stderr.decode().count("\n") == 1 and text in stderr.decode(), stderr
    assert temporaries(out) == []
    assert_untouched(out, old)


def test_temporaries_of_a_killed_run_are_removed_by_the_next_run_into_that_folder(
        room, room_potential, cli):
    """SIGKILL cannot be caught: its temporaries stay, named after the run's process.  The
    next run writing into the folder removes them once that process is gone -- and never
    those of a run still in progress."""
    import signal

    from tests.cli.failures import fifo, temporaries

    folder, _, _ = room
    out = folder / "out"
    killed = _blocked_plan(room_potential, out, fifo(folder / "pipe"))
    left = temporaries(out)
    killed.send_signal(signal.SIGKILL)
    killed.communicate()
    assert temporaries(out) == left and all(f"-{killed.pid}-" in n for n in left)
    alive = _blocked_plan(room_potential, out, folder / "pipe")
    mine = sorted(set(temporaries(out)) - set(left))
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", out, "-q")
    assert r.code == 0, r.err
    assert temporaries(out) == mine                 # the killed run's gone, the live kept
    alive.send_signal(signal.SIGTERM)
    alive.communicate()
    assert temporaries(out) == []
