"""fluidplan plan --reuse and fluidplan run: outputs, statuses and exit codes."""

from __future__ import annotations

import csv
import json
import stat
import zipfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fluidplan.io.potential_npz import phi_digest
from tests.cli.failures import (
    FifoReader,
    assert_same,
    assert_untouched,
    device,
    endless,
    fifo,
    is_kind,
    no_temporaries,
    one_line_error,
    read_csv,
    scenario,
    scenario_with_inputs,
    seed_outputs,
    snapshot,
    write,
)
from tests.conftest import save_map
from tests.helpers import check_path


@pytest.fixture()
def potential(cli, room_map, tmp_path):
    path, free = room_map
    out = tmp_path / "p.npz"
    assert cli("solve", path, "--goal", "35,20", "-o", out).code == 0
    return out, free


def test_plan_reuse_all_reached(cli, potential, tmp_path):
    pot, free = potential
    r = cli("plan", "--reuse", pot, "--start", "3,3", "--start", "10,25,45", "-o",
            tmp_path / "o")
    assert r.code == 0, r.err
    rows = read_csv(tmp_path / "o" / "paths.csv")
    assert list(rows[0]) == ["path_id", "step", "x", "y", "theta", "col", "row", "phi", "speed",
                             "time", "motion"]
    for name in ("start1", "start2"):
        motion = [r["motion"] for r in rows if r["path_id"] == name]
        assert motion[0] == "start" and set(motion[1:]) == {"move"}
    summary = read_csv(tmp_path / "o" / "summary.csv")
    assert [s["status"] for s in summary] == ["reached", "reached"]
    for name in ("start1", "start2"):
        pts = [(float(r["col"]), float(r["row"])) for r in rows if r["path_id"] == name]
        xs, ys = zip(*pts, strict=True)
        assert check_path(free, xs, ys, goal=(20, 35)) == []
        t = [float(r["time"]) for r in rows if r["path_id"] == name]
        assert all(b >= a for a, b in zip(t, t[1:], strict=False))
    first = [r for r in rows if r["path_id"] == "start2"][0]
    assert float(first["theta"]) == pytest.approx(45.0)


def test_mixed_good_and_bad_starts_exit_3(cli, potential, tmp_path):
    pot, _ = potential
    starts = tmp_path / "s.csv"
    starts.write_text("x,y,name\n3,3,good\n0,0,wall\n500,5,off\n33,4,pocket\n")
    r = cli("plan", "--reuse", pot, "--starts", starts, "-o", tmp_path / "o", "--json")
    assert r.code == 3
    doc = json.loads(r.out)
    status = {p["path_id"]: p["status"] for p in doc["paths"]}
    assert status == {"good": "reached", "wall": "start_blocked", "off": "off_map",
                      "pocket": "unreachable"}
    summary = read_csv(tmp_path / "o" / "summary.csv")
    assert {s["path_id"]: s["status"] for s in summary} == status
    # every status but reached says why, in the CSV and the JSON alike
    reasons = {s["path_id"]: s["reason"] for s in summary}
    assert reasons == {"good": "", "wall": "the start lies on an obstacle (cell col=0, row=0)",
                       "off": "the start is off the map (40 x 30 cells)",
                       "pocket": "the start's free region holds no goal"}
    assert {p["path_id"]: p["reason"] for p in doc["paths"]} == reasons


def test_bad_starts_file_is_exit_2(cli, potential, tmp_path):
    pot, _ = potential
    starts = tmp_path / "s.csv"
    starts.write_text("x,y\n3,3\n4,x\n")
    r = cli("plan", "--reuse", pot, "--starts", starts, "-o", tmp_path / "o")
    assert r.code == 2 and "s.csv:3" in r.err and "not a number" in r.err
    assert not (tmp_path / "o" / "paths.csv").exists()


def test_no_starts_is_exit_2(cli, potential, tmp_path):
    pot, _ = potential
    r = cli("plan", "--reuse", pot, "-o", tmp_path / "o")
    assert r.code == 2 and "no starts" in r.err


def test_plan_equals_plan_after_fresh_solve(cli, room_map, potential, tmp_path):
    """black's assert_stable, for us: plan --reuse == planning right after solving."""
    import fluidplan

    pot, _ = potential
    r = cli("plan", "--reuse", pot, "--start", "3,3", "--start", "15,27", "-o", tmp_path / "a")
    assert r.code == 0
    fresh = fluidplan.solve_map(room_map[0], (35, 20))
    paths = fluidplan.plan(fresh, [(3, 3), (15, 27)])
    rows = read_csv(tmp_path / "a" / "paths.csv")
    for p, name in zip(paths, ("start1", "start2"), strict=True):
        xs = np.array([float(r["col"]) for r in rows if r["path_id"] == name])
        np.testing.assert_allclose(xs, p.x, atol=1e-3)


def test_methods(cli, potential, tmp_path):
    pot, free = potential
    for method in ("sfm", "fdc", "streamline", "shortest"):
        r = cli("plan", "--reuse", pot, "--start", "3,3", "--method", method, "-o",
                tmp_path / method)
        assert r.code == 0, (method, r.err)


def test_overlay_and_determinism(cli, potential, tmp_path):
    pot, _ = potential
    for d in ("a", "b"):
        r = cli("plan", "--reuse", pot, "--start", "3,3", "-o", tmp_path / d, "--overlay",
                tmp_path / d / "ov.png")
        assert r.code == 0
    for f in ("paths.csv", "ov.png"):
        assert (tmp_path / "a" / f).read_bytes() == (tmp_path / "b" / f).read_bytes()


