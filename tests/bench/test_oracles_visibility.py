"""The visibility-graph reference: hand-computed optima, bounds, and the lattice check."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from fluidplan.bench.oracles.clearance import ClearanceField
from fluidplan.bench.oracles.lattice import lattice_shortest_path
from fluidplan.bench.oracles.visibility import VisibilityOracle, convex_corners, shortest_path

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"


@pytest.fixture(scope="module")
def rosmap_crop():
    """40 x 40 cells of Nav2's tb3_sandbox (tests/fixtures/rosmaps; free_thresh 0.196)."""
    img = np.asarray(Image.open(FIXTURES / "rosmaps/tb3_sandbox/tb3_sandbox.pgm"), float)
    free = (255.0 - img) / 255.0 < 0.196
    return free[150:190, 150:190].copy()


def octile(free, s, g):
    """Octile Dijkstra between cell centres, no corner cutting (a feasible c = 0 path)."""
    h, w = free.shape
    idx = np.full(free.shape, -1)
    idx[free] = np.arange(free.sum())
    rows, cols, wts = [], [], []
    for r, c in np.argwhere(free):
        for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
            r2, c2 = r + dr, c + dc
            if not (0 <= r2 < h and 0 <= c2 < w and free[r2, c2]):
                continue
            if dr and dc and not (free[r2, c] and free[r, c2]):
                continue
            rows.append(idx[r, c])
            cols.append(idx[r2, c2])
            wts.append(math.hypot(dr, dc))
    n = int(free.sum())
    graph = coo_matrix((wts, (rows, cols)), shape=(n, n)).tocsr()
    return dijkstra(graph, directed=False, indices=idx[s[1], s[0]])[idx[g[1], g[0]]]


def test_convex_corners_of_one_square():
    free = np.ones((3, 3), bool)
    free[1, 1] = False
    x, y, sx, sy = convex_corners(free)
    got = sorted(zip(x.tolist(), y.tolist(), sx.tolist(), sy.tolist(), strict=True))
    assert got == [(0.5, 0.5, 1.0, 1.0), (0.5, 1.5, 1.0, -1.0), (1.5, 0.5, -1.0, 1.0),
                   (1.5, 1.5, -1.0, -1.0)]


def test_l_shaped_room():
    free = np.ones((10, 10), bool)
    free[:6, 5:] = False  # the top-right block; its convex corner is (4.5, 5.5)
    r = shortest_path(free, (8, 8), (2, 1))
    assert r.length == pytest.approx(math.hypot(3.5, 2.5) + math.hypot(2.5, 4.5), abs=1e-12)
    np.testing.assert_allclose(r.path, [[8, 8], [4.5, 5.5], [2, 1]])
    assert r.exact and r.lower == r.upper == r.length


def test_wall_with_a_gap():
    free = np.ones((11, 11), bool)
    free[5, :] = False
    free[5, 8] = True  # the gap: cell (5, 8), x in [7.5, 8.5]
    r = shortest_path(free, (1, 1), (1, 9))
    # around the gap's two left corners (7.5, 4.5) and (7.5, 5.5)
    assert r.length == pytest.approx(2 * math.hypot(6.5, 3.5) + 1.0, abs=1e-12)


def test_a_pinch_does_not_connect():
    free = np.ones((8, 12), bool)
    free[3, 0:5] = False
    free[4, 5:11] = False  # the walls meet only at the corner (4.5, 3.5); a gap at column 11
    o = VisibilityOracle(free)
    # the pinch: (3, 4) and (4, 5) blocked, (3, 5) and (4, 4) free
    assert not o.valid_c0([5.5], [2.5], [3.5], [4.5])[0]       # through it, NE to SW
    assert not o.valid_c0([4.5], [2.0], [4.5], [5.0])[0]       # along x = 4.5 through it
    assert o.valid_c0([5.5], [2.5], [4.5], [3.5])[0]           # up to it is fine
    assert o.valid_c0([3.5], [4.5], [4.5], [3.5])[0]           # and from the other side
    r = o.query((4.0, 2.0), (5.0, 5.0))
    assert r.length == pytest.approx(math.hypot(6.5, 1.5) + 1 + math.hypot(5.5, 0.5))
    free2 = free.copy()
    free2[4, 11] = False
    assert not shortest_path(free2, (4.0, 2.0), (5.0, 5.0)).reachable


