"""The descent field: SFM (Eq. 19-21), shortest descent (Theorem 2), escape (Property 2)."""

from __future__ import annotations

import math

import numpy as np

from fluidplan import gallery
from fluidplan.core.tracing import DescentField, successor_rule, walk_cells
from tests.builders import solved_on


def walk(field, start, method="sfm", rho=3.0):
    seqs, _, ok = walk_cells(field, np.array([start[0] * field.w + start[1]]),
                             successor_rule(field, method, rho), 1000)
    return [divmod(int(v), field.w) for v in seqs[0]], ok[0]


def test_sfm_takes_the_steepest_distance_weighted_drop():
    phi = np.array([[9.0, 9.0, 9.0],
                    [9.0, 5.0, 4.2],
                    [9.0, 3.0, 9.0]])
    f = DescentField(phi, [(2, 1)])
    g = f.neighbour_drops(np.array([1]), np.array([1]))[0]
    # moves: E, N, W, S, NE, NW, SW, SE; xi = 1 on axes, 1/sqrt(2) on diagonals (Eq. 21)
    d = -4.0 / math.sqrt(2)
    np.testing.assert_allclose(g, [0.8, -4.0, -4.0, 2.0, d, d, d, d])
    assert f.sfm_successor[1 * 3 + 1] == 2 * 3 + 1                # Eq. (19): argmax is S


def test_sfm_successor_table_by_hand():
    # a 2 x 3 ramp falling to the sink in the top-right corner
    phi = np.array([[2.0, 1.0, 0.0],
                    [3.0, 2.0, 1.0]])
    f = DescentField(phi, [(0, 2)])
    # (0,0): E drops 1; (0,1): E 1; (1,0): E 1, N 1, NE 2/sqrt2 = 1.41 -> NE; (1,1): NE 1.41;
    # (1,2): N 1; the sink has none
    assert f.sfm_successor.tolist() == [1, 2, -1, 1, 2, 2]


def test_diagonal_steps_never_cut_corners():
    # the lowest neighbour is diagonal, but one of its side cells is blocked
    phi = np.array([[np.nan, 0.0],
                    [5.0, 4.0]])
    f = DescentField(phi, [(0, 1)])
    assert f.sfm_successor[1 * 2 + 0] == 1 * 2 + 1                # E, not the diagonal NE
    g = f.neighbour_drops(np.array([1]), np.array([0]))[0]
    assert g[4] == -np.inf


def test_shortest_descent_takes_the_fewest_steps_theorem_2():
    # from (2, 0) SFM takes the steep first step down (to (2, 1)) and then walks the long
    # way; the shortest path along which phi falls goes diagonally
    phi = np.array([[2.0, 1.0, 0.0],
                    [3.0, 2.5, 1.5],
                    [4.0, 2.8, 2.6]])
    f = DescentField(phi, [(0, 2)])
    assert f.shortest_successor[2 * 3 + 0] in (1 * 3 + 1,)        # NE onto (1, 1)
    cells, ok = walk(f, (2, 0), "descent")
    assert ok and cells == [(2, 0), (1, 1), (0, 2)]
    np.testing.assert_allclose(f.descent_length[2 * 3 + 0], 2 * math.sqrt(2))


def test_sfm_descends_strictly_property_4():
    free = gallery.caves(64, 64, seed=3)
    goal = tuple(int(v) for v in np.argwhere(free)[100])
    phi = solved_on(free, goal).point.phi
    f = DescentField(phi, [goal])
    rng = np.random.default_rng(0)
    for r, c in np.argwhere(free)[rng.choice(free.sum(), 40, replace=False)]:
        cells, ok = walk(f, (r, c))
        assert ok
        vals = [phi[rr, cc] for rr, cc in cells]
        assert all(a > b for a, b in zip(vals, vals[1:], strict=False))     # Eq. (16)
        assert cells[-1] == goal


