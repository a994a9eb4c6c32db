"""Reliability (issue 7): every failure is one clear line and a documented exit code.

Each case is asserted for

* the exit code (SPEC.md: 0, 2, 3, 4, 1; 130/143 on SIGINT/SIGTERM);
* the message: exactly one line on stderr, no traceback, naming the file and,
  where it applies, the line, key or value;
* the files left behind: no output, no stray temporary (``.*.tmp``) in the
  output folder, and outputs of an earlier run untouched.

The closing note of issue 7 lists these cases and their results.
"""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fluidplan.errors import ConvergenceError
from fluidplan.io.potential_npz import phi_digest
from tests.conftest import save_map
from tests.helpers import check_path

FLUIDPLAN = Path(sys.executable).with_name("fluidplan")
RUN_OUTPUTS = ("potential.npz", "paths.csv", "summary.csv", "overlay.png")


# -- helpers ---------------------------------------------------------------------------------

def one_line_error(r, code: int, *needles: str) -> str:
    """Assert exit ``code`` and one message line holding every needle; returns the line."""
    assert r.code == code, (r.code, r.err)
    assert "Traceback" not in r.err and "Traceback" not in r.out
    assert r.err.endswith("\n") and r.err.count("\n") == 1, repr(r.err)
    for n in needles:
        assert n in r.err, (n, r.err)
    return r.err.strip()


def seed_outputs(folder: Path, names=RUN_OUTPUTS) -> dict[str, bytes]:
    """Outputs of an earlier run, which a failed run must leave byte for byte."""
    folder.mkdir(parents=True, exist_ok=True)
    old = {}
    for n in names:
        old[n] = f"earlier {n}\n".encode()
        (folder / n).write_bytes(old[n])
    return old


def assert_untouched(folder: Path, old: dict[str, bytes]) -> None:
    now = {p.name: p.read_bytes() for p in folder.iterdir()}
    assert now == old, sorted(now)


def no_temporaries(*folders: Path) -> None:
    for f in folders:
        if f.is_dir():
            stray = [p.name for p in f.iterdir() if p.name.startswith(".")
                     and p.name.endswith(".tmp")]
            assert stray == [], stray


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


@pytest.fixture()
def room(room_map):
    """The 40 x 30 room of conftest: a door at column 20, a closed pocket (rows 3-4)."""
    path, free = room_map
    return path.parent, path, free


def scenario(folder: Path, body: str, name: str = "s.yaml") -> Path:
    return write(folder / name, "version: 1\nmap: room.png\n" + body)


@pytest.fixture()
def potential(cli, room):
    folder, path, free = room
    pot = folder / "pot.npz"
    r = cli("solve", path, "--goal", "35,20", "-o", pot, "-q")
    assert r.code == 0, r.err
    return pot


# -- images and maps ---------------------------------------------------------------------------