def test_foreign_or_truncated_potential(cli, potential, tmp_path):
    pot, _ = potential
    data = pot.read_bytes()
    bad = tmp_path / "trunc.npz"
    bad.write_bytes(data[: len(data) // 2])
    r = cli("plan", "--reuse", bad, "--start", "3,3", "-o", tmp_path / "o")
    assert r.code == 2 and "trunc.npz" in r.err
    np.savez(tmp_path / "foreign.npz", phi=np.zeros((3, 3)))
    r = cli("plan", "--reuse", tmp_path / "foreign.npz", "--start", "1,1", "-o", tmp_path / "o")
    assert r.code == 2 and "not a fluidplan potential" in r.err
    assert not (tmp_path / "o").exists()


def test_run_scenario(cli, room_map, tmp_path):
    path, free = room_map
    scen = tmp_path / "s.yaml"
    scen.write_text(f"version: 1\nmap: {path.name}\ngoal: [35, 20]\n"
                    "robots:\n  - {name: a, start: [3, 3]}\n  - {name: b, start: [10, 25]}\n")
    r = cli("run", scen, "-o", tmp_path / "out")
    assert r.code == 0, r.err
    for f in ("potential.npz", "paths.csv", "summary.csv", "overlay.png"):
        assert (tmp_path / "out" / f).stat().st_size > 0
    r = cli("plan", "--reuse", tmp_path / "out" / "potential.npz", "-s", scen, "-o",
            tmp_path / "again")
    assert r.code == 0
    assert (tmp_path / "out" / "paths.csv").read_bytes() == (
        tmp_path / "again" / "paths.csv").read_bytes()


def test_plan_refuses_another_maps_potential(cli, potential, tmp_path):
    pot, free = potential
    other = free.copy()
    other[10, 10] = False
    from tests.conftest import save_map

    save_map(tmp_path / "other.png", other)
    scen = tmp_path / "s.yaml"
    scen.write_text("version: 1\nmap: other.png\ngoal: [35, 20]\n"
                    "robots: [{name: a, start: [3, 3]}]\n")
    r = cli("plan", "--reuse", pot, "-s", scen, "-o", tmp_path / "o")
    assert r.code == 2 and "another map" in r.err


def _shapes_scenario(tmp_path, robots):
    from tests.builders import three_rooms
    from tests.conftest import save_map

    save_map(tmp_path / "rooms.png", three_rooms())
    scen = tmp_path / "s.yaml"
    scen.write_text("version: 1\nmap: rooms.png\ngoal: [60, 60]\nrobots:\n" + robots)
    return scen


def test_plan_reuse_never_solves_nor_builds_a_configuration_space(cli, tmp_path, monkeypatch):
    scen = _shapes_scenario(tmp_path, "  - {name: cart, start: [12, 20, 90], "
                                      "shape: {type: rectangle, length: 10, width: 3}}\n")
    assert cli("solve", "-s", scen, "-o", tmp_path / "p.npz", "-q").code == 0

    def refuse(*a, **k):
        raise AssertionError("plan --reuse solved something")

    import fluidplan.core.potential as potential
    import fluidplan.core.shapes.cspace as cspace
    import fluidplan.core.solution as solution

    monkeypatch.setattr(potential, "solve_potential", refuse)
    monkeypatch.setattr(solution, "solve_potential", refuse)
    monkeypatch.setattr(cspace, "_compute_tables", refuse)
    r = cli("plan", "--reuse", tmp_path / "p.npz", "-s", scen, "-o", tmp_path / "o")
    assert r.code == 0, r.err
    assert "cart,reached" in (tmp_path / "o" / "summary.csv").read_text()


def test_a_shape_the_potential_lacks_names_the_command_that_adds_it(cli, tmp_path):
    scen = _shapes_scenario(tmp_path, "  - {name: cart, start: [12, 20, 90], "
                                      "shape: {type: rectangle, length: 10, width: 3}}\n")
    assert cli("solve", tmp_path / "rooms.png", "--goal", "60,60", "-o", tmp_path / "p.npz",
               "-q").code == 0
    r = cli("plan", "--reuse", tmp_path / "p.npz", "-s", scen, "-o", tmp_path / "o")
    assert r.code == 2 and r.err.count("\n") == 1
    assert "'cart'" in r.err and "rectangle" in r.err
    assert f"fluidplan solve -s {scen} -o {tmp_path / 'p.npz'}" in r.err
    assert not (tmp_path / "o").exists()


# -- failures --------------------------------------------------------------------------------

def test_absurd_start_coordinates(cli, room, room_potential):
    folder, _, _ = room
    write(folder / "s.csv", "x,y\n3,3\n1e16,3\n")
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", folder / "o")
    one_line_error(r, 2, "s.csv:3", "column 'x'", "at most 1e+15")
    r = cli("plan", "--reuse", room_potential, "--start", "3,1e300", "-o", folder / "o")
    one_line_error(r, 2, "--start", "at most 1e+15")
    assert not (folder / "o").exists()
    write(folder / "s.csv", "x,y\n3,3\n1e15,3\n")          # far off the map: a status
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", folder / "o")
    assert r.code == 3 and "start2: off_map (the start is off the map" in r.err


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
def test_truncated_foreign_and_tampered_potentials(cli, room, room_potential, case):
    folder, _, _ = room
    bad, text = _bad_potentials(folder, room_potential)[case]
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv", "overlay.png"])
    r = cli("plan", "--reuse", bad, "--start", "3,3", "-o", out, "--overlay",
            out / "overlay.png")
    one_line_error(r, 2, bad.name, text)
    assert_untouched(out, old)


def test_potential_of_another_map_than_the_scenarios(cli, room, room_potential):
    folder, _, free = room
    other = free.copy()
    other[10, 10] = False
    save_map(folder / "other.png", other)
    scen = write(folder / "s.yaml", "version: 1\nmap: other.png\ngoal: [35, 20]\n"
                                    "robots: [{name: a, start: [3, 3]}]\n")
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    r = cli("plan", "--reuse", room_potential, "-s", scen, "-o", out)
    one_line_error(r, 2, "pot.npz", "another map", "other.png")
    assert_untouched(out, old)
    # the same map under another name is the same map: accepted
    (folder / "copy.png").write_bytes((folder / "room.png").read_bytes())
    write(folder / "s2.yaml", "version: 1\nmap: copy.png\ngoal: [35, 20]\n"
                              "robots: [{name: a, start: [3, 3]}]\n")
    assert cli("plan", "--reuse", room_potential, "-s", folder / "s2.yaml", "-o", out).code == 0


def test_potential_path_problems(cli, room, room_potential):
    folder, _, _ = room
    one_line_error(cli("plan", "--reuse", folder / "none.npz", "--start", "3,3", "-o",
                       folder / "o"), 2, "none.npz", "not found")
    one_line_error(cli("plan", "--reuse", folder, "--start", "3,3", "-o", folder / "o"), 2,
                   "--reuse", "directory")
    assert not (folder / "o").exists()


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
def test_bad_start_csv_names_the_line(cli, room, room_potential, text, where, msg, value):
    folder, _, _ = room
    (folder / "s.csv").write_bytes(text.encode())
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", out)
    one_line_error(r, 2, where, msg, value)
    assert_untouched(out, old)


def test_oversized_csv_field(cli, room, room_potential):
    folder, _, _ = room
    write(folder / "s.csv", "x,y\n3,3\n" + "3" * 200_000 + ",3\n")
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", folder / "o")
    one_line_error(r, 2, "s.csv:3", "not valid CSV", "field limit")
    assert not (folder / "o").exists()


def test_bad_start_arguments(cli, room, room_potential):
    folder, _, _ = room
    for arg, text in (("3", "X,Y[,THETA]"), ("a,b", "numbers"), ("1,2,3,4", "X,Y[,THETA]"),
                      ("inf,3", "finite")):
        r = cli("plan", "--reuse", room_potential, "--start", arg, "-o", folder / "o")
        one_line_error(r, 2, "--start", repr(arg), text)
    assert not (folder / "o").exists()


def test_names_that_need_quoting_survive_in_the_csvs(cli, room, room_potential):
    folder, _, free = room
    write(folder / "s.csv", 'x,y,name\n3,3,"a,b"\n4,4,"say ""hi"""\n5,5,plain\n')
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", folder / "o")
    assert r.code == 0, r.err
    for f in ("paths.csv", "summary.csv"):
        with open(folder / "o" / f, newline="") as fh:
            rows = list(csv.reader(fh))
        assert len({len(row) for row in rows}) == 1, f
        assert {row[0] for row in rows[1:]} == {"a,b", 'say "hi"', "plain"}


def test_mixed_good_and_bad_starts(cli, room, room_potential):
    folder, _, free = room
    write(folder / "s.csv", "x,y,name\n3,3,good\n0,0,wall\n20,5,door_wall\n500,5,off\n"
                            "-3,4,neg\n33,4,pocket\n10,25,good2\n")
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv", "overlay.png"])
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", out,
            "--overlay", out / "overlay.png")
    assert r.code == 3, r.err
    # a warning names every start that did not reach, one line each
    lines = r.err.strip().splitlines()
    assert lines == [f"fluidplan: warning: {n}: {s}" for n, s in (
        ("wall", "start_blocked (the start lies on an obstacle (cell col=0, row=0))"),
        ("door_wall", "start_blocked (the start lies on an obstacle (cell col=20, row=5))"),
        ("off", "off_map (the start is off the map (40 x 30 cells))"),
        ("neg", "off_map (the start is off the map (40 x 30 cells))"),
        ("pocket", "unreachable (the start's free region holds no goal)"))]
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", out,
            "--overlay", out / "overlay.png", "--json")
    assert r.code == 3, r.err
    assert "Traceback" not in r.err
    want = {"good": "reached", "wall": "start_blocked", "door_wall": "start_blocked",
            "off": "off_map", "neg": "off_map", "pocket": "unreachable",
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


def test_output_path_is_a_directory(cli, room, room_potential):
    folder, png, _ = room
    (folder / "d").mkdir()
    r = cli("solve", png, "--goal", "35,20", "-o", folder / "d")
    one_line_error(r, 2, "'-o' / '--output'", "is a directory")
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", folder / "o", "--overlay",
            folder / "d")
    one_line_error(r, 2, "--overlay", "is a directory")
    assert not (folder / "o").exists()
    # paths.csv is a folder: refused before anything is planned or written
    out = folder / "out"
    (out / "paths.csv").mkdir(parents=True)
    (out / "summary.csv").write_bytes(b"earlier\n")
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", out)
    one_line_error(r, 2, "paths.csv", "output path is a directory")
    assert (out / "summary.csv").read_bytes() == b"earlier\n"
    # -o is a file
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", png)
    one_line_error(r, 2, "room.png", "is a file")
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")
    r = cli("run", scen, "-o", folder / "s.yaml")
    one_line_error(r, 2, "s.yaml", "is a file")
    no_temporaries(folder, out)


