"""Smoke tests of ``fluidplan bench``: every bench in --quick mode, the table
structure, missing peers reported as skipped, and the peers' own correctness.

No wall-clock limits here: the benches measure time, the tests only check shape.
"""

from __future__ import annotations

import importlib.abc
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from fluidplan import gallery
from fluidplan.bench import peers, quality

BUNDLED = Path(__file__).resolve().parents[1] / "benchmarks" / "movingai"
HAVE_PYAMG = importlib.util.find_spec("pyamg") is not None
HAVE_SKFMM = importlib.util.find_spec("skfmm") is not None


def _json(res):
    assert res.code == 0, res.err
    return json.loads(res.out)


class _Block(importlib.abc.MetaPathFinder):
    def __init__(self, names):
        self.names = set(names)

    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in self.names:
            raise ImportError(f"blocked for the test: {name}")
        return None


@pytest.fixture()
def no_peers(monkeypatch):
    """pyamg and scikit-fmm cannot be imported (as on a machine without the bench extra)."""
    for mod in list(sys.modules):
        if mod.split(".")[0] in ("pyamg", "skfmm"):
            monkeypatch.delitem(sys.modules, mod)
    monkeypatch.setattr(sys, "meta_path", [_Block({"pyamg", "skfmm"}), *sys.meta_path])


# -- the commands ------------------------------------------------------------------------------

def test_table1_json_has_rows_beside_the_paper(cli):
    doc = _json(cli("bench", "table1", "--quick", "--json", "-q"))
    assert isinstance(doc["rows"], list) and doc["rows"]
    row = doc["rows"][0]
    for key in ("M", "mu", "gso_iterations", "gso_seconds", "gso_residual", "mam_iterations",
                "mam_residual", "speedup", "paper_gso_iterations", "paper_speedup"):
        assert key in row
    assert row["gso_iterations"] > 0 and row["mam_iterations"] > 0
    assert {(p["M"], p["mu"]) for p in doc["paper"]} >= {(64, 1e-3), (256, 5e-4)}
    assert doc["machine"]["cpu_count"] >= 1 and doc["machine"]["numpy"]


def test_table1_text_and_markdown(cli, tmp_path):
    md = tmp_path / "t1.md"
    res = cli("bench", "table1", "--sizes", "32", "--mu", "1e-3", "--markdown", md, "-q")
    assert res.code == 0, res.err
    assert "Table I" in res.out and "GSO I.N" in res.out and "paper" in res.out
    text = md.read_text()
    assert text.startswith("# fluidplan benchmarks")
    assert "## Machine" in text and "numpy" in text and "| M |" in text


def test_scale_quick_reports_every_method(cli):
    doc = _json(cli("bench", "scale", "--quick", "--json", "-q"))
    methods = {r["method"] for r in doc["rows"]}
    assert {"fluidplan solve", "pyamg RS+CG", "pyamg SA+CG", "scipy direct",
            "scipy dijkstra"} <= methods
    fp = next(r for r in doc["rows"] if r["method"] == "fluidplan solve")
    assert fp["converged"] and fp["iterations"] > 0 and fp["residual"] < 1e-9
    assert fp["process_seconds"] > 0
    rs = next(r for r in doc["rows"] if r["method"] == "pyamg RS+CG")
    if HAVE_PYAMG:
        assert rs["converged"] and rs["residual"] <= max(1e-10, rs["residual_floor"])
    else:                                           # `make test` does not install the peers
        assert "not installed" in rs["skipped"]


def test_quality_quick_on_the_bundled_maps(cli):
    doc = _json(cli("bench", "quality", "--quick", "--json", "-q"))
    rows = doc["rows"]
    methods = {r["method"] for r in rows}
    assert {"fluidplan shortest", "fluidplan sfm", "fluidplan fdc", "fluidplan streamline",
            "octile dijkstra", "octile dijkstra + taut", "scikit-fmm descent"} <= methods
    dij = [r for r in rows if r["method"] == "octile dijkstra"]
    assert dij and all(r["matches_published"] for r in dij)
    for r in rows:
        if r["method"] == "scikit-fmm descent" and not HAVE_SKFMM:
            assert "not installed" in r["skipped"]
            continue
        assert r["success"], r                      # tiny maps: everything reaches
        assert r["length"] > 0 and r["clearance"] >= 0 and r["turning"] >= 0
    assert any(t["name"].startswith("MovingAI") for t in doc["targets"])


