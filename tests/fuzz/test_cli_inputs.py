"""Fuzzing the readers through the real CLI boundary (issue 7).

Scenario YAML, MovingAI ``.map``, start CSV, ROS YAML (+ its image),
``potential.npz`` and ``paths.csv`` (read back by ``render``) are mutated by
hypothesis and handed to ``fluidplan`` in this process.  Whatever the input,
the exit code is 0, 2 or 3 (render: 0 or 2) -- never 1 (a bug), never an
uncaught exception -- no traceback is printed, and a refusal (exit 2) is
exactly one line on stderr.

A short run is in the default suite; ``-m slow`` runs many more examples.
"""

from __future__ import annotations

import io
import json
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from PIL import Image

from tests.conftest import save_map

QUICK = settings(max_examples=40, deadline=None,
                 suppress_health_check=[HealthCheck.function_scoped_fixture,
                                        HealthCheck.too_slow])
LONG = settings(max_examples=1500, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow, HealthCheck.data_too_large])


def both(*strategies):
    """A quick fuzz test for the default suite and a long one marked slow."""
    def wrap(fn):
        return QUICK(given(*strategies)(fn)), pytest.mark.slow(LONG(given(*strategies)(fn)))
    return wrap


def assert_clean_exit(r, allowed=(0, 2, 3)):
    event(f"exit {r.code}")              # --hypothesis-show-statistics shows the spread
    assert r.code in allowed, (r.code, r.err)
    assert "Traceback" not in r.err and "Traceback" not in r.out, r.err
    assert "internal error" not in r.err, r.err
    if r.code == 2:
        assert r.err.count("\n") == 1 and r.err.startswith("fluidplan"), repr(r.err)


def room() -> np.ndarray:
    free = np.ones((16, 20), bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[:, 10] = False
    free[6:9, 10] = True
    free[2:5, 14:18] = False
    free[3, 15:17] = True                                      # a closed pocket
    return free


@pytest.fixture()
def workdir(tmp_path):
    """A folder with the room map and a solved potential of it; one fresh subfolder a call."""
    save_map(tmp_path / "room.png", room())
    from fluidplan.cli.main import main

    try:
        main(["solve", str(tmp_path / "room.png"), "--goal", "17,12", "-o",
              str(tmp_path / "pot.npz"), "-q"])
    except SystemExit as exc:
        assert exc.code == 0

    def fresh() -> Path:
        return Path(tempfile.mkdtemp(dir=tmp_path))

    fresh.root = tmp_path
    return fresh


# -- values ------------------------------------------------------------------------------------

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.integers(),
    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12),
    st.sampled_from(["", "1e9", "0x1f", ".inf", "-.nan", "~", "yes", "room.png", "point",
                     "distributed", "sor", "direct", "fdc", "sfm", "world", "grid", "free",
                     "rectangle", "polygon", "circle", "starts.csv", "../room.png"]),
)
extremes = st.sampled_from([1e300, -1e300, 1e-300, 5e-324, 1e15, 1.0000001e15, 1e16, 2**64,
                            10**30, -0.0, 1e-9, 1e-10, 1e9])
scalars = scalars | extremes
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=8) | st.sampled_from(
        ["at", "rate", "type", "length", "width", "points", "radius", "name", "start",
         "shape", "method", "tol"]), inner, max_size=4)), max_leaves=12)

