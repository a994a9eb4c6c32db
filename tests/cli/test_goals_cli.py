"""Goals per robot, several goals in one potential, and the goal tolerance (SPEC.md,
Version 2: "Goals per robot", "Goal tolerance"; issue 16).

Every check reads the written files back with the csv module and compares with
what the inputs asked for, by its own arithmetic (no fluidplan code).
"""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from tests.cli.failures import one_line_error


def write(path, text: str):
    path.write_text(text)
    return path


def last_poses(paths_csv) -> dict[str, dict[str, float]]:
    """The last row of every path in paths.csv, by path_id (read independently)."""
    out: dict[str, dict[str, float]] = {}
    with open(paths_csv, newline="") as fh:
        for row in csv.DictReader(fh):
            out[row["path_id"]] = {k: float(row[k]) for k in ("x", "y", "theta", "col", "row")}
    return out


def summary(summary_csv) -> dict[str, dict[str, str]]:
    with open(summary_csv, newline="") as fh:
        return {row["path_id"]: row for row in csv.DictReader(fh)}


def scenario(folder, map_path, body: str, name="s.yaml"):
    return write(folder / name, f"version: 1\nmap: {map_path}\n{body}")


def test_two_robots_with_their_own_goals_reach_them(cli, room):
    folder, path, free = room
    scen = scenario(folder, path, "goal: [35, 20]\nrobots:\n"
                    "  - {name: left, start: [5, 25], goal: [10, 5]}\n"
                    "  - {name: right, start: [5, 5], goal: [30, 25]}\n"
                    "  - {name: plain, start: [10, 20]}\n")
    r = cli("run", scen, "-o", folder / "out", "--json")
    assert r.code == 0, r.err
    ends = last_poses(folder / "out" / "paths.csv")
    rows = summary(folder / "out" / "summary.csv")
    want = {"left": (10, 5), "right": (30, 25), "plain": (35, 20)}
    for name, (gx, gy) in want.items():
        end = ends[name]
        # the last pose lies in the goal's cell (the grid frame: cell centres at integers)
        assert abs(end["x"] - gx) <= 0.5 and abs(end["y"] - gy) <= 0.5, (name, end)
        assert (float(rows[name]["goal_x"]), float(rows[name]["goal_y"])) == (gx, gy)
        assert rows[name]["status"] == "reached"
    doc = json.loads(r.out)
    by_name = {p["path_id"]: p for p in doc["paths"]}
    assert [by_name[n]["goal_x"] for n in want] == [g[0] for g in want.values()]
    # one potential.npz holds the three goals, and its meta lists them
    import zipfile
    with zipfile.ZipFile(folder / "out" / "potential.npz") as zf:
        names = set(zf.namelist())
        meta = json.loads(str(np.load(folder / "out" / "potential.npz")["meta"]))
    assert {"goal1_phi.npy", "goal2_phi.npy"} <= names
    assert sorted(tuple(g["goal"]) for g in meta["goals"]) == sorted(
        (float(x), float(y)) for x, y in want.values())
    # plan --reuse of the run's file plans the same scenario without solving
    r = cli("plan", "--reuse", folder / "out" / "potential.npz", "-s", scen,
            "-o", folder / "again")
    assert r.code == 0, r.err
    assert summary(folder / "again" / "summary.csv")["left"]["goal_x"] == "10.000"


def test_a_scenario_whose_robots_all_have_goals_needs_no_goal(cli, room):
    folder, path, free = room
    scen = scenario(folder, path, "robots:\n"
                    "  - {name: a, start: [5, 25], goal: [10, 5]}\n"
                    "  - {name: b, start: [5, 5], goal: [30, 25]}\n")
    r = cli("run", scen, "-o", folder / "out", "-q")
    assert r.code == 0, r.err
    ends = last_poses(folder / "out" / "paths.csv")
    assert round(ends["a"]["x"]) == 10 and round(ends["a"]["y"]) == 5
    assert round(ends["b"]["x"]) == 30 and round(ends["b"]["y"]) == 25
    # one robot without a goal: the top-level goal is needed, and the message says who
    bad = scenario(folder, path, "robots:\n  - {name: a, start: [5, 25], goal: [10, 5]}\n"
                   "  - {name: lost, start: [5, 5]}\n", "bad.yaml")
    one_line_error(cli("run", bad, "-o", folder / "o2"), 2, "bad.yaml", "missing 'goal",
                   "'lost'")