def test_quality_with_explicit_scen_and_methods(cli):
    doc = _json(cli("bench", "quality", "--scen", BUNDLED / "arena.map.scen", "--longest", "1",
                    "--stratified", "1", "--methods", "sfm", "--json", "-q"))
    assert {r["method"] for r in doc["rows"]} == {"fluidplan shortest", "fluidplan sfm",
                                                  "octile dijkstra", "octile dijkstra + taut",
                                                  "scikit-fmm descent"}
    assert doc["selection"]["files"] == ["arena.map.scen"]


def test_reuse_quick(cli):
    doc = _json(cli("bench", "reuse", "--quick", "--json", "-q"))
    assert [r["K"] for r in doc["rows"]] == [1, 10]
    for r in doc["rows"]:
        assert r["fluidplan_reached"] == r["K"]
        assert r["fluidplan"] > 0 and r["astar"] > 0 and r["dijkstra"] > 0
    assert doc["process"] and doc["process"][0]["exit"] == 0


def test_the_fastest_plan_run_is_one_that_succeeded():
    from types import SimpleNamespace

    from fluidplan.bench.reuse import _fastest

    run = [SimpleNamespace(code=2, seconds=0.1), SimpleNamespace(code=0, seconds=0.9),
           SimpleNamespace(code=0, seconds=0.5)]
    assert _fastest(run) is run[2]              # not the quicker failure before it
    failed = [SimpleNamespace(code=2, seconds=0.3), SimpleNamespace(code=1, seconds=0.1)]
    assert _fastest(failed) is failed[0]        # all failed: the first, with its exit code


def test_missing_peers_are_reported_as_skipped(cli, no_peers):
    assert peers.peer_status()["pyamg"].startswith("skipped")
    doc = _json(cli("bench", "scale", "--quick", "--sor-max", "0", "--json", "-q"))
    amg = [r for r in doc["rows"] if r["method"].startswith("pyamg")]
    assert amg and all("not installed" in r["skipped"] for r in amg)
    assert any(r["method"] == "scipy direct" and r.get("converged") for r in doc["rows"])
    doc = _json(cli("bench", "quality", "--scen", BUNDLED / "arena.map.scen", "--longest", "1",
                    "--stratified", "0", "--methods", "shortest", "--json", "-q"))
    fmm = [r for r in doc["rows"] if r["method"] == "scikit-fmm descent"]
    assert fmm and all("not installed" in r["skipped"] for r in fmm)
    res = cli("bench", "quality", "--scen", BUNDLED / "arena.map.scen", "--longest", "1",
              "--stratified", "0", "--methods", "shortest", "-q")
    assert res.code == 0 and "skipped" in res.out


@pytest.mark.parametrize("args", [
    ("table1", "--sizes", "abc"),
    ("table1", "--sizes", "8"),
    ("scale", "--families", "nope"),
    ("quality", "--scen", "missing.map.scen"),
    ("quality", "--methods", "teleport"),
    ("reuse", "--starts", "0"),
    ("robots", "--families", "nope"),
    ("robots", "--maps", "no-such-map"),
    ("robots", "--movingai", "no-such-map"),
])
def test_bad_options_exit_2(cli, args):
    res = cli("bench", *args, "-q")
    assert res.code == 2
    assert "Traceback" not in res.err and res.err.strip()


def test_every_bench_command_has_an_example(cli):
    for sub in ("table1", "scale", "quality", "reuse", "robots", "all"):
        res = cli("bench", sub, "--help")
        assert res.code == 0 and "Example" in res.out and "fluidplan bench" in res.out


# -- the peers themselves --------------------------------------------------------------------------