VALID_SCENARIO = {
    "version": 1, "map": "room.png", "goal": [17, 12],
    "solver": {"method": "auto", "tol": 1e-10},
    "planner": {"method": "fdc", "rho": 3},
    "speed": {"alpha": 1.0, "min": 0.05, "max": 1.0},
    "occupancy": {"negate": False, "occupied_thresh": 0.65, "free_thresh": 0.196},
    "robots": [{"name": "a", "start": [3, 3]},
               {"name": "cart", "start": [4, 12, 90],
                "shape": {"type": "rectangle", "length": 2, "width": 1}},
               {"name": "wedge", "start": [6, 3, 0],
                "shape": {"type": "polygon", "points": [[-1, -1], [1.5, 0], [-1, 1]]}}],
    "starts": "starts.csv",
}
KEY_PATHS = [("version",), ("map",), ("frame",), ("resolution",), ("origin",), ("goal",),
             ("goal", 0), ("sinks",), ("sources",), ("source_model",), ("solver",),
             ("solver", "method"), ("solver", "tol"), ("solver", "omega"),
             ("solver", "max_iter"), ("solver", "levels"), ("solver", "stop"), ("solver", "mu"),
             ("planner", "method"), ("planner", "rho"), ("planner", "tighten"),
             ("planner", "max_steps"), ("speed", "min"), ("speed", "accel"), ("speed", "max"),
             ("speed", "alpha"), ("robots", 1, "shape", "width"), ("robots", 0, "start", 0),
             ("robots", 2, "shape", "points", 0, 1), ("occupancy",),
             ("occupancy", "unknown"), ("occupancy", "mode"), ("occupancy", "free_thresh"),
             ("robots",), ("robots", 0), ("robots", 0, "start"), ("robots", 1, "shape"),
             ("robots", 1, "shape", "length"), ("robots", 2, "shape", "points"),
             ("robots", 2, "shape", "points", 1), ("robots", 0, "name"), ("starts",),
             ("bogus",)]


def _set(doc, path, value):
    node = doc
    for k in path[:-1]:
        if isinstance(node, dict) and k in node:
            node = node[k]
        elif isinstance(node, list) and isinstance(k, int) and k < len(node):
            node = node[k]
        else:
            return
    k = path[-1]
    if isinstance(node, dict):
        node[k] = value
    elif isinstance(node, list) and isinstance(k, int) and k < len(node):
        node[k] = value


def _delete(doc, path):
    node = doc
    for k in path[:-1]:
        try:
            node = node[k]
        except (KeyError, IndexError, TypeError):
            return
    if isinstance(node, dict):
        node.pop(path[-1], None)
    elif isinstance(node, list) and isinstance(path[-1], int) and path[-1] < len(node):
        del node[path[-1]]


mutation = st.one_of(
    st.tuples(st.just("set"), st.sampled_from(KEY_PATHS), values),
    st.tuples(st.just("world"), st.just(("frame",)), extremes | st.floats(1e-3, 10)),
    st.tuples(st.just("delete"), st.sampled_from(KEY_PATHS), st.none()),
)
NO_EDIT = st.tuples(st.just("none"), st.none(), st.none())
text_edit = st.one_of(
    NO_EDIT, NO_EDIT, NO_EDIT,
    st.tuples(st.just("truncate"), st.floats(0, 1), st.none()),
    st.tuples(st.just("insert"), st.floats(0, 1), st.binary(min_size=1, max_size=8)),
    st.tuples(st.just("insert"), st.floats(0, 1),
              st.sampled_from([b":", b"[", b"{", b"\t", b"- ", b"\n  ", b"&a", b"*a",
                               b"!!python/object:os.system", b"'", b'"', b"\xff", b"\x00",
                               b"%YAML 1.1\n", b"---\n", b"? ", b"!!binary "])),
)


def _edit_bytes(data: bytes, edit) -> bytes:
    kind, where, what = edit
    if kind == "none":
        return data
    i = int(where * len(data))
    if kind == "truncate":
        return data[:i]
    return data[:i] + what + data[i:]


# -- scenario YAML -----------------------------------------------------------------------------

def _scenario(cli, workdir, mutations, edit, starts_text, command):
    d = workdir()
    (d / "room.png").write_bytes((workdir.root / "room.png").read_bytes())
    (d / "starts.csv").write_text(starts_text)
    doc = json.loads(json.dumps(VALID_SCENARIO))
    for kind, path, value in mutations:
        if kind == "world":                 # the world frame needs a resolution
            doc["frame"], doc["resolution"] = "world", value
        elif kind == "set":
            _set(doc, path, value)
        else:
            _delete(doc, path)
    text = yaml.safe_dump(doc, sort_keys=False, allow_unicode=True).encode()
    (d / "s.yaml").write_bytes(_edit_bytes(text, edit))
    if command == "run":
        r = cli("run", d / "s.yaml", "-o", d / "out", "-q")
    elif command == "plan":
        r = cli("plan", "--reuse", workdir.root / "pot.npz", "-s", d / "s.yaml", "-o",
                d / "out", "-q")
    else:
        r = cli(command, d / "s.yaml")
    assert_clean_exit(r)
    if r.code == 2:
        assert not (d / "out").exists() or not any((d / "out").iterdir())


