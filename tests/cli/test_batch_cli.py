"""fluidplan batch: per-scenario outputs, batch.json, the worst exit code, pools and Dask.

The scenarios are on the 40 x 30 room of tests/conftest.py: ``a`` (every robot
reaches the door-side goal), ``b`` (one robot sealed in the closed pocket:
unreachable, exit 3) and ``c`` (the goal on the wall: exit 2).  Results are
checked from the files each scenario wrote (summary.csv, paths.csv,
potential.npz), read here without fluidplan's readers.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from fluidplan.cli.batch import worst_exit
from tests.cli.failures import FLUIDPLAN, no_temporaries, read_csv, write

GOAL = (35, 20)
SCENARIOS = {
    # every start reaches the goal through the door at column 20
    "a": "goal: [35, 20]\nrobots:\n  - {name: left, start: [3, 3]}\n"
         "  - {name: low, start: [5, 25]}\n",
    # 'sealed' starts in the closed pocket (rows 3-4, columns 31-34): unreachable
    "b": "goal: [35, 20]\nrobots:\n  - {name: near, start: [30, 20]}\n"
         "  - {name: sealed, start: [32, 3]}\n",
    # column 20 is the wall (row 3 is not the door): the goal is on an obstacle
    "c": "goal: [20, 3]\nrobots:\n  - {name: left, start: [3, 3]}\n",
}


@pytest.fixture()
def scenarios(room):
    folder, _, _ = room
    return {k: write(folder / f"{k}.yaml", "version: 1\nmap: room.png\n" + body)
            for k, body in SCENARIOS.items()}


def load(path):
    with open(path) as fh:
        return json.load(fh)


def ends_at_goal(paths_csv, name) -> bool:
    rows = [r for r in read_csv(paths_csv) if r["path_id"] == name]
    x, y = float(rows[-1]["x"]), float(rows[-1]["y"])
    return np.hypot(x - GOAL[0], y - GOAL[1]) <= 1.0


def check_scenario_outputs(folder, entry, statuses):
    """The scenario's own files say what its batch.json entry says."""
    summary = read_csv(folder / "summary.csv")
    assert {r["path_id"]: r["status"] for r in summary} == statuses
    counted = {}
    for r in summary:
        counted[r["status"]] = counted.get(r["status"], 0) + 1
    assert {k: v for k, v in entry["counts"].items() if v} == counted
    assert entry["total"] == len(summary)
    by_name = {p["path_id"]: p for p in entry["paths"]}
    for r in summary:
        p = by_name[r["path_id"]]
        assert p["travel_seconds"] == pytest.approx(float(r["seconds"]), abs=1e-6)
        assert p["reason"] == r["reason"]
        assert (r["reason"] == "") == (r["status"] == "reached")
        if r["status"] == "reached":
            assert ends_at_goal(folder / "paths.csv", r["path_id"])
            assert p["travel_seconds"] > 0
    with np.load(folder / "potential.npz") as z:
        assert z["phi"].shape == (30, 40)
    assert (folder / "overlay.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert sorted(entry["outputs"]) == ["overlay", "paths", "potential", "summary"]
    for v in entry["outputs"].values():
        assert os.path.dirname(v) == entry["output"]


def check_batch(out, code, err):
    """The batch of a, b, c: exit 2 (c) over 3 (b) over 0 (a), each scenario's files."""
    assert code == 2, err
    doc = load(out / "batch.json")
    assert doc["schema_version"] == 2 and doc["angle_unit"] == "degrees"
    assert doc["exit_code"] == 2
    entries = {e["name"]: e for e in doc["scenarios"]}
    assert [e["name"] for e in doc["scenarios"]] == ["a", "b", "c"]     # the order given
    assert {k: e["exit_code"] for k, e in entries.items()} == {"a": 0, "b": 3, "c": 2}
    check_scenario_outputs(out / "a", entries["a"], {"left": "reached", "low": "reached"})
    check_scenario_outputs(out / "b", entries["b"], {"near": "reached",
                                                     "sealed": "unreachable"})
    assert entries["a"]["error"] is None and entries["b"]["error"] is None
    assert "obstacle" in entries["c"]["error"] and "c.yaml" in entries["c"]["error"]
    assert not (out / "c").exists()                 # a failed scenario leaves no folder
    assert "fluidplan: error: c:" in err and "obstacle" in err
    assert doc["counts"]["reached"] == 3 and doc["counts"]["unreachable"] == 1
    assert doc["total"] == 4 and doc["failed_scenarios"] == 1
    for e in doc["scenarios"]:
        assert isinstance(e["compute_seconds"], float) and e["compute_seconds"] >= 0
    assert doc["compute_seconds"] >= max(e["compute_seconds"] for e in doc["scenarios"])
    no_temporaries(out, out / "a", out / "b")
    return doc


def test_batch_in_process(cli, scenarios, tmp_path):
    out = tmp_path / "out"
    r = cli("batch", scenarios["a"], scenarios["b"], scenarios["c"], "-o", out)
    doc = check_batch(out, r.code, r.err)
    assert doc["runner"] == "in-process"
    lines = r.out.splitlines()
    assert lines[0].startswith("a: exit 0, 2 paths: 2 reached")
    assert lines[1].startswith("b: exit 3") and lines[2].startswith("c: exit 2")
    assert "b: sealed: unreachable" in r.err        # run's warnings, named by scenario


def test_batch_json_is_batch_json(cli, scenarios, tmp_path):
    out = tmp_path / "out"
    r = cli("batch", scenarios["a"], scenarios["c"], "-o", out, "--json")
    assert r.code == 2
    assert json.loads(r.out) == load(out / "batch.json")


def test_batch_with_a_process_pool(scenarios, tmp_path):
    """--jobs 2 from the installed script: spawned workers, the same files as in-process."""
    out = tmp_path / "pool"
    p = subprocess.run([str(FLUIDPLAN), "batch", str(scenarios["a"]), str(scenarios["b"]),
                        str(scenarios["c"]), "-o", str(out), "--jobs", "2", "-q"],
                       capture_output=True, text=True, timeout=600)   # a guard, not a claim
    doc = check_batch(out, p.returncode, p.stderr)
    assert doc["runner"] == "processes" and doc["jobs"] == 2
    assert p.stdout == ""                   # -q
    solo = tmp_path / "solo"
    subprocess.run([str(FLUIDPLAN), "batch", str(scenarios["a"]), "-o", str(solo), "-q"],
                   check=True, timeout=600)
    for name in ("paths.csv", "summary.csv"):
        assert (out / "a" / name).read_bytes() == (solo / "a" / name).read_bytes()


@pytest.mark.parametrize("processes", [False, True])
def test_batch_on_a_dask_cluster(cli, scenarios, tmp_path, processes):
    distributed = pytest.importorskip("dask.distributed")
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=processes,
                                  dashboard_address=None) as cluster:
        r = cli("batch", scenarios["a"], scenarios["b"], scenarios["c"], "-o", out,
                "--dask", cluster.scheduler_address)
    doc = check_batch(out, r.code, r.err)
    assert doc["runner"] == "dask" and doc["dask"].startswith(("tcp://", "inproc://"))


