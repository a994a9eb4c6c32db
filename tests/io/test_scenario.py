"""Scenario YAML v1: valid files load; every bad input names file, key and line."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest
from PIL import Image

import fluidplan
from fluidplan.core.problem import PlannerOptions, SolverOptions, SpeedOptions
from fluidplan.errors import InputError, MapError, ScenarioError, StartsError
from fluidplan.io.scenario import load_scenario


@pytest.fixture()
def room(tmp_path):
    free = np.ones((20, 30), bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[5:15, 14:16] = False          # a wall in the middle
    Image.fromarray(np.where(free, 255, 0).astype(np.uint8)).save(tmp_path / "room.png")
    return tmp_path


def write(dirpath, text, name="s.yaml"):
    p = dirpath / name
    p.write_text(textwrap.dedent(text))
    return p


BASE = """\
version: 1
map: room.png
goal: [25, 10]
"""


def test_minimal_scenario(room):
    s = load_scenario(write(room, BASE))
    assert s.grid.shape == (20, 30)
    assert s.frame.kind == "grid"
    assert s.problem.source_model == "distributed"
    (sink,) = s.problem.sinks
    assert (sink.x, sink.y, sink.rate) == (25, 10, -1.0)


def test_full_scenario(room):
    (room / "starts.csv").write_text("x,y,theta,name\n3,3,90,a\n4,16,,b\n")
    s = load_scenario(write(room, BASE + """\
        frame: grid
        occupancy: {negate: false, occupied_thresh: 0.6, free_thresh: 0.2, unknown: free}
        source_model: point
        solver: {method: sor, tol: 1.0e-9, omega: 1.9, max_iter: 5000}
        planner: {method: fdc, rho: 2, tighten: false}
        speed: {alpha: 2.0, min: 0.1, max: 1.5}
        robots:
          - {name: scout, start: [2, 2]}
          - name: cart
            start: [5, 5, 90]
            shape: {type: rectangle, length: 4, width: 2}
          - name: wedge
            start: [8, 8, 0]
            shape: {type: polygon, points: [[-3, -2], [4, 0], [-3, 2]]}
          - {name: round, start: [10, 3], shape: {type: circle, radius: 1.5}}
        starts: starts.csv
    """.replace("        ", "")))
    p = s.problem
    assert p.solver.method == "sor" and p.solver.omega == 1.9 and p.solver.max_iter == 5000
    assert p.planner.method == "fdc" and p.planner.rho == 2 and p.planner.tighten is False
    assert p.speed.alpha == 2.0 and p.speed.max == 1.5
    assert [r.name for r in p.robots] == ["scout", "cart", "wedge", "round"]
    assert p.robots[1].theta == 90 and p.robots[1].shape.kind == "rectangle"
    assert p.robots[2].shape.points.shape == (3, 2)
    assert [r.name for r in s.starts] == ["a", "b"]
    assert s.starts[0].theta == 90 and s.starts[1].theta is None
    assert s.grid.unknown_is_free


def test_sources_and_sinks_must_balance(room):
    text = BASE.replace("goal: [25, 10]\n", "") + textwrap.dedent("""\
        source_model: point
        sinks: [{at: [25, 10], rate: 1.0}]
        sources: [{at: [3, 3], rate: 2.0}]
    """)
    with pytest.raises(ScenarioError, match="sum to zero") as e:
        load_scenario(write(room, text))
    assert e.value.key == "sources" and e.value.line == 5


def test_balanced_sources_load(room):
    text = BASE.replace("goal: [25, 10]\n", "") + textwrap.dedent("""\
        source_model: point
        sinks: [{at: [25, 10], rate: 1.0}]
        sources: [{at: [3, 3], rate: 0.5}, {at: [3, 15], rate: 0.5}]
    """)
    s = load_scenario(write(room, text))
    assert [e.rate for e in s.problem.sources] == [0.5, 0.5]
    assert s.problem.sinks[0].rate == -1.0


@pytest.mark.parametrize("extra, key, line, match", [
    ("bogus: 1\n", "bogus", 4, "unknown key 'bogus'"),
    ("solver: {method: sor, speed: 3}\n", "solver.speed", 4, "unknown key"),
    ("solver: {tol: -1}\n", "solver.tol", 4, "between 0 and 1"),
    ("solver: {tol: .nan}\n", "solver.tol", 4, "finite"),
    ("solver: {method: magic}\n", "solver.method", 4, "must be one of"),
    ("planner: {rho: 0}\n", "planner.rho", 4, "positive"),
    ("speed: {min: 2, max: 1}\n", "speed.min", 4, "must not exceed"),
    ("occupancy: {occupied_thresh: 1.5}\n", "occupancy.occupied_thresh", 4, "at most 1"),
    ("occupancy: {unknown: maybe}\n", "occupancy.unknown", 4, "obstacle, free"),
    ("source_model: rain\n", "source_model", 4, "point, distributed"),
    ("frame: world\n", "frame", 4, "needs 'resolution'"),
    ("resolution: -0.05\n", "resolution", 4, "positive"),
    ("robots: [{name: a, start: [1]}]\n", "robots[0].start", 4, "point"),
    ("robots: [{name: a, start: [0, 0]}]\n", "robots[0].start", 4, "obstacle"),
    ("robots: [{name: a, start: [300, 3]}]\n", "robots[0].start", 4, "off the map"),
    ("robots: [{name: a, start: [2, 2]}, {name: a, start: [3, 3]}]\n", "robots[1].name", 4,
     "duplicate"),
    ("robots: [{name: a, start: [2, 2], shape: {type: rectangle, length: 0, width: 2}}]\n",
     "robots[0].shape.length", 4, "positive"),
    ("robots: [{name: a, start: [2, 2], shape: {type: blob}}]\n", "robots[0].shape.type", 4,
     "rectangle, polygon or circle"),
    ("robots: [{name: a, start: [2, 2], shape: {type: polygon, points: [[0,0],[1,1]]}}]\n",
     "robots[0].shape.points", 4, "at least 3"),
    ("robots: [{name: a, start: [2, 2], shape: {type: polygon, "
     "points: [[0,0],[1,1],[2,2]]}}]\n", "robots[0].shape.points", 4, "collinear"),
    ("robots: [{name: a, start: [2, 2], shape: {type: polygon, "
     "points: [[0,0],[2,2],[2,0],[0,2]]}}]\n", "robots[0].shape.points", 4, "not simple"),
    ("robots: [{name: a, start: [2, 2], shape: {type: circle}}]\n", "robots[0].shape", 4,
     "needs 'radius'"),
    ("sources: [{at: [3, 3], rate: 1}]\n", "sources", 4, "applies to source_model: point"),
])
def test_bad_values_name_key_and_line(room, extra, key, line, match):
    with pytest.raises(ScenarioError, match=match) as e:
        load_scenario(write(room, BASE + extra))
    err = e.value
    assert err.key == key
    assert err.line == line
    assert str(room / "s.yaml") in str(err)


def test_goal_off_map_and_on_obstacle(room):
    with pytest.raises(ScenarioError, match="off the map") as e:
        load_scenario(write(room, BASE.replace("[25, 10]", "[99, 10]")))
    assert e.value.key == "goal" and e.value.line == 3
    with pytest.raises(ScenarioError, match="obstacle"):
        load_scenario(write(room, BASE.replace("[25, 10]", "[14, 10]")))


def test_yaml_syntax_error_gives_the_line(room):
    with pytest.raises(ScenarioError, match="YAML syntax error") as e:
        load_scenario(write(room, BASE + "robots: [{name: a, start: [1, 2}\n"))
    assert e.value.line == 4


def test_duplicate_keys_are_refused(room):
    with pytest.raises(ScenarioError, match="duplicate key 'goal'") as e:
        load_scenario(write(room, BASE + "goal: [3, 3]\n"))
    assert e.value.line == 4


def test_version_and_required_keys(room):
    with pytest.raises(ScenarioError, match="version"):
        load_scenario(write(room, BASE.replace("version: 1\n", "")))
    with pytest.raises(ScenarioError, match="unsupported scenario version"):
        load_scenario(write(room, BASE.replace("version: 1", "version: 2")))
    with pytest.raises(ScenarioError, match="missing 'goal"):
        load_scenario(write(room, BASE.replace("goal: [25, 10]\n", "")))
    with pytest.raises(ScenarioError, match="either 'goal' or 'sinks'"):
        load_scenario(write(room, BASE + "sinks: [{at: [3, 3]}]\n"))


def test_empty_and_non_mapping_files(room):
    with pytest.raises(ScenarioError, match="empty"):
        load_scenario(write(room, ""))
    with pytest.raises(ScenarioError, match="mapping"):
        load_scenario(write(room, "- 1\n- 2\n"))
    with pytest.raises(ScenarioError, match="not found"):
        load_scenario(room / "nope.yaml")


def test_missing_map_names_the_map(room):
    with pytest.raises(MapError, match="not found") as e:
        load_scenario(write(room, BASE.replace("room.png", "gone.png")))
    assert "gone.png" in str(e.value)


def test_world_frame_on_a_plain_image(room):
    s = load_scenario(write(room, BASE.replace("goal: [25, 10]", "goal: [1.275, 0.475]")
                            + "frame: world\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"))
    (sink,) = s.problem.sinks
    # x = (col + 0.5) * res, y = (H - 1 - row + 0.5) * res -> col 25, row 10
    assert sink.cell == (10, 25)
    assert s.frame.cell_size == 0.05


def test_world_frame_shapes_are_scaled_to_cells(room):
    s = load_scenario(write(room, BASE.replace("goal: [25, 10]", "goal: [1.275, 0.475]")
                            + "frame: world\nresolution: 0.05\n"
                            + "robots: [{name: a, start: [0.125, 0.875, 0], "
                            + "shape: {type: rectangle, length: 0.2, width: 0.1}}]\n"))
    shape = s.problem.robots[0].shape
    assert shape.length == pytest.approx(4.0) and shape.width == pytest.approx(2.0)


def test_bad_starts_csv_lines(room):
    (room / "starts.csv").write_text("x,y,name\n1,2,a\nz,3,b\n")
    with pytest.raises(StartsError, match="not a number") as e:
        load_scenario(write(room, BASE + "starts: starts.csv\n"))
    assert e.value.line == 3
    (room / "starts.csv").write_text("x,y,name\n1,2,a\n3,4,a\n")
    with pytest.raises(StartsError, match="duplicate start name 'a'") as e:
        load_scenario(write(room, BASE + "starts: starts.csv\n"))
    assert e.value.line == 3
    (room / "starts.csv").write_text("x,name\n1,a\n")
    with pytest.raises(StartsError, match="missing column 'y'") as e:
        load_scenario(write(room, BASE + "starts: starts.csv\n"))
    assert e.value.line == 1


def test_starts_off_the_map_are_not_errors(room):
    (room / "starts.csv").write_text("x,y\n1000,2\n0,0\n3,3\n")
    s = load_scenario(write(room, BASE + "starts: starts.csv\n"))
    assert len(s.starts) == 3


def test_check_json_is_what_the_api_reads(room, capsys):
    """``fluidplan check --json`` reports the scenario exactly as ``fluidplan.load_scenario``
    reads it: the same goals, starts (in the frame) and map."""
    from fluidplan.cli.main import main

    path = write(room, BASE + "robots: [{name: a, start: [2, 2]}, {name: b, start: [3.5, 1]}]\n")
    with pytest.raises(SystemExit) as e:
        main(["check", str(path), "--json"])
    assert e.value.code == 0
    doc = json.loads(capsys.readouterr().out)
    scen = fluidplan.load_scenario(path)
    assert {k: v for k, v in doc.items() if k not in ("schema_version", "angle_unit")} == \
        fluidplan.check_scenario(scen)
    assert (doc["schema_version"], doc["angle_unit"]) == (2, "degrees")
    assert [s["name"] for s in doc["starts"]] == ["a", "b"]
    assert [s["at"] for s in doc["starts"]] == [[r.x, r.y] for r in scen.problem.robots]
    assert [g["at"] for g in doc["goals"]] == [[s.x, s.y] for s in scen.problem.sinks]
    assert doc["map"]["sha256"] == scen.grid.sha256


@pytest.mark.parametrize("section,cls,key,value", [
    ("solver", SolverOptions, "tol", 0), ("solver", SolverOptions, "tol", 1.5),
    ("solver", SolverOptions, "omega", 2), ("solver", SolverOptions, "max_iter", 0),
    ("solver", SolverOptions, "levels", -1), ("solver", SolverOptions, "mu", -1e-3),
    ("solver", SolverOptions, "method", "magic"), ("solver", SolverOptions, "stop", "never"),
    ("planner", PlannerOptions, "rho", 0), ("planner", PlannerOptions, "max_steps", 0),
    ("planner", PlannerOptions, "method", "teleport"), ("speed", SpeedOptions, "alpha", -1),
    ("speed", SpeedOptions, "max", 0),
])
def test_option_limits_have_one_owner(room, section, cls, key, value):
    """The scenario refuses exactly what the option class refuses, with its message."""
    with pytest.raises(InputError) as want:
        cls(**{key: value})
    path = write(room, BASE + f"{section}: {{{key}: {json.dumps(value)}}}\n")
    with pytest.raises(ScenarioError) as got:
        load_scenario(path)
    assert got.value.message == want.value.message
    assert got.value.key == f"{section}.{key}" and got.value.line == 4


def test_errors_are_input_errors(room):
    with pytest.raises(InputError):
        load_scenario(write(room, BASE + "bogus: 1\n"))
