"""fluidplan solve: outputs, JSON, errors and exit codes."""

from __future__ import annotations

import json
import os
import re
import signal
import stat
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
    FifoReader,
    assert_same,
    assert_untouched,
    bad_images,
    default_signals,
    device,
    endless,
    fifo,
    is_kind,
    no_temporaries,
    one_line_error,
    scenario,
    scenario_with_inputs,
    seed_outputs,
    snapshot,
    unix_socket,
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
                            stderr=subprocess.PIPE, env=env, preexec_fn=default_signals)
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


# -- issue 14: inputs reached indirectly, special files, endless inputs --------------------------

def _indirect_cases(f: dict[str, Path], folder: Path) -> dict[str, tuple[tuple, str, str]]:
    """solve arguments whose -o is an input solve reads, though the command line does not
    name it: (args, the file named in the message, what the message says it is)."""
    (folder / "hard.npz").hardlink_to(f["pgm"])
    (folder / "link.npz").symlink_to(f["starts"].name)
    return {
        "ros-image": ((f["ros"], "--goal", "17.75,4.75", "-o", f["pgm"]), "room.pgm",
                      "the map image of"),
        "scenario-starts": (("-s", f["scenario"], "-o", f["starts"]), "st.csv",
                            "the start list of"),
        "scenario-map": (("-s", f["scenario"], "-o", f["map"]), "room.png", "the map"),
        "scenario-ros-image": (("-s", f["ros_scenario"], "-o", f["pgm"]), "room.pgm",
                               "the map image of"),
        "scenario-ros-yaml": (("-s", f["ros_scenario"], "-o", f["ros"]), "ros.yaml", "the map"),
        "hard-link-of-image": ((f["ros"], "--goal", "17.75,4.75", "-o", folder / "hard.npz"),
                               "hard.npz", "the map image of"),
        "symlink-to-starts": (("-s", f["scenario"], "-o", folder / "link.npz"), "link.npz",
                              "the start list of"),
        "dotted-path": (("-s", f["scenario"], "-o", folder / "x" / ".." / "st.csv"), "st.csv",
                        "the start list of"),
        "map-and-scenario": ((f["map"], "-s", f["scenario"], "-o", f["map"]), "room.png",
                             "the map"),
    }


INDIRECT_SOLVE = ("ros-image", "scenario-starts", "scenario-map", "scenario-ros-image",
                  "scenario-ros-yaml", "hard-link-of-image", "symlink-to-starts", "dotted-path",
                  "map-and-scenario")


@pytest.mark.parametrize("case", INDIRECT_SOLVE)
def test_solve_never_overwrites_an_input_reached_indirectly(cli, room, case):
    folder, png, _ = room
    f = scenario_with_inputs(folder, png)
    args, named, what = _indirect_cases(f, folder)[case]
    before = snapshot(f.values())
    (folder / "x").mkdir()
    r = cli("solve", *args)
    one_line_error(r, 2, named, "output would overwrite an input file", what)
    assert_same(before)
    no_temporaries(folder)


def test_special_files_as_the_potential_are_written_through_or_refused(cli, room):
    """-o a null device, a FIFO (with a reader), a link to either: written through, the
    node left as it was; a socket, a block device, another character device: refused."""
    folder, png, _ = room
    null = device(folder / "null", 1, 3)
    full = device(folder / "full", 1, 7)
    other = device(folder / "local", 240, 0)
    block = device(folder / "disk", 240, 0, block=True)
    sock = unix_socket(folder / "sock")
    (folder / "to-null.npz").symlink_to("null")
    goal = ("--goal", "35,20", "-q")
    for target in (null, folder / "to-null.npz"):
        r = cli("solve", png, *goal, "-o", target)
        assert r.code == 0, r.err
        assert is_kind(null, stat.S_ISCHR) and is_kind(folder / "to-null.npz", stat.S_ISLNK)
    pipe = fifo(folder / "pipe")
    reader = FifoReader(pipe)
    reader.start()
    r = cli("solve", png, *goal, "-o", pipe)
    reader.join()
    assert r.code == 0, r.err
    assert is_kind(pipe, stat.S_ISFIFO)
    assert load_solution(_save_bytes(folder / "got.npz", reader.data))[0].grid.shape == (30, 40)
    one_line_error(cli("solve", png, *goal, "-o", full), 2, "full", "No space left")
    assert is_kind(full, stat.S_ISCHR)
    for target, text in ((other, "character device"), (block, "block device"),
                         (sock, "socket")):
        one_line_error(cli("solve", png, *goal, "-o", target), 2, target.name, text)
    assert is_kind(other, stat.S_ISCHR) and is_kind(block, stat.S_ISBLK)
    assert is_kind(sock, stat.S_ISSOCK)
    no_temporaries(folder)