def test_dask_missing_names_the_extra(cli, scenarios, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "dask.distributed", None)     # import fails
    out = tmp_path / "out"
    r = cli("batch", scenarios["a"], "-o", out, "--dask", "tcp://127.0.0.1:8786")
    assert r.code == 2 and "fluidplan[dask]" in r.err, r.err
    assert not out.exists()


def test_unreachable_scheduler_is_exit_2(cli, scenarios, tmp_path):
    pytest.importorskip("dask.distributed")
    r = cli("batch", scenarios["a"], "-o", tmp_path / "out", "--dask", "not-a-scheduler://x")
    assert r.code == 2 and "Dask scheduler" in r.err, r.err
    assert not (tmp_path / "out").exists()


def test_jobs_and_dask_are_exclusive(cli, scenarios, tmp_path):
    r = cli("batch", scenarios["a"], "-o", tmp_path / "out", "--jobs", "2", "--dask",
            "tcp://127.0.0.1:8786")
    assert r.code == 2 and "mutually exclusive" in r.err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("names,code", [("a", 0), ("ab", 3), ("ba", 3), ("ac", 2),
                                        ("bc", 2), ("cb", 2)])
def test_exit_code_is_the_worst(cli, scenarios, tmp_path, names, code):
    out = tmp_path / "out"
    r = cli("batch", *[scenarios[n] for n in names], "-o", out, "-q")
    assert r.code == code
    doc = load(out / "batch.json")
    assert doc["exit_code"] == code
    assert [e["name"] for e in doc["scenarios"]] == list(names)