def test_escape_from_a_flat_plateau():
    phi = np.full((7, 7), 50.0)              # a plateau with no descent at all
    phi[6, :] = np.linspace(40.0, 0.0, 7)    # and a falling row at the bottom
    f = DescentField(phi, [(6, 6)])
    cells, ok = walk(f, (1, 1))
    assert ok and cells[-1] == (6, 6)
    route = f.escape_route(1 * 7 + 1)
    # the nearest lower cells, ring by ring in octile distance: (6, 1) is 5 steps down
    assert [divmod(v, 7) for v in route] == [(2, 1), (3, 1), (4, 1), (5, 1), (6, 1)]


def test_interpolation_is_bilinear_on_solved_cells_only():
    phi = np.array([[0.0, 1.0],
                    [2.0, np.nan]])
    f = DescentField(phi, [(0, 0)])
    got = f.interpolate(phi, np.array([0.5, 0.0, 0.25]), np.array([0.0, 0.5, 0.25]))
    # (0.5, 0): halfway between 0 and 1; (0, 0.5): halfway between 0 and 2; (0.25, 0.25):
    # weights 9/16, 3/16, 3/16 on 0, 1, 2 (the NaN corner gets none), renormalised by 15/16
    np.testing.assert_allclose(got, [0.5, 1.0, (3 / 16 + 6 / 16) / (15 / 16)])


def test_the_shortest_route_goes_round_the_short_way_where_the_descent_does_not():
    """A route over every move, not only the ones phi falls along (tracing.route)."""
    from fluidplan.core.tracing import route_successor

    # a 9 x 9 room, the sink at the top, a wall across the middle with a gap at each end; the
    # start sits just left of the centre below the wall: the left gap is the shorter way
    free = np.ones((9, 9), bool)
    free[4, 1:8] = False
    succ, cost = route_successor(free, [(0, 4)])
    w = 9
    cells = [(7, 3)]
    while succ[cells[-1][0] * w + cells[-1][1]] >= 0:
        cells.append(divmod(int(succ[cells[-1][0] * w + cells[-1][1]]), w))
    assert cells[-1] == (0, 4)
    assert all(c <= 4 for _, c in cells)                   # never right of the centre
    assert (4, 0) in cells                                  # through the left gap
    # the route's cost is the shortest over the 16 moves, by a plain heap Dijkstra written
    # from the rule (a diagonal needs both side cells free, a knight's move the two cells its
    # segment crosses), shorter than the octile length by hand: two diagonals to (5, 1), three
    # axis steps through the gap to (3, 0), three diagonals to (0, 3) and one step
    assert abs(cost[7 * w + 3] - _heap_route_cost(free, (0, 4), (7, 3))) < 1e-9
    assert cost[7 * w + 3] < 5 * np.sqrt(2) + 4


def _heap_route_cost(free, sink, start):
    import heapq
    h, w = free.shape

    def ok(r, c):
        return 0 <= r < h and 0 <= c < w and free[r, c]

    moves = []
    for dr in (-2, -1, 0, 1, 2):
        for dc in (-2, -1, 0, 1, 2):
            if (dr, dc) == (0, 0) or abs(dr) == abs(dc) == 2 or {abs(dr), abs(dc)} == {0, 2}:
                continue
            if abs(dr) + abs(dc) == 3:          # knight: the two cells the segment crosses
                sr, sc = (int(np.sign(dr)), 0) if abs(dr) == 2 else (0, int(np.sign(dc)))
                cross = [(sr, sc), (dr - sr, dc - sc)]
            elif dr and dc:
                cross = [(dr, 0), (0, dc)]
            else:
                cross = []
            moves.append((dr, dc, cross))
    best = {sink: 0.0}
    heap = [(0.0, sink)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if (r, c) == start:
            return d
        if d > best[(r, c)]:
            continue
        for dr, dc, cross in moves:
            if ok(r + dr, c + dc) and all(ok(r + a, c + b) for a, b in cross):
                nd = d + float(np.hypot(dr, dc))
                if nd < best.get((r + dr, c + dc), np.inf):
                    best[(r + dr, c + dc)] = nd
                    heapq.heappush(heap, (nd, (r + dr, c + dc)))
    return np.inf