def test_sliding_along_a_wall_is_allowed_but_not_between_two_blocked_squares():
    free = np.ones((5, 8), bool)
    free[2, 2:6] = False
    o = VisibilityOracle(free)
    assert o.valid_c0([1.5], [1.5], [6.5], [1.5])[0]      # along the wall's top edge
    assert not o.valid_c0([2.5], [2.0], [4.5], [2.0])[0]  # through it
    free[1, 2:6] = False
    o = VisibilityOracle(free)
    assert not o.valid_c0([1.5], [1.5], [6.5], [1.5])[0]  # the edge between rows 1 and 2


@pytest.mark.parametrize("seed", range(12))
def test_random_maps_between_straight_line_and_octile(seed):
    rng = np.random.default_rng(seed)
    free = rng.random((14, 18)) > 0.3
    cells = np.argwhere(free)
    s = tuple(cells[rng.integers(len(cells))][::-1])
    g = tuple(cells[rng.integers(len(cells))][::-1])
    r = shortest_path(free, s, g)
    oc = octile(free, s, g)
    if not np.isfinite(oc):
        assert not r.reachable
        return
    assert math.hypot(g[0] - s[0], g[1] - s[1]) - 1e-12 <= r.length <= oc + 1e-9
    o = VisibilityOracle(free)
    p = r.path
    assert o.valid_c0(p[:-1, 0], p[:-1, 1], p[1:, 0], p[1:, 1]).all()


# The lattice (k = 8, radius 6, 72 directions) agrees within 0.5%: its angular error
# is below 1 / cos(half the largest gap between offset directions) - 1 ~ 0.35%, plus
# nothing at s and g (cell centres are lattice points).  It can only be longer.
LATTICE_TOL = 0.005
# At c > 0 the optimum bends on arcs, between lattice points: 1% there.
LATTICE_TOL_ARC = 0.01


@pytest.mark.parametrize("seed", range(4))
def test_c0_agrees_with_the_lattice_and_the_error_shrinks(seed):
    rng = np.random.default_rng(50 + seed)
    free = rng.random((9, 10)) > 0.25
    cells = np.argwhere(free)
    for _ in range(20):
        s = tuple(cells[rng.integers(len(cells))][::-1].astype(float))
        g = tuple(cells[rng.integers(len(cells))][::-1].astype(float))
        ref = shortest_path(free, s, g)
        if ref.reachable and ref.length > 4:
            break
    coarse, _ = lattice_shortest_path(free, s, g, 0.0, k=2, radius=1)
    mid, _ = lattice_shortest_path(free, s, g, 0.0, k=4, radius=3)
    fine, path = lattice_shortest_path(free, s, g, 0.0, k=8, radius=6)
    if not ref.reachable:
        assert not np.isfinite(fine)
        return
    assert ref.length - 1e-9 <= fine <= mid + 1e-9 <= coarse + 2e-9
    assert fine <= ref.length * (1 + LATTICE_TOL)


def test_single_square_at_clearance_two_tangents_and_two_arcs():
    n = 21
    free = np.ones((n, n), bool)
    free[10, 10] = False  # the square [9.5, 10.5]^2
    c, half = 0.7, 6.0
    s, g = (10 - half, 10.0), (10 + half, 10.0)
    # By hand: tangent from s to the circle of radius c about the corner v = (9.5, 9.5),
    # the arc from the tangent point up to the top of the circle, the offset top edge
    # (length 1), and the mirror image.
    dvx, dvy = s[0] - 9.5, s[1] - 9.5
    d = math.hypot(dvx, dvy)
    tangent = math.sqrt(d * d - c * c)
    # angles measured from +x with y down; v -> s points at atan2(dvy, dvx)
    a_s = math.atan2(dvy, dvx)
    a_t = a_s + math.acos(c / d)          # the tangent point on the upper side
    arc = abs(a_t - (-math.pi / 2 + 2 * math.pi)) % (2 * math.pi)
    arc = min(arc, 2 * math.pi - arc)
    exact = 2 * (tangent + c * arc) + 1.0
    r = VisibilityOracle(free, c, arc_segments=24).query(s, g)
    assert r.lower <= exact <= r.upper
    assert r.gap <= 1e-4
    # the returned (upper) path really keeps c, exactly measured
    fld = ClearanceField(free)
    p = r.path
    assert fld.segments(p[:-1, 0], p[:-1, 1], p[1:, 0], p[1:, 1]).min() >= c - 1e-9
    lat, _ = lattice_shortest_path(free, s, g, c, k=8, radius=5)
    assert r.lower <= lat <= exact * 1.005


