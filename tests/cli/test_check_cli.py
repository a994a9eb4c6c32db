"""fluidplan check and --help."""

from __future__ import annotations

import json

import pytest

from tests.cli.failures import one_line_error, write


def test_check_reports_regions_and_warns(cli, room_map, tmp_path):
    path, _ = room_map
    scen = tmp_path / "s.yaml"
    (tmp_path / "st.csv").write_text("x,y,name\n33,4,pocket\n")
    scen.write_text(f"version: 1\nmap: {path.name}\ngoal: [35, 20]\n"
                    "robots: [{name: a, start: [3, 3]}]\nstarts: st.csv\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    r = cli("check", scen)
    assert r.code == 0, r.err
    assert "40 x 30" in r.out and "2 free regions" in r.out
    assert "pocket" in r.err and "cannot reach" in r.err
    r = cli("check", scen, "--json")
    doc = json.loads(r.out)
    assert doc["regions"] == 2
    assert {s["name"]: s["reaches_goal"] for s in doc["starts"]} == {"a": True, "pocket": False}
    assert sorted(p.name for p in tmp_path.iterdir()) == before     # wrote nothing


def test_check_bad_scenario(cli, room_map, tmp_path):
    path, _ = room_map
    scen = tmp_path / "s.yaml"
    scen.write_text(f"version: 1\nmap: {path.name}\ngoal: [35, 20]\nbogus: 3\n")
    r = cli("check", scen)
    assert r.code == 2
    assert "s.yaml:4" in r.err and "bogus" in r.err


def test_help_lists_every_command(cli):
    r = cli("--help")
    assert r.code == 0
    for name in ("solve", "plan", "run", "render", "check", "bench"):
        assert name in r.out
    for name in ("solve", "plan", "run", "render", "check", "bench"):
        r = cli(name, "--help")
        assert r.code == 0, name
        assert "Example" in r.out, name


def test_unknown_option_is_exit_2(cli):
    r = cli("solve", "--frobnicate")
    assert r.code == 2 and "frobnicate" in r.err


def test_debug_shows_traceback_only_when_asked(cli, tmp_path):
    r = cli("solve", tmp_path / "x.png", "--goal", "1,1")
    assert "Traceback" not in r.err
    r = cli("--debug", "solve", tmp_path / "x.png", "--goal", "1,1")
    assert r.code == 2 and "Traceback" in r.err


def test_python_dash_m_runs_the_cli():
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "fluidplan", "--help"], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0
    for cmd in ("solve", "plan", "run", "render", "check", "bench"):
        assert cmd in r.stdout


def test_check_is_shape_aware_and_agrees_with_run(cli, tmp_path):
    """check decides each shaped robot as run does: its start pose, then the lattice search."""
    import json

    from tests.builders import three_rooms
    from tests.conftest import save_map

    save_map(tmp_path / "rooms.png", three_rooms())
    scen = tmp_path / "s.yaml"
    scen.write_text(
        "version: 1\nmap: rooms.png\ngoal: [60, 60]\nrobots:\n"
        "  - {name: cart, start: [12, 20, 90], shape: {type: rectangle, length: 10, width: 3}}\n"
        "  - {name: big, start: [19, 19, 0], shape: {type: rectangle, length: 9, width: 8}}\n"
        "  - {name: wedged, start: [5, 20, 0], shape: {type: rectangle, length: 10, width: 3}}\n"
        "  - {name: point, start: [10, 10]}\n")
    r = cli("check", scen, "--json")
    assert r.code == 0, r.err
    got = {s["name"]: (s["status"], s["reason"]) for s in json.loads(r.out)["starts"]}
    assert got["cart"] == ("reached", "") and got["point"] == ("reached", "")
    assert got["wedged"] == ("no_feasible_pose",
                             "the footprint at the start pose overlaps an obstacle")
    assert got["big"] == ("unreachable", "start and goal not connected in the configuration "
                          "space: the robot fits in no heading somewhere between them")
    r = cli("run", scen, "-o", tmp_path / "out", "--json")
    assert r.code == 3
    ran = {p["path_id"]: (p["status"], p["reason"]) for p in json.loads(r.out)["paths"]}
    assert ran == got


