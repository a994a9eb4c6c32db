"""Exact clearance: hand cases, and random maps against a brute force over every square."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fluidplan.bench.oracles.clearance import (
    ClearanceField,
    point_clearance,
    polyline_clearance,
    segment_clearance,
    segment_square_distance,
)


def brute_segment(free, a, b):
    """Minimum over every blocked square (two rings of outside included) of the exact
    segment-square distance; the outside beyond two rings is never nearer."""
    bp = np.pad(~free, 2, constant_values=True)
    rr, cc = np.nonzero(bp)
    return float(segment_square_distance(a[0], a[1], b[0], b[1], cc - 2, rr - 2).min())


def sampled_segment(free, a, b, n=3000):
    """Dense sampling: an upper bound that must come within the sample spacing."""
    bp = np.pad(~free, 2, constant_values=True)
    rr, cc = np.nonzero(bp)
    t = np.linspace(0, 1, n)[:, None]
    p = a + t * (b - a)
    dx = np.maximum(np.abs(p[:, :1] - (cc - 2)) - 0.5, 0)
    dy = np.maximum(np.abs(p[:, 1:] - (rr - 2)) - 0.5, 0)
    return float(np.hypot(dx, dy).min())


def test_point_between_two_walls():
    free = np.ones((5, 7), bool)
    free[:, 0] = free[:, 6] = False
    # walls end at x = 0.5 and x = 5.5; the outside rows start at y = -0.5 and 4.5
    assert point_clearance(free, [[2.2, 2.0]])[0] == pytest.approx(1.7, abs=1e-12)
    assert point_clearance(free, [[3.0, 2.0]])[0] == pytest.approx(2.5, abs=1e-12)
    assert point_clearance(free, [[3.0, 0.5]])[0] == pytest.approx(1.0, abs=1e-12)


def test_segment_passing_a_corner():
    free = np.ones((11, 11), bool)
    free[5, 5] = False  # the square [4.5, 5.5]^2
    a, b = np.array([1.5, 7.0]), np.array([7.0, 1.5])  # the line x + y = 8.5
    assert segment_clearance(free, a, b)[0] == pytest.approx(0.5 / math.sqrt(2), abs=1e-12)
    a, b = np.array([2.0, 7.0]), np.array([7.0, 2.0])  # x + y = 9 touches (4.5, 4.5)
    assert segment_clearance(free, a, b)[0] == pytest.approx(0.0, abs=1e-12)
    # passing along the top at y = 4: 0.5 from the square, its vertices 2 from the border
    assert segment_clearance(free, [2.0, 4.0], [8.0, 4.0])[0] == pytest.approx(0.5, abs=1e-12)


def test_off_map_counts_as_blocked():
    free = np.ones((3, 3), bool)
    assert point_clearance(free, [[0.0, 0.0]])[0] == pytest.approx(0.5)
    assert point_clearance(free, [[1.0, 1.0]])[0] == pytest.approx(1.5)
    assert point_clearance(free, [[-0.7, 1.0], [1.0, 2.5]]).tolist() == [0.0, 0.0]
    assert segment_clearance(free, [1.0, 1.0], [4.0, 1.0])[0] == 0.0
    assert polyline_clearance(free, [[1, 1], [1.2, 1.1], [1.0, 1.3]]) == pytest.approx(1.2)


def test_segment_square_distance_hand_values():
    # square [-1/2, 1/2]^2; segments (ax, ay) -> (bx, by)
    d = segment_square_distance([2.0, -3.0, 0.0, 0.5, -3.0], [0.0, 0.0, 2.0, 0.5, 0.0],
                                [3.0, -2.0, 0.0, 0.7, -2.0], [1.0, 0.0, 3.0, 0.7, 2.0],
                                0.0, 0.0)
    assert d[0] == pytest.approx(1.5)   # to the right: its end (2, 0)
    assert d[1] == pytest.approx(1.5)   # to the left: its end (-2, 0)
    assert d[2] == pytest.approx(1.5)   # vertical, below (y grows down): its end (0, 2)
    assert d[3] == 0.0                  # starts on the corner (1/2, 1/2)
    # nearest at the square's corner (-1/2, 1/2) against the interior of (-3,0)-(-2,2)
    assert d[4] == pytest.approx(abs(2 * -0.5 - 0.5 + 6) / math.sqrt(5))


@pytest.mark.parametrize("seed", range(6))
def test_random_segments_against_every_square(seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(4, 16, 2)
    free = rng.random((h, w)) > rng.uniform(0.1, 0.4)
    fld = ClearanceField(free)
    a = rng.uniform([-0.45, -0.45], [w - 0.55, h - 0.55], (40, 2))
    b = a + rng.normal(0, rng.choice([0.3, 3.0]), (40, 2))
    b = np.clip(b, [-0.45, -0.45], [w - 0.55, h - 0.55])
    got = fld.segments(a[:, 0], a[:, 1], b[:, 0], b[:, 1])
    for i in range(len(a)):
        exact = brute_segment(free, a[i], b[i])
        assert got[i] == pytest.approx(exact, abs=1e-9)
        sampled = sampled_segment(free, a[i], b[i])
        step = np.hypot(*(b[i] - a[i])) / 2999
        assert exact - 1e-12 <= sampled <= exact + step


def test_half_lattice_transform_is_exact_at_lattice_points():
    rng = np.random.default_rng(7)
    free = rng.random((9, 11)) > 0.3
    fld = ClearanceField(free)
    ii, jj = np.meshgrid(np.arange(2, 2 * 9 + 3), np.arange(2, 2 * 11 + 3), indexing="ij")
    x, y = (jj - 3) / 2.0, (ii - 3) / 2.0
    sel = (x > -0.5) & (x < 10.5) & (y > -0.5) & (y < 8.5)
    exact = [brute_segment(free, np.array([px, py]), np.array([px, py]))
             for px, py in zip(x[sel], y[sel], strict=True)]
    np.testing.assert_allclose(fld.lattice[ii[sel], jj[sel]], exact, atol=1e-12)
    lo, hi = fld.bounds(x[sel] + 0.13, y[sel] - 0.07)
    true = fld.points(np.stack([x[sel] + 0.13, y[sel] - 0.07], 1))
    assert np.all(lo <= true + 1e-12) and np.all(true <= hi + 1e-12)


@pytest.mark.parametrize("seed", range(3))
def test_polylines_equal_the_minimum_over_their_segments(seed):
    rng = np.random.default_rng(100 + seed)
    free = rng.random((20, 25)) > 0.15
    fld = ClearanceField(free)
    polys = []
    for _ in range(30):
        n = int(rng.integers(1, 40))
        p0 = rng.uniform([0, 0], [24, 19])
        polys.append(np.clip(p0 + np.cumsum(rng.normal(0, 0.6, (n, 2)), axis=0),
                             [-0.4, -0.4], [24.4, 19.4]))
    got, where = fld.polylines(polys, return_segment=True)
    for p, g, k in zip(polys, got, where, strict=True):
        if len(p) == 1:
            ref = fld.points(p)[0]
        else:
            seg = fld.segments(p[:-1, 0], p[:-1, 1], p[1:, 0], p[1:, 1], np.inf)
            ref = seg.min()
            assert seg[k] == pytest.approx(g, abs=1e-12)
        assert g == pytest.approx(ref, abs=1e-12)


def test_at_least_agrees_with_the_capped_value():
    rng = np.random.default_rng(11)
    free = rng.random((18, 22)) > 0.2
    fld = ClearanceField(free)
    p = rng.uniform(-0.4, 17.4, (2000, 4))
    for c in (0.0, 0.3, 1.1, 2.7):
        v = fld.segments(*p.T, np.inf)
        np.testing.assert_array_equal(fld.at_least(*p.T, c), v >= c - 1e-9)
