"""The brute-force lattice: its own c = 0 test agrees with the visibility row test."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fluidplan.bench.oracles.lattice import lattice_shortest_path, offsets, valid_c0_walk
from fluidplan.bench.oracles.visibility import VisibilityOracle


def test_offsets_are_primitive_and_counted():
    # one of each +- pair, so half the neighbourhood
    assert len(offsets(1)) == 2        # 4-connected
    assert len(offsets(2)) == 4        # 8-connected
    assert len(offsets(3)) == 8        # 16-connected: adds (1, +-2), (2, +-1)
    assert len(offsets(4)) == 16       # 32-connected
    assert len(offsets(5)) == 24       # 48-connected
    for di, dj in offsets(5):
        assert math.gcd(int(di), abs(int(dj))) == 1 and di * di + dj * dj <= 25


@pytest.mark.parametrize("seed", range(5))
def test_walk_and_row_tests_agree(seed):
    rng = np.random.default_rng(seed)
    h, w = rng.integers(5, 14, 2)
    free = rng.random((h, w)) > 0.3
    o = VisibilityOracle(free)
    p = rng.uniform(-0.5, [w - 0.5, h - 0.5, w - 0.5, h - 0.5], (3000, 4))
    p[:1500] = np.round(p[:1500] * 2) / 2          # corners, edges and centres
    p[:300, 1] = p[:300, 3]                        # horizontal
    p[300:600, 0] = p[300:600, 2]                  # vertical
    p[600:900, 2:] = p[600:900, :2] + rng.integers(-3, 4, (300, 2))  # exact diagonals
    p = p[(p[:, 0] != p[:, 2]) | (p[:, 1] != p[:, 3])]
    np.testing.assert_array_equal(o.valid_c0(*p.T), valid_c0_walk(free, *p.T))


def test_open_map_is_the_straight_line():
    free = np.ones((6, 9), bool)
    length, path = lattice_shortest_path(free, (0, 0), (8, 5), 0.0, k=4, radius=3)
    # (8, 5) is not a lattice direction within radius 3: the best two-direction split
    assert math.hypot(8, 5) <= length <= math.hypot(8, 5) * 1.01
    assert path[0].tolist() == [0, 0] and path[-1].tolist() == [8, 5]


def test_blocked_start_is_unreachable():
    free = np.ones((4, 4), bool)
    free[1, 1] = False
    assert lattice_shortest_path(free, (1, 1), (3, 3), 0.0, k=2, radius=2)[1] is None
    assert lattice_shortest_path(free, (0, 0), (3, 3), 0.6, k=2, radius=2)[1] is None
