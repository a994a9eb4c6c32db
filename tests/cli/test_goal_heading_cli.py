"""Goal headings (SPEC.md, Version 2: ``robots[].goal: [x, y, yaw]``, ``goal_theta``): a
shaped robot's last pose has the heading, in radians on a ROS map; a point robot's last
pose too; a heading a robot cannot turn to at the goal is a status with its reason."""

from __future__ import annotations

import csv
import math

import numpy as np
from PIL import Image

from tests.shape_checker import check_motion


def ros_map(folder, free: np.ndarray, resolution=0.05, origin=(-1.0, -1.0)):
    """A ROS map_server map (PGM + YAML) of ``free`` (rows top down, as the image)."""
    Image.fromarray(np.where(free, 254, 0).astype(np.uint8), "L").save(folder / "m.pgm")
    (folder / "m.yaml").write_text(
        f"image: m.pgm\nresolution: {resolution}\norigin: [{origin[0]}, {origin[1]}, 0.0]\n"
        "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    return folder / "m.yaml"


def rows_of(path) -> dict[str, list[dict[str, float]]]:
    out: dict[str, list[dict[str, float]]] = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            out.setdefault(row["path_id"], []).append(
                {k: float(row[k]) for k in ("x", "y", "theta", "col", "row")})
    return out


def room(h=60, w=80) -> np.ndarray:
    free = np.ones((h, w), bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    return free


def angle_diff(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


def collisions(free, poses, length, width) -> list:
    """The independent checker on the poses as written (cells, and grid degrees: the map's
    yaw is 0, so a world yaw in radians is the grid heading in radians)."""
    body = [(-length / 2, -width / 2), (length / 2, -width / 2), (length / 2, width / 2),
            (-length / 2, width / 2)]
    return check_motion(~free, body, [p["col"] for p in poses], [p["row"] for p in poses],
                        [math.degrees(p["theta"]) for p in poses])


def test_shaped_and_point_robots_end_in_the_goal_yaw_in_radians(cli, tmp_path):
    m = ros_map(tmp_path, room())
    # world frame: x from -1 to 3 m, y from -1 to 2 m; yaws in radians (REP-103)
    scen = tmp_path / "s.yaml"
    scen.write_text(f"version: 1\nmap: {m}\ngoal: [2.0, 1.0]\nrobots:\n"
                    "  - name: amr\n    start: [-0.5, -0.5, 0.0]\n    goal: [2.0, 1.0, 1.2]\n"
                    "    shape: {type: rectangle, length: 0.4, width: 0.2}\n"
                    "  - {name: dot, start: [-0.5, 1.5], goal: [2.5, -0.5, -2.5]}\n"
                    "  - {name: free, start: [0.0, 0.0]}\n")
    r = cli("run", scen, "-o", tmp_path / "out", "-q")
    assert r.code == 0, r.err
    paths = rows_of(tmp_path / "out" / "paths.csv")
    for name, (gx, gy, yaw) in {"amr": (2.0, 1.0, 1.2), "dot": (2.5, -0.5, -2.5)}.items():
        last = paths[name][-1]
        assert math.hypot(last["x"] - gx, last["y"] - gy) <= 0.05 * math.sqrt(2) / 2 + 1e-9
        assert angle_diff(last["theta"], yaw) <= 1e-6, (name, last)
    # the shaped robot turned to it: the heading of its last move is not the goal's
    amr = paths["amr"]
    assert any(angle_diff(p["theta"], 1.2) > 0.1 for p in amr[-5:])
    assert collisions(room(), amr, 8, 4) == []
    # a robot without a goal heading keeps the heading it arrives in (that of its last move)
    last, before = paths["free"][-1], paths["free"][-2]
    move = math.atan2(last["y"] - before["y"], last["x"] - before["x"])
    assert angle_diff(last["theta"], move) <= 1e-5


def test_solve_goal_with_a_yaw_is_kept_for_plan_reuse(cli, tmp_path):
    """``solve --goal X,Y,YAW`` keeps the yaw in potential.npz: starts heading to that goal
    without a heading of their own end in it, one with its own goal_theta in that."""
    m = ros_map(tmp_path, room())
    pot = tmp_path / "p.npz"
    r = cli("solve", m, "--goal", "2.0,1.0,1.2", "--goal", "0.5,1.5,-2.0", "-o", pot, "-q")
    assert r.code == 0, r.err
    starts = tmp_path / "st.csv"
    starts.write_text("x,y,name,goal_x,goal_y,goal_theta\n-0.5,-0.5,a,,,\n"
                      "0.0,0.0,b,0.5,1.5,\n2.5,-0.5,c,2.0,1.0,0.3\n")
    r = cli("plan", "--reuse", pot, "--starts", starts, "--start", "-0.5,1.5", "-o",
            tmp_path / "o", "-q")
    assert r.code == 0, r.err
    paths = rows_of(tmp_path / "o" / "paths.csv")
    want = {"a": (2.0, 1.0, 1.2), "b": (0.5, 1.5, -2.0), "c": (2.0, 1.0, 0.3),
            "start1": (2.0, 1.0, 1.2)}
    for name, (gx, gy, yaw) in want.items():
        last = paths[name][-1]
        assert math.hypot(last["x"] - gx, last["y"] - gy) <= 0.05 * math.sqrt(2) / 2 + 1e-9
        assert angle_diff(last["theta"], yaw) <= 1e-6, (name, last)
    # a goal solved without a yaw keeps the arrival heading
    r = cli("solve", m, "--goal", "2.0,1.0", "-o", tmp_path / "q.npz", "-q")
    assert r.code == 0, r.err
    r = cli("plan", "--reuse", tmp_path / "q.npz", "--start", "-0.5,-0.5", "-o",
            tmp_path / "o2", "-q")
    poses = rows_of(tmp_path / "o2" / "paths.csv")["start1"]
    last = poses[-1]
    before = [p for p in poses if math.hypot(p["x"] - last["x"], p["y"] - last["y"]) > 1e-6][-1]
    move = math.atan2(last["y"] - before["y"], last["x"] - before["x"])
    assert angle_diff(last["theta"], move) <= 1e-5
    assert angle_diff(last["theta"], 1.2) > 0.1          # the premise: not the other's yaw


def test_a_goal_heading_the_robot_cannot_turn_to_says_so(cli, tmp_path):
    # a corridor 6 cells (0.3 m) wide: a 0.6 x 0.2 m robot passes along it, never across;
    # it may turn round only in the room on its way (columns 30-49)
    free = np.zeros((30, 80), bool)
    free[12:18, 2:78] = True
    free[1:29, 30:50] = True
    m = ros_map(tmp_path, free)
    scen = tmp_path / "s.yaml"
    scen.write_text(f"version: 1\nmap: {m}\ngoal: [2.5, -0.25]\nrobots:\n"
                    "  - name: long\n    start: [-0.3, -0.25, 0.0]\n"
                    "    goal: [2.5, -0.25, 1.5708]\n"
                    "    shape: {type: rectangle, length: 0.6, width: 0.2}\n"
                    "  - name: along\n    start: [-0.3, -0.25, 0.0]\n"
                    "    goal: [2.5, -0.25, 3.1416]\n"
                    "    shape: {type: rectangle, length: 0.6, width: 0.2}\n")
    r = cli("run", scen, "-o", tmp_path / "out", "-q")
    assert r.code == 3, r.err
    with open(tmp_path / "out" / "summary.csv", newline="") as fh:
        rows = {row["path_id"]: row for row in csv.DictReader(fh)}
    assert rows["long"]["status"] == "no_feasible_pose"
    assert "goal heading" in rows["long"]["reason"]
    # facing back along the corridor is reachable: the robot turns round in the room
    assert rows["along"]["status"] == "reached", rows["along"]["reason"]
    along = rows_of(tmp_path / "out" / "paths.csv")["along"]
    assert angle_diff(along[-1]["theta"], 3.1416) <= 1e-6
    assert math.hypot(along[-1]["x"] - 2.5, along[-1]["y"] + 0.25) <= 0.036
    assert collisions(free, along, 12, 4) == []


def test_a_reused_potential_reports_the_goal_as_asked(cli, tmp_path):
    """A goal off its cell's centre (1.52, 0.51 m on 5 cm cells) is reported as asked by
    plan --reuse, as by run: the file keeps the exact point, not only its cell."""
    import json

    m = ros_map(tmp_path, room())
    pot = tmp_path / "p.npz"
    assert cli("solve", m, "--goal", "1.52,0.51", "-o", pot, "-q").code == 0
    r = cli("plan", "--reuse", pot, "--start", "-0.5,-0.5", "-o", tmp_path / "o", "--json")
    assert r.code == 0, r.err
    with open(tmp_path / "o" / "summary.csv", newline="") as fh:
        row = next(csv.DictReader(fh))
    assert (float(row["goal_x"]), float(row["goal_y"])) == (1.52, 0.51)
    last = rows_of(tmp_path / "o" / "paths.csv")["start1"][-1]
    # the path ends on the goal's cell (its centre), within half a cell's diagonal
    assert math.hypot(last["x"] - 1.52, last["y"] - 0.51) <= 0.05 * math.sqrt(0.5) + 1e-9
    assert json.loads(r.out)["paths"][0]["goal_x"] == 1.52