def _save_bytes(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


def test_a_symlink_as_output_keeps_the_link_and_replaces_its_file(cli, room):
    folder, png, _ = room
    (folder / "real.npz").write_bytes(b"old")
    (folder / "link.npz").symlink_to("real.npz")
    (folder / "dangling.npz").symlink_to("new" + os.sep + "made.npz")
    for link in ("link.npz", "dangling.npz"):
        r = cli("solve", png, "--goal", "35,20", "-q", "-o", folder / link)
        assert r.code == 0, r.err
        assert is_kind(folder / link, stat.S_ISLNK)
    assert load_solution(folder / "real.npz")[0].grid.shape == (30, 40)
    assert load_solution(folder / "new" / "made.npz")[0].grid.shape == (30, 40)


@pytest.mark.parametrize("what,kind", [
    ("image", "fifo"), ("image", "zero"), ("movingai", "fifo"), ("movingai", "zero"),
    ("ros", "fifo"), ("ros", "zero"), ("ros", f"sparse:{(1 << 20) + 1}"),
    ("ros-image", "fifo"), ("ros-image", "zero"), ("ros-image", f"sparse:{(4 << 30) + 1}")])
def test_endless_maps_are_refused_unread(cli, room, what, kind):
    """A map (image, MovingAI, ROS YAML, or the image a ROS YAML names) that is a FIFO, a
    device or larger than its cap: exit 2 naming it; nothing blocks, nothing is written."""
    folder, _, _ = room
    name = {"image": "m.png", "movingai": "m.map", "ros": "m.yaml", "ros-image": "m.pgm"}[what]
    path, text = endless(folder, kind, name)
    arg = path
    if what == "ros-image":
        arg = write(folder / "r.yaml", "image: m.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n")
    out = folder / "out"
    old = seed_outputs(out, ["potential.npz"])
    r = cli("solve", arg, "--goal", "1,1", "-o", out / "potential.npz")
    one_line_error(r, 2, name, text)
    assert_untouched(out, old)


def _limited(limit_bytes: int):
    def set_limit():
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (limit_bytes, resource.RLIM_INFINITY))
    return set_limit


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="RLIMIT_AS as Linux has it")
@pytest.mark.parametrize("limit,solver,text", [
    (200 * 2**20, "auto", "the address-space limit (ulimit -v) is 200 MiB; fluidplan needs at "
                          "least 512 MiB"),
    (2**30, "direct", "but the limit is"),
])
def test_an_address_space_limit_is_a_clean_refusal(tmp_path, limit, solver, text):
    """Under ``ulimit -v`` a solve is refused by the guard (which sees the limit, and that
    the sparse LU maps far more than it touches), never a crash: OpenBLAS loops or exits in
    its loader under a tiny limit, SuperLU segfaults past one."""
    from fluidplan.gallery import maze

    free = maze(512, 512, corridor=3)
    save_map(tmp_path / "m.png", free)
    rows, cols = np.nonzero(free)
    out = tmp_path / "out"
    proc = subprocess.run([str(FLUIDPLAN), "solve", str(tmp_path / "m.png"), "--goal",
                           f"{cols[0]},{rows[0]}", "--solver", solver, "-o",
                           str(out / "p.npz")], capture_output=True, text=True,
                          preexec_fn=_limited(limit))
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and text in proc.stderr, proc.stderr
    if solver == "direct":
        assert "address-space limit (ulimit -v)" in proc.stderr
    assert not out.exists()