def test_overlay_in_a_missing_folder_is_created(cli, room, room_potential):
    """Every output's folder is created, as -o OUTDIR is: the overlay's too."""
    folder, _, _ = room
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", folder / "o", "--overlay",
            folder / "new" / "deeper" / "ov.png")
    assert r.code == 0, r.err
    assert (folder / "new" / "deeper" / "ov.png").stat().st_size > 0
    r = cli("solve", folder / "room.png", "--goal", "35,20", "-o", folder / "a" / "b" / "p.npz",
            "-q")
    assert r.code == 0 and (folder / "a" / "b" / "p.npz").exists()


def test_overlay_that_cannot_be_written_writes_no_csv_either(cli, room, room_potential):
    folder, _, _ = room
    (folder / "afile").write_bytes(b"x")
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", out, "--overlay",
            folder / "afile" / "ov.png")
    one_line_error(r, 2, "afile", "not a directory")
    assert_untouched(out, old)


def test_refuses_to_overwrite_inputs(cli, room, room_potential):
    folder, png, _ = room
    before = room_potential.read_bytes()
    write(folder / "s.csv", "x,y\n3,3\n")
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", folder,
            "--overlay", room_potential)
    one_line_error(r, 2, "pot.npz", "only PNG images are written")
    assert room_potential.read_bytes() == before
    (folder / "pot.png").hardlink_to(room_potential)        # the potential under a PNG name
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", folder,
            "--overlay", folder / "pot.png")
    one_line_error(r, 2, "pot.png", "overwrite an input")
    assert room_potential.read_bytes() == before
    out = folder / "out"
    out.mkdir()
    (out / "ov.png").symlink_to("paths.csv")       # the overlay would land on paths.csv
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", out, "--overlay",
            out / "ov.png")
    one_line_error(r, 2, "ov.png", "two outputs would be written to the same file")
    assert [p.name for p in out.iterdir()] == ["ov.png"]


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