def test_worst_exit_ranks_every_code():
    assert worst_exit([]) == 0
    assert worst_exit([0, 3, 0]) == 3
    assert worst_exit([3, 4]) == 4 and worst_exit([4, 2]) == 2 and worst_exit([2, 1]) == 1


def test_same_stem_is_refused_before_any_work(cli, room, scenarios, tmp_path):
    folder, _, _ = room
    (folder / "other").mkdir()
    twin = write(folder / "other" / "a.yaml",
                 "version: 1\nmap: ../room.png\n" + SCENARIOS["a"])
    out = tmp_path / "out"
    r = cli("batch", scenarios["b"], scenarios["a"], twin, "-o", out)
    assert r.code == 2
    assert "same file stem" in r.err and str(scenarios["a"]) in r.err and str(twin) in r.err
    assert r.err.count("\n") == 1
    assert not out.exists()                  # not even b ran
    r = cli("batch", scenarios["a"], scenarios["a"], "-o", out)
    assert r.code == 2 and "same file stem" in r.err and not out.exists()


def test_a_scenario_that_cannot_write_leaves_the_others(cli, scenarios, tmp_path):
    """b's folder is a file: b fails (exit 2) and keeps it; a still writes all of its."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "b").write_text("not a folder\n")
    r = cli("batch", scenarios["a"], scenarios["b"], "-o", out)
    assert r.code == 2
    doc = load(out / "batch.json")
    entries = {e["name"]: e for e in doc["scenarios"]}
    assert entries["a"]["exit_code"] == 0 and entries["b"]["exit_code"] == 2
    assert entries["b"]["error"] and entries["b"]["counts"] is None
    assert (out / "b").read_text() == "not a folder\n"
    check_scenario_outputs(out / "a", entries["a"], {"left": "reached", "low": "reached"})
    no_temporaries(out, out / "a")


def test_missing_scenario_file_is_reported_and_others_run(cli, scenarios, tmp_path):
    out = tmp_path / "out"
    r = cli("batch", tmp_path / "nope.yaml", scenarios["a"], "-o", out)
    assert r.code == 2
    doc = load(out / "batch.json")
    assert [e["exit_code"] for e in doc["scenarios"]] == [2, 0]
    assert "nope.yaml" in doc["scenarios"][0]["error"] and "nope.yaml" in r.err
    assert (out / "a" / "summary.csv").is_file()


# -- --fail-on ---------------------------------------------------------------------------


@pytest.mark.parametrize("fail_on,code", [(None, 3), ("unreachable", 3), ("stuck", 0),
                                          ("stuck,off_map,start_blocked", 0),
                                          ("off_map, unreachable", 3)])
def test_fail_on_for_run_plan_and_batch(cli, scenarios, tmp_path, fail_on, code):
    extra = () if fail_on is None else ("--fail-on", fail_on)
    r = cli("run", scenarios["b"], "-o", tmp_path / "run", *extra)
    assert r.code == code, r.err
    r = cli("plan", "--reuse", tmp_path / "run" / "potential.npz", "-s", scenarios["b"],
            "-o", tmp_path / "plan", "--json", *extra)
    assert r.code == code, r.err
    doc = json.loads(r.out)
    assert doc["exit_code"] == code
    want = sorted(n.strip() for n in fail_on.split(",")) if fail_on else [
        "no_feasible_pose", "off_map", "start_blocked", "stuck", "unreachable"]
    assert doc["fail_on"] == want
    r = cli("batch", scenarios["a"], scenarios["b"], "-o", tmp_path / "batch", "-q", *extra)
    assert r.code == code
    assert [e["exit_code"] for e in load(tmp_path / "batch" / "batch.json")["scenarios"]] \
        == [0, code]


@pytest.mark.parametrize("value,needle", [("bogus", "unknown status 'bogus'"),
                                          ("stuck,nope", "unknown status 'nope'"),
                                          ("reached", "'reached' never gives exit 3"),
                                          ("", "name at least one status")])
@pytest.mark.parametrize("cmd", ["run", "plan", "batch"])
def test_fail_on_unknown_status_lists_the_valid_ones(cli, scenarios, tmp_path, cmd, value,
                                                     needle):
    out = tmp_path / "out"
    args = {"run": ("run", scenarios["a"]), "batch": ("batch", scenarios["a"]),
            "plan": ("plan", "--reuse", tmp_path / "p.npz", "--start", "3,3")}[cmd]
    r = cli(*args, "-o", out, "--fail-on", value)
    assert r.code == 2 and r.err.count("\n") == 1, r.err
    assert needle in r.err and "--fail-on" in r.err
    for status in ("unreachable", "start_blocked", "off_map", "stuck", "no_feasible_pose"):
        assert status in r.err
    assert not out.exists()


# -- the JSON documents --------------------------------------------------------------------


def test_json_fields_of_run_and_plan(cli, scenarios, tmp_path):
    r = cli("run", scenarios["b"], "-o", tmp_path / "run", "--json")
    assert r.code == 3
    runs = json.loads(r.out)
    r = cli("plan", "--reuse", tmp_path / "run" / "potential.npz", "--start", "32,3",
            "--start", "3,3", "--start", "20,3", "--start", "99,3", "-o", tmp_path / "plan",
            "--json")
    assert r.code == 3
    plans = json.loads(r.out)
    for doc, folder in ((runs, tmp_path / "run"), (plans, tmp_path / "plan")):
        assert doc["schema_version"] == 2 and doc["angle_unit"] == "degrees"
        assert doc["frame"] == "grid"
        assert isinstance(doc["compute_seconds"], float) and doc["compute_seconds"] > 0
        summary = read_csv(folder / "summary.csv")
        statuses = [r["status"] for r in summary]
        assert doc["counts"] == {s: statuses.count(s) for s in (
            "reached", "unreachable", "start_blocked", "off_map", "stuck", "no_feasible_pose")}
        assert sum(doc["counts"].values()) == doc["total"] == len(summary)
        for p, row in zip(doc["paths"], summary, strict=True):
            assert p["path_id"] == row["path_id"]
            assert p["travel_seconds"] == pytest.approx(float(row["seconds"]), abs=1e-6)
            assert p["reason"] == row["reason"]
    assert [p["status"] for p in plans["paths"]] == ["unreachable", "reached",
                                                     "start_blocked", "off_map"]
    for p in plans["paths"]:
        assert (p["reason"] == "") == (p["status"] == "reached")
    assert "off the map" in plans["paths"][3]["reason"]
    assert "obstacle" in plans["paths"][2]["reason"]


def test_json_of_a_world_frame_batch_says_radians(cli, room, tmp_path):
    """The room as a ROS map (world frame, 0.1 m cells): radians in batch.json and its entry,
    degrees for a grid-frame scenario beside it, 'mixed' over both."""
    folder, _, _ = room
    write(folder / "room_ros.yaml", "image: room.png\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    ros = write(folder / "ros.yaml", "version: 1\nmap: room_ros.yaml\ngoal: [3.55, 0.95]\n"
                                     "robots:\n  - {name: r, start: [0.35, 2.65, 1.5]}\n")
    grid = write(folder / "a.yaml", "version: 1\nmap: room.png\n" + SCENARIOS["a"])
    out = tmp_path / "out"
    r = cli("batch", ros, "-o", out, "-q")
    assert r.code == 0, r.err
    doc = load(out / "batch.json")
    assert doc["frame"] == "world" and doc["angle_unit"] == "radians"
    assert doc["scenarios"][0]["angle_unit"] == "radians"
    r = cli("batch", ros, grid, "-o", out, "-q")
    assert r.code == 0, r.err
    doc = load(out / "batch.json")
    assert doc["frame"] == "mixed" and doc["angle_unit"] == "mixed"
    assert [e["angle_unit"] for e in doc["scenarios"]] == ["radians", "degrees"]
    # and render's document of the world-frame potential
    r = cli("render", out / "ros" / "potential.npz", "-o", tmp_path / "r.png", "--json")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["frame"] == "world" and doc["angle_unit"] == "radians"
    r = cli("render", out / "a" / "potential.npz", "-o", tmp_path / "a.png", "--json")
    assert json.loads(r.out)["angle_unit"] == "degrees"


def test_solve_and_check_json_give_the_schema_and_angle_unit(cli, room, scenarios, tmp_path):
    folder, png, _ = room
    write(folder / "room_ros.yaml", "image: room.png\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                    "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    for m, goal, unit in ((png, "35,20", "degrees"), (folder / "room_ros.yaml", "3.55,0.95",
                                                       "radians")):
        r = cli("solve", m, "--goal", goal, "-o", tmp_path / "p.npz", "--json")
        assert r.code == 0, r.err
        doc = json.loads(r.out)
        assert (doc["schema_version"], doc["angle_unit"]) == (2, unit)
    r = cli("check", scenarios["a"], "--json")
    doc = json.loads(r.out)
    assert (doc["schema_version"], doc["angle_unit"]) == (2, "degrees")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs a FIFO")
def test_sigterm_stops_the_pool_and_leaves_no_debris(scenarios, tmp_path):
    """SIGTERM while b's worker waits on its overlay (a FIFO nobody reads): exit 143, one
    line, the workers gone, no batch.json, nothing of b, a complete, no temporary."""
    import signal
    import time

    from tests.cli.failures import default_signals

    psutil = pytest.importorskip("psutil")
    out = tmp_path / "out"
    (out / "b").mkdir(parents=True)
    os.mkfifo(out / "b" / "overlay.png")
    proc = subprocess.Popen([str(FLUIDPLAN), "batch", str(scenarios["a"]), str(scenarios["b"]),
                             "-o", str(out), "--jobs", "2"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, preexec_fn=default_signals)
    try:
        deadline = time.monotonic() + 120          # a guard against hanging, not a claim
        while not all((out / "a" / n).exists() for n in ("paths.csv", "summary.csv",
                                                          "potential.npz", "overlay.png")):
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "scenario a never finished"
            time.sleep(0.05)
        workers = psutil.Process(proc.pid).children(recursive=True)
        assert workers
        proc.send_signal(signal.SIGTERM)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    err = stderr.decode()
    assert proc.returncode == 143, err
    assert err.count("\n") == 1 and "terminated (SIGTERM)" in err, err
    assert stdout == b""
    _, alive = psutil.wait_procs(workers, timeout=30)
    assert alive == []
    assert not (out / "batch.json").exists()
    assert [p.name for p in (out / "b").iterdir()] == ["overlay.png"]
    assert sorted(p.name for p in (out / "a").iterdir()) == sorted(
        ["overlay.png", "paths.csv", "potential.npz", "summary.csv"])
    no_temporaries(out, out / "a", out / "b")
