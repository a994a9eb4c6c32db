"""fluidplan plan --reuse and fluidplan run: outputs, statuses and exit codes."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from tests.helpers import check_path


@pytest.fixture()
def potential(cli, room_map, tmp_path):
    path, free = room_map
    out = tmp_path / "p.npz"
    assert cli("solve", path, "--goal", "35,20", "-o", out).code == 0
    return out, free


def read_csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def test_plan_reuse_all_reached(cli, potential, tmp_path):
    pot, free = potential
    r = cli("plan", "--reuse", pot, "--start", "3,3", "--start", "10,25,45", "-o",
            tmp_path / "o")
    assert r.code == 0, r.err
    rows = read_csv(tmp_path / "o" / "paths.csv")
    assert list(rows[0]) == ["path_id", "step", "x", "y", "theta", "col", "row", "phi", "speed",
                             "time"]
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
    assert status == {"good": "reached", "wall": "start_blocked", "off": "start_blocked",
                      "pocket": "unreachable"}
    summary = read_csv(tmp_path / "o" / "summary.csv")
    assert {s["path_id"]: s["status"] for s in summary} == status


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