def test_many_unreached_starts_are_counted_not_listed(cli, room, room_potential):
    folder, _, _ = room
    rows = "".join(f"{500 + i},5,far{i}\n" for i in range(30))
    write(folder / "s.csv", "x,y,name\n3,3,good\n" + rows)
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", folder / "o")
    assert r.code == 3
    lines = r.err.strip().splitlines()
    assert len(lines) == 21 and lines[0].startswith("fluidplan: warning: far0: off_map")
    assert lines[-1] == ("fluidplan: warning: ... and 10 more that did not reach their goal "
                         "(summary.csv gives each reason)")
    assert len(read_csv(folder / "o" / "summary.csv")) == 31


def test_world_frame_angles_are_radians_in_and_out(cli, tmp_path):
    """REP-103: on a ROS map every angle is radians, counter-clockwise from +x.

    Each pose after the first faces along the step that reaches it: its theta
    is recomputed here from the world x, y columns with atan2, independently
    of the planner's grid-frame headings.  The first pose keeps the start's.
    """
    import math
    from pathlib import Path

    ros = Path(__file__).resolve().parents[1] / "fixtures" / "rosmaps" / "depot" / "depot.yaml"
    pot = tmp_path / "p.npz"
    assert cli("solve", ros, "--goal", "25,5", "-o", pot, "-q").code == 0
    r = cli("plan", "--reuse", pot, "--start", "3,3,1.25", "--clearance", "0", "-o",
            tmp_path / "o", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["angle_unit"] == "radians" and doc["frame"] == "world"
    rows = read_csv(tmp_path / "o" / "paths.csv")
    x = np.array([float(r["x"]) for r in rows])
    y = np.array([float(r["y"]) for r in rows])
    th = np.array([float(r["theta"]) for r in rows])
    assert abs(th[0] - 1.25) < 1e-6
    step = np.hypot(np.diff(x), np.diff(y)) > 1e-9
    want = np.arctan2(np.diff(y), np.diff(x))[step]
    got = th[1:][step]
    assert np.all(np.abs(np.angle(np.exp(1j * (got - want)))) < 2e-3)
    assert np.all((th >= -math.pi) & (th < math.pi))


# -- issue 14 --------------------------------------------------------------------------------

def _plan_indirect(f: dict[str, Path], folder: Path, pot: Path):
    """plan arguments whose outputs land on an input the scenario reaches."""
    return {
        "overlay-on-the-map": (("-s", f["scenario"], "-o", folder / "o", "--overlay", f["map"]),
                               "room.png", "the map"),
        "paths-on-the-start-list": (("-s", f["scenario"], "-o", folder / "csvs"),
                                    "paths.csv", "the start list of"),
        "overlay-on-a-ros-image": (("-s", f["ros_scenario"], "-o", folder / "o", "--overlay",
                                    folder / "pgm.png"), "pgm.png", "the map image of"),
        "summary-on-the-starts-file": (("--starts", folder / "csvs" / "summary.csv", "-o",
                                        folder / "csvs"), "summary.csv", "an input"),
    }


PLAN_INDIRECT = ("overlay-on-the-map", "paths-on-the-start-list", "overlay-on-a-ros-image",
                 "summary-on-the-starts-file")


@pytest.mark.parametrize("case", PLAN_INDIRECT)
def test_plan_never_overwrites_an_input_reached_indirectly(cli, room, case):
    folder, png, _ = room
    f = scenario_with_inputs(folder, png)
    (folder / "csvs").mkdir()
    (folder / "csvs" / "paths.csv").write_text("x,y,name\n10,25,csv\n")
    (folder / "csvs" / "summary.csv").write_text("x,y\n10,25\n")
    f["paths"], f["summary"] = folder / "csvs" / "paths.csv", folder / "csvs" / "summary.csv"
    write(f["scenario"], f["scenario"].read_text().replace("st.csv", "csvs/paths.csv"))
    (folder / "pgm.png").hardlink_to(f["pgm"])
    pot = folder / "pot.npz"
    src = f["ros_scenario"] if case == "overlay-on-a-ros-image" else f["scenario"]
    assert cli("solve", "-s", src, "-o", pot, "-q").code == 0
    args, named, what = _plan_indirect(f, folder, pot)[case]
    before = snapshot(f.values())
    r = cli("plan", "--reuse", pot, *args)
    one_line_error(r, 2, named, "output would overwrite an input file", what)
    assert_same(before)
    assert not (folder / "o").exists()


def test_overlay_to_special_files(cli, room, room_potential):
    folder, _, _ = room
    null = device(folder / "null", 1, 3)
    other = device(folder / "local", 240, 1)
    pipe = fifo(folder / "pipe")
    out = folder / "out"
    base = ("plan", "--reuse", room_potential, "--start", "3,3", "-o", out, "-q")
    assert cli(*base, "--overlay", null).code == 0
    assert is_kind(null, stat.S_ISCHR) and (out / "paths.csv").exists()
    reader = FifoReader(pipe)
    reader.start()
    r = cli(*base, "--overlay", pipe)
    reader.join()
    assert r.code == 0, r.err
    assert reader.data.startswith(b"\x89PNG\r\n\x1a\n") and is_kind(pipe, stat.S_ISFIFO)
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    one_line_error(cli(*base, "--overlay", other), 2, "local", "character device")
    assert_untouched(out, old)
    assert is_kind(other, stat.S_ISCHR)


GOAL_SOURCE_FRAME = [
    # (scenario body after 'version' and 'map', key named, the scenario's value, the file's)
    ("goal: [10, 25]\n", "goal", "goal [10, 25]", "goal [35, 20]"),
    ("goal: [35.4, 20.2]\nsource_model: point\nsources: [{at: [3, 3]}]\n", "source_model",
     "source_model point", "source_model distributed"),
    ("sinks: [{at: [35, 20], rate: 2}]\n", "sinks", "sinks [35, 20] rate 2",
     "sinks [35, 20]"),
    ("sinks: [{at: [35, 20]}, {at: [10, 25]}]\n", "sinks", "[35, 20], [10, 25]]",
     "sinks [35, 20]"),
    ("goal: [35, 20]\nframe: world\nresolution: 0.5\n", "frame", "frame world", "frame grid"),
]


@pytest.mark.parametrize("body,key,asked,solved", GOAL_SOURCE_FRAME)
def test_plan_reuse_refuses_a_scenario_the_potential_disagrees_with(cli, room, room_potential,
                                                                    body, key, asked, solved):
    """plan --reuse never solves: a goal, source model or frame the scenario asks for and
    the potential lacks is exit 2 naming the key and both values (SPEC v2)."""
    folder, _, _ = room
    if "frame: world" in body:       # the world frame: (col, row) (35, 20) is (17.75, 4.75)
        body = body.replace("goal: [35, 20]", "goal: [17.75, 4.75]")
    scen = write(folder / "s.yaml", "version: 1\nmap: room.png\n" + body
                 + "robots: [{name: a, start: [3, 3]}]\n")
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    r = cli("plan", "--reuse", room_potential, "-s", scen, "-o", out)
    one_line_error(r, 2, "s.yaml", f"{key}: the scenario asks for", asked, solved,
                   "plan --reuse never solves", f"fluidplan solve -s {scen}")
    assert_untouched(out, old)


def test_plan_reuse_compares_world_frame_resolution_origin_and_sources(cli, room):
    folder, png, _ = room
    head = "version: 1\nmap: room.png\nframe: world\n"
    a = write(folder / "a.yaml", head + "resolution: 0.5\norigin: [0, 0, 0]\n"
              "goal: [17.75, 4.75]\nsource_model: point\nsources: [{at: [1.75, 13.25]}]\n")
    pot = folder / "a.npz"
    assert cli("solve", "-s", a, "-o", pot, "-q").code == 0
    for name, body, key, asked, solved in (
            ("res", "resolution: 0.25\norigin: [0, 0, 0]\ngoal: [8.875, 2.375]\n"
             "source_model: point\nsources: [{at: [0.875, 6.625]}]\n", "resolution",
             "resolution 0.25", "resolution 0.5"),
            ("origin", "resolution: 0.5\norigin: [1, 0, 0]\ngoal: [18.75, 4.75]\n"
             "source_model: point\nsources: [{at: [2.75, 13.25]}]\n", "origin",
             "origin [1, 0, 0]", "origin [0, 0, 0]"),
            ("sources", "resolution: 0.5\norigin: [0, 0, 0]\ngoal: [17.75, 4.75]\n"
             "source_model: point\nsources: [{at: [5.25, 5.25]}]\n", "sources",
             "sources [5.25, 5.25]", "sources [1.75, 13.25]")):
        start = body.split("sources: [{at: ")[1].split("}")[0]
        if name == "sources":
            start = "[1.75, 13.25]"
        scen = write(folder / f"{name}.yaml",
                     head + body + f"robots: [{{name: r, start: {start}}}]\n")
        r = cli("plan", "--reuse", pot, "-s", scen, "-o", folder / "o")
        one_line_error(r, 2, f"{name}.yaml", f"{key}: the scenario asks for", asked, solved)
    # the same scenario, and one whose goal lies elsewhere in the same cell: accepted
    same = write(folder / "same.yaml", a.read_text().replace("[17.75, 4.75]", "[17.9, 4.6]")
                 + "robots: [{name: r, start: [1.75, 13.25]}]\n")
    r = cli("plan", "--reuse", pot, "-s", same, "-o", folder / "o")
    assert r.code == 0, r.err


def test_every_written_path_passes_the_segment_check_as_written(cli, tmp_path):
    """A one-cell maze, starts up to 0.49996 cells off their cell centres: the paths of
    every method, tightened or not, pass the independent check as paths.csv writes them
    (col, row rounded to 3 decimals) -- streamlines once clipped walls by ~1e-4 cells, and
    a start 0.49996 off its centre was written on the wall's edge."""
    from fluidplan.gallery import maze

    free = maze(41, 41, corridor=1, seed=0)
    save_map(tmp_path / "m.png", free)
    rows, cols = np.nonzero(free)
    goal = (int(cols[-1]), int(rows[-1]))
    rng = np.random.default_rng(0)
    pick = rng.choice(len(rows), 60, replace=False)
    offsets = np.concatenate([rng.uniform(-0.45, 0.45, (40, 2)),
                              rng.choice([-0.49996, 0.49996], (20, 2))])  # round to +-0.5
    write(tmp_path / "s.csv", "x,y\n" + "".join(
        f"{cols[i] + dx:.5f},{rows[i] + dy:.5f}\n" for i, (dx, dy) in zip(pick, offsets,
                                                                            strict=True)))
    pot = tmp_path / "p.npz"
    assert cli("solve", tmp_path / "m.png", "--goal", f"{goal[0]},{goal[1]}", "-o", pot,
               "-q").code == 0
    for tighten in ("true", "false"):
        scen = write(tmp_path / f"t{tighten}.yaml", f"version: 1\nmap: m.png\ngoal: {list(goal)}\n"
                     f"planner: {{tighten: {tighten}, spacing: 0.3}}\nstarts: s.csv\n")
        for method in ("streamline", "shortest", "sfm", "fdc"):
            out = tmp_path / f"{method}-{tighten}"
            r = cli("plan", "--reuse", pot, "-s", scen, "--method", method, "-o", out, "-q")
            assert r.code == 0, (method, r.err)
            rows_ = read_csv(out / "paths.csv")
            ids = {row["path_id"] for row in rows_}
            assert len(ids) == 60
            for pid in ids:
                xs = [float(row["col"]) for row in rows_ if row["path_id"] == pid]
                ys = [float(row["row"]) for row in rows_ if row["path_id"] == pid]
                assert check_path(free, xs, ys, goal=(goal[1], goal[0])) == [], (method, pid)


@pytest.mark.parametrize("option,kind", [("--reuse", "fifo"), ("--reuse", "zero"),
                                         ("--starts", "fifo"), ("--starts", "zero"),
                                         ("--starts", f"sparse:{(1 << 30) + 1}")])
def test_endless_inputs_of_plan_are_refused_unread(cli, room, room_potential, option, kind):
    folder, _, _ = room
    path, text = endless(folder, kind, "input.npz" if option == "--reuse" else "input.csv")
    args = {"--reuse": ("--reuse", path, "--start", "3,3"),
            "--starts": ("--reuse", room_potential, "--starts", path)}[option]
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    one_line_error(cli("plan", *args, "-o", out), 2, path.name, text)
    assert_untouched(out, old)


def test_a_start_list_read_past_its_cap_is_refused(cli, room, room_potential, monkeypatch):
    """A file whose size the kernel does not report (/proc) is read only up to the cap."""
    import fluidplan.io.starts_csv as starts_csv

    monkeypatch.setattr(starts_csv, "MAX_STARTS_BYTES", 64)
    folder, _, _ = room
    r = cli("plan", "--reuse", room_potential, "--starts", "/proc/self/maps", "-o", folder / "o")
    one_line_error(r, 2, "/proc/self/maps", "start list holds more than the 64 bytes")
    assert not (folder / "o").exists()


def _declared_bomb(path: Path, meta: dict, shape) -> Path:
    """A small file whose members declare ``shape`` arrays of zeros (deflated ~1000:1),
    with a meta that agrees with them -- everything a loader can check without reading."""
    import io

    from numpy.lib import format as npf

    def header(dtype):
        buf = io.BytesIO()
        npf.write_array_header_1_0(buf, {"descr": np.dtype(dtype).str, "fortran_order": False,
                                         "shape": shape})
        return buf.getvalue()

    meta = dict(meta, shape=list(shape), map_sha256="0" * 64, phi_sha256="0" * 64)
    with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED, compresslevel=1) as z:
        for key, dtype in (("phi", "<f8"), ("free", "|b1"), ("state", "|u1")):
            with z.open(f"{key}.npy", "w", force_zip64=True) as fh:
                fh.write(header(dtype))
                chunk = bytes(1 << 22)
                left = int(np.prod(shape)) * np.dtype(dtype).itemsize
                while left:
                    fh.write(chunk[:min(left, len(chunk))])
                    left -= min(left, len(chunk))
        buf = io.BytesIO()
        np.save(buf, np.array(json.dumps(meta)))
        z.writestr("meta.npy", buf.getvalue())
    return path