def test_astar_and_dijkstra_agree_and_cut_no_corners():
    free = gallery.maze(31, 31, corridor=1, wall=1, seed=3) | gallery.forest(31, 31, seed=2)
    free = gallery.keep_largest_region(free)
    cells = np.argwhere(free)
    goal = tuple(cells[len(cells) // 2])
    dist, pred, _, _ = peers.dijkstra_from(free, goal)
    fp, pw = peers.pad_free(free)
    w = free.shape[1]
    rng = np.random.default_rng(0)
    for r, c in cells[rng.choice(len(cells), 15, replace=False)]:
        path, cost, _ = peers.astar(fp, pw, (r + 1) * pw + c + 1, (goal[0] + 1) * pw + goal[1] + 1)
        assert path is not None
        assert math.isclose(cost, dist[r * w + c], rel_tol=1e-12, abs_tol=1e-12)
        seq = peers.extract_paths(pred, np.array([r * w + c]))[0]
        y, x = np.divmod(seq, w)
        assert quality.check_path(free, x.astype(float), y.astype(float), (c, r),
                                  (goal[1], goal[0])) is None
        assert math.isclose(np.hypot(np.diff(x), np.diff(y)).sum(), dist[r * w + c])


def test_octile_graph_forbids_corner_cutting():
    free = np.array([[1, 0], [1, 1]], bool)
    g = peers.octile_graph(free).toarray()
    # (0,0) -> (1,1) is diagonal past the blocked (0,1): not an edge
    assert g[0, 3] == 0 and g[0, 2] == 1 and g[2, 3] == 1


def test_check_path_catches_corner_cutting_and_walls():
    free = np.array([[1, 0], [1, 1]], bool)
    assert quality.check_path(free, np.array([0.0, 1.0]), np.array([0.0, 1.0]), (0, 0),
                              (1, 1)) == "touches a blocked cell or cuts a corner"
    assert quality.check_path(free, np.array([0.0, 0.0, 1.0]), np.array([0.0, 1.0, 1.0]),
                              (0, 0), (1, 1)) is None
    assert quality.check_path(free, np.array([0.0, 1.0]), np.array([0.0, 0.0]), (0, 0),
                              (1, 0)) is not None


def test_pyamg_peer_solves_the_projected_system():
    pytest.importorskip("pyamg")
    from fluidplan.core.laplacian import grid_graph, laplacian_matrix

    free = gallery.rooms(40, 40, seed=1)
    g = grid_graph(free)
    A = laplacian_matrix(g).tocsr()
    b = np.full(g.n, 1.0 / g.n)
    b[0] -= 1.0
    for kind in ("rs", "sa"):
        res = peers.pyamg_solve(A, b, kind, tol=1e-10)
        assert res.converged and res.residual < 1e-9
        assert np.linalg.norm(b - A @ res.x) / np.linalg.norm(b) < 1e-9


def test_scenario_files_of_all_three_variants_parse():
    for name in ("arena.map.scen", "AR0011SR.map.scen", "Berlin_0_256.map.scen",
                 "64room_005.map.scen"):
        probs = quality.read_scen(BUNDLED / name)
        assert len(probs) > 100
        assert all(p.optimal >= 0 and p.precision >= 1e-2 for p in probs)
    chosen = quality.select_problems(quality.read_scen(BUNDLED / "arena.map.scen"), 3, 3)
    assert len(chosen) == 6
    lengths = sorted((p.optimal for p in quality.read_scen(BUNDLED / "arena.map.scen")),
                     reverse=True)
    assert [p.optimal for p in chosen[:3]] == lengths[:3]


def test_bundled_data_is_complete_and_attributed():
    scens = sorted(BUNDLED.glob("*.scen"))
    assert len(scens) >= 8
    for s in scens:
        assert s.with_suffix("").is_file(), s
    readme = (BUNDLED / "README.md").read_text()
    assert "Sturtevant" in readme
    assert (BUNDLED.parent / "README.md").is_file()


# -- bench robots (issue 12) -------------------------------------------------------------------

FIXTURE_ROS = Path(__file__).resolve().parent / "fixtures" / "rosmaps"


def test_robots_quick_has_every_table_and_target(cli):
    from fluidplan.bench import robots

    doc = _json(cli("bench", "robots", "--quick", "--json", "-q"))
    tables = {r["table"] for r in doc["rows"]}
    assert {"maps", "success", "shaped", "fleet", "peer", "length"} <= tables
    maps = [r for r in doc["rows"] if r["table"] == "maps"]
    assert {r["kind"] for r in maps} == {"ros", "movingai", "generated"}
    assert all(r["free_mismatch"] == 0 for r in maps)      # our reading = fluidplan's
    success = [r for r in doc["rows"] if r["table"] == "success"]
    assert {r["robot"] for r in success} <= {"AMR", "L-cart", "TB3"}
    assert any(r["robot"] == "TB3" for r in success)
    for r in success:
        yes, no, unknown = (int(v) for v in r["cert"].split("/"))
        assert yes + no + unknown == r["n"] and r["yes"] == yes
        checked = int(r["verified_text"].split("/")[1])
        assert 0 <= r["violations"] <= checked <= r["n"]
    shaped = [r for r in doc["rows"] if r["table"] == "shaped"]
    fleet = [r for r in doc["rows"] if r["table"] == "fleet"]
    assert len(shaped) == len(fleet) == 1
    assert shaped[0]["robots"] == "AMR, L-cart" and fleet[0]["n"] == robots.QUICK_FLEET
    peer = [r for r in doc["rows"] if r["table"] == "peer"]
    assert sum(1 for r in peer if r.get("peer")) == 1
    assert sum(1 for r in peer if r.get("default")) == 1
    assert {r.get("setting") for r in peer if not r.get("peer")} >= set(robots.QUICK_CLEARANCES)
    length = [r for r in doc["rows"] if r["table"] == "length"]
    assert {r["group"] for r in length} == {"ROS", "MovingAI", "generated"}
    for r in length:
        if "error" in r:
            continue
        assert r["compared"] + r["excluded"] + r["not_reached"] == r["problems"]
        if r["compared"]:
            assert r["median"] > 0 and r["p95"] >= r["median"] * (1 - 1e-12)
    names = [t["name"] for t in doc["targets"]]
    assert len(names) >= 8 and all(n.startswith("robots:") for n in names)
    assert all(t["met"] is None for t in doc["targets"])  # quick: nothing is judged
    assert doc["robots"]["L-cart"]["type"] == "polygon"


def test_robots_disc_certificate_on_a_door():
    from fluidplan.bench.robots import disc_connects

    # two rooms joined by a door 3 cells wide in a wall 1 cell thick (column 20)
    free = np.ones((31, 41), bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[:, 20] = False
    free[14:17, 20] = True
    s, g = (8.0, 15.0), (32.0, 15.0)
    # the door's widest point keeps 1.5 cells from its jambs
    assert disc_connects(free, 1.0, s, g) == "yes"
    assert disc_connects(free, 1.5, s, g) == "yes"
    assert disc_connects(free, 1.6, s, g) == "unknown"     # within the Lipschitz slack
    assert disc_connects(free, 2.0, s, g) == "no"
    assert disc_connects(free, 2.0, (1.0, 1.0), (8.0, 8.0)) == "no"   # no room at the start


def test_robots_reads_ros_maps_as_map_server_does():
    from fluidplan.bench.robots import read_ros_map

    # free pixel counts stated in the maps' READMEs (trinary, unknown is not free)
    for name, n_free in (("depot", 179_481), ("tb3_sandbox", 7_903),
                         ("willow-2010-02-18-0.10", 109_207)):
        m = read_ros_map(FIXTURE_ROS / name / f"{name}.yaml")
        assert int(m.free.sum()) == n_free, name
    m = read_ros_map(FIXTURE_ROS / "tb3_sandbox" / "tb3_sandbox.yaml")
    h = m.free.shape[0]
    # the lower-left corner of the lower-left pixel is the origin
    x, y = m.to_frame(-0.5, h - 0.5)
    assert math.isclose(x, -10.0) and math.isclose(y, -10.0)
    c, r = m.to_grid(*m.to_frame(12.0, 34.0))
    assert math.isclose(c, 12.0) and math.isclose(r, 34.0)


def test_robots_without_the_ros_maps_says_so(monkeypatch, tmp_path):
    from fluidplan.bench import robots

    monkeypatch.setattr(robots, "ROS_DIR", tmp_path / "not-here")
    sec = robots.run(movingai=(), families=("rooms",), size=32, quick=True)
    assert any("checkout" in n and "--maps" in n for n in sec.intro)
    assert not [r for r in sec.rows if r["table"] in ("success", "shaped", "fleet", "peer")]
    assert [r for r in sec.rows if r["table"] == "length"]
    assert all(t.met is None for t in sec.targets)


def test_the_checkout_data_is_found_beside_the_package_or_in_the_current_directory(
        monkeypatch, tmp_path):
    from fluidplan.bench import common

    assert common.checkout_dir("benchmarks", "movingai") == BUNDLED    # this checkout
    # an installed wheel: nothing beside the package; a checkout it is run in is used
    monkeypatch.setattr(common, "PACKAGE_ROOT", tmp_path / "site-packages")
    monkeypatch.chdir(tmp_path)
    assert common.checkout_dir("benchmarks", "movingai") is None
    (tmp_path / "benchmarks" / "movingai").mkdir(parents=True)
    assert common.checkout_dir("benchmarks", "movingai") == Path("benchmarks/movingai").resolve()


def test_quality_without_the_checkout_says_so(monkeypatch, tmp_path, cli):
    monkeypatch.setattr(quality, "checkout_dir", lambda *parts: None)
    assert quality.bundled_scen_files() == []
    with pytest.raises(Exception, match="source checkout") as err:
        quality.run(quick=True)
    assert "--scen" in str(err.value)
    # bench all runs on without it, and says why its quality section is empty
    sec = quality.run(quick=True, missing_ok=True)
    assert sec.rows == [] and "checkout" in sec.intro[0]
    assert sec.extra["skipped"] == quality.NOT_BUNDLED
    r = cli("bench", "quality", "--quick")
    assert r.code == 2 and "source checkout" in r.err and "--scen FILE.scen" in r.err
