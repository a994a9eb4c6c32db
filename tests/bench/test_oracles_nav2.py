"""The Nav2-style peer: the inflation formula, paths on the corridor's centre line, no
path through lethal or inscribed cells, and batch planning equal to one-by-one."""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from fluidplan.bench.oracles import nav2
from fluidplan.bench.oracles.nav2 import (
    INSCRIBED_INFLATED_OBSTACLE,
    LETHAL_OBSTACLE,
    Nav2Peer,
    descend,
    inflation_costmap,
    navfn_weights,
    navigation_function,
)


def test_cost_function_at_chosen_distances():
    # one lethal cell in the middle; resolution 0.05 m, TurtleBot3 inscribed 0.105 m
    free = np.ones((41, 41), bool)
    free[20, 20] = False
    cm = inflation_costmap(free, 0.05, inscribed_radius=0.105, inflation_radius=0.55,
                           cost_scaling_factor=3.0, outside_lethal=False)
    assert cm[20, 20] == LETHAL_OBSTACLE
    assert cm[20, 22] == INSCRIBED_INFLATED_OBSTACLE          # 2 cells = 0.10 m <= 0.105
    assert cm[20, 23] == int(252 * math.exp(-3.0 * (0.15 - 0.105)))  # 3 cells: 220
    assert cm[20, 23] == 220
    # sqrt(5) = 2.236 cells is looked up at 2.24 (COST_LUT_PRECISION = 100)
    assert cm[21, 22] == int(252 * math.exp(-3.0 * (2.24 * 0.05 - 0.105)))
    assert cm[20, 31] == int(252 * math.exp(-3.0 * (0.55 - 0.105)))  # 11 cells: 66
    assert cm[20, 32] == 0                                     # beyond ceil(0.55 / 0.05)
    # 6 sqrt(2) = 8.485 cells, looked up at 8.49; 8 sqrt(2) = 11.3 cells is beyond 11
    assert cm[26, 26] == int(252 * math.exp(-3.0 * (8.49 * 0.05 - 0.105)))
    assert cm[28, 28] == 0


def test_navfn_weights():
    w = navfn_weights(np.array([0, 1, 100, 252, 253, 254], np.uint8))
    assert w[:4].tolist() == [50.0, 50.0, 130.0, 251.0]   # int(50 + 0.8 v)
    assert np.isinf(w[4:]).all()


CORRIDOR = np.zeros((13, 90), bool)
CORRIDOR[1:12, 1:89] = True  # 11 cells wide, centre row 6


@pytest.mark.parametrize("method", ["dijkstra", "fmm"])
def test_corridor_path_keeps_to_the_centre_line(method):
    if method == "fmm":
        pytest.importorskip("skfmm")
    peer = Nav2Peer(CORRIDOR, 0.05, robot_radius=0.0, method=method)
    on, off = peer.plan([(3, 6), (3, 3)], (86, 6))
    assert on.reached and off.reached
    assert np.abs(on.path[:, 1] - 6).max() < 1e-6
    assert on.length == pytest.approx(83.0)
    # from a quarter off the centre the path moves onto it and stays there
    middle = off.path[(off.path[:, 0] > 30) & (off.path[:, 0] < 80)]
    assert np.abs(middle[:, 1] - 6).max() < 0.5
    assert on.min_clearance == pytest.approx(2.5)   # its end, 2.5 cells from x = 0.5


@pytest.mark.parametrize("seed", range(4))
def test_paths_never_enter_lethal_or_inscribed_cells(seed):
    rng = np.random.default_rng(seed)
    free = rng.random((50, 60)) > 0.03
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    peer = Nav2Peer(free, 0.05, robot_radius=0.105, method="dijkstra")
    ok = np.argwhere(peer.costmap < INSCRIBED_INFLATED_OBSTACLE)[:, ::-1]
    starts = ok[rng.integers(len(ok), size=20)].astype(float)
    goal = ok[rng.integers(len(ok))]
    for p in peer.plan(starts, goal):
        if not p.reached:
            continue
        assert p.path[-1].tolist() == goal.tolist()
        t = np.linspace(0, 1, 9)[:, None, None]
        pts = p.path[:-1][None] + t * (p.path[1:] - p.path[:-1])[None]
        cells = np.rint(pts.reshape(-1, 2)).astype(int)
        assert (peer.costmap[cells[:, 1], cells[:, 0]] < INSCRIBED_INFLATED_OBSTACLE).all()
        # measured independently: the polyline keeps at least the inscribed radius - a cell
        assert p.min_clearance_m >= 0.105 - 0.05


def test_batch_equals_one_by_one():
    rng = np.random.default_rng(9)
    free = rng.random((40, 40)) > 0.05
    peer = Nav2Peer(free, 0.05, method="dijkstra")
    ok = np.argwhere(peer.costmap < INSCRIBED_INFLATED_OBSTACLE)[:, ::-1].astype(float)
    starts = ok[rng.integers(len(ok), size=12)]
    goal = (int(ok[0, 0]), int(ok[0, 1]))
    pot = peer.potential(goal)
    batch = descend(pot, starts, goal)
    for s, b in zip(starts, batch, strict=True):
        one = descend(pot, s[None], goal)[0]
        if b is None:
            assert one is None
        else:
            np.testing.assert_array_equal(b, one)


def test_dijkstra_fallback_without_skfmm(monkeypatch):
    monkeypatch.setitem(sys.modules, "skfmm", None)  # import skfmm -> ImportError
    assert not nav2._have_skfmm()
    w = navfn_weights(inflation_costmap(CORRIDOR, 0.05))
    auto = navigation_function(w, (40, 6), "auto")
    np.testing.assert_array_equal(auto, navigation_function(w, (40, 6), "dijkstra"))
    assert auto[6, 40] == 0.0
    assert auto[6, 41] == pytest.approx(0.5 * (w[6, 40] + w[6, 41]))


def test_fmm_field_is_an_eikonal_travel_time():
    pytest.importorskip("skfmm")
    w = np.full((30, 30), 50.0)
    pot = navigation_function(w, (15, 15), "fmm")
    # uniform cost: potential = 50 x (distance from the goal cell's border at 1/2)
    assert pot[15, 25] == pytest.approx(50 * 9.5, rel=0.02)
    assert pot[5, 25] == pytest.approx(50 * (math.hypot(10, 10) - 0.5), rel=0.03)