def test_a_potential_declaring_huge_arrays_is_refused_before_any_is_read(cli, room,
                                                                         room_potential,
                                                                         monkeypatch):
    """A few MB of file declaring 4e7-cell arrays: its meta is judged against the
    scenario's map, and its declared sizes against the memory left, before one array is
    read (allocated)."""
    import fluidplan.io.potential_npz as store

    folder, _, _ = room
    _, _, _, meta = _npz_parts(room_potential)
    bomb = _declared_bomb(folder / "bomb.npz", meta, (20_000, 2_000))
    assert bomb.stat().st_size < 2_000_000
    reads = []
    real_read = store._Member.read
    monkeypatch.setattr(store._Member, "read", lambda self: (reads.append(self.key),
                                                             real_read(self))[1])
    scen = scenario(folder, "goal: [35, 20]\nrobots: [{name: a, start: [3, 3]}]\n")
    r = cli("plan", "--reuse", bomb, "-s", scen, "-o", folder / "o")
    one_line_error(r, 2, "bomb.npz", "another map than the scenario's")
    assert reads == ["meta"]
    reads.clear()
    monkeypatch.setattr(store, "available_memory", lambda: 100 * 2**20)
    r = cli("plan", "--reuse", bomb, "--start", "3,3", "-o", folder / "o")
    one_line_error(r, 2, "bomb.npz", "its arrays declare 0.373 GiB", "can be allocated")
    assert reads == ["meta"]
    assert not (folder / "o").exists()


