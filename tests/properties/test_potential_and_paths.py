"""Property-based tests (hypothesis) on random small maps (issue 7).

* the distributed potential has no pits: every free cell of the goal's region
  but the sink has a strictly lower 4-neighbour;
* every reached path of every method (shortest, sfm, fdc, streamline; tightened
  or not) is valid -- no blocked cell touched, no corner cut, ends on the goal
  cell -- and every start in the goal's region is reached, every other start
  gets its status;
* φ strictly decreases along every SFM path (Property 4 / Eq. 16);
* a potential saved and loaded plans identically;
* the same inputs give byte-identical CSVs and PNGs.

The checks come from :mod:`tests.helpers` (a path validator, a flood fill),
written independently of the planner.  (SOR, multigrid and direct agreeing is
tests/core/solvers/.)
"""

from __future__ import annotations

import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fluidplan.api import load_solution, save_solution
from fluidplan.core.path import Status
from fluidplan.core.planner import Planner
from fluidplan.core.problem import PlannerOptions, Robot
from fluidplan.core.solution import Solution
from tests.builders import solved_on
from tests.helpers import check_path, largest_component

METHODS = ("shortest", "descent", "sfm", "fdc", "streamline")
SETTINGS = settings(max_examples=40, deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])
#: The long run (``-m slow``): many more and larger maps.
LONG = settings(max_examples=400, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


def both(*strategies, big=None):
    """A quick property test for the default suite and a long one marked slow."""
    def wrap(fn):
        quick = SETTINGS(given(*strategies)(fn))
        long_ = pytest.mark.slow(LONG(given(*(big or strategies))(fn)))
        return quick, long_
    return wrap


@st.composite
def maps(draw, max_side: int = 11):
    """A random occupancy grid (mostly free), and a goal in its largest free region."""
    h = draw(st.integers(1, max_side))
    w = draw(st.integers(2, max_side))
    free = draw(arrays(np.bool_, (h, w), elements=st.sampled_from([True, True, True, False])))
    region = largest_component(free)
    cells = np.argwhere(region)
    if len(cells) == 0:
        free[0, 0] = True
        region = largest_component(free)
        cells = np.argwhere(region)
    r, c = (int(v) for v in cells[draw(st.integers(0, len(cells) - 1))])
    return free, region, (r, c)


def plan(sol: Solution, robots, method="shortest", tighten=True):
    return Planner(sol, PlannerOptions(method=method, tighten=tighten)).plan(robots)


def every_cell(free: np.ndarray) -> list[Robot]:
    return [Robot(name=f"r{r}_{c}", x=float(c), y=float(r)) for r, c in np.ndindex(free.shape)]


def _no_pits(m):
    free, region, goal = m
    phi = solved_on(free, goal).point.phi
    assert np.array_equal(np.isfinite(phi), region)        # solved: exactly the goal's region
    assert phi[goal] == 0.0 and np.nanmin(phi) == 0.0
    h, w = free.shape
    for r, c in zip(*np.nonzero(region), strict=True):
        if (r, c) == goal:
            continue
        lower = [phi[rr, cc] for rr, cc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1))
                 if 0 <= rr < h and 0 <= cc < w and region[rr, cc] and phi[rr, cc] < phi[r, c]]
        assert lower, f"pit at row={r} col={c}: phi={phi[r, c]}"


def _valid_paths(m, method, tighten):
    free, region, goal = m
    sol = solved_on(free, goal)
    robots = every_cell(free)
    paths = plan(sol, robots, method, tighten)
    assert len(paths) == len(robots)
    for rb, p in zip(robots, paths, strict=True):
        cell = (int(rb.y), int(rb.x))
        if region[cell]:
            assert p.status == Status.REACHED, (rb.name, p.status)
            assert (p.x[0], p.y[0]) == (rb.x, rb.y)            # starts at its start
            problems = check_path(free, p.x, p.y, goal=goal)
            assert problems == [], (rb.name, method, tighten, problems)
            assert np.all(np.diff(p.time) >= 0)
        elif free[cell]:
            assert p.status == Status.UNREACHABLE, (rb.name, p.status)
        else:
            assert p.status == Status.START_BLOCKED, (rb.name, p.status)


def _sfm_descends(m):
    """Property 4 / Eq. (16): SFM moves to a lower cell every step."""
    free, region, goal = m
    sol = solved_on(free, goal)
    pot = sol.point
    robots = [rb for rb in every_cell(free) if region[int(rb.y), int(rb.x)]]
    for p in plan(sol, robots, "sfm", tighten=False):
        assert p.status == Status.REACHED
        cols = p.x.astype(int)
        rows = p.y.astype(int)
        assert np.array_equal(cols, p.x) and np.array_equal(rows, p.y)   # poses are cells
        phi = pot.phi[rows, cols]
        assert np.all(np.diff(phi) < 0), (p.name, phi)
        np.testing.assert_array_equal(p.phi, phi)
        assert (rows[-1], cols[-1]) == goal


