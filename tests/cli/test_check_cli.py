"""fluidplan check and --help."""

from __future__ import annotations

import json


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