def test_a_failed_solve_leaves_no_folder_it_created(cli, room, monkeypatch):
    import fluidplan.io.potential_npz as store

    folder, png, _ = room

    def half_write(fh, **arrays):
        fh.write(b"PK\x03\x04 half a zip")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(store.np, "savez", half_write)
    r = cli("solve", png, "--goal", "35,20", "-o", folder / "a" / "b" / "p.npz")
    one_line_error(r, 2, "p.npz", "No space left on device")
    assert not (folder / "a").exists()


@pytest.mark.parametrize("size", ["inf", "nan", "nanG", "1e400G", "-1G", "0", "0G", "1e-9",
                                  "\uff11G", "\u0664G", "4_0G", "G", "", "1e31", "2P", "4GiBB",
                                  "0x10G", "5iB"])
def test_max_memory_values_that_are_not_sizes(cli, room, size):
    folder, png, _ = room
    r = cli("solve", png, "--goal", "35,20", "-o", folder / "p.npz", "--max-memory", size)
    one_line_error(r, 2, "--max-memory", "is not a size")
    assert not (folder / "p.npz").exists()


@pytest.mark.parametrize("size", ["4G", "4GiB", "500m", "1.5G", "1e3M", "4 G", "3T"])
def test_max_memory_values_that_are(cli, room, size):
    folder, png, _ = room
    assert cli("solve", png, "--goal", "35,20", "-o", folder / "p.npz", "--max-memory", size,
               "-q").code == 0


def test_names_longer_than_the_file_system_allows(cli, room, room_potential):
    """A component over 255 bytes, or a path over PATH_MAX: exit 2 naming it, as input or
    output, never an OSError escaping as a bug.  An output name close to 255 bytes still
    gets its temporary (whose name repeats only a part of it)."""
    folder, png, _ = room
    long = "n" * 300
    for args in (("solve", png, "--goal", "35,20", "-o", folder / f"{long}.npz"),
                 ("solve", folder / f"{long}.png", "--goal", "35,20", "-o", folder / "p.npz"),
                 ("plan", "--reuse", folder / f"{long}.npz", "--start", "3,3", "-o",
                  folder / "o"),
                 ("plan", "--reuse", room_potential, "--starts", folder / f"{long}.csv", "-o",
                  folder / "o"),
                 ("check", folder / ("d/" * 3000 + "s.yaml"))):
        one_line_error(cli(*args), 2, "File name too long")
    scen = scenario(folder, f"goal: [35, 20]\nrobots: [{{name: a, start: [3, 3]}}]\n"
                            f"starts: {long}.csv\n")
    one_line_error(cli("check", scen), 2, "File name too long")
    edge = "e" * 250 + ".npz"
    assert cli("solve", png, "--goal", "35,20", "-o", folder / edge, "-q").code == 0
    assert (folder / edge).exists()


@pytest.mark.parametrize("key", ["map", "starts"])
def test_a_nul_in_a_scenario_path(cli, room, key):
    folder, _, _ = room
    body = 'map: "room\\0.png"\n' if key == "map" else 'starts: "st\\0.csv"\n'
    scen = write(folder / "s.yaml", "version: 1\n" + ("map: room.png\n" if key == "starts"
                                                      else "") + body + "goal: [35, 20]\n")
    one_line_error(cli("check", scen), 2, "s.yaml:2" if key == "map" else "s.yaml:3",
                   f"{key}: a file name must not hold control characters (U+0000)")