def _save_load(m, method):
    free, region, goal = m
    sol = solved_on(free, goal)
    with tempfile.TemporaryDirectory() as d:
        save_solution(Path(d) / "p.npz", sol)
        back = load_solution(Path(d) / "p.npz")
    np.testing.assert_array_equal(back.point.phi, sol.point.phi)
    assert back.point.sinks == sol.point.sinks and back.grid.sha256 == sol.grid.sha256
    robots = every_cell(free)
    a = plan(sol, robots, method)
    b = plan(back, robots, method)
    for pa, pb in zip(a, b, strict=True):
        assert pa.status == pb.status
        for k in ("x", "y", "theta", "phi", "speed", "time"):
            np.testing.assert_array_equal(getattr(pa, k), getattr(pb, k), err_msg=k)


BIG = maps(max_side=24)
(test_distributed_potential_has_no_pits,
 test_distributed_potential_has_no_pits_long) = both(maps(), big=[BIG])(_no_pits)
(test_every_reached_path_is_valid_and_the_goal_region_is_reached,
 test_every_reached_path_is_valid_long) = both(
    maps(), st.sampled_from(METHODS), st.booleans(),
    big=[BIG, st.sampled_from(METHODS), st.booleans()])(_valid_paths)
(test_phi_strictly_decreases_along_every_sfm_path,
 test_phi_strictly_decreases_along_every_sfm_path_long) = both(maps(), big=[BIG])(_sfm_descends)
(test_saved_and_loaded_potential_plans_identically,
 test_saved_and_loaded_potential_plans_identically_long) = both(
    maps(), st.sampled_from(METHODS), big=[BIG, st.sampled_from(METHODS)])(_save_load)


# -- determinism of the files -------------------------------------------------------------------

@pytest.fixture()
def generated_scenario(tmp_path):
    from fluidplan.gallery import rooms
    from tests.conftest import save_map

    free = rooms(48, 64, room=12, door=3, seed=3)
    save_map(tmp_path / "rooms.png", free)
    cells = np.argwhere(free)
    goal = cells[len(cells) // 2]
    rng = np.random.default_rng(0)
    picks = cells[rng.choice(len(cells), 12, replace=False)]
    (tmp_path / "starts.csv").write_text(
        "x,y,name\n" + "".join(f"{c},{r},s{i}\n" for i, (r, c) in enumerate(picks))
        + "0,0,wall\n")
    scen = tmp_path / "s.yaml"
    scen.write_text(f"version: 1\nmap: rooms.png\ngoal: [{goal[1]}, {goal[0]}]\n"
                    "planner: {method: fdc}\nstarts: starts.csv\n"
                    "robots:\n  - {name: cart, start: "
                    f"[{picks[0][1]}, {picks[0][0]}, 90], shape: {{type: rectangle, "
                    "length: 2, width: 1}}\n")
    return scen


def test_csv_and_png_outputs_are_byte_identical_across_runs(cli, generated_scenario, tmp_path):
    """Two runs (one in this process, one in a fresh one with another hash seed)."""
    a, b = tmp_path / "a", tmp_path / "b"
    r = cli("run", generated_scenario, "-o", a, "-q")
    assert r.code == 3, r.err                      # the 'wall' start is start_blocked
    env = {"PYTHONHASHSEED": "12345", "OPENBLAS_NUM_THREADS": "1", "PATH": ""}
    proc = subprocess.run([str(Path(sys.executable).with_name("fluidplan")), "run",
                           str(generated_scenario), "-o", str(b), "-q"], env=env,
                          capture_output=True)
    assert proc.returncode == 3, proc.stderr
    for f in ("paths.csv", "overlay.png"):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    assert (a / "summary.csv").read_bytes() == (b / "summary.csv").read_bytes()
    # plan --reuse on either potential gives the same bytes again
    for d in (a, b):
        r = cli("plan", "--reuse", d / "potential.npz", "-s", generated_scenario, "-o",
                d / "again", "--overlay", d / "again" / "overlay.png", "-q")
        assert r.code == 3, r.err
    for f in ("paths.csv", "summary.csv", "overlay.png"):
        assert (a / "again" / f).read_bytes() == (b / "again" / f).read_bytes() == \
            (a / f).read_bytes(), f
