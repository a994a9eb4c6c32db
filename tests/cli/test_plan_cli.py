"""fluidplan plan --reuse and fluidplan run: outputs, statuses and exit codes."""

from __future__ import annotations

import csv
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from fluidplan.io.potential_npz import phi_digest
from tests.cli.failures import (
    assert_untouched,
    no_temporaries,
    one_line_error,
    read_csv,
    scenario,
    seed_outputs,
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
    one_line_error(r, 2, "pot.npz", "overwrite an input")
    assert room_potential.read_bytes() == before
    out = folder / "out"
    r = cli("plan", "--reuse", room_potential, "--start", "3,3", "-o", out, "--overlay",
            out / "paths.csv")
    one_line_error(r, 2, "paths.csv", "two outputs would be written to the same file")
    assert not out.exists()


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