(test_fuzz_scenario_yaml, test_fuzz_scenario_yaml_long) = both(
    st.lists(mutation, max_size=4), text_edit,
    st.sampled_from(["x,y\n5,5\n", "x,y,theta,name\n5,5,0,s1\n0,0,,wall\n16,3,,pocket\n",
                     "x,y\n", "x,y\n5,5\n5,5\n"]),
    st.sampled_from(["check", "run", "plan"]))(_scenario)


# -- MovingAI .map -----------------------------------------------------------------------------

@st.composite
def movingai_files(draw) -> bytes:
    h = draw(st.integers(1, 12))
    w = draw(st.integers(1, 12))
    body_chars = st.sampled_from(list(".GS@OTW ") + ["\t", "x"])
    cells = draw(st.lists(st.sampled_from([True, True, True, False]), min_size=h * w,
                          max_size=h * w))
    rows = ["".join("." if ok else draw(body_chars) for ok in cells[r * w:(r + 1) * w])
            for r in range(h)]
    passable = [(i % w, i // w) for i, ok in enumerate(cells) if ok]
    if passable and draw(st.integers(0, 3)):
        gx, gy = passable[draw(st.integers(0, len(passable) - 1))]
        goal = f"{gx},{gy}"
    else:
        goal = draw(st.sampled_from(["0,0", "1,1", "5,0", "-1,2", "1.4,0.6", "0,99"]))
    good = draw(st.booleans())
    hh = str(h) if good else draw(st.sampled_from(
        [str(h), str(h + 1), str(max(h - 1, 0)), "-1", "abc", "1e3", str(10**12),
         "99999999999999999999999", ""]))
    ww = str(w) if good else draw(st.sampled_from([str(w), str(w + 1), "0", "x", str(10**9)]))
    typ = "type octile" if good else draw(st.sampled_from(["type octile", "type foo", "",
                                                            "octile"]))
    eol = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    lines = [typ, f"height {hh}", f"width {ww}",
             "map" if good else draw(st.sampled_from(["map", "MAP", "mapp"]))]
    lines += rows
    data = eol.join(lines).encode() + draw(st.sampled_from([b"", eol.encode()]))
    return _edit_bytes(data, draw(text_edit)), goal


def _movingai(cli, workdir, case):
    data, goal = case
    d = workdir()
    (d / "m.map").write_bytes(data)
    r = cli("solve", d / "m.map", "--goal", goal, "-o", d / "p.npz", "-q")
    assert_clean_exit(r, (0, 2))
    if r.code == 2:
        assert not (d / "p.npz").exists()


(test_fuzz_movingai_map, test_fuzz_movingai_map_long) = both(
    movingai_files())(_movingai)


# -- start CSV ---------------------------------------------------------------------------------

csv_token = st.one_of(
    st.integers(-5, 25).map(str), st.floats(-5, 25).map(repr),
    st.sampled_from(["", " ", "nan", "inf", "-inf", "1e400", "x", "3_0", "0x1", '"', '""',
                     '"a,b"', '"a\nb"', "\x00", "é", "start1", "a", "\t"]),
    st.text(max_size=5))


@st.composite
def start_csvs(draw) -> bytes:
    cols = draw(st.lists(st.sampled_from(["x", "y", "theta", "name", "X", " y ", "z", ""]),
                         min_size=0, max_size=5))
    good = draw(st.booleans())
    if good or draw(st.booleans()):
        cols = ["x", "y"] + [c for c in cols[:2] if c in ("theta", "name")]
    rows = [",".join(cols)]
    numbers = st.integers(-2, 21).map(str) | st.floats(-2, 21).map(lambda v: f"{v:.3f}")
    for i in range(draw(st.integers(1 if good else 0, 6))):
        if good:
            rows.append(",".join(f"n{i}" if c == "name" else draw(numbers) for c in cols))
            continue
        n = draw(st.sampled_from([len(cols), len(cols), len(cols), len(cols) + 1, 1]))
        rows.append(",".join(draw(csv_token | numbers) for _ in range(max(n, 0))))
    eol = draw(st.sampled_from(["\n", "\r\n", "\r"]))
    data = eol.join(rows).encode("utf-8") + eol.encode()
    if draw(st.booleans()):
        data = b"\xef\xbb\xbf" + data
    return _edit_bytes(data, draw(text_edit))


def _starts(cli, workdir, data, extra):
    d = workdir()
    (d / "s.csv").write_bytes(data)
    r = cli("plan", "--reuse", workdir.root / "pot.npz", "--starts", d / "s.csv", *extra,
            "-o", d / "out", "-q")
    assert_clean_exit(r)
    if r.code == 2:
        assert not (d / "out").exists()


(test_fuzz_starts_csv, test_fuzz_starts_csv_long) = both(
    start_csvs(), st.sampled_from([(), ("--start", "3,3"), ("--method", "sfm"),
                                   ("--method", "streamline")]))(_starts)


# -- ROS YAML and its image --------------------------------------------------------------------

ROS_VALID = {"image": "m.png", "resolution": 0.05, "origin": [0.0, 0.0, 0.0], "negate": 0,
             "occupied_thresh": 0.65, "free_thresh": 0.196}
ROS_KEYS = ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode",
            "extra"]


@st.composite
def ros_maps(draw):
    doc = dict(ROS_VALID)
    for _ in range(draw(st.sampled_from([0, 0, 0, 0, 0, 1, 1, 2, 3]))):
        key = draw(st.sampled_from(ROS_KEYS))
        if draw(st.booleans()):
            doc.pop(key, None)
        else:
            doc[key] = draw(values | st.sampled_from(
                ["m.pgm", "m.bmp", "none.png", "5e-2", "trinary", "scale", "raw", [0, 0],
                 [1, 2, "a"], "/dev/null", ".", ""]))
    text = _edit_bytes(yaml.safe_dump(doc).encode(), draw(text_edit))
    h, w = draw(st.integers(1, 10) | st.just(8)), draw(st.integers(1, 10) | st.just(8))
    mode = draw(st.sampled_from(["L", "L", "L", "RGB", "RGBA", "LA", "P", "1", "I;16", "I",
                                 "F"]))
    shades = st.sampled_from([255] * 8 + [254, 0, 0, 100, 128, 205, 230]) | st.integers(0, 255)
    pixels = np.array(draw(st.lists(shades, min_size=h * w * 4, max_size=h * w * 4)),
                      dtype=np.uint8).reshape(h, w, 4)
    if mode in ("RGBA", "LA"):
        pixels[..., -1] = np.where(pixels[..., -1] > 40, 255, pixels[..., -1])
    if mode in ("RGB", "RGBA"):
        img = Image.fromarray(pixels[..., :len(mode)].copy(), mode)
    elif mode == "LA":
        img = Image.fromarray(pixels[..., :2].copy(), "LA")
    elif mode == "F":
        img = Image.fromarray(pixels[..., 0].astype(np.float32) / draw(
            st.sampled_from([255.0, 100.0, 1.0])), "F")
    elif mode in ("I;16", "I"):
        img = Image.fromarray(pixels[..., 0].astype(np.uint16) * 257).convert(mode) \
            if mode == "I" else Image.fromarray(pixels[..., 0].astype(np.uint16) * 257)
    else:
        img = Image.fromarray(pixels[..., 0].copy(), "L").convert(mode)
    fmt = draw(st.sampled_from(["PNG", "PNG", "PPM", "BMP", "TIFF"]))
    buf = io.BytesIO()
    try:
        img.save(buf, format=fmt)
    except (OSError, ValueError, KeyError):
        img.convert("L").save(buf, format="PNG")
    image = buf.getvalue()
    if draw(st.integers(0, 3)) == 0:
        image = _edit_bytes(image, draw(text_edit))
    return text, image


def _ros(cli, workdir, ros, goal):
    text, image = ros
    d = workdir()
    (d / "m.yaml").write_bytes(text)
    for name in ("m.png", "m.pgm", "m.bmp"):
        (d / name).write_bytes(image)
    r = cli("solve", d / "m.yaml", "--goal", goal, "-o", d / "p.npz", "-q")
    assert_clean_exit(r, (0, 2))
    if r.code == 2:
        assert not (d / "p.npz").exists()
    elif r.code == 0:
        r = cli("plan", "--reuse", d / "p.npz", "--start", goal, "-o", d / "out", "-q")
        assert_clean_exit(r)


(test_fuzz_ros_map, test_fuzz_ros_map_long) = both(
    ros_maps(), st.sampled_from(["0.025,0.025", "0.075,0.375", "0.125,0.225", "0.225,0.125",
                                 "0.3,0.1", "-1,0", "0.06,0.04", "0.175,0.175"]))(_ros)


# -- potential.npz -----------------------------------------------------------------------------

json_values = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False)
    | st.text(max_size=8),
    lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=6), inner,
                                                                 max_size=3),
    max_leaves=8)
