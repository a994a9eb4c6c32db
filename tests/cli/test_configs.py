"""The bundled scenarios (configs/) run as the README says, and the ROS one keeps its
promises: every robot ends at its own goal, in metres, facing its goal yaw in radians.

The checks read paths.csv with the csv module and the scenario with yaml, and
compare by their own arithmetic.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import pytest
import yaml

CONFIGS = Path(__file__).resolve().parents[2] / "configs"


def rows_by_path(paths_csv: Path) -> dict[str, list[dict[str, str]]]:
    out: dict[str, list[dict[str, str]]] = {}
    with open(paths_csv, newline="") as fh:
        for row in csv.DictReader(fh):
            out.setdefault(row["path_id"], []).append(row)
    return out


@pytest.mark.parametrize("name", ["demo.yaml", "shapes.yaml", "ros.yaml"])
def test_a_bundled_scenario_runs_and_every_robot_reaches_its_goal(cli, tmp_path, name):
    r = cli("run", CONFIGS / name, "-o", tmp_path / "o", "-q")
    assert r.code == 0, r.err
    with open(tmp_path / "o" / "summary.csv", newline="") as fh:
        assert {row["status"] for row in csv.DictReader(fh)} == {"reached"}


def test_the_ros_scenario_ends_each_robot_at_its_own_goal_and_yaw(cli, tmp_path):
    doc = yaml.safe_load((CONFIGS / "ros.yaml").read_text())
    res = 0.05                                   # tb3_sandbox.yaml's resolution, metres
    r = cli("run", CONFIGS / "ros.yaml", "-o", tmp_path / "o", "-q")
    assert r.code == 0, r.err
    paths = rows_by_path(tmp_path / "o" / "paths.csv")
    assert set(paths) == {rb["name"] for rb in doc["robots"]}
    for rb in doc["robots"]:
        goal = rb.get("goal", doc["goal"])
        first, last = paths[rb["name"]][0], paths[rb["name"]][-1]
        assert math.hypot(float(first["x"]) - rb["start"][0],
                          float(first["y"]) - rb["start"][1]) < 1e-3
        # the end is on the goal's cell: within half a cell's diagonal of the goal point
        assert math.hypot(float(last["x"]) - goal[0], float(last["y"]) - goal[1]) \
            <= res * math.sqrt(0.5) + 1e-3, rb["name"]
        if len(goal) == 3:                       # radians, wrapped to [-pi, pi)
            turn = math.remainder(float(last["theta"]) - goal[2], 2 * math.pi)
            assert abs(turn) < 1e-3, (rb["name"], last["theta"], goal[2])