def _bad_images(folder: Path, room_png: Path) -> dict[str, tuple[Path, str]]:
    data = room_png.read_bytes()
    (folder / "empty.png").write_bytes(b"")
    (folder / "corrupt.png").write_bytes(data[: len(data) // 2])
    (folder / "notimage.png").write_bytes(b"this is not an image\n" * 20)
    (folder / "afolder.png").mkdir()
    Image.fromarray(np.zeros((30, 40), np.uint8)).save(folder / "black.png")
    return {
        "missing": (folder / "none.png", "not found"),
        "empty": (folder / "empty.png", "empty"),
        "corrupt": (folder / "corrupt.png", "corrupt or truncated"),
        "not-an-image": (folder / "notimage.png", "not an image"),
        "a-folder": (folder / "afolder.png", "directory"),
        "all-obstacle": (folder / "black.png", "no free cell"),
    }


BAD_IMAGES = ("missing", "empty", "corrupt", "not-an-image", "a-folder", "all-obstacle")


@pytest.mark.parametrize("case", BAD_IMAGES)
def test_bad_image_with_solve(cli, room, case):
    folder, png, _ = room
    img, text = _bad_images(folder, png)[case]
    out = folder / "out"
    old = seed_outputs(out, ["potential.npz"])
    r = cli("solve", img, "--goal", "5,5", "-o", out / "potential.npz")
    one_line_error(r, 2, img.name, text)
    assert_untouched(out, old)


@pytest.mark.parametrize("case", BAD_IMAGES)
def test_bad_image_in_a_scenario(cli, room, case):
    folder, png, _ = room
    img, text = _bad_images(folder, png)[case]
    scen = write(folder / "s.yaml", f"version: 1\nmap: {img.name}\ngoal: [5, 5]\n"
                                    "robots: [{name: a, start: [3, 3]}]\n")
    for cmd in ("run", "check"):
        out = folder / f"out-{cmd}"
        old = seed_outputs(out)
        r = cli(cmd, scen, "-o", out) if cmd == "run" else cli(cmd, scen)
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


# -- goals ------------------------------------------------------------------------------------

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


def test_sink_in_sinks_list_on_an_obstacle_names_its_index(cli, room):
    folder, _, _ = room
    scen = scenario(folder, "sinks:\n  - {at: [35, 20]}\n  - {at: [20, 3], rate: 1}\n")
    one_line_error(cli("check", scen), 2, "s.yaml:5", "sinks[1].at", "obstacle")


# -- scenario YAML ------------------------------------------------------------------------------

YAML_SYNTAX = [
    ("goal: [35, 20\nrobots: []\n", 4, "expected ',' or ']'"),
    ("goal: [35, 20]\n  robots: []\n", 4, "expected <block end>"),
    ("goal: [35, 20]\n\trobots: []\n", 4, "'\\t'"),
    ("goal: {at: [35, 20]\n", 4, "syntax error"),
    ("goal: [35, 20]\nrobots:\n  - {name: a, start: [3, 3]}\n  - name: 'b\n", 7,
     "while scanning a quoted scalar on line 6"),
    ("goal: [35, 20]\ngoal: [3, 3]\n", 4, "duplicate key 'goal' (first on line 3)"),
    ("goal: *anchor\n", 3, "syntax error"),
]


@pytest.mark.parametrize("body,line,text", YAML_SYNTAX)
def test_yaml_syntax_errors_give_the_line(cli, room, body, line, text):
    folder, _, _ = room
    scen = scenario(folder, body)
    out = folder / "out"
    old = seed_outputs(out)
    for args in (("check", scen), ("run", scen, "-o", out)):
        one_line_error(cli(*args), 2, f"s.yaml:{line}", text)
    assert_untouched(out, old)


def test_hostile_yaml_is_refused_quickly(cli, room):
    """Deep nesting, a "billion laughs" of aliases, a NUL byte: exit 2, one line each."""
    folder, _, _ = room
    deep = scenario(folder, "goal: " + "[" * 3000 + "]" * 3000 + "\n", "deep.yaml")
    one_line_error(cli("check", deep), 2, "deep.yaml", "nested too deeply")
    laughs = "".join(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]\n"
                     for i in range(1, 10))
    bomb = write(folder / "bomb.yaml", "l0: &l0 [lol]\n" + laughs + "version: 1\n")
    one_line_error(cli("check", bomb), 2, "bomb.yaml:1", "unknown key 'l0'")
    nul = scenario(folder, "goal: [35, 20]\nname: \x00\n", "nul.yaml")
    one_line_error(cli("check", nul), 2, "nul.yaml:4", "U+0000")
    alias = scenario(folder, "goal: [35, 20]\nrobots:\n  - &r {name: a, start: [3, 3], "
                             "colour: red}\n  - *r\n", "alias.yaml")
    one_line_error(cli("check", alias), 2, "alias.yaml:5", "robots[0].colour")


def test_yaml_12_floats_are_numbers(cli, room):
    """``tol: 1e-8`` is a number (YAML 1.2, yaml-cpp); PyYAML alone reads a string."""
    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nsolver: {tol: 1e-8}\nspeed: {max: 2E0}\n")
    assert cli("check", scen).code == 0
    scen = scenario(folder, "goal: [35, 20]\nsolver: {tol: '1e-8'}\n")
    one_line_error(cli("check", scen), 2, "s.yaml:4", "solver.tol", "must be a number")


EXTREMES = [
    ("speed: {alpha: 1.0e+300, max: 1.0e+300}", "s.yaml:4", "speed.alpha", "at most 1e+15"),
    ("planner: {max_steps: 99999999999999999999999}", "s.yaml:4", "planner.max_steps",
     "at most"),
    ("frame: world\nresolution: 1.0e-300", "s.yaml:5", "resolution", "at least 1e-09"),
    ("origin: [1.0e+300, 0, 0]", "s.yaml:4", "origin[0]", "at most"),
    ("robots: [{name: a, start: [3, 3], shape: {type: circle, radius: 1.0e+3}}]", "s.yaml:4",
     "robots[0].shape", "more than the whole map's diagonal"),
    ("robots: [{name: a, start: [3, 3, 0], shape: {type: rectangle, length: 60, width: 2}}]",
     "s.yaml:4", "robots[0].shape", "fits nowhere"),
    ("robots: [{name: a, start: [3, 3], shape: {type: polygon, points: [[0, 0], "
     "[1.0e+300, 0], [0, 1]]}}]", "s.yaml:4", "robots[0].shape.points[1][0]", "at most"),
]


@pytest.mark.parametrize("body,where,key,text", EXTREMES)
def test_absurd_numbers_are_refused_not_overflowed(cli, room, body, where, key, text):
    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\n" + body + "\n")
    out = folder / "out"
    one_line_error(cli("run", scen, "-o", out), 2, where, key, text)
    assert not out.exists()


def test_absurd_start_coordinates(cli, room, potential):
    folder, _, _ = room
    write(folder / "s.csv", "x,y\n3,3\n1e16,3\n")
    r = cli("plan", "--reuse", potential, "--starts", folder / "s.csv", "-o", folder / "o")
    one_line_error(r, 2, "s.csv:3", "column 'x'", "at most 1e+15")
    r = cli("plan", "--reuse", potential, "--start", "3,1e300", "-o", folder / "o")
    one_line_error(r, 2, "--start", "at most 1e+15")
    assert not (folder / "o").exists()
    write(folder / "s.csv", "x,y\n3,3\n1e15,3\n")          # far off the map: a status
    r = cli("plan", "--reuse", potential, "--starts", folder / "s.csv", "-o", folder / "o")
    assert r.code == 3 and "start2: start_blocked" in r.err


UNKNOWN_KEYS = [
    ("goal: [35, 20]\nbogus: 3\n", "s.yaml:4", "unknown key 'bogus'"),
    ("goal: [35, 20]\nsolver: {method: sor, tolerance: 1.0e-3}\n", "s.yaml:4",
     "solver.tolerance: unknown key 'tolerance'"),
    ("goal: [35, 20]\nrobots:\n  - {name: a, start: [3, 3]}\n  - {name: b, start: [4, 4], "
     "colour: red}\n", "s.yaml:6", "robots[1].colour: unknown key 'colour'"),
    ("goal: [35, 20]\noccupancy:\n  negate: false\n  threshold: 0.5\n", "s.yaml:6",
     "occupancy.threshold"),
    ("sinks: [{at: [35, 20], weight: 2}]\n", "s.yaml:3", "sinks[0].weight"),
    ("goal: [35, 20]\nplanner: {method: fdc, rho: 3, smooth: true}\n", "s.yaml:4",
     "planner.smooth"),
]


@pytest.mark.parametrize("body,where,text", UNKNOWN_KEYS)
def test_unknown_keys_are_named_with_their_line(cli, room, body, where, text):
    folder, _, _ = room
    one_line_error(cli("check", scenario(folder, body)), 2, where, text)


def test_unbalanced_source_and_sink_rates(cli, room):
    folder, _, _ = room
    scen = scenario(folder, "source_model: point\nsinks: [{at: [35, 20], rate: 1}]\n"
                            "sources:\n  - {at: [3, 3], rate: 1}\n  - {at: [5, 5], rate: 0.5}\n")
    out = folder / "out"
    old = seed_outputs(out)
    for args in (("check", scen), ("run", scen, "-o", out)):
        one_line_error(cli(*args), 2, "s.yaml:5", "sources", "sum to zero", "1.5")
    assert_untouched(out, old)
    # a source in a region without a sink breaks Eq. (2) per region
    scen = scenario(folder, "source_model: point\ngoal: [35, 20]\n"
                            "sources:\n  - {at: [3, 3], rate: 0.5}\n  - {at: [33, 4], rate: 0.5}\n"
                            "robots: [{name: a, start: [3, 3]}]\n")
    for args in (("run", scen, "-o", out), ("solve", "-s", scen, "-o", out / "potential.npz")):
        one_line_error(cli(*args), 2, "s.yaml", "sources", "region", "[33.0, 4.0]")
    assert_untouched(out, old)


@pytest.mark.parametrize("value,text", [("-0.05", "must be positive"), ("0", "must be positive"),
                                        (".nan", "finite"), ("'fine'", "must be a number")])
def test_bad_resolution(cli, room, value, text):
    folder, _, _ = room
    scen = scenario(folder, f"goal: [35, 20]\nframe: world\nresolution: {value}\n")
    one_line_error(cli("check", scen), 2, "s.yaml:5", "resolution", text)


SHAPES = [
    ("{type: rectangle, length: -2, width: 1}", "robots[0].shape.length", "must be positive"),
    ("{type: rectangle, length: 2}", "robots[0].shape", "needs 'width'"),
    ("{type: hexagon, side: 2}", "robots[0].shape.type", "rectangle, polygon or circle"),
    ("{type: circle, radius: .inf}", "robots[0].shape.radius", "finite"),
    ("{type: circle, radius: 1, length: 3}", "robots[0].shape.length", "unknown key"),
    ("{type: polygon, points: [[0, 0], [1, 1]]}", "robots[0].shape.points", "at least 3"),
    ("{type: polygon, points: [[0, 0], [1, 0], [2, 0]]}", "robots[0].shape.points",
     "collinear"),
    ("{type: polygon, points: [[0, 0], [1, 1], [1, 0], [0, 1]]}", "robots[0].shape.points",
     "not simple"),
    ("{type: polygon, points: [[0, 0], [1, 0, 5], [0, 1]]}", "robots[0].shape.points[1]",
     "[x, y]"),
    ("{type: polygon, points: 3}", "robots[0].shape.points", "list"),
    ("[1, 2]", "robots[0].shape", "mapping"),
]


@pytest.mark.parametrize("shape,key,text", SHAPES)
def test_bad_robot_shapes(cli, room, shape, key, text):
    folder, _, _ = room
    scen = scenario(folder, f"goal: [35, 20]\nrobots:\n  - name: cart\n    start: [3, 3, 0]\n"
                            f"    shape: {shape}\n")
    out = folder / "out"
    old = seed_outputs(out)
    r = cli("run", scen, "-o", out)
    one_line_error(r, 2, "s.yaml:7", key, text)
    assert_untouched(out, old)


# -- potential files ----------------------------------------------------------------------------

def _npz_parts(pot: Path):
    with np.load(pot) as z:
        return z["phi"], z["free"], z["state"], json.loads(str(z["meta"]))


def _save(path, phi, free, state, meta, *, rehash=False):
    if rehash:
        meta = dict(meta, phi_sha256=phi_digest(phi))
    np.savez(path, phi=phi, free=free, state=state, meta=np.array(json.dumps(meta)))


def _bad_potentials(folder: Path, pot: Path) -> dict[str, tuple[Path, str]]:
    data = pot.read_bytes()
    phi, free, state, meta = _npz_parts(pot)
    cases: dict[str, tuple[Path, str]] = {}

    def add(name, text, writer):
        p = folder / f"{name}.npz"
        writer(p)
        cases[name] = (p, text)

    add("truncated-half", "truncated or corrupt", lambda p: p.write_bytes(data[: len(data) // 2]))
    add("truncated-tail", "truncated or corrupt", lambda p: p.write_bytes(data[:-7]))
    add("empty", "truncated or corrupt", lambda p: p.write_bytes(b""))
    add("text", "truncated or corrupt", lambda p: p.write_bytes(b"phi,free,meta\n1,2,3\n"))
    flipped = bytearray(data)
    flipped[len(data) // 3] ^= 0xFF
    add("bit-flip", "corrupt", lambda p: p.write_bytes(bytes(flipped)))
    add("foreign-keys", "key 'phi' is missing", lambda p: np.savez(p, a=np.zeros(3)))
    add("foreign-meta", "not a fluidplan potential",
        lambda p: np.savez(p, phi=phi, free=free, meta=np.array('{"format": "other"}')))
    add("pickled-meta", "Python objects",
        lambda p: np.savez(p, phi=phi, free=free, meta=np.array([{"a": 1}], dtype=object)))
    add("meta-not-json", "not valid JSON",
        lambda p: np.savez(p, phi=phi, free=free, meta=np.array("{format: fluidplan")))
    add("phi-float32", "float64",
        lambda p: np.savez(p, phi=phi.astype(np.float32), free=free, state=state,
                           meta=np.array(json.dumps(meta))))

    def bomb(p):
        import io

        from numpy.lib import format as npf
        buf = io.BytesIO()
        npf.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                         "shape": (100_000, 100_000)})
        with zipfile.ZipFile(p, "w") as z:
            for k in ("phi", "free", "meta"):
                z.writestr(f"{k}.npy", buf.getvalue() + b"\0" * 64)
    add("header-bomb", "claims shape (100000, 100000)", bomb)
    # tampering: values, map, meta
    p2 = phi.copy()
    p2[20, 5] += 0.5
    add("phi-edited", "phi_sha256", lambda p: _save(p, p2, free, state, meta))
    p3 = phi.copy()
    p3[20, 5] = np.nan
    add("phi-hole-rehashed", "exactly the free regions", lambda p: _save(p, p3, free, state, meta,
                                                                          rehash=True))
    p4 = phi.copy()
    p4[3, 32] = 1.0                                     # a value in the unsolved pocket
    add("phi-island-rehashed", "exactly the free regions",
        lambda p: _save(p, p4, free, state, meta, rehash=True))
    f2, s2 = free.copy(), state.copy()
    f2[10, 10], s2[10, 10] = False, 1
    add("map-edited", "map_sha256", lambda p: _save(p, np.where(f2, phi, np.nan), f2, s2, meta,
                                                    rehash=True))
    for name, change, text in (
            ("meta-version", {"format_version": 7}, "format version 7"),
            ("meta-shape", {"shape": [10, 10]}, "meta.shape says [10, 10]"),
            ("meta-model", {"source_model": "magic"}, "meta.source_model"),
            ("meta-residual", {"residual": "small"}, "meta.residual"),
            ("meta-no-sinks", {"sinks": []}, "meta.sinks"),
            ("meta-sink-nan", {"sinks": [{"col": float("nan"), "row": 3, "rate": -1}]}, "'col'"),
            ("meta-sink-wall", {"sinks": [{"col": 0, "row": 0, "rate": -1}]}, "sink"),
            ("meta-frame", {"frame": "world"}, "resolution"),
            ("meta-origin", {"origin": "abc"}, "origin"),
            ("meta-no-hash", {"phi_sha256": None}, "phi_sha256")):
        m = dict(meta, **change)
        if change.get("phi_sha256", 1) is None:
            del m["phi_sha256"]
        add(name, text, lambda p, m=m: _save(p, phi, free, state, m))
    return cases


POTENTIALS = ("truncated-half", "truncated-tail", "empty", "text", "bit-flip", "foreign-keys",
              "foreign-meta", "pickled-meta", "meta-not-json", "phi-float32", "header-bomb",
              "phi-edited", "phi-hole-rehashed", "phi-island-rehashed", "map-edited",
              "meta-version", "meta-shape", "meta-model", "meta-residual", "meta-no-sinks",
              "meta-sink-nan", "meta-sink-wall", "meta-frame", "meta-origin", "meta-no-hash")


@pytest.mark.parametrize("case", POTENTIALS)
def test_truncated_foreign_and_tampered_potentials(cli, room, potential, case):
    folder, _, _ = room
    bad, text = _bad_potentials(folder, potential)[case]
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv", "overlay.png"])
    r = cli("plan", "--reuse", bad, "--start", "3,3", "-o", out, "--overlay",
            out / "overlay.png")
    one_line_error(r, 2, bad.name, text)
    assert_untouched(out, old)


def test_potential_of_another_map_than_the_scenarios(cli, room, potential):
    folder, _, free = room
    other = free.copy()
    other[10, 10] = False
    save_map(folder / "other.png", other)
    scen = write(folder / "s.yaml", "version: 1\nmap: other.png\ngoal: [35, 20]\n"
                                    "robots: [{name: a, start: [3, 3]}]\n")
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    r = cli("plan", "--reuse", potential, "-s", scen, "-o", out)
    one_line_error(r, 2, "pot.npz", "another map", "other.png")
    assert_untouched(out, old)
    # the same map under another name is the same map: accepted
    (folder / "copy.png").write_bytes((folder / "room.png").read_bytes())
    write(folder / "s2.yaml", "version: 1\nmap: copy.png\ngoal: [35, 20]\n"
                              "robots: [{name: a, start: [3, 3]}]\n")
    assert cli("plan", "--reuse", potential, "-s", folder / "s2.yaml", "-o", out).code == 0


def test_potential_path_problems(cli, room, potential):
    folder, _, _ = room
    one_line_error(cli("plan", "--reuse", folder / "none.npz", "--start", "3,3", "-o",
                       folder / "o"), 2, "none.npz", "not found")
    one_line_error(cli("plan", "--reuse", folder, "--start", "3,3", "-o", folder / "o"), 2,
                   "--reuse", "directory")
    assert not (folder / "o").exists()


# -- start lists -------------------------------------------------------------------------------

BAD_STARTS = [
    ("x,y\n3,3\n4,abc\n", "s.csv:3", "column 'y' is not a number", "'abc'"),
    ("x,y\n3,3\n0x10,4\n", "s.csv:3", "column 'x' is not a number", "'0x10'"),
    ("x,y\n3,3\n3_0,4\n", "s.csv:3", "column 'x' is not a number", "'3_0'"),
    ("x,y\nnan,3\n", "s.csv:2", "finite", "'nan'"),
    ("x,y\n3,-inf\n", "s.csv:2", "finite", "'-inf'"),
    ("x,y,theta\n3,3,north\n", "s.csv:2", "column 'theta' is not a number", "'north'"),
    ("x,name\n3,a\n", "s.csv:1", "missing column 'y'", ""),
    ("y,theta\n3,0\n", "s.csv:1", "missing column 'x'", ""),
    ("3,3\n4,4\n", "s.csv:1", "header line missing", "'3'"),
    ("x,y,z\n3,3,3\n", "s.csv:1", "unknown column 'z'", ""),
    ("x,y,x\n3,3,3\n", "s.csv:1", "named twice", ""),
    ("x,y,name\n3,3,a\n4,4,b\n5,5,a\n", "s.csv:4", "duplicate start name 'a' (first on line 2)",
     ""),
    ("x,y,name\n\n3,3,a\n\n\n5,5,a\n", "s.csv:6", "(first on line 3)", ""),
    ("x,y,name\n3,3,\"a\nb\"\n", "s.csv:2", "control characters", ""),
    ("x,y\n\"3\n\",3\n4,4\n5\n", "s.csv:5", "expected 2 values", ""),
    ("x,y\r3,3\r4,q\r", "s.csv:3", "column 'y' is not a number", ""),
    ("x,y\n3,3\n4,4,4\n", "s.csv:3", "expected 2 values (x,y), found 3", ""),
    ("x,y\n3,\"3\n", "s.csv:2", "not valid CSV", ""),
    ("", "s.csv", "empty", ""),
    ("\n\n  \n", "s.csv", "empty", ""),
]


@pytest.mark.parametrize("text,where,msg,value", BAD_STARTS)
def test_bad_start_csv_names_the_line(cli, room, potential, text, where, msg, value):
    folder, _, _ = room
    (folder / "s.csv").write_bytes(text.encode())
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    r = cli("plan", "--reuse", potential, "--starts", folder / "s.csv", "-o", out)
    one_line_error(r, 2, where, msg, value)
    assert_untouched(out, old)


def test_bad_start_csv_of_a_scenario(cli, room):
    folder, _, _ = room
    write(folder / "st.csv", "x,y,name\n3,3,a\n4,x,b\n")
    scen = scenario(folder, "goal: [35, 20]\nstarts: st.csv\n")
    for args in (("check", scen), ("run", scen, "-o", folder / "out")):
        one_line_error(cli(*args), 2, "st.csv:3", "'y'", "'x'")
    assert not (folder / "out").exists()
    write(folder / "st.csv", "x,y,name\n3,3,a\n")
    scen = scenario(folder, "goal: [35, 20]\nstarts: st.csv\nrobots: [{name: a, start: [5, 5]}]\n")
    one_line_error(cli("check", scen), 2, "st.csv:2", "already a robot's name")
    scen = scenario(folder, "goal: [35, 20]\nstarts: nothere.csv\n")
    one_line_error(cli("check", scen), 2, "nothere.csv", "not found")
    (folder / "bin.csv").write_bytes(b"x,y\n3,\xff\xfe\n")
    scen = scenario(folder, "goal: [35, 20]\nstarts: bin.csv\n")
    one_line_error(cli("check", scen), 2, "bin.csv", "not UTF-8")
    scen = scenario(folder, "goal: [35, 20]\nstarts: [3, 3]\n")
    one_line_error(cli("check", scen), 2, "s.yaml:4", "starts", "CSV file")


def test_oversized_csv_field(cli, room, potential):
    folder, _, _ = room
    write(folder / "s.csv", "x,y\n3,3\n" + "3" * 200_000 + ",3\n")
    r = cli("plan", "--reuse", potential, "--starts", folder / "s.csv", "-o", folder / "o")
    one_line_error(r, 2, "s.csv:3", "not valid CSV", "field limit")
    assert not (folder / "o").exists()


@pytest.mark.parametrize("text,where,msg", [
    ("path_id,step,x,y\n", "p.csv:1", "header must be"),
    ("HEADER\nstart1,0,3,3,0,3,3,1,1,0\nstart1,1,3,x,0,3,3,1,1,0\n", "p.csv:3",
     "column 'y' is not a number"),
    ("HEADER\nstart1,0,3,3,0,3,3,1,1,0\nstart1,1,3,3,0,nan,3,1,1,0\n", "p.csv:3",
     "column 'col' must be finite"),
    ("HEADER\n\"a\nb\",0,3,3,0,3,3,1,1,0\nc,0,3,3\n", "p.csv:4", "expected 10 values"),
    ("HEADER\nstart1,0,500,3,0,500,3,1,1,0\n", "p.csv", "off the potential's 40 x 30 map"),
])
def test_bad_paths_csv_for_render(cli, room, potential, text, where, msg):
    from fluidplan.io.paths_csv import PATH_COLUMNS

    folder, _, _ = room
    write(folder / "p.csv", text.replace("HEADER", ",".join(PATH_COLUMNS)))
    out = folder / "out"
    old = seed_outputs(out, ["overlay.png"])
    r = cli("render", potential, "--paths", folder / "p.csv", "-o", out / "overlay.png")
    one_line_error(r, 2, where, msg)
    assert_untouched(out, old)


def test_bad_start_arguments(cli, room, potential):
    folder, _, _ = room
    for arg, text in (("3", "X,Y[,THETA]"), ("a,b", "numbers"), ("1,2,3,4", "X,Y[,THETA]"),
                      ("inf,3", "finite")):
        r = cli("plan", "--reuse", potential, "--start", arg, "-o", folder / "o")
        one_line_error(r, 2, "--start", repr(arg), text)
    assert not (folder / "o").exists()


def test_names_that_need_quoting_survive_in_the_csvs(cli, room, potential):
    folder, _, free = room
    write(folder / "s.csv", 'x,y,name\n3,3,"a,b"\n4,4,"say ""hi"""\n5,5,plain\n')
    r = cli("plan", "--reuse", potential, "--starts", folder / "s.csv", "-o", folder / "o")
    assert r.code == 0, r.err
    for f in ("paths.csv", "summary.csv"):
        with open(folder / "o" / f, newline="") as fh:
            rows = list(csv.reader(fh))
        assert len({len(row) for row in rows}) == 1, f
        assert {row[0] for row in rows[1:]} == {"a,b", 'say "hi"', "plain"}


def test_mixed_good_and_bad_starts(cli, room, potential):
    folder, _, free = room
    write(folder / "s.csv", "x,y,name\n3,3,good\n0,0,wall\n20,5,door_wall\n500,5,off\n"
                            "-3,4,neg\n33,4,pocket\n10,25,good2\n")
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv", "overlay.png"])
    r = cli("plan", "--reuse", potential, "--starts", folder / "s.csv", "-o", out,
            "--overlay", out / "overlay.png")
    assert r.code == 3, r.err
    # a warning names every start that did not reach, one line each
    lines = r.err.strip().splitlines()
    assert lines == [f"fluidplan: warning: {n}: {s}" for n, s in (
        ("wall", "start_blocked"), ("door_wall", "start_blocked"), ("off", "start_blocked"),
        ("neg", "start_blocked"), ("pocket", "unreachable"))]
    r = cli("plan", "--reuse", potential, "--starts", folder / "s.csv", "-o", out,
            "--overlay", out / "overlay.png", "--json")
    assert r.code == 3, r.err
    assert "Traceback" not in r.err
    want = {"good": "reached", "wall": "start_blocked", "door_wall": "start_blocked",
            "off": "start_blocked", "neg": "start_blocked", "pocket": "unreachable",
            "good2": "reached"}
    doc = json.loads(r.out)
    assert {p["path_id"]: p["status"] for p in doc["paths"]} == want
    assert (doc["reached"], doc["total"]) == (2, 7)
    summary = read_csv(out / "summary.csv")
    assert [s["path_id"] for s in summary] == list(want)
    assert {s["path_id"]: s["status"] for s in summary} == want
    rows = read_csv(out / "paths.csv")
    assert {row["path_id"] for row in rows} == {"good", "good2"}
    for name in ("good", "good2"):
        xs = [float(row["col"]) for row in rows if row["path_id"] == name]
        ys = [float(row["row"]) for row in rows if row["path_id"] == name]
        assert check_path(free, xs, ys, goal=(20, 35)) == []
    assert (out / "overlay.png").read_bytes() != old["overlay.png"]
    Image.open(out / "overlay.png").verify()
    no_temporaries(out)


def test_run_with_mixed_starts_writes_everything_and_exits_3(cli, room):
    folder, _, _ = room
    write(folder / "st.csv", "x,y,name\n3,3,good\n33,4,pocket\n0,0,wall\n")
    scen = scenario(folder, "goal: [35, 20]\nstarts: st.csv\nrobots: [{name: r, start: [5, 5]}]\n")
    out = folder / "out"
    r = cli("run", scen, "-o", out, "-q")
    assert r.code == 3 and "Traceback" not in r.err
    assert sorted(p.name for p in out.iterdir()) == sorted(RUN_OUTPUTS)
    status = {s["path_id"]: s["status"] for s in read_csv(out / "summary.csv")}
    assert status == {"r": "reached", "good": "reached", "pocket": "unreachable",
                      "wall": "start_blocked"}


def test_start_on_an_obstacle_in_a_scenario_is_an_error(cli, room):
    """A robot of the scenario (not a start list) on a wall is bad input, per SPEC."""
    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nrobots:\n  - {name: a, start: [3, 3]}\n"
                            "  - {name: b, start: [20, 5]}\n")
    one_line_error(cli("run", scen, "-o", folder / "out"), 2, "s.yaml:6", "robots[1].start",
                   "obstacle")
    assert not (folder / "out").exists()


# -- memory guard ------------------------------------------------------------------------------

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


# -- output paths ------------------------------------------------------------------------------

def _unwritable_folder(tmp_path: Path) -> Path:
    """A folder this process cannot write into: mode 0555, or (as root) a system folder."""
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o555)
    try:
        probe = ro / "probe"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError:
        return ro
    # root ignores permission bits: fall back on a kernel filesystem nobody may write to
    for cand in (Path("/sys"), Path("/proc/sys")):
        try:
            (cand / ".fluidplan-probe").write_bytes(b"")
        except OSError:
            return cand
    pytest.skip("no unwritable folder available")


def test_read_only_output_folder(cli, room, tmp_path):
    folder, png, _ = room
    ro = _unwritable_folder(tmp_path)
    before = sorted(p.name for p in ro.iterdir()) if ro.parent == tmp_path else None
    try:
        r = cli("solve", png, "--goal", "35,20", "-o", ro / "potential.npz")
        one_line_error(r, 2, str(ro / "potential.npz"), "cannot write")
        scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")
        r = cli("run", scen, "-o", ro)
        one_line_error(r, 2, str(ro), "cannot write")
        if before is not None:
            assert sorted(p.name for p in ro.iterdir()) == before
    finally:
        if ro.parent == tmp_path:
            ro.chmod(0o755)


def test_output_path_is_a_directory(cli, room, potential):
    folder, png, _ = room
    (folder / "d").mkdir()
    r = cli("solve", png, "--goal", "35,20", "-o", folder / "d")
    one_line_error(r, 2, "'-o' / '--output'", "is a directory")
    r = cli("plan", "--reuse", potential, "--start", "3,3", "-o", folder / "o", "--overlay",
            folder / "d")
    one_line_error(r, 2, "--overlay", "is a directory")
    assert not (folder / "o").exists()
    # paths.csv is a folder: refused before anything is planned or written
    out = folder / "out"
    (out / "paths.csv").mkdir(parents=True)
    (out / "summary.csv").write_bytes(b"earlier\n")
    r = cli("plan", "--reuse", potential, "--start", "3,3", "-o", out)
    one_line_error(r, 2, "paths.csv", "output path is a directory")
    assert (out / "summary.csv").read_bytes() == b"earlier\n"
    # -o is a file
    r = cli("plan", "--reuse", potential, "--start", "3,3", "-o", png)
    one_line_error(r, 2, "room.png", "is a file")
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")
    r = cli("run", scen, "-o", folder / "s.yaml")
    one_line_error(r, 2, "s.yaml", "is a file")
    no_temporaries(folder, out)


def test_overlay_in_a_missing_folder_is_created(cli, room, potential):
    """Every output's folder is created, as -o OUTDIR is: the overlay's too."""
    folder, _, _ = room
    r = cli("plan", "--reuse", potential, "--start", "3,3", "-o", folder / "o", "--overlay",
            folder / "new" / "deeper" / "ov.png")
    assert r.code == 0, r.err
    assert (folder / "new" / "deeper" / "ov.png").stat().st_size > 0
    r = cli("solve", folder / "room.png", "--goal", "35,20", "-o", folder / "a" / "b" / "p.npz",
            "-q")
    assert r.code == 0 and (folder / "a" / "b" / "p.npz").exists()


def test_overlay_that_cannot_be_written_writes_no_csv_either(cli, room, potential):
    folder, _, _ = room
    (folder / "afile").write_bytes(b"x")
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    r = cli("plan", "--reuse", potential, "--start", "3,3", "-o", out, "--overlay",
            folder / "afile" / "ov.png")
    one_line_error(r, 2, "afile", "not a directory")
    assert_untouched(out, old)


def test_refuses_to_overwrite_inputs(cli, room, potential):
    folder, png, _ = room
    before = potential.read_bytes()
    write(folder / "s.csv", "x,y\n3,3\n")
    r = cli("plan", "--reuse", potential, "--starts", folder / "s.csv", "-o", folder,
            "--overlay", potential)
    one_line_error(r, 2, "pot.npz", "overwrite an input")
    assert potential.read_bytes() == before
    out = folder / "out"
    r = cli("plan", "--reuse", potential, "--start", "3,3", "-o", out, "--overlay",
            out / "paths.csv")
    one_line_error(r, 2, "paths.csv", "two outputs would be written to the same file")
    assert not out.exists()


# -- failures after work has started ----------------------------------------------------------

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


@pytest.mark.parametrize("exc,code", [(KeyboardInterrupt, 130), ("terminated", 143)])
def test_interrupt_while_drawing_leaves_every_output_as_it_was(cli, room, monkeypatch, exc,
                                                             code):
    """paths.csv and summary.csv are written before the overlay; none is renamed into place."""
    import fluidplan.overlay as overlay
    from fluidplan.cli.main import Terminated

    exc = Terminated if exc == "terminated" else exc
    folder, _, _ = room
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")
    out = folder / "out"
    old = seed_outputs(out)

    def interrupted(*a, **k):
        raise exc()

    monkeypatch.setattr(overlay, "render_overlay", interrupted)
    r = cli("run", scen, "-o", out)
    one_line_error(r, code, "no partial output")
    assert_untouched(out, old)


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


# -- a real interrupt of a real solve ----------------------------------------------------------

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