META_KEYS = ["format", "format_version", "map_sha256", "phi_sha256", "shape", "frame",
             "resolution", "origin", "unknown", "source_model", "sinks", "sources", "solver",
             "iterations", "residual", "solved_cells", "regions"]
dtypes = st.sampled_from([np.float64, np.float32, np.int64, np.uint8, np.bool_, np.complex128,
                          "U3", "S4", ">f8"])


@st.composite
def npz_files(draw, base: dict):
    kind = draw(st.sampled_from(["bytes", "arrays", "meta", "meta", "meta", "zipbytes"]))
    buf = io.BytesIO()
    if kind == "bytes":
        return draw(st.binary(max_size=300))
    if kind == "arrays":
        arrays = {}
        for name in draw(st.lists(st.sampled_from(["phi", "free", "meta", "state", "x"]),
                                  max_size=5, unique=True)):
            shape = tuple(draw(st.lists(st.integers(0, 17), max_size=3)))
            if draw(st.booleans()):
                shape = base[name].shape if name in base else shape
            arrays[name] = np.zeros(shape, dtype=draw(dtypes))
        if "meta" in arrays and draw(st.booleans()):
            arrays["meta"] = base["meta"]
        np.savez(buf, **arrays)
        return buf.getvalue()
    meta = json.loads(str(base["meta"]))
    for _ in range(draw(st.integers(0, 3))):
        key = draw(st.sampled_from(META_KEYS))
        if draw(st.booleans()):
            meta.pop(key, None)
        else:
            meta[key] = draw(json_values)
    arrays = {k: v for k, v in base.items() if k != "meta"}
    text = json.dumps(meta)
    if draw(st.integers(0, 3)) == 0:
        i = draw(st.integers(0, len(text)))
        text = text[:i] + draw(st.text(max_size=4)) + text[i:]
    np.savez(buf, meta=np.array(text), **arrays)
    data = buf.getvalue()
    if kind == "zipbytes":
        return _edit_bytes(data, draw(text_edit))
    return data