@pytest.mark.parametrize("seed", range(3))
def test_brackets_contain_the_lattice_and_tighten(seed):
    rng = np.random.default_rng(200 + seed)
    free = np.ones((12, 14), bool)
    free[rng.integers(1, 11, 6), rng.integers(1, 13, 6)] = False
    c = 0.4
    fld = ClearanceField(free)
    pts = np.argwhere(free)[:, ::-1].astype(float)
    pts = pts[fld.points(pts) >= c]
    s, g = pts[0], pts[-1]
    r8 = VisibilityOracle(free, c, arc_segments=8, field=fld).query(s, g)
    r32 = VisibilityOracle(free, c, arc_segments=32, field=fld).query(s, g)
    lat, _ = lattice_shortest_path(free, s, g, c, k=8, radius=5, field=fld)
    assert r8.lower <= r32.lower + 1e-9 <= r32.upper + 2e-9 <= r8.upper + 3e-9
    assert r32.gap <= 1e-4
    assert r32.lower <= lat + 1e-9
    assert lat <= r32.upper * (1 + LATTICE_TOL_ARC)


def test_invalid_or_disconnected_queries():
    free = np.ones((10, 10), bool)
    free[:, 5] = False
    o = VisibilityOracle(free, 0.0)
    assert not o.query((1, 1), (8, 8)).reachable
    assert math.isinf(o.query((1, 1), (8, 8)).length)
    oc = VisibilityOracle(free, 1.0)
    assert not oc.query((4.2, 3), (1, 1)).reachable  # 0.3 from the wall
    assert oc.query((2.0, 3.0), (2.0, 6.0)).length == pytest.approx(3.0)


def test_on_a_real_map_crop(rosmap_crop):
    free = rosmap_crop
    cells = np.argwhere(free)
    rng = np.random.default_rng(3)
    o = VisibilityOracle(free)
    for _ in range(6):
        s = tuple(cells[rng.integers(len(cells))][::-1])
        g = tuple(cells[rng.integers(len(cells))][::-1])
        r = o.query(s, g)
        oc = octile(free, s, g)
        if np.isfinite(oc):
            assert math.dist(s, g) - 1e-12 <= r.length <= oc + 1e-9
        else:
            assert not r.reachable


@pytest.mark.parametrize(("seed", "c"), [(0, 0.0), (1, 0.0), (2, 0.4), (3, 1.0), (4, 0.25)])
def test_one_search_from_the_goal_answers_every_start_as_a_query_does(seed, c):
    # from_goal + query_from (one exhaustive search, then a visibility test per start) and
    # query (A* per start) search the same graphs: the same lengths, brackets and verdicts
    rng = np.random.default_rng(seed)
    free = rng.random((18, 22)) > (0.25 if c == 0 else 0.05)
    cells = np.argwhere(free)
    if c > 0:                                 # starts and goal that keep c
        cells = cells[ClearanceField(free).points(cells[:, ::-1].astype(float)) >= c]
    o = VisibilityOracle(free, c, arc_segments=4)
    g = tuple(float(v) for v in cells[rng.integers(len(cells))][::-1])
    table = o.from_goal(g)
    answered = 0
    for k in rng.integers(len(cells), size=12):
        s = tuple(float(v) for v in cells[k][::-1])
        a, b = o.query(s, g), o.query_from(table, s)
        assert a.reachable == b.reachable
        if not a.reachable:
            continue
        answered += 1
        assert b.lower == pytest.approx(a.lower, rel=1e-12)
        assert b.upper == pytest.approx(a.upper, rel=1e-12)
        # the path it gives keeps c, as written, by the independent clearance field
        p = b.path
        assert p[0].tolist() == list(s) and p[-1].tolist() == list(g)
        if c == 0:
            assert o.valid_c0(p[:-1, 0], p[:-1, 1], p[1:, 0], p[1:, 1]).all()
        else:
            assert ClearanceField(free).polylines([p])[0] >= c - 1e-9
    assert answered >= 3