def test_the_map_of_a_potential_is_checked_before_its_phi_is_read(cli, room, room_potential,
                                                                  monkeypatch):
    import fluidplan.io.potential_npz as store

    folder, _, _ = room
    phi, free, state, meta = _npz_parts(room_potential)
    _save(folder / "t.npz", phi, free, state, dict(meta, map_sha256="f" * 64))
    reads = []
    real_read = store._Member.read
    monkeypatch.setattr(store._Member, "read", lambda self: (reads.append(self.key),
                                                             real_read(self))[1])
    one_line_error(cli("plan", "--reuse", folder / "t.npz", "--start", "3,3", "-o",
                       folder / "o"), 2, "t.npz", "map_sha256")
    assert "phi" not in reads and {"meta", "free", "state"} <= set(reads)


CSV_NAMES = [("cr", '"a\rb"', "U+000D"), ("lf", '"a\nb"', "U+000A"),
             ("osc", "\x1b]0;pwned\x07", "U+001B"), ("csi-c1", "a\x9b31mb", "U+009B"),
             ("rlo", "a\u202eb", "U+202E"), ("bom", "a\ufeff", "U+FEFF"),
             ("para-sep", "a\u2029b", "U+2029"), ("long", "y" * 201, "at most 200 characters"),
             ("nul", "a\x00b", "NUL")]