def _npz(cli, workdir, data_fn, start):
    d = workdir()
    (d / "f.npz").write_bytes(data_fn)
    r = cli("plan", "--reuse", d / "f.npz", "--start", start, "-o", d / "out", "-q")
    assert_clean_exit(r)
    if r.code == 2:
        assert not (d / "out").exists()


def _base_arrays() -> dict:
    from fluidplan.api import solve
    from fluidplan.core.grid import Frame, OccupancyGrid
    from fluidplan.core.problem import Endpoint, Problem
    from fluidplan.io.potential_npz import potential_meta

    grid = OccupancyGrid.from_free(room())
    pot = solve(Problem(grid=grid, frame=Frame.for_grid(grid),
                        sinks=(Endpoint(17, 12, -1.0),))).point
    meta = json.dumps(potential_meta(pot), default=float)
    return {"phi": pot.phi, "free": grid.free.copy(), "state": grid.state.copy(),
            "meta": np.array(meta)}


BASE = _base_arrays()
(test_fuzz_potential_npz, test_fuzz_potential_npz_long) = both(
    npz_files(BASE), st.sampled_from(["3,3", "5,12", "0,0", "15,3"]))(_npz)


def test_an_unmutated_base_potential_is_accepted(cli, workdir):
    """The fuzzers start from inputs that are valid (else they would test nothing)."""
    d = workdir()
    buf = io.BytesIO()
    np.savez(buf, **BASE)
    (d / "f.npz").write_bytes(buf.getvalue())
    assert cli("plan", "--reuse", d / "f.npz", "--start", "3,3", "-o", d / "o").code == 0
    (d / "room.png").write_bytes((workdir.root / "room.png").read_bytes())
    (d / "starts.csv").write_text("x,y\n5,5\n")
    (d / "s.yaml").write_text(yaml.safe_dump(VALID_SCENARIO))
    r = cli("run", d / "s.yaml", "-o", d / "out")
    assert r.code == 0, r.err
    (d / "m.png").write_bytes((workdir.root / "room.png").read_bytes())
    (d / "m.yaml").write_text(yaml.safe_dump(ROS_VALID))
    r = cli("solve", d / "m.yaml", "--goal", "0.3,0.3", "-o", d / "p.npz")
    assert r.code == 0, r.err
    with zipfile.ZipFile(d / "p.npz") as z:
        assert sorted(z.namelist()) == ["free.npy", "meta.npy", "phi.npy", "state.npy"]