def test_starts_csv_goal_columns(cli, room):
    folder, path, free = room
    starts = write(folder / "starts.csv", "x,y,name,goal_x,goal_y\n5,25,a,10,5\n"
                                          "5,5,b,,\n8,10,c,30,25\n")
    pot = folder / "pot.npz"
    r = cli("solve", path, "--goal", "35,20", "--starts", starts, "-o", pot, "-q")
    assert r.code == 0, r.err
    r = cli("plan", "--reuse", pot, "--starts", starts, "-o", folder / "out")
    assert r.code == 0, r.err
    ends = last_poses(folder / "out" / "paths.csv")
    rows = summary(folder / "out" / "summary.csv")
    for name, (gx, gy) in {"a": (10, 5), "b": (35, 20), "c": (30, 25)}.items():
        assert abs(ends[name]["x"] - gx) <= 0.5 and abs(ends[name]["y"] - gy) <= 0.5
        assert (float(rows[name]["goal_x"]), float(rows[name]["goal_y"])) == (gx, gy)


def test_repeated_goal_solves_each_into_one_file(cli, room):
    folder, path, free = room
    pot = folder / "pot.npz"
    r = cli("solve", path, "--goal", "35,20", "--goal", "10,5", "-o", pot, "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert [g["goal"] for g in doc["goals"]] == [[35.0, 20.0], [10.0, 5.0]]
    starts = write(folder / "st.csv", "x,y,goal_x,goal_y\n5,25,10,5\n")
    r = cli("plan", "--reuse", pot, "--starts", starts, "-o", folder / "out", "-q")
    assert r.code == 0, r.err
    end = last_poses(folder / "out" / "paths.csv")["start1"]
    assert (round(end["x"]), round(end["y"])) == (10, 5)
    # a picture of the file marks both goals: the goal ring's dark centre at each
    png = folder / "both.png"
    r = cli("render", pot, "-o", png, "--no-crop", "--scale", "4", "--layers", "map,paths",
            "--legend", "none")
    assert r.code == 0, r.err
    from PIL import Image

    img = np.asarray(Image.open(png).convert("RGB")).astype(int)
    for gx, gy in ((35, 20), (10, 5)):
        px = img[int(4 * (gy + 0.5)), int(4 * (gx + 0.5))]
        assert px.max() < 60, (gx, gy, px)     # the halo colour, not the white free cell


def test_a_reuse_file_lacking_a_goal_is_exit_2_naming_it(cli, room, room_potential):
    folder, path, free = room
    starts = write(folder / "st.csv", "x,y,name,goal_x,goal_y\n5,25,a,10,5\n")
    r = cli("plan", "--reuse", room_potential, "--starts", starts, "-o", folder / "out")
    one_line_error(r, 2, "goal [10, 5]", "'a'", "plan --reuse never solves",
                   "fluidplan solve", "--starts")
    assert not (folder / "out").exists()
    # a scenario robot's own goal the file lacks: the same, with the scenario's command
    scen = scenario(folder, path, "goal: [35, 20]\nrobots:\n"
                    "  - {name: r, start: [5, 25], goal: [30, 25]}\n")
    r = cli("plan", "--reuse", room_potential, "-s", scen, "-o", folder / "out")
    one_line_error(r, 2, "goal [30, 25]", "'r'", f"fluidplan solve -s {scen}")
    # a scenario's default goal the file lacks
    other = scenario(folder, path, "goal: [30, 25]\nrobots: [{name: r, start: [5, 25]}]\n",
                     "other.yaml")
    r = cli("plan", "--reuse", room_potential, "-s", other, "-o", folder / "out")
    one_line_error(r, 2, "other.yaml", "goal [30, 25]", "goal [35, 20]", "fluidplan solve")


def nearest_free_within(free: np.ndarray, x: float, y: float, t: float):
    """Brute force over every free cell: the centre nearest (x, y) within t, ties by row,
    then column; None if there is none."""
    best = None
    for r in range(free.shape[0]):
        for c in range(free.shape[1]):
            if free[r, c]:
                d = math.hypot(c - x, r - y)
                if d <= t and (best is None or (d, r, c) < best):
                    best = (d, r, c)
    return None if best is None else (best[2], best[1], best[0])


def test_goal_tolerance_moves_a_blocked_goal_to_the_nearest_free_cell(cli, room):
    folder, path, free = room
    # (20, 5) is on the wall at column 20; the nearest free cells are beside it
    for t, body in ((2.0, "goal_tolerance: 2\n"), (2.0, "")):
        scen = scenario(folder, path, f"goal: [20.3, 5]\n{body}"
                        "robots: [{name: r, start: [5, 25]}]\n")
        args = ("run", scen, "-o", folder / "out", "--json")
        r = cli(*args) if body else cli(*args, "--goal-tolerance", t)
        assert r.code == 0, r.err
        gx, gy, d = nearest_free_within(free, 20.3, 5.0, t)
        assert 0 < d <= t
        row = summary(folder / "out" / "summary.csv")["r"]
        assert (float(row["goal_x"]), float(row["goal_y"])) == (gx, gy)
        end = last_poses(folder / "out" / "paths.csv")["r"]
        assert abs(end["x"] - gx) <= 0.5 and abs(end["y"] - gy) <= 0.5
        assert math.hypot(end["x"] - 20.3, end["y"] - 5) <= t + 0.5 * math.sqrt(2)
        doc = json.loads(r.out)
        assert doc["paths"][0]["goal_requested"] == [20.3, 5.0]
        assert doc["paths"][0]["goal_moved"] is True
        assert "sink moved to" in r.err and f"[{gx:g}, {gy:g}]" in r.err
    # without a tolerance: exit 2, as before, with its message
    scen = scenario(folder, path, "goal: [20.3, 5]\nrobots: [{name: r, start: [5, 25]}]\n",
                    "blocked.yaml")
    one_line_error(cli("run", scen, "-o", folder / "o2"), 2, "blocked.yaml", "goal",
                   "lies on an obstacle")
    # a tolerance too small to reach a free cell: exit 2 too
    small = scenario(folder, path, "goal: [20, 5]\ngoal_tolerance: 0.5\n"
                     "robots: [{name: r, start: [5, 25]}]\n", "small.yaml")
    one_line_error(cli("run", small, "-o", folder / "o3"), 2, "small.yaml", "goal",
                   "goal tolerance")
    # plan --reuse with a tolerance other than the file's: exit 2, naming the fix
    r = cli("plan", "--reuse", folder / "out" / "potential.npz", "--start", "5,25",
            "--goal-tolerance", "3", "-o", folder / "o4")
    one_line_error(r, 2, "--goal-tolerance is 3", "goal tolerance 2", "fluidplan solve")


@pytest.mark.parametrize("body,key,text", [
    ("robots: [{name: r, start: [5, 25], goal: [100, 5]}]\n", "robots[0].goal", "off the map"),
    ("robots: [{name: r, start: [5, 25], goal: [1, 2, 3, 4]}]\n", "robots[0].goal",
     "[x, y] or [x, y, theta]"),
    ("robots: [{name: r, start: [5, 25], goal: [20, 5]}]\n", "robots[0].goal",
     "lies on an obstacle"),
    ("robots: [{name: r, start: [5, 25], goal: [a, 5]}]\n", "robots[0].goal[0]",
     "must be a number"),
    ("goal_tolerance: -1\nrobots: [{name: r, start: [5, 25]}]\n", "goal_tolerance",
     "at least 0"),
])
def test_bad_goals_in_a_scenario(cli, room, body, key, text):
    folder, path, free = room
    scen = scenario(folder, path, "goal: [35, 20]\n" + body)
    one_line_error(cli("run", scen, "-o", folder / "out"), 2, "s.yaml:", key, text)


@pytest.mark.parametrize("rows,line,text", [
    ("x,y,goal_x,goal_y\n5,25,ten,5\n", ":2", "column 'goal_x' is not a number"),
    ("x,y,goal_x,goal_y\n5,25,10,5\n5,5,99,5\n", ":3", "off the map"),
    ("x,y,goal_x,goal_y\n5,25,20,5\n", ":2", "lies on an obstacle"),
    ("x,y,goal_x\n5,25,10\n", ":1", "goal_x,goal_y[,goal_theta]"),
    ("x,y,goal_x,goal_y\n5,25,10,\n", ":2", "'goal_y' is empty"),
])
def test_bad_goal_columns_in_a_start_list(cli, room, room_potential, rows, line, text):
    folder, path, free = room
    starts = write(folder / "st.csv", rows)
    r = cli("plan", "--reuse", room_potential, "--starts", starts, "-o", folder / "out")
    one_line_error(r, 2, f"st.csv{line}", text)
    r = cli("solve", path, "--goal", "35,20", "--starts", starts, "-o", folder / "p.npz")
    one_line_error(r, 2, f"st.csv{line}", text)
    assert not (folder / "p.npz").exists()


def test_check_judges_each_start_against_its_own_goal(cli, room):
    folder, path, free = room
    # (32, 3) lies in the closed pocket: a region of its own, which no start shares
    assert free[3, 32] and not free[2, 32]
    scen = scenario(folder, path, "goal: [35, 20]\ngoal_tolerance: 2\nrobots:\n"
                    "  - {name: boxed, start: [5, 25], goal: [32, 3]}\n"
                    "  - {name: fine, start: [5, 5], goal: [20.2, 5]}\n"
                    "  - {name: plain, start: [10, 20]}\n")
    r = cli("check", scen, "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    verdict = {s["name"]: (s["status"], s["reaches_goal"]) for s in doc["starts"]}
    assert verdict == {"boxed": ("unreachable", False), "fine": ("reached", True),
                       "plain": ("reached", True)}
    # the blocked goal (20.2, 5) is placed where the solve places it: (21, 5) here
    placed = [g.get("placed_at") for g in doc["goals"] if g["at"] == [20.2, 5.0]]
    assert placed == [[21.0, 5.0]]
    # and run agrees
    r = cli("run", scen, "-o", folder / "out", "-q")
    assert r.code == 3
    rows = summary(folder / "out" / "summary.csv")
    assert rows["boxed"]["status"] == "unreachable" and rows["fine"]["status"] == "reached"


def test_a_shape_solved_for_another_goal_only_is_exit_2_on_reuse(cli, room):
    folder, path, free = room
    rect = "shape: {type: rectangle, length: 4, width: 2}"
    scen = scenario(folder, path, "goal: [35, 20]\nrobots:\n"
                    f"  - {{name: cart, start: [5, 25, 0], goal: [10, 20], {rect}}}\n"
                    "  - {name: dot, start: [5, 5]}\n")
    r = cli("run", scen, "-o", folder / "out", "-q")
    assert r.code == 0, r.err
    end = last_poses(folder / "out" / "paths.csv")["cart"]
    assert (round(end["x"]), round(end["y"])) == (10, 20)
    # the same cart sent to the default goal: the file has its space but not its potential
    other = scenario(folder, path, "goal: [35, 20]\nrobots:\n"
                     f"  - {{name: cart, start: [5, 25, 0], {rect}}}\n", "other.yaml")
    r = cli("plan", "--reuse", folder / "out" / "potential.npz", "-s", other,
            "-o", folder / "o2")
    one_line_error(r, 2, "not solved for the shape of robot 'cart'", "solve for it with",
                   "other.yaml")