@pytest.mark.parametrize("case,field,text", CSV_NAMES)
def test_a_start_name_with_control_characters_is_refused(cli, room, room_potential, case,
                                                         field, text):
    """The same rule as for a scenario's robots: a NUL (the csv module refuses the line),
    CR, LF, escapes, bidi overrides, separators, an overlong name."""
    folder, _, _ = room
    (folder / "s.csv").write_bytes(f"x,y,name\n3,3,ok\n10,25,{field}\n".encode())
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv"])
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", out)
    one_line_error(r, 2, "s.csv:3", text)
    assert_untouched(out, old)


def test_the_api_cannot_write_a_name_the_readers_refuse(tmp_path, room_map):
    """Robots built in Python bypass the readers; the CSV writers apply the same rule."""
    import fluidplan
    from fluidplan.core.problem import Robot
    from fluidplan.errors import InputError
    from fluidplan.io.paths_csv import write_summary_csv

    sol = fluidplan.solve_map(room_map[0], (35, 20))
    paths = fluidplan.plan(sol, [Robot("a\x1b[2J", 3.0, 3.0)])
    with pytest.raises(InputError, match="control characters"):
        write_summary_csv(tmp_path / "s.csv", paths, sol.frame)
    assert not (tmp_path / "s.csv").exists()


def _waiting_on_flock(pid: int) -> bool:
    """/proc/locks lists a blocked flock of ``pid`` (a line with ``->``)."""
    with open("/proc/locks") as fh:
        return any("->" in line and "FLOCK" in line and f" {pid} " in f" {line} "
                   for line in fh)