# -- paths.csv, read back by render ------------------------------------------------------------

path_token = st.sampled_from(["nan", "inf", "-1", "0", "3", "3.5", "1e300", "", "a", '"', "39",
                              "29", "40", "-0.6", "1e-300", '"x,y"']) | st.floats().map(repr)


@st.composite
def paths_csvs(draw, good: bytes):
    lines = good.decode().splitlines()
    out = [lines[0]] if draw(st.integers(0, 9)) else [draw(st.text(max_size=20))]
    body = [line.split(",") for line in lines[1:draw(st.integers(2, len(lines)))]]
    for _ in range(draw(st.sampled_from([0, 0, 1, 2, 3]))):       # a few cells changed
        parts = body[draw(st.integers(0, len(body) - 1))]
        parts[draw(st.integers(0, len(parts) - 1))] = draw(path_token)
    if draw(st.integers(0, 9)) == 0:                               # a row cut short
        parts = body[draw(st.integers(0, len(body) - 1))]
        del parts[draw(st.integers(0, len(parts))):]
    out += [",".join(parts) for parts in body]
    return _edit_bytes(("\n".join(out) + "\n").encode(), draw(text_edit))


def _good_paths(workdir) -> bytes:
    d = workdir()
    from fluidplan.cli.main import main

    try:
        main(["plan", "--reuse", str(workdir.root / "pot.npz"), "--start", "3,3", "--start",
              "5,12", "-o", str(d), "-q"])
    except SystemExit as exc:
        assert exc.code == 0
    return (d / "paths.csv").read_bytes()


def test_fuzz_paths_csv_through_render(cli, workdir):
    good = _good_paths(workdir)

    @QUICK
    @given(paths_csvs(good), st.sampled_from([(), ("--layers", "map,paths"), ("--scale", "2")]))
    def run(data, extra):
        _render(cli, workdir, data, extra)

    RENDER_EXITS.clear()
    run()
    assert RENDER_EXITS.get(0, 0) > 0 and RENDER_EXITS.get(2, 0) > 0, RENDER_EXITS


