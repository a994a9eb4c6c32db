"""The complete lattice search, against a brute-force search of the raw pose lattice.

The reference knows nothing of arcs: it runs Dijkstra over every pose
``(ix, iy, k)`` that :meth:`ConfigurationSpace.lattice_free` admits, with the
lattice's moves (8 translations at a fixed heading, a turn by one heading step
on the spot), translations costing their length and turns nothing.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan.core.shapes import Shape, search
from fluidplan.core.shapes.cspace import ConfigurationSpace, lattice_cell
from fluidplan.core.shapes.search import ArcGraph, complete_search

MOVES = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]


def brute_force(cs: ConfigurationSpace, start, goal_cell) -> float:
    """The shortest translation length (cells) from ``start`` to a pose on ``goal_cell``."""
    sub, kk = cs.fp.sub, cs.fp.K
    best = {start: 0.0}
    heap = [(0.0, start)]
    while heap:
        g, s = heapq.heappop(heap)
        if g > best[s]:
            continue
        x, y, k = s
        if lattice_cell(x, y, sub) == goal_cell:
            return g
        nxt = [((x + dx, y + dy, k), math.hypot(dx, dy) / sub) for dx, dy in MOVES]
        nxt += [((x, y, (k + 1) % kk), 0.0), ((x, y, (k - 1) % kk), 0.0)]
        for p, step in nxt:
            if g + step < best.get(p, math.inf) - 1e-12 and cs.lattice_free(*p):
                best[p] = g + step
                heapq.heappush(heap, (g + step, p))
    return math.inf


def assert_lattice_path(cs: ConfigurationSpace, poses, start, goal_cell) -> float:
    """Every pose free, every step one lattice move; returns the translation length."""
    sub, kk = cs.fp.sub, cs.fp.K
    assert poses[0] == start
    assert lattice_cell(poses[-1][0], poses[-1][1], sub) == goal_cell
    length = 0.0
    for (x0, y0, k0), (x1, y1, k1) in zip(poses, poses[1:], strict=False):
        assert cs.lattice_free(x1, y1, k1)
        if (x0, y0) == (x1, y1):
            assert (k1 - k0) % kk in (1, kk - 1)
        else:
            assert k0 == k1 and max(abs(x1 - x0), abs(y1 - y0)) == 1
            length += math.hypot(x1 - x0, y1 - y0) / sub
    return length


def random_map(seed: int, n: int = 16) -> np.ndarray:
    rng = np.random.default_rng(seed)
    free = np.ones((n, n), bool)
    free[[0, -1], :] = free[:, [0, -1]] = False
    for _ in range(rng.integers(3, 9)):
        r, c = rng.integers(1, n - 1, 2)
        h, w = rng.integers(1, 5, 2)
        free[r:r + h, c:c + w] = False
    return free


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), length=st.floats(2.5, 6.0), width=st.floats(1.0, 2.5),
       pick=st.integers(0, 10**9))
def test_the_complete_search_finds_what_a_brute_force_search_finds(seed, length, width, pick):
    free = random_map(seed)
    cs = ConfigurationSpace(free, Shape("rectangle", length=length, width=width))
    sub, kk = cs.fp.sub, cs.fp.K
    poses = [(x, y, k) for y in range(cs.h * sub) for x in range(cs.w * sub)
             for k in range(0, kk, max(kk // 8, 1)) if cs.lattice_free(x, y, k)]
    cells = np.argwhere(free)
    if not poses:
        return
    start = poses[pick % len(poses)]
    goal = tuple(int(v) for v in cells[(pick // 7) % len(cells)])
    want = brute_force(cs, start, goal)
    got = complete_search(cs, start, goal)
    if math.isinf(want):
        assert got.poses is None and got.exhausted
        return
    assert got.poses is not None
    # the shortest path within the region searched; the region holds the shortest path
    # unless the cells' octile distances overstate it by more than the region's slack
    length = assert_lattice_path(cs, got.poses, start, goal)
    assert want - 1e-9 <= length <= 1.05 * want + 1e-9


def two_rooms_and_a_door() -> np.ndarray:
    free = np.zeros((18, 18), bool)
    free[1:17, 1:17] = True
    free[:, 8] = False
    free[7:10, 8] = True  # a 3-cell door in a vertical wall
    return free


@pytest.mark.parametrize("region", [search.REGION, -1.0])
def test_a_long_robot_turns_to_pass_the_door(monkeypatch, region):
    # -1: no region holds a path, so every start reads the whole lattice's tree
    monkeypatch.setattr(search, "REGION", region)
    cs = ConfigurationSpace(two_rooms_and_a_door(), Shape("rectangle", length=5, width=1.5))
    sub, kk = cs.fp.sub, cs.fp.K
    goal = (12, 13)
    # upright (90 degrees): 5 cells long, it cannot pass the 3-cell door so
    starts = [(x * sub, y * sub, kk // 4) for x, y in ((4, 4), (3, 12), (5, 9))]
    assert all(cs.lattice_free(*s) for s in starts)
    for s in starts:
        got = complete_search(cs, s, goal)
        assert got.poses is not None
        length = assert_lattice_path(cs, got.poses, s, goal)
        assert math.isclose(length, brute_force(cs, s, goal), abs_tol=1e-9)
        at_door = [k for x, y, k in got.poses if lattice_cell(x, y, sub)[1] == 8]
        assert at_door and all(abs(math.cos(2 * math.pi * k / kk)) > 0.5 for k in at_door)
    if region < 0:
        assert list(search._WHOLE[cs].trees) == [goal]  # one tree for the three starts


def test_a_start_cut_off_from_the_goal_is_exhausted_without_a_path():
    free = np.zeros((30, 30), bool)
    free[1:29, 1:14] = True
    free[1:29, 16:29] = True
    free[14, 14:16] = True  # a one-cell hole the 6 x 2 robot cannot pass
    cs = ConfigurationSpace(free, Shape("rectangle", length=6, width=2))
    sub = cs.fp.sub
    start = (7 * sub, 7 * sub, 0)
    assert cs.lattice_free(*start)
    got = complete_search(cs, start, (20, 22))
    assert got.poses is None and got.exhausted
    assert math.isinf(brute_force(cs, start, (20, 22)))


def test_a_region_holds_the_positions_based_in_its_cells():
    free = two_rooms_and_a_door()
    cs = ConfigurationSpace(free, Shape("rectangle", length=5, width=1.5))
    region = np.zeros_like(free)
    region[2:8, 2:7] = True
    whole, part = ArcGraph.build(cs), ArcGraph.build(cs, region)
    sub = cs.fp.sub
    cells = {(int(q // part.width) // sub, int(q % part.width) // sub) for q in part.node_pos}
    assert cells and all(region[rc] for rc in cells)
    assert part.graph.shape[0] < whole.graph.shape[0]
    # the region's graph is the whole graph's restriction: a node there is a node here
    for node in range(0, part.graph.shape[0], 7):
        q = int(part.node_pos[node])
        x, y = q % part.width, q // part.width
        k = next(k for k in range(cs.fp.K) if part.holds(node, k))
        assert whole.arc_at(x, y, k) >= 0 and part.arc_at(x, y, k) == node


def _centre_clearance(free: np.ndarray, poses, sub: int) -> np.ndarray:
    """Brute force: each pose's centre to the nearest blocked closed square."""
    br, bc = np.nonzero(~free)
    out = []
    for x, y, _ in poses:
        px, py = x / sub, y / sub
        dx = np.maximum(np.abs(px - bc) - 0.5, 0.0)
        dy = np.maximum(np.abs(py - br) - 0.5, 0.0)
        out.append(np.hypot(dx, dy).min())
    return np.array(out)


