"""fluidplan run: scenarios that are refused, and runs that finish with some start unreached."""

from __future__ import annotations

import pytest

from tests.cli.failures import (
    BAD_IMAGES,
    RUN_OUTPUTS,
    assert_untouched,
    bad_images,
    one_line_error,
    read_csv,
    scenario,
    seed_outputs,
    write,
)


@pytest.mark.parametrize("case", BAD_IMAGES)
def test_bad_image_in_a_scenario(cli, room, case):
    folder, png, _ = room
    img, text = bad_images(folder, png)[case]
    scen = write(folder / "s.yaml", f"version: 1\nmap: {img.name}\ngoal: [5, 5]\n"
                                    "robots: [{name: a, start: [3, 3]}]\n")
    for cmd in ("run", "check"):
        out = folder / f"out-{cmd}"
        old = seed_outputs(out)
        r = cli(cmd, scen, "-o", out) if cmd == "run" else cli(cmd, scen)
        one_line_error(r, 2, img.name, text)
        assert_untouched(out, old)


def test_sink_in_sinks_list_on_an_obstacle_names_its_index(cli, room):
    folder, _, _ = room
    scen = scenario(folder, "sinks:\n  - {at: [35, 20]}\n  - {at: [20, 3], rate: 1}\n")
    one_line_error(cli("check", scen), 2, "s.yaml:5", "sinks[1].at", "obstacle")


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