@pytest.mark.slow
def test_fuzz_paths_csv_through_render_long(cli, workdir):
    good = _good_paths(workdir)

    @LONG
    @given(paths_csvs(good), st.sampled_from([(), ("--layers", "map,paths"), ("--scale", "2")]))
    def run(data, extra):
        _render(cli, workdir, data, extra)

    run()


RENDER_EXITS: dict[int, int] = {}


def _render(cli, workdir, data, extra):
    d = workdir()
    (d / "paths.csv").write_bytes(data)
    r = cli("render", workdir.root / "pot.npz", "--paths", d / "paths.csv", "-o", d / "o.png",
            *extra)
    RENDER_EXITS[r.code] = RENDER_EXITS.get(r.code, 0) + 1
    assert_clean_exit(r, (0, 2))
    if r.code == 2:
        assert not (d / "o.png").exists()


# -- issue 14: files a scenario reaches, and special files as outputs --------------------------

def _hostile_file(d: Path, kind: str, name: str) -> str:
    """Make ``d / name`` of ``kind`` (or leave it absent); returns the text a YAML names it
    by.  Devices are made only under the test's folder, with majors that cannot write."""
    import os
    import stat

    p = d / name
    if kind == "good-map":
        Image.fromarray(np.where(room(), 255, 0).astype(np.uint8), "L").save(p, format="PNG")
    elif kind == "good-csv":
        p.write_text("x,y\n5,5\n")
    elif kind == "fifo":
        os.mkfifo(p)
    elif kind == "zero-device":
        try:
            os.mknod(p, stat.S_IFCHR | 0o666, os.makedev(1, 5))
        except OSError:
            os.mkfifo(p)
    elif kind == "directory":
        p.mkdir()
    elif kind == "dangling-link":
        p.symlink_to(d / "nowhere" / "at-all")
    elif kind == "link-loop":
        p.symlink_to(p)
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "binary":
        p.write_bytes(bytes(range(256)) * 8)
    elif kind == "the-scenario":
        return "s.yaml"
    elif kind == "too-long":
        return "x" * 300
    elif kind == "nul":
        return "a\\0b"
    elif kind == "newline":
        return "a\\nb"
    return name


REACHED_KINDS = ["good-map", "good-csv", "fifo", "zero-device", "directory", "dangling-link",
                 "link-loop", "empty", "binary", "the-scenario", "too-long", "nul", "newline",
                 "absent"]


def _snapshot(d: Path) -> dict:
    import os

    out = {}
    for p in d.rglob("*"):
        st = os.lstat(p)
        data = p.read_bytes() if p.is_file() and not p.is_symlink() else None
        out[p] = (st.st_mode, data)
    return out


def _reached(cli, workdir, map_kind, starts_kind, image_kind, command):
    d = workdir()
    ros = image_kind != "none"
    map_name = _hostile_file(d, map_kind if not ros else "good-map", "m.png")
    if ros:
        image = _hostile_file(d, image_kind, "img.pgm")
        (d / "r.yaml").write_text(f'image: "{image}"\nresolution: 1.0\norigin: [0, 0, 0]\n')
        map_name = "r.yaml"
    starts = _hostile_file(d, starts_kind, "st.csv")
    (d / "s.yaml").write_text(f'version: 1\nmap: "{map_name}"\ngoal: [17, 12]\n'
                              f'starts: "{starts}"\nrobots: [{{name: a, start: [3, 3]}}]\n')
    before = _snapshot(d)
    if command == "plan":
        r = cli("plan", "--reuse", workdir.root / "pot.npz", "-s", d / "s.yaml", "-o",
                d / "out", "-q")
    elif command == "run":
        r = cli("run", d / "s.yaml", "-o", d / "out", "-q")
    else:
        r = cli(command, d / "s.yaml")
    assert_clean_exit(r)
    after = _snapshot(d)
    assert {p: v for p, v in after.items() if p in before} == before   # no input changed
    if r.code == 2:
        assert not (d / "out").exists()