@pytest.mark.skipif(not Path("/proc/locks").exists(), reason="reads /proc/locks")
def test_a_run_commits_its_outputs_as_one_unit_under_the_folder_lock(room, room_potential):
    """While another run holds the output folder, a run waits with every output staged;
    then all of them appear together (never paths.csv of one run beside summary.csv of
    another)."""
    import fcntl
    import os
    import subprocess
    import time

    from tests.cli.failures import FLUIDPLAN

    folder, _, _ = room
    out = folder / "out"
    old = seed_outputs(out, ["paths.csv", "summary.csv", "o.png"])
    fd = os.open(out, os.O_RDONLY)
    fcntl.flock(fd, fcntl.LOCK_EX)                 # another run, committing
    try:
        proc = subprocess.Popen([str(FLUIDPLAN), "plan", "--reuse", str(room_potential),
                                 "--start", "3,3", "--start", "10,25", "-o", str(out),
                                 "--overlay", str(out / "o.png"), "-q"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        while not _waiting_on_flock(proc.pid):     # staged, and waiting for the lock
            assert proc.poll() is None, proc.communicate()
            time.sleep(0.01)
        assert {p.name: p.read_bytes() for p in out.iterdir()
                if not p.name.startswith(".")} == old
        assert len([p for p in out.iterdir() if p.name.endswith(".tmp")]) == 3
    finally:
        os.close(fd)                               # the other run is done
    assert proc.wait() == 0, proc.communicate()
    assert {r["path_id"] for r in read_csv(out / "paths.csv")} == {"start1", "start2"}
    assert {r["path_id"] for r in read_csv(out / "summary.csv")} == {"start1", "start2"}
    assert (out / "o.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    no_temporaries(out)


@pytest.mark.slow
def test_concurrent_runs_into_one_folder_leave_one_complete_set(room, room_potential):
    import subprocess

    from tests.cli.failures import FLUIDPLAN

    folder, _, _ = room
    out = folder / "out"
    for _ in range(10):
        procs = [subprocess.Popen([str(FLUIDPLAN), "plan", "--reuse", str(room_potential),
                                   "--start", start, "-o", str(out), "--overlay",
                                   str(out / "o.png"), "-q"])
                 for start in ("3,3", "10,25", "5,20", "15,5")]
        assert [p.wait() for p in procs] == [0, 0, 0, 0]
        paths = {r["path_id"] for r in read_csv(out / "paths.csv")}
        summary = read_csv(out / "summary.csv")
        assert paths == {"start1"} and len(summary) == 1
        first = [r for r in read_csv(out / "paths.csv")][0]
        assert (float(first["col"]), float(first["row"])) == (float(summary[0]["start_x"]),
                                                             float(summary[0]["start_y"]))
        no_temporaries(out)


def test_one_folder_by_two_names_is_locked_once(tmp_path):
    from fluidplan.io.atomic import _folder_locks

    (tmp_path / "d").mkdir()
    with _folder_locks({tmp_path / "d", tmp_path / "d" / ".." / "d", tmp_path}):
        pass                                        # no self-deadlock


def test_planning_options_some_starts_do_not_use_are_said(cli, tmp_path):
    scen = _shapes_scenario(tmp_path, "  - {name: cart, start: [12, 20, 90], "
                                      "shape: {type: rectangle, length: 10, width: 3}}\n"
                                      "  - {name: dot, start: [12, 30]}\n")
    assert cli("solve", "-s", scen, "-o", tmp_path / "p.npz", "-q").code == 0
    base = ("plan", "--reuse", tmp_path / "p.npz", "-s", scen, "-o", tmp_path / "o")
    r = cli(*base, "--method", "streamline")
    assert r.code == 0 and r.err == ("fluidplan: warning: --method streamline applies to point "
                                     "robots; the shaped robot follows its configuration "
                                     "space\n"), r.err
    r = cli(*base, "--method", "sfm", "--clearance", "2")
    assert r.code == 0 and "--clearance is a preference of the method 'shortest'" in r.err
    write(scen, scen.read_text() + "planner: {tighten: false}\n")
    r = cli(*base, "--spacing", "0.5")
    assert r.code == 0 and "--spacing spaces tightened paths" in r.err, r.err
    r = cli(*base, "--spacing", "0.5", "-q")
    assert r.code == 0 and r.err == ""


UNICODE_DIGITS = ["\u0661\u0662", "\uff11\uff12", "\u0967", "1\u00b2", "\u2155"]


@pytest.mark.parametrize("digits", UNICODE_DIGITS)
def test_numbers_are_ascii_decimals_everywhere(cli, room, room_potential, digits):
    """float() reads Arabic-Indic, full-width and Devanagari digits; no reader of ours does:
    the start list, --start, --goal, the paths file read back."""
    folder, png, _ = room
    (folder / "s.csv").write_text(f"x,y\n{digits},3\n", encoding="utf-8")
    one_line_error(cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o",
                       folder / "o"), 2, "s.csv:2", "column 'x' is not a number")
    one_line_error(cli("plan", "--reuse", room_potential, "--start", f"{digits},3", "-o",
                       folder / "o"), 2, "--start", "with numbers")
    one_line_error(cli("solve", png, "--goal", f"35,{digits}", "-o", folder / "p.npz"), 2,
                   "--goal", "with numbers")
    one_line_error(cli("solve", png, "--goal", "35,20", "--tol", f"{digits}e-5", "-o",
                       folder / "p.npz"), 2, "--tol", "is not a decimal number")
    write(folder / "p.csv", "path_id,step,x,y,theta,col,row,phi,speed,time\n"
                            f"p,0,3,3,0,3,3,1,1,0\np,1,{digits},3,0,4,3,1,1,1\n")
    one_line_error(cli("render", room_potential, "--paths", folder / "p.csv", "-o",
                       folder / "r.png"), 2, "p.csv:3", "column 'x' is not a number")
    assert not (folder / "o").exists() and not (folder / "p.npz").exists()


def test_both_csv_readers_take_a_byte_order_mark(cli, room, room_potential):
    folder, _, _ = room
    (folder / "s.csv").write_bytes(b"\xef\xbb\xbfx,y\n3,3\n")
    assert cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o",
               folder / "o", "-q").code == 0
    (folder / "bom.csv").write_bytes(b"\xef\xbb\xbf" + (folder / "o" / "paths.csv").read_bytes())
    r = cli("render", room_potential, "--paths", folder / "bom.csv", "-o", folder / "r.png",
            "--json")
    assert r.code == 0 and json.loads(r.out)["paths"] == 1, r.err


def test_dash_reads_the_start_list_and_the_paths_file_from_stdin(room, room_potential):
    import subprocess

    from tests.cli.failures import FLUIDPLAN

    folder, _, _ = room
    out = folder / "o"
    proc = subprocess.run([str(FLUIDPLAN), "plan", "--reuse", str(room_potential), "--starts",
                           "-", "-o", str(out), "-q"], input=b"x,y,name\n3,3,piped\n",
                          capture_output=True)
    assert proc.returncode == 0, proc.stderr
    assert [r["path_id"] for r in read_csv(out / "summary.csv")] == ["piped"]
    proc = subprocess.run([str(FLUIDPLAN), "plan", "--reuse", str(room_potential), "--starts",
                           "-", "-o", str(out)], input=b"x,y\n3,q\n", capture_output=True)
    assert proc.returncode == 2 and b"<stdin>:2: column 'y' is not a number" in proc.stderr
    proc = subprocess.run([str(FLUIDPLAN), "render", str(room_potential), "--paths", "-",
                           "-o", str(folder / "r.png"), "--json"],
                          input=(out / "paths.csv").read_bytes(), capture_output=True)
    assert proc.returncode == 0 and json.loads(proc.stdout)["paths"] == 1, proc.stderr


def test_plan_has_a_memory_guard(cli, room, room_potential):
    folder, _, _ = room
    write(folder / "s.csv", "x,y\n" + "3,3\n" * 2000)
    r = cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o", folder / "o",
            "--max-memory", "100M")
    one_line_error(r, 2, "planning 2,000 starts on this 40 x 30 map needs about",
                   "but the limit is 0.0977 GiB (--max-memory)", "smaller batches")
    assert not (folder / "o").exists()
    assert cli("plan", "--reuse", room_potential, "--starts", folder / "s.csv", "-o",
               folder / "o", "--max-memory", "2G", "-q").code == 0


def test_progress_over_many_starts_on_a_terminal(room_potential, monkeypatch):
    """Planning in chunks shows a bar on a terminal and gives the very same paths."""
    import io
    import re

    import fluidplan.cli.console as console
    from fluidplan.api import load_solution
    from fluidplan.core.planner import Planner
    from fluidplan.core.problem import Robot

    sol = load_solution(room_potential)
    robots = [Robot(f"r{i}", 3.0 + (i % 15), 3.0 + (i % 10)) for i in range(50)]
    once = Planner(sol).plan(robots)
    class Terminal(io.StringIO):
        def isatty(self):
            return True

    screen = Terminal()
    monkeypatch.setattr(console.sys, "stderr", screen)
    chunked = console.plan_with_progress(Planner(sol), robots, quiet=False, chunk=8)
    counts = re.findall(r"planning\s+\[[#-]+\]\s+(\d+)/50", screen.getvalue())
    assert counts == ["0", "8", "16", "24", "32", "40", "48", "50"], screen.getvalue()
    for a, b in zip(once, chunked, strict=True):
        assert a.name == b.name and np.array_equal(a.x, b.x) and np.array_equal(a.y, b.y)