def test_results_to_a_full_stdout_write_nothing(room, tmp_path):
    """stdout on a full device: exit 2, one line, and the potential is not written (the
    summary goes out before the file is committed).  A reader that goes away early (a pipe
    into head) is not an error: the file is written."""
    folder, png, _ = room
    full = device(folder / "full", 1, 7)
    out = folder / "p.npz"
    with open(full, "wb") as stdout:
        proc = subprocess.run([str(FLUIDPLAN), "solve", str(png), "--goal", "35,20", "-o",
                               str(out)], stdout=stdout, stderr=subprocess.PIPE, text=True)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1
    assert "cannot write the results to standard output: No space left" in proc.stderr
    assert not out.exists() and list(folder.glob(".*.tmp")) == []
    with open(full, "wb") as stdout:
        proc = subprocess.run([str(FLUIDPLAN), "solve", str(png), "--goal", "35,20", "-o",
                               str(out), "--json"], stdout=stdout, stderr=subprocess.PIPE)
    assert proc.returncode == 2 and not out.exists()
    proc = subprocess.Popen([str(FLUIDPLAN), "solve", str(png), "--goal", "35,20", "-o",
                             str(out), "--json"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE)
    proc.stdout.close()                          # the reader is gone before a byte is read
    assert proc.wait() == 0 and proc.stderr.read() == b""
    assert load_solution(out)[0].grid.shape == (30, 40)


@pytest.mark.parametrize("message,code,text", [
    ("libfoo.so: failed to map segment from shared object", 2, "not enough memory"),
    ("libfoo.so: cannot allocate memory", 2, "raise the address-space limit"),
    ("No module named 'scipy'", 1, "is fluidplan installed?"),
])
def test_an_import_that_fails_under_memory_pressure_is_not_a_bug(cli, monkeypatch, message,
                                                                 code, text):
    import importlib

    real = importlib.import_module

    def failing(name, *a, **k):
        if name.endswith(".solve"):
            raise ImportError(message, name="scipy.sparse")
        return real(name, *a, **k)

    monkeypatch.setattr(importlib, "import_module", failing)
    r = cli("solve", "x.png", "--goal", "1,1")
    assert r.code == code and text in r.err and "Traceback" not in r.err, r.err
    assert r.err.count("\n") == 1


def test_an_os_error_from_the_file_system_is_exit_2_naming_the_file(cli, room, monkeypatch):
    import errno

    import fluidplan.io.maps as maps

    def broken(*a, **k):
        raise OSError(errno.EIO, "Input/output error", "/mnt/flaky/room.png")

    folder, png, _ = room
    monkeypatch.setattr(maps, "_load_image", broken)
    r = cli("solve", png, "--goal", "35,20", "-o", folder / "p.npz")
    one_line_error(r, 2, "/mnt/flaky/room.png: Input/output error")


def test_a_tolerance_below_the_float64_floor_is_met_as_far_as_it_can_be_and_said(cli, room):
    """--tol 1e-300: the solve stops at the rounding floor (exit 0: SPEC's exit 4 is for a
    solve no solver of the chain brought to the tolerance *or* the floor) and says so."""
    folder, png, _ = room
    r = cli("solve", png, "--goal", "35,20", "--tol", "1e-300", "-o", folder / "p.npz")
    assert r.code == 0, r.err
    warning = r.err.strip()
    assert r.err.count("\n") == 1 and warning.startswith("fluidplan: warning: the potential:")
    assert "float64 rounding floor" in warning and "requested tolerance 1.0e-300" in warning
    r = cli("solve", png, "--goal", "35,20", "--tol", "1e-300", "-o", folder / "p.npz",
            "--json")
    assert r.code == 0 and json.loads(r.out)["warnings"] == [warning.split("warning: ")[1]]
    r = cli("solve", png, "--goal", "35,20", "--tol", "1e-300", "-o", folder / "p.npz", "-q")
    assert r.code == 0 and r.err == ""
    r = cli("solve", png, "--goal", "35,20", "-o", folder / "p.npz")
    assert r.code == 0 and r.err == ""                 # a request met: nothing to say


def test_a_fallback_solver_is_said(cli, room, monkeypatch):
    """--solver sor that misses falls back to multigrid: exit 0, and stderr says which
    solver was asked, how far it got, and which one reached the tolerance."""
    import fluidplan.core.solvers.dispatch as dispatch
    from fluidplan.core.solvers.interface import SolveResult

    def sor_that_misses(graph, f, options, *, callback=None):
        return SolveResult(x=np.zeros_like(f), iterations=7)

    monkeypatch.setitem(dispatch.SOLVERS, "sor", sor_that_misses)
    folder, png, _ = room
    r = cli("solve", png, "--goal", "35,20", "--solver", "sor", "-o", folder / "p.npz")
    assert r.code == 0, r.err
    assert r.err.count("\n") == 1
    assert "solver 'sor' missed the tolerance (relative residual 1.0e+00 after 7 " \
           "iterations); the fallback 'multigrid' reached it" in r.err
    scen = scenario(folder, "goal: [35, 20]\nsolver: {method: sor}\n"
                            "robots: [{name: a, start: [3, 3]}]\n")
    r = cli("run", scen, "-o", folder / "out")
    assert r.code == 0 and "the fallback 'multigrid' reached it" in r.err, r.err


def _frames_and_exif(folder: Path, png: Path) -> dict[str, tuple[Path, str]]:
    from PIL import Image

    room = Image.open(png).convert("L")
    cases = {}
    for orientation in (3, 6, 8, 2):
        exif = Image.Exif()
        exif[0x0112] = orientation
        path = folder / f"o{orientation}.png"
        room.save(path, exif=exif)
        cases[f"exif-{orientation}"] = (path, f"EXIF orientation {orientation}")
    upright = Image.Exif()
    upright[0x0112] = 1
    room.save(folder / "o1.png", exif=upright)
    for fmt in ("gif", "tiff", "png"):
        path = folder / f"anim.{fmt}"
        room.save(path, save_all=True, append_images=[room.rotate(180)])
        cases[f"frames-{fmt}"] = (path, "holds 2 frames")
    return cases


@pytest.mark.parametrize("case", ["exif-3", "exif-6", "exif-8", "exif-2", "frames-gif",
                                  "frames-tiff", "frames-png"])
def test_images_a_viewer_and_map_server_read_differently_are_refused(cli, room, case):
    folder, png, _ = room
    path, text = _frames_and_exif(folder, png)[case]
    r = cli("solve", path, "--goal", "35,20", "-o", folder / "p.npz")
    one_line_error(r, 2, path.name, text)
    assert not (folder / "p.npz").exists()
    assert cli("solve", folder / "o1.png", "--goal", "35,20", "-o", folder / "p.npz",
               "-q").code == 0                      # orientation 1 is upright: read


def test_max_memory_counts_what_further_goals_keep(cli, room):
    """A limit that holds one goal's solve refuses the same solve for three goals: each
    further goal keeps its own float64 potential, one per cell of the map."""
    from fluidplan.core.potential import estimate_solve_bytes

    folder, png, free = room
    region = int(free.sum()) - 8
    one = estimate_solve_bytes(free.shape, region)
    kept = 2 * 8 * free.size                           # two further goals, points only
    goals = ("--goal", "35,20", "--goal", "10,5", "--goal", "30,25")
    r = cli("solve", png, *goals, "-o", folder / "p.npz", "--max-memory", str(one + kept - 1))
    line = one_line_error(r, 2, "room.png", "needs about",
                          f"{(one + kept) / 2**30:.3g} GiB", "further goals keep")
    assert not (folder / "p.npz").exists(), line
    assert cli("solve", png, *goals, "-o", folder / "p.npz", "--max-memory",
               str(one + kept)).code == 0
