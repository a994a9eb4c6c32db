"""Exact clearance (fluidplan.core.clearance) against hand-computed answers and brute force.

The oracle below shares no code with the module: it measures every blocked
closed square with the textbook formula for the distance between a segment and
an axis-aligned square (0 when they meet, else the least of the end points'
distances to the square and the corners' distances to the segment), and the
outside of the map by the end points' slack to the map's edges.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fluidplan.core.clearance as clearance
from fluidplan.core.clearance import ClearanceMap, distance_field
from fluidplan.core.collision import (
    EPS,
    blocked_features,
    chebyshev_clearance,
    min_clearances,
    segments_valid,
    square_distances,
)

# -- the oracle ---------------------------------------------------------------------------


def _inside(free, x, y):
    h, w = free.shape
    return (x > -0.5) & (x < w - 0.5) & (y > -0.5) & (y < h - 0.5)


def _border(free, x, y):
    """Distance from an on-map point to the outside of the map."""
    h, w = free.shape
    return min(x + 0.5, w - 0.5 - x, y + 0.5, h - 0.5 - y)


def _point_square(x, y, c, r):
    return np.hypot(np.maximum(np.abs(x - c) - 0.5, 0.0), np.maximum(np.abs(y - r) - 0.5, 0.0))


def brute_point(free, x, y) -> float:
    if not _inside(free, x, y):
        return 0.0
    r, c = np.nonzero(~free)
    return float(min(_point_square(x, y, c, r).min(initial=np.inf), _border(free, x, y)))


def _segment_squares(x0, y0, x1, y1, c, r):
    """Distance from one segment to each square (r, c): the dense exact formula."""
    dx, dy = x1 - x0, y1 - y0
    # Liang-Barsky clipping against every square at once: do they meet?
    t0, t1 = np.zeros(c.shape), np.ones(c.shape)
    meet = np.ones(c.shape, dtype=bool)
    for p, q in ((-dx, x0 - (c - 0.5)), (dx, (c + 0.5) - x0),
                 (-dy, y0 - (r - 0.5)), (dy, (r + 0.5) - y0)):
        if p == 0:
            meet &= q >= 0
        elif p < 0:
            t0 = np.maximum(t0, q / p)
        else:
            t1 = np.minimum(t1, q / p)
    meet &= t0 <= t1
    d = np.minimum(_point_square(x0, y0, c, r), _point_square(x1, y1, c, r))
    ll = dx * dx + dy * dy
    for sx in (-0.5, 0.5):
        for sy in (-0.5, 0.5):
            vx, vy = c + sx, r + sy
            t = np.clip(((vx - x0) * dx + (vy - y0) * dy) / ll, 0, 1) if ll > 0 else 0.0
            d = np.minimum(d, np.hypot(x0 + t * dx - vx, y0 + t * dy - vy))
    return np.where(meet, 0.0, d)


def brute_segment(free, x0, y0, x1, y1) -> float:
    if not (_inside(free, x0, y0) and _inside(free, x1, y1)):
        return 0.0           # an end off the map: the segment meets the outside
    # the distance to each side of the map is affine along the segment: least at an end
    out = min(_border(free, x0, y0), _border(free, x1, y1))
    r, c = np.nonzero(~free)
    if r.size:
        out = min(out, float(_segment_squares(x0, y0, x1, y1, c * 1.0, r * 1.0).min()))
    return out


# -- strategies ---------------------------------------------------------------------------

maps = st.tuples(st.integers(1, 30), st.integers(1, 30), st.floats(0.0, 0.7),
                 st.integers(0, 2**32 - 1)).map(
    lambda a: np.random.default_rng(a[3]).random((a[0], a[1])) >= a[2])


def _coords(rng, n, size):
    """Half-cell lattice values (corners, edges, centres) and arbitrary ones, some off map."""
    lattice = rng.integers(-3, 2 * size + 2, n) / 2.0
    anywhere = rng.uniform(-1.0, size, n)
    return np.where(rng.random(n) < 0.5, lattice, anywhere)


def _segments(rng, free, n):
    h, w = free.shape
    x0, y0 = _coords(rng, n, w), _coords(rng, n, h)
    x1, y1 = _coords(rng, n, w), _coords(rng, n, h)
    kind = rng.integers(0, 4, n)
    short = kind == 0                                  # short, in any direction
    x1 = np.where(short, x0 + rng.uniform(-2, 2, n), x1)
    y1 = np.where(short, y0 + rng.uniform(-2, 2, n), y1)
    along_x = kind == 1                                # along a row line or cell edge
    y1 = np.where(along_x, y0, y1)
    y0 = np.where(along_x, np.round(y0 * 2) / 2, y0)
    y1 = np.where(along_x, y0, y1)
    diagonal = kind == 2                               # at 45 degrees, through corners
    y1 = np.where(diagonal, y0 + (x1 - x0), y1)
    return x0, y0, x1, y1


# -- the distance field -------------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(maps)
def test_distance_field_is_exact_at_cell_centres(free):
    """The half-cell lattice transform gives the exact distance to the closed squares."""
    h, w = free.shape
    field = distance_field(free)
    want = np.array([[brute_point(free, c, r) for c in range(w)] for r in range(h)])
    want[~free] = 0.0
    assert np.allclose(field, want, rtol=0, atol=1e-12)
    rr, cc = np.nonzero(np.ones_like(free))
    assert np.array_equal(square_distances(free, rr, cc), field.ravel())


def test_nearest_square_is_not_the_one_with_the_nearest_centre():
    # from cell (7, 7): the blocked cell at offset (7, 0) has the nearer centre (7 < 7.07),
    # the one at offset (5, 5) the nearer square (4.5·√2 = 6.36 < 6.5)
    free = np.ones((20, 20), dtype=bool)
    free[7, 14] = free[12, 12] = False
    assert np.hypot(7, 0) < np.hypot(5, 5)
    want = 4.5 * np.sqrt(2.0)
    assert distance_field(free)[7, 7] == pytest.approx(want, abs=1e-12)
    assert square_distances(free, [7], [7])[0] == pytest.approx(want, abs=1e-12)
    assert ClearanceMap(free).points(7.0, 7.0) == pytest.approx(want, abs=1e-12)


def test_map_border_counts_as_blocked():
    free = np.ones((3, 4), dtype=bool)
    field = distance_field(free)
    assert field[1, 1] == 1.5 and field[0, 0] == 0.5 and field[1, 2] == 1.5
    cm = ClearanceMap(free)
    assert cm.points([-0.5, 0.0, 3.6, 1.0], [1.0, 0.0, 1.0, 2.5]).tolist() == [0, 0.5, 0, 0]
    assert cm.segment_clearance(0.0, 1.0, 3.0, 1.0)[0] == 0.5
    assert cm.segment_clearance(1.0, 1.0, 1.0, 5.0)[0] == 0.0      # leaves the map


def test_point_between_two_walls():
    free = np.ones((5, 5), dtype=bool)
    free[:, 0] = free[:, 4] = False                   # walls: squares up to x = 0.5, from 3.5
    cm = ClearanceMap(free)
    assert cm.points(1.75, 2.0) == pytest.approx(1.25, abs=1e-12)
    assert cm.points(2.0, 2.0) == pytest.approx(1.5, abs=1e-12)
    assert cm.points(0.5, 2.0) == 0.0                 # on a wall's side


# -- segments by hand ---------------------------------------------------------------------


def _one_block():
    free = np.ones((8, 8), dtype=bool)
    free[2, 2] = False                                # the square [1.5, 2.5]²
    return free, ClearanceMap(free)


def test_segment_passing_a_corner():
    # x + y = 6 passes the corner (2.5, 2.5) at 1/√2, nearest at (3, 3) inside the segment
    free, cm = _one_block()
    got = cm.segment_clearance(1.0, 5.0, 5.0, 1.0)[0]
    assert got == pytest.approx(np.sqrt(0.5), abs=1e-12)
    # the vertices are 1.5 from the map's edge and 2.5 from the square: the minimum is
    # between them
    assert cm.points([1.0, 5.0], [5.0, 1.0]).tolist() == [1.5, 1.5]


def test_segment_crossing_or_touching_a_square_is_zero():
    free, cm = _one_block()
    got = cm.segment_clearance([0.0, 0.0, 0.0, 1.5], [2.0, 5.0, 1.5, 0.0],
                               [4.0, 5.0, 4.0, 1.5], [2.0, 0.0, 1.5, 1.5])
    # through the square; through its corner (2.5, 2.5); along its top side; up to its
    # corner (1.5, 1.5)
    assert got.tolist() == [0.0, 0.0, 0.0, 0.0]
    assert cm.segment_clearance(1.5, 0.0, 1.5, 1.0)[0] == 0.5       # short of it
    assert not segments_valid(blocked_features(free), [0.0], [5.0], [5.0], [0.0])[0]


def test_diagonal_pinch():
    free = np.ones((6, 6), dtype=bool)
    free[2, 2] = free[3, 3] = False                   # they meet at the corner (2.5, 2.5)
    cm = ClearanceMap(free)
    # in a free quadrant of the pinch the feet on the two sides are nearest, not the corner
    assert cm.points(2.8, 2.1) == pytest.approx(0.3, abs=1e-12)
    # from one free quadrant to the other through the pinch: it touches both squares
    assert cm.segment_clearance(3.0, 2.0, 2.0, 3.0)[0] == 0.0
    # toward the pinch along the diagonal: the feet at the near end, 0.3 from both sides
    assert cm.segment_clearance(3.2, 1.8, 2.8, 2.2)[0] == pytest.approx(0.3, abs=1e-12)


def test_need_exactly_at_the_clearance():
    free = np.ones((6, 10), dtype=bool)
    free[0, :] = False                                # a wall up to y = 0.5
    cm = ClearanceMap(free)
    seg = (2.0, 2.0, 6.0, 2.0)                        # 1.5 from the wall, 2.5 from the sides
    assert cm.segment_clearance(*seg)[0] == 1.5
    assert cm.segments_clear(*seg, [1.5, 1.5 - 1e-7, 1.5 + 1e-7, 0.0]).tolist() == [
        True, True, False, True]
    free, cm = _one_block()
    corner = (1.0, 5.0, 5.0, 1.0)                     # 1/√2 from the corner
    assert cm.segments_clear(*corner, [np.sqrt(0.5), np.sqrt(0.5) + 1e-7]).tolist() == [
        True, False]


def test_need_and_cap_are_checked():
    _, cm = _one_block()
    with pytest.raises(ValueError):
        cm.segments_clear(0, 0, 1, 1, -1.0)
    with pytest.raises(ValueError):
        cm.segment_clearance(0, 0, 1, 1, cap=np.nan)
    assert np.isnan(cm.segment_clearance(np.nan, 0.0, 1.0, 1.0)[0])
    assert not cm.segments_clear(np.nan, 0.0, 1.0, 1.0, 0.5)[0]


# -- segments against brute force ---------------------------------------------------------


@settings(max_examples=300, deadline=None)
@given(maps, st.integers(0, 2**32 - 1))
def test_segment_clearance_matches_brute_force(free, seed):
    rng = np.random.default_rng(seed)
    cm = ClearanceMap(free)
    x0, y0, x1, y1 = _segments(rng, free, 24)
    want = np.array([brute_segment(free, *s) for s in zip(x0, y0, x1, y1, strict=True)])
    got = cm.segment_clearance(x0, y0, x1, y1)
    assert np.allclose(got, want, rtol=0, atol=1e-9), np.c_[x0, y0, x1, y1, got, want]
    # a cap only clips
    cap = rng.uniform(0, 3, x0.size)
    assert np.allclose(cm.segment_clearance(x0, y0, x1, y1, cap), np.minimum(want, cap),
                       rtol=0, atol=1e-9)
    # need: clear exactly where the clearance reaches it (away from the tie)
    need = np.where(rng.random(x0.size) < 0.3, want, rng.uniform(0, 4, x0.size))
    clear = cm.segments_clear(x0, y0, x1, y1, need)
    assert np.array_equal(clear, got >= need - EPS)
    tie = np.abs(want - need) < 1e-7
    assert np.array_equal(clear[~tie], (want >= need)[~tie])
    assert clear[tie & (need == want)].all()


@settings(max_examples=100, deadline=None)
@given(maps, st.integers(0, 2**32 - 1))
def test_corner_raster_and_tree_agree(free, seed):
    """The corners near a piece come off a raster of them, far reaches from the k-d tree:
    with the raster off (the tree alone) and on, the same clearances."""
    rng = np.random.default_rng(seed)
    cm = ClearanceMap(free)
    x0, y0, x1, y1 = _segments(rng, free, 24)
    cap = rng.choice([0.1, 1.0, 2.5, 10.0, np.inf], x0.size)
    got = {}
    for reach in (0.0, clearance._WINDOW_REACH):
        old = clearance._WINDOW_REACH
        clearance._WINDOW_REACH = reach
        try:
            got[reach] = cm.segment_clearance(x0, y0, x1, y1, cap)
        finally:
            clearance._WINDOW_REACH = old
    a, b = got[0.0], got[clearance._WINDOW_REACH]
    assert np.allclose(a, b, rtol=0, atol=1e-12), np.c_[x0, y0, x1, y1, cap, a, b]


@settings(max_examples=150, deadline=None)
@given(maps, st.integers(0, 2**32 - 1))
def test_points_match_brute_force(free, seed):
    rng = np.random.default_rng(seed)
    h, w = free.shape
    x, y = _coords(rng, 40, w), _coords(rng, 40, h)
    want = np.array([brute_point(free, a, b) for a, b in zip(x, y, strict=True)])
    got = ClearanceMap(free).points(x, y)
    assert np.allclose(got, want, rtol=0, atol=1e-12)


@settings(max_examples=150, deadline=None)
@given(maps, st.integers(0, 2**32 - 1))
def test_need_zero_against_segments_valid(free, seed):
    """Clearance >= 0 holds for every segment; segments_valid is the strict test and
    refuses exactly the segments at clearance 0 (up to EPS)."""
    rng = np.random.default_rng(seed)
    cm = ClearanceMap(free)
    x0, y0, x1, y1 = _segments(rng, free, 30)
    valid = segments_valid(blocked_features(free), x0, y0, x1, y1)
    clear = cm.segments_clear(x0, y0, x1, y1, 0.0)
    assert clear.all()
    d = cm.segment_clearance(x0, y0, x1, y1)
    differ = clear != valid
    assert (d[differ] <= 1e-6).all()
    assert valid[d > 1e-6].all()


# -- polylines ----------------------------------------------------------------------------


@settings(max_examples=100, deadline=None)
@given(maps, st.integers(0, 2**32 - 1))
def test_polyline_clearance_is_the_least_over_its_segments(free, seed):
    rng = np.random.default_rng(seed)
    h, w = free.shape
    counts = rng.integers(0, 7, 6)                   # empty and single-vertex ones too
    bounds = np.concatenate([[0], np.cumsum(counts)])
    x, y = _coords(rng, bounds[-1], w), _coords(rng, bounds[-1], h)
    got = ClearanceMap(free).polyline_clearance(x, y, bounds)
    for j, (a, b) in enumerate(zip(bounds[:-1], bounds[1:], strict=True)):
        if b == a:
            want = np.inf
        elif b - a == 1:
            want = brute_point(free, x[a], y[a])
        else:
            want = min(brute_segment(free, x[k], y[k], x[k + 1], y[k + 1])
                       for k in range(a, b - 1))
        assert got[j] == pytest.approx(want, abs=1e-9)


def test_polyline_clearance_sees_between_vertices():
    free, cm = _one_block()
    # vertices 1.5·√2 from the square; the middle of the first leg passes the corner at 1/√2
    got = cm.polyline_clearance([1.0, 5.0, 6.0], [5.0, 1.0, 1.0], [0, 3])
    assert got[0] == pytest.approx(np.sqrt(0.5), abs=1e-12)
    with pytest.raises(ValueError):
        cm.polyline_clearance([1.0], [1.0], [0, 2])


def test_small_chunks_give_the_same_answers(monkeypatch):
    rng = np.random.default_rng(5)
    free = rng.random((25, 30)) > 0.3
    cm = ClearanceMap(free)
    x0, y0, x1, y1 = _segments(rng, free, 200)
    bounds = np.arange(0, 201, 8)
    want = (cm.segment_clearance(x0, y0, x1, y1), cm.polyline_clearance(x0, y0, bounds),
            cm.segments_clear(x0, y0, x1, y1, 1.0))
    monkeypatch.setattr(clearance, "_CHUNK_LENGTH", 7.0)
    monkeypatch.setattr(clearance, "_CHUNK", 16)
    got = (cm.segment_clearance(x0, y0, x1, y1), cm.polyline_clearance(x0, y0, bounds),
           cm.segments_clear(x0, y0, x1, y1, 1.0))
    for g, wv in zip(got, want, strict=True):
        assert np.array_equal(g, wv)


# -- the cell-centre wrappers -------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(maps, st.integers(0, 2**32 - 1))
def test_min_clearances_with_and_without_chebyshev(free, seed):
    """The least cell-centre distance of each group, blocked cells (0) included."""
    rng = np.random.default_rng(seed)
    h, w = free.shape
    rows, cols = rng.integers(0, h, 30), rng.integers(0, w, 30)
    bounds = np.concatenate([[0], np.sort(rng.integers(0, 31, 4)), [30]])
    field = distance_field(free)
    want = [field[rows[a:b], cols[a:b]].min(initial=np.inf)
            for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    for cap in (2, 48):
        cheb = chebyshev_clearance(free, cap)
        assert np.array_equal(min_clearances(free, rows, cols, bounds, cheb, cap), want)
    assert np.array_equal(min_clearances(free, rows, cols, bounds), want)


def test_min_clearances_far_from_walls():
    # an open map with two posts: most cells are beyond the Chebyshev cap and the 8 x 8
    # block bounds do the pruning
    free = np.ones((160, 200), dtype=bool)
    free[40, 50] = free[120, 150] = False
    rng = np.random.default_rng(1)
    rows, cols = rng.integers(0, 160, 600), rng.integers(0, 200, 600)
    bounds = np.arange(0, 601, 20)
    field = distance_field(free)
    want = [field[rows[a:b], cols[a:b]].min() for a, b in zip(bounds[:-1], bounds[1:],
                                                               strict=True)]
    got = min_clearances(free, rows, cols, bounds, chebyshev_clearance(free, 4), 4)
    assert np.array_equal(got, want)
    assert np.array_equal(square_distances(free, rows, cols), field[rows, cols])
