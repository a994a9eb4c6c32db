"""fluidplan solve: outputs, JSON, errors and exit codes."""

from __future__ import annotations

import json

import numpy as np

from fluidplan.io.potential_npz import load_solution


def test_solve_writes_a_valid_potential(cli, room_map, tmp_path):
    path, free = room_map
    out = tmp_path / "p.npz"
    r = cli("solve", path, "--goal", "35,20", "-o", out)
    assert r.code == 0, r.err
    assert "cells solved" in r.out and r.err == ""
    sol, meta = load_solution(out)
    pot = sol.point
    assert pot.phi.shape == free.shape
    assert np.isnan(pot.phi[3:5, 31:35]).all()           # the other region is not solved
    assert pot.phi[20, 35] == 0.0
    for key in ("map_sha256", "sources", "sinks", "source_model", "solver", "iterations",
                "residual", "seconds", "format_version"):
        assert key in meta
    assert meta["residual"] < 1e-10
    assert meta["source_model"] == "distributed"


def test_solve_json(cli, room_map, tmp_path):
    path, _ = room_map
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz", "--json",
            "--solver", "sor", "--tol", "1e-9")
    assert r.code == 0, r.err
    doc = json.loads(r.out)
    assert doc["requested"] == "sor" and doc["residual"] < 1e-9
    assert doc["sinks"][0]["col"] == 35


def test_quiet_prints_nothing(cli, room_map, tmp_path):
    path, _ = room_map
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz", "-q")
    assert r.code == 0 and r.out == "" and r.err == ""


def test_point_model_needs_sources(cli, room_map, tmp_path):
    path, _ = room_map
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz",
            "--source-model", "point")
    assert r.code == 2
    assert "point model needs a source" in r.err
    assert not (tmp_path / "p.npz").exists()


def test_bad_goals(cli, room_map, tmp_path):
    path, _ = room_map
    for goal, text in (("0,0", "obstacle"), ("99,99", "off the map"), ("3", "X,Y"),
                       ("a,b", "numbers"), ("nan,3", "finite")):
        r = cli("solve", path, "--goal", goal, "-o", tmp_path / "p.npz")
        assert r.code == 2, goal
        assert text in r.err and "Traceback" not in r.err
        assert r.err.count("\n") == 1
    assert not (tmp_path / "p.npz").exists()


def test_missing_inputs(cli, tmp_path):
    r = cli("solve", tmp_path / "none.png", "--goal", "1,1", "-o", tmp_path / "p.npz")
    assert r.code == 2 and "not found" in r.err and "none.png" in r.err
    r = cli("solve", "-o", tmp_path / "p.npz")
    assert r.code == 2 and "MAP" in r.err


def test_refuses_to_overwrite_its_input(cli, room_map):
    path, _ = room_map
    before = path.read_bytes()
    r = cli("solve", path, "--goal", "35,20", "-o", path)
    assert r.code == 2 and "overwrite" in r.err
    assert path.read_bytes() == before


def test_memory_guard(cli, room_map, tmp_path):
    path, _ = room_map
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz", "--max-memory", "1K")
    assert r.code == 2 and "needs about" in r.err and "GiB" in r.err
    r = cli("solve", path, "--goal", "35,20", "-o", tmp_path / "p.npz", "--max-memory", "lots")
    assert r.code == 2 and "size like" in r.err
