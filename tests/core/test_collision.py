"""segments_valid against an independent exact test: clip the segment to every blocked square."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan.core.collision import blocked_features, points_free, segments_valid


def _touches_square(x0, y0, x1, y1, c, r) -> bool:
    """Liang-Barsky: does the closed segment meet the closed square of cell (r, c)?"""
    t0, t1 = 0.0, 1.0
    dx, dy = x1 - x0, y1 - y0
    for p, q in ((-dx, x0 - (c - 0.5)), (dx, (c + 0.5) - x0),
                 (-dy, y0 - (r - 0.5)), (dy, (r + 0.5) - y0)):
        if p == 0:
            if q < 0:
                return False
        else:
            with np.errstate(over="ignore"):
                t = q / p
            if p < 0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
    return t0 <= t1


def _brute(free, x0, y0, x1, y1) -> bool:
    h, w = free.shape
    # the outside of the map counts as blocked, its boundary included
    if min(x0, x1) <= -0.5 or max(x0, x1) >= w - 0.5:
        return False
    if min(y0, y1) <= -0.5 or max(y0, y1) >= h - 0.5:
        return False
    return not any(_touches_square(x0, y0, x1, y1, c, r)
                   for r, c in np.argwhere(~free))


maps = st.integers(3, 9).flatmap(lambda h: st.integers(3, 9).flatmap(
    lambda w: st.lists(st.booleans(), min_size=h * w, max_size=h * w).map(
        lambda v: np.array(v, dtype=bool).reshape(h, w))))
# half-cell lattice points make exact touches (corners, edges) common
coord = st.one_of(st.integers(-2, 20).map(lambda k: k / 2.0),
                  st.floats(-1.0, 9.5, allow_nan=False, allow_infinity=False))


@settings(max_examples=400, deadline=None)
@given(maps, st.lists(st.tuples(coord, coord, coord, coord), min_size=1, max_size=12))
def test_segments_valid_matches_exact_clipping(free, segs):
    seg = np.array(segs, dtype=np.float64)
    for with_chebyshev in (False, True):
        got = segments_valid(blocked_features(free, with_chebyshev=with_chebyshev), *seg.T)
        want = [_brute(free, *s) for s in seg]
        for s, g, wv in zip(seg, got, want, strict=True):
            if g != wv:
                # the check is exact up to EPS: disagreement only where the segment
                # passes within 1e-6 of a square it is said to touch or miss
                near = [_brute(free, *(s + d)) for d in (np.array([1e-6, 0, 1e-6, 0]),
                                                         np.array([-1e-6, 0, -1e-6, 0]),
                                                         np.array([0, 1e-6, 0, 1e-6]),
                                                         np.array([0, -1e-6, 0, -1e-6]))]
                assert g in near, (free.astype(int).tolist(), s.tolist(), g, wv)


def test_diagonal_through_a_blocked_corner_is_invalid():
    free = np.array([[1, 0], [1, 1]], dtype=bool)
    obs = blocked_features(free)
    # (0,0) -> (1,1) passes the shared corner of blocked (0,1)
    assert not segments_valid(obs, [0.0], [0.0], [1.0], [1.0])[0]
    assert segments_valid(obs, [0.0, 0.0], [0.0, 1.0], [0.0, 1.0], [1.0, 1.0]).all()
    assert not points_free(obs, [1.0], [0.0])[0] and points_free(obs, [0.0], [0.0])[0]