def test_an_inflation_cost_keeps_the_search_off_the_walls_where_the_room_allows():
    free = np.zeros((40, 60), bool)
    free[1:39, 1:59] = True
    free[:26, 28:33] = False  # a wall hanging from the top, its end at row 25
    cs = ConfigurationSpace(free, Shape("rectangle", length=4, width=2))
    sub = cs.fp.sub
    start, goal = (6 * sub, 6 * sub, 0), (6, 54)
    plain = complete_search(cs, start, goal)
    cost = search.inflation_cost(free, 1.0, 8.0, 0.1)
    kept = complete_search(cs, start, goal, cost)
    assert plain.poses is not None and kept.poses is not None
    a = assert_lattice_path(cs, plain.poses, start, goal)
    b = assert_lattice_path(cs, kept.poses, start, goal)
    near_a = _centre_clearance(free, plain.poses, sub)
    near_b = _centre_clearance(free, kept.poses, sub)
    # round the wall's end, the shortest path hugs it; the inflated one keeps off it
    assert np.median(near_b) >= np.median(near_a) + 1.0
    assert near_b.min() > near_a.min()
    assert b <= 1.3 * a
    # where it asks for nothing beyond the inscribed radius, there is no cost
    assert search.inflation_cost(free, 3.0, 2.0, 0.1) is None