def test_a_polygon_of_thousands_of_vertices_is_refused_at_once(cli, room):
    """Validation was quadratic in pure Python: 5000 vertices hung ``check``.  The reader
    refuses more than the cap before reading a point, naming the key and the count."""
    import math

    from fluidplan.core.shapes.shape import MAX_POLYGON_VERTICES

    folder, _, _ = room
    for n in (MAX_POLYGON_VERTICES + 1, 5000):
        pts = ", ".join(f"[{2 * math.cos(6.283 * k / n):.5f}, {2 * math.sin(6.283 * k / n):.5f}]"
                        for k in range(n))
        scen = write(folder / "s.yaml", "version: 1\nmap: room.png\ngoal: [35, 20]\nrobots:\n"
                     f"  - {{name: blob, start: [5, 5, 0], shape: {{type: polygon, points: "
                     f"[{pts}]}}}}\n")
        r = cli("check", scen)
        one_line_error(r, 2, "s.yaml:5", "robots[0].shape.points",
                       f"at most {MAX_POLYGON_VERTICES} vertices", f"(got {n})")
    # at the cap, a valid polygon is checked (and fast: the test is vectorised)
    n = MAX_POLYGON_VERTICES
    pts = ", ".join(f"[{2 * math.cos(6.283 * k / n):.5f}, {2 * math.sin(6.283 * k / n):.5f}]"
                    for k in range(n))
    scen = write(folder / "s.yaml", "version: 1\nmap: room.png\ngoal: [35, 20]\nrobots:\n"
                 f"  - {{name: blob, start: [5, 5, 0], shape: {{type: polygon, points: "
                 f"[{pts}]}}}}\n")
    from fluidplan.io.scenario import load_scenario

    assert load_scenario(scen).problem.robots[0].shape.points.shape == (n, 2)


def test_thousands_of_unreachable_starts_are_counted_not_listed(cli, room):
    folder, _, _ = room
    write(folder / "st.csv", "x,y\n" + "33,4\n" * 3000)
    scen = write(folder / "s.yaml", "version: 1\nmap: room.png\ngoal: [35, 20]\n"
                                    "starts: st.csv\n")
    r = cli("check", scen)
    assert r.code == 0
    lines = r.err.strip().splitlines()
    assert len(lines) == 21 and lines[0].startswith("fluidplan: warning: start 'start1'")
    assert lines[-1] == ("fluidplan: warning: ... and 2980 more starts that cannot reach the "
                         "goal (--json lists all)")


WRONG_TYPES = [("solver: false\n", "solver", "must be a mapping"),
               ("planner: 0\n", "planner", "must be a mapping"),
               ("speed: []\n", "speed", "must be a mapping"),
               ("occupancy: false\n", "occupancy", "must be a mapping"),
               ("robot: 0\n", "robot", "must be a mapping"),
               ("robots: 0\n", "robots", "must be a list of robots"),
               ("robots: false\n", "robots", "must be a list of robots"),
               ("robots: ''\n", "robots", "must be a list of robots"),
               ("planner: {tighten: 0}\n", "planner.tighten", "must be true or false"),
               ("planner: {tighten: 'yes'}\n", "planner.tighten", "must be true or false"),
               ("occupancy: {negate: 2}\n", "occupancy.negate", "must be true or false"),
               ("starts: false\n", "starts", "must be the path of a CSV file"),
               ("map2: x\n", "map2", "unknown key")]


@pytest.mark.parametrize("body,key,text", WRONG_TYPES)
def test_wrong_yaml_types_are_errors_not_defaults(cli, room, body, key, text):
    folder, _, _ = room
    scen = write(folder / "s.yaml", "version: 1\nmap: room.png\ngoal: [35, 20]\n" + body)
    one_line_error(cli("check", scen), 2, "s.yaml:4", key, text)


@pytest.mark.parametrize("version", ["1.0", "true", "'1'", "1.5", "2", "1e0"])
def test_only_the_integer_1_is_version_1(cli, room, version):
    folder, _, _ = room
    scen = write(folder / "s.yaml", f"version: {version}\nmap: room.png\ngoal: [35, 20]\n")
    one_line_error(cli("check", scen), 2, "s.yaml:1", "version", "knows version 1")


def test_null_sections_and_ros_style_negate_are_still_defaults(cli, room):
    folder, _, _ = room
    scen = write(folder / "s.yaml", "version: 1\nmap: room.png\ngoal: [35, 20]\nplanner: ~\n"
                                    "robots: []\noccupancy: {negate: 0}\n")
    assert cli("check", scen, "-q").code == 0