(test_fuzz_files_a_scenario_reaches, test_fuzz_files_a_scenario_reaches_long) = both(
    st.sampled_from(REACHED_KINDS), st.sampled_from(REACHED_KINDS),
    st.sampled_from(["none"] * 3 + REACHED_KINDS), st.sampled_from(["check", "run", "plan"])
)(_reached)


OUTPUT_KINDS = ["fresh", "nested", "existing", "null-device", "fifo", "socket", "directory",
                "link-to-null", "link-to-input", "hard-link-to-input", "local-device",
                "block-device", "dangling-link", "input-itself", "long-name"]


def _output_target(d: Path, kind: str, suffix: str):
    """An output path of ``kind``; returns (path, a FIFO reader thread to join or None)."""
    import os
    import socket
    import stat

    from tests.cli.failures import FifoReader

    p = d / f"target{suffix}"
    devices = {"null-device": (stat.S_IFCHR, 1, 3), "local-device": (stat.S_IFCHR, 240, 0),
               "block-device": (stat.S_IFBLK, 240, 0)}
    reader = None
    if kind == "nested":
        p = d / "a" / "b" / f"target{suffix}"
    elif kind == "existing":
        p.write_bytes(b"old")
    elif kind in devices:
        mode, major, minor = devices[kind]
        try:
            os.mknod(p, mode | 0o666, os.makedev(major, minor))
        except OSError:
            pytest.skip("no device nodes here")
    elif kind == "fifo":
        os.mkfifo(p)
        reader = FifoReader(p)
        reader.start()
    elif kind == "socket":
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(p))
        s.close()
    elif kind == "directory":
        p.mkdir()
    elif kind == "link-to-null":
        try:
            os.mknod(d / "null", stat.S_IFCHR | 0o666, os.makedev(1, 3))
        except OSError:
            pytest.skip("no device nodes here")
        p.symlink_to("null")
    elif kind == "link-to-input":
        p.symlink_to("room.png")
    elif kind == "hard-link-to-input":
        os.link(d / "room.png", p)
    elif kind == "dangling-link":
        p.symlink_to("made" + os.sep + "here" + suffix)
    elif kind == "input-itself":
        p = d / "room.png"
    elif kind == "long-name":
        p = d / ("y" * 260 + suffix)
    return p, reader


def _special_outputs(cli, workdir, kind, command):
    d = workdir()
    save_map(d / "room.png", room())
    (d / "s.yaml").write_text("version: 1\nmap: room.png\ngoal: [17, 12]\n"
                              "robots: [{name: a, start: [3, 3]}]\n")
    suffix = ".npz" if command == "solve" else ".png"
    target, reader = _output_target(d, kind, suffix)
    before = _snapshot(d)
    pot = workdir.root / "pot.npz"
    args = {"solve": ("solve", d / "room.png", "--goal", "17,12", "-o", target),
            "plan": ("plan", "--reuse", pot, "-s", d / "s.yaml", "-o", d / "out",
                     "--overlay", target),
            "render": ("render", pot, "-s", d / "s.yaml", "-o", target),
            "run": ("run", d / "s.yaml", "-o", target)}[command]      # OUTDIR itself
    r = cli(*args, "-q")
    if reader is not None:
        import os

        try:                                     # nothing was written: free the reader
            os.close(os.open(target, os.O_WRONLY | os.O_NONBLOCK))
        except OSError:
            pass                                 # it has read everything and is gone
        reader.join()
    assert_clean_exit(r, (0, 2))
    after = _snapshot(d)
    for p, (mode, data) in before.items():      # inputs and special files as they were
        if p.name in ("room.png", "s.yaml", "null") or not (mode & 0o100000):
            assert after[p][0] == mode, p
            if p.name in ("room.png", "s.yaml"):
                assert after[p][1] == data, p
    assert not [p for p in d.rglob(".*.tmp")]


(test_fuzz_special_files_as_outputs, test_fuzz_special_files_as_outputs_long) = both(
    st.sampled_from(OUTPUT_KINDS), st.sampled_from(["solve", "plan", "render", "run"])
)(_special_outputs)