def test_each_arc_is_a_circular_run_of_the_free_headings_at_its_position():
    # the packed arcs (starts counted up to a heading, the run before the first start
    # wrapping round from the last) against the runs read off lattice_free heading by heading
    free = random_map(3, 14)
    free[5:9, 5:8] = True
    for shape in (Shape("rectangle", length=4.5, width=1.5),
                  Shape("polygon", points=[[-2, -1], [2, -1], [2, 1], [-0.5, 1], [-0.5, 0],
                                           [-2, 0]])):
        cs = ConfigurationSpace(free, shape)
        arcs = ArcGraph.build(cs)
        kk = cs.fp.K
        seen = set()
        for y in range(arcs.height):
            for x in range(arcs.width):
                ok = [cs.lattice_free(x, y, k) for k in range(kk)]
                nodes = [arcs.arc_at(x, y, k) for k in range(kk)]
                assert [n >= 0 for n in nodes] == ok
                for k in range(kk):
                    if ok[k]:
                        # the same node as the next heading exactly when that one is free too
                        assert (nodes[(k + 1) % kk] == nodes[k]) == ok[(k + 1) % kk]
                        assert arcs.holds(nodes[k], k) and int(arcs.node_pos[nodes[k]]) == (
                            y * arcs.width + x)
                runs = {n for n in nodes if n >= 0}
                assert not runs & seen  # no node at two positions
                seen |= runs
                if 0 < sum(ok) < kk:
                    assert len(runs) == sum(ok[k] and not ok[k - 1] for k in range(kk))
        assert seen == set(range(arcs.graph.shape[0]))


def test_on_an_open_map_a_small_robot_may_stand_on_the_lattice_edge_and_steps_off_it_nowhere():
    # the map's outside is blocked, but a footprint within half a cell less the margin of
    # its origin fits at the lattice's first and last positions: no edge may wrap round a row
    cs = ConfigurationSpace(np.ones((9, 11), bool), Shape("circle", radius=0.3))
    arcs = ArcGraph.build(cs)
    ys, xs = np.divmod(arcs.node_pos, arcs.width)
    assert xs.min() == 0 and ys.min() == 0    # the edge case is here
    g = arcs.graph.tocoo()
    dx = np.abs(xs[g.row] - xs[g.col])
    dy = np.abs(ys[g.row] - ys[g.col])
    assert g.nnz > 0 and np.maximum(dx, dy).max() == 1
    sub = cs.fp.sub
    start = next((x, 0, k) for x in range(arcs.width) for k in range(cs.fp.K)
                 if cs.lattice_free(x, 0, k))
    got = complete_search(cs, start, (8, 10))
    assert got.poses is not None
    length = assert_lattice_path(cs, got.poses, start, (8, 10))
    assert math.isclose(length, brute_force(cs, start, (8, 10)), abs_tol=1e-9)
    assert sub > 1
