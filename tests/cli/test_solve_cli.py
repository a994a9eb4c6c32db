"""fluidplan solve: outputs, JSON, errors and exit codes."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fluidplan.errors import ConvergenceError
from fluidplan.io.potential_npz import load_solution
from tests.cli.failures import (
    BAD_IMAGES,
    FLUIDPLAN,
    assert_untouched,
    bad_images,
    one_line_error,
    scenario,
    seed_outputs,
    write,
)
from tests.conftest import save_map


def test_solve_writes_a_valid_potential(cli, room_map, tmp_path):
    path, free = room_map
    out = tmp_path / "p.npz"
    r = cli("solve", path, "--goal", "35,20", "-o", out)
    assert r.code == 0, r.err
    assert "cells solved" in r.out and r.err == ""
    sol, meta = load_solution(out)
    pot = sol.point
    assert pot.phi.shape == free.shape
    assert np.isnan(pot.phi[3:5, 31:35]).all()           # the other region is not solved
    assert pot.phi[20, 35] == 0.0
    for key in ("map_sha256", "sources", "sinks", "source_model", "solver", "iterations",
                "residual", "seconds", "format_version"):
        assert key in meta
    assert meta["residual"] < 1e-10
    assert meta["source_model"] == "distributed"


def test_solve_json(cli, room_map, tmp_path):
    path, _ = room_map
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz", "--json",
            "--solver", "sor", "--tol", "1e-9")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["requested"] == "sor" and doc["residual"] < 1e-9
    assert doc["sinks"][0]["col"] == 35


def test_quiet_prints_nothing(cli, room_map, tmp_path):
    path, _ = room_map
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz", "-q")
    assert r.code == 0 and r.out == "" and r.err == ""


def test_point_model_needs_sources(cli, room_map, tmp_path):
    path, _ = room_map
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz",
            "--source-model", "point")
    assert r.code == 2
    assert "point model needs a source" in r.err
    assert not (tmp_path / "p.npz").exists()


def test_bad_goals(cli, room_map, tmp_path):
    path, _ = room_map
    for goal, text in (("0,0", "obstacle"), ("99,99", "off the map"), ("3", "X,Y"),
                       ("a,b", "numbers"), ("nan,3", "finite")):
        r = cli("solve", path, "--goal", goal, "-o", tmp_path / "p.npz")
        assert r.code == 2, goal
        assert text in r.err and "Traceback" not in r.err
        assert r.err.count("\n") == 1
    assert not (tmp_path / "p.npz").exists()


def test_missing_inputs(cli, tmp_path):
    r = cli("solve", tmp_path / "none.png", "--goal", "1,1", "-o", tmp_path / "p.npz")
    assert r.code == 2 and "not found" in r.err and "none.png" in r.err
    r = cli("solve", "-o", tmp_path / "p.npz")
    assert r.code == 2 and "MAP" in r.err


def test_refuses_to_overwrite_its_input(cli, room_map):
    path, _ = room_map
    before = path.read_bytes()
    r = cli("solve", path, "--goal", "35,20", "-o", path)
    assert r.code == 2 and "overwrite" in r.err
    assert path.read_bytes() == before


def test_memory_guard(cli, room_map, tmp_path):
    path, _ = room_map
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz", "--max-memory", "1K")
    assert r.code == 2 and "needs about" in r.err and "GiB" in r.err
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz", "--max-memory", "lots")
    assert r.code == 2 and "size like" in r.err


# -- failures --------------------------------------------------------------------------------

@pytest.mark.parametrize("case", BAD_IMAGES)
def test_bad_image_with_solve(cli, room, case):
    folder, png, _ = room
    img, text = bad_images(folder, png)[case]
    out = folder / "out"
    old = seed_outputs(out, ["potential.npz"])
    r = cli("solve", img, "--goal", "5,5", "-o", out / "potential.npz")
    one_line_error(r, 2, img.name, text)
    assert_untouched(out, old)


def test_ros_map_with_negative_resolution(cli, room):
    folder, png, _ = room
    ros = write(folder / "ros.yaml", "image: room.png\nresolution: -0.05\n"
                                     "origin: [0.0, 0.0, 0.0]\nnegate: 0\n")
    r = cli("solve", ros, "--goal", "1,1", "-o", folder / "p.npz")
    one_line_error(r, 2, "ros.yaml", "resolution")
    assert not (folder / "p.npz").exists()


def test_billion_cell_movingai_header_is_refused_before_the_body(cli, tmp_path):
    side = 31623                                 # side**2 = 1.0000e9 cells
    m = write(tmp_path / "huge.map", f"type octile\nheight {side}\nwidth {side}\nmap\n"
                                     + "." * 64 + "\n")
    r = cli("solve", m, "--goal", "1,1", "-o", tmp_path / "p.npz")
    one_line_error(r, 2, "huge.map", f"header says {side} rows of {side} cells")
    # and one that is larger than any map may be, with a body that would match
    m2 = write(tmp_path / "huger.map", "type octile\nheight 40000\nwidth 40000\nmap\n")
    r = cli("solve", m2, "--goal", "1,1", "-o", tmp_path / "p.npz")
    one_line_error(r, 2, "huger.map")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["huge.map", "huger.map"]


def test_billion_pixel_png_header_is_refused_without_decoding(cli, tmp_path):
    import struct
    import zlib

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data
                + struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    def png(w, h):
        return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0,
                                                                  0))
                + chunk(b"IDAT", zlib.compress(b"\0" * 64)) + chunk(b"IEND", b""))

    (tmp_path / "big.png").write_bytes(png(40000, 40000))
    r = cli("solve", tmp_path / "big.png", "--goal", "1,1", "-o", tmp_path / "p.npz")
    one_line_error(r, 2, "big.png", "40000 x 40000")
    (tmp_path / "1e9.png").write_bytes(png(31623, 31623))
    r = cli("solve", tmp_path / "1e9.png", "--goal", "1,1", "-o", tmp_path / "p.npz")
    one_line_error(r, 2, "1e9.png", "truncated")
    assert not (tmp_path / "p.npz").exists()


@pytest.mark.parametrize("goal,text", [("0,0", "on an obstacle"), ("20,5", "on an obstacle"),
                                       ("40,5", "off the map"), ("-1,5", "off the map"),
                                       ("5,1e9", "off the map")])
def test_goal_on_an_obstacle_or_off_the_map(cli, room, goal, text):
    folder, png, _ = room
    out = folder / "out"
    old = seed_outputs(out, ["potential.npz"])
    r = cli("solve", png, "--goal", goal, "-o", out / "potential.npz")
    one_line_error(r, 2, "room.png", "--goal", text)
    assert_untouched(out, old)
    scen = scenario(folder, f"goal: [{goal}]\nrobots: [{{name: a, start: [3, 3]}}]\n")
    r = cli("run", scen, "-o", out)
    one_line_error(r, 2, "s.yaml:3", "goal", text, f"[{float(goal.split(',')[0])}")
    assert_untouched(out, old)
    one_line_error(cli("check", scen), 2, "s.yaml:3", "goal", text)


def test_max_memory_refusal_gives_the_estimate(cli, room):
    from fluidplan.core.potential import estimate_solve_bytes

    folder, png, free = room
    out = folder / "out"
    old = seed_outputs(out, ["potential.npz"])
    region = int(free.sum()) - 8                      # every free cell but the pocket's 8
    need = estimate_solve_bytes(free.shape, region)
    limit = need - 1
    r = cli("solve", png, "--goal", "35,20", "-o", out / "potential.npz", "--max-memory",
            str(limit))
    line = one_line_error(r, 2, "room.png", "needs about", f"{need / 2**30:.3g} GiB",
                          f"{region:,} free cells", "--max-memory")
    assert re.search(r"limit is [0-9.e-]+ GiB", line)
    assert_untouched(out, old)
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")
    r = cli("run", scen, "-o", out, "--max-memory", "1K")
    one_line_error(r, 2, "room.png", "needs about", "cells alone", "--max-memory")
    assert_untouched(out, old)
    assert cli("solve", png, "--goal", "35,20", "-o", folder / "p.npz", "--max-memory",
               str(need)).code == 0
    r = cli("solve", png, "--goal", "35,20", "-o", folder / "p.npz", "--max-memory", "-3G")
    one_line_error(r, 2, "--max-memory", "'-3G'")


def test_huge_map_is_refused_by_its_size_before_labelling_regions(cli, tmp_path, monkeypatch):
    """A map whose cells alone exceed the limit is refused without labelling its regions."""
    from fluidplan.core.grid import OccupancyGrid

    free = np.ones((600, 800), bool)
    save_map(tmp_path / "big.png", free)

    def boom(self):
        raise AssertionError("regions labelled before the cheap memory bound")

    monkeypatch.setattr(OccupancyGrid, "regions", property(boom))
    r = cli("solve", tmp_path / "big.png", "--goal", "5,5", "-o", tmp_path / "p.npz",
            "--max-memory", "1M")
    one_line_error(r, 2, "big.png", "800 x 600 cells alone")


def _no_convergence(*args, **kwargs):
    raise ConvergenceError("the potential did not converge", residual=3.25e-4, tol=1e-10,
                           solver="multigrid then direct")


def test_solver_that_cannot_converge_is_exit_4(cli, room, monkeypatch):
    import fluidplan.core.solvers as solvers

    folder, png, _ = room
    monkeypatch.setattr(solvers, "solve_system", _no_convergence)
    out = folder / "out"
    old = seed_outputs(out)
    r = cli("solve", png, "--goal", "35,20", "-o", out / "potential.npz")
    one_line_error(r, 4, "room.png", "did not converge", "residual 3.250e-04",
                   "tolerance 1.0e-10", "multigrid then direct")
    assert_untouched(out, old)
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")
    one_line_error(cli("run", scen, "-o", out), 4, "room.png", "residual 3.250e-04")
    assert_untouched(out, old)
    one_line_error(cli("run", scen, "-o", folder / "fresh"), 4, "residual")
    assert not (folder / "fresh").exists()


@pytest.mark.parametrize("exc,code,text", [(KeyboardInterrupt, 130, "interrupted (SIGINT)"),
                                           ("terminated", 143, "terminated (SIGTERM)")])
def test_interrupt_while_writing_the_potential(cli, room, monkeypatch, exc, code, text):
    """An interrupt in the middle of writing leaves the old file and no temporary."""
    import fluidplan.io.potential_npz as store
    from fluidplan.cli.main import Terminated
    from fluidplan.io.atomic import live_temporaries

    exc = Terminated if exc == "terminated" else exc
    folder, png, _ = room
    out = folder / "out"
    old = seed_outputs(out, ["potential.npz"])
    seen = []

    def half_write(fh, **arrays):
        fh.write(b"PK\x03\x04 half a zip")
        seen.extend(live_temporaries())
        raise exc()

    monkeypatch.setattr(store.np, "savez", half_write)
    r = cli("solve", png, "--goal", "35,20", "-o", out / "potential.npz")
    one_line_error(r, code, text)
    assert len(seen) == 1 and Path(seen[0]).parent == out and not Path(seen[0]).exists()
    assert_untouched(out, old)
    assert live_temporaries() == set()


@pytest.fixture(scope="module")
def maze2048(tmp_path_factory):
    from fluidplan.gallery import maze

    folder = tmp_path_factory.mktemp("maze2048")
    free = maze(2048, 2048, corridor=3)
    save_map(folder / "maze.png", free)
    rows, cols = np.nonzero(free)
    return folder / "maze.png", (int(cols[0]), int(rows[0]))


def _rss_kib(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
    except OSError:
        pass
    return 0


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc for the RSS")
@pytest.mark.parametrize("sig,code,text", [(signal.SIGINT, 130, "interrupted (SIGINT)"),
                                           (signal.SIGTERM, 143, "terminated (SIGTERM)")])
def test_interrupted_2048_solve(maze2048, tmp_path, sig, code, text):
    """SIGINT/SIGTERM while solving a 2048^2 maze: 130/143, one line, nothing at the target.

    The signal is sent once the solve is under way -- the process has grown past
    the map it loaded (a 2048^2 map is ~100 MB of RSS with Python; the solve
    reaches ~1.1 GB) -- rather than after a fixed sleep.
    """
    png, (gx, gy) = maze2048
    out = tmp_path / "out"
    old = seed_outputs(out, ["potential.npz"])
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    proc = subprocess.Popen([str(FLUIDPLAN), "solve", str(png), "--goal", f"{gx},{gy}", "-o",
                             str(out / "potential.npz")], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, env=env)
    try:
        deadline = time.monotonic() + 120          # a guard against hanging, not a claim
        while _rss_kib(proc.pid) < 350_000:
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "the solve never got under way"
            time.sleep(0.02)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    err = stderr.decode()
    assert proc.returncode == code, err
    assert err.count("\n") == 1 and text in err and "Traceback" not in err, err
    assert stdout == b""
    assert_untouched(out, old)
