"""The footprint checker: hand cases, a swept corner, and agreement with tests/shape_checker."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan.bench.oracles.footprint import check_motion, place, pose_clearance
from tests.shape_checker import pose_hits, triangulate

RECT = [[-2, -1], [2, -1], [2, 1], [-2, 1]]          # 4 x 2 cells
ELL = [[-4, -1.5], [4, -1.5], [4, 1.5], [-1, 1.5], [-1, 4], [-4, 4]]


def test_frame_convention():
    # theta = 0 faces +column, its left is toward row 0; theta = 90 faces row 0
    np.testing.assert_allclose(place([[1, 0], [0, 1]], 5, 5, 0)[0], [[6, 5], [5, 4]])
    np.testing.assert_allclose(place([[1, 0], [0, 1]], 5, 5, 90)[0], [[5, 4], [4, 5]],
                               atol=1e-12)


def test_rectangle_touching_a_wall_has_zero_clearance():
    free = np.ones((10, 12), bool)
    free[:, 8] = False                  # wall face at x = 7.5
    assert pose_clearance(free, RECT, 5.5, 5, 0)[0] == 0.0      # front at x = 7.5
    assert pose_clearance(free, RECT, 5.25, 5, 0)[0] == pytest.approx(0.25)
    assert pose_clearance(free, RECT, 6.0, 5, 0)[0] == 0.0      # overlapping


def test_known_gap():
    free = np.ones((12, 12), bool)
    free[2, :] = False                  # faces y = 2.5 ...
    free[8, :] = False                  # ... and y = 7.5: a gap 5 wide
    # the 4 x 2 rectangle along the gap: 1.5 to either side; across it: 0.5
    assert pose_clearance(free, RECT, 6, 5, 0)[0] == pytest.approx(1.5)
    assert pose_clearance(free, RECT, 6, 5, 90)[0] == pytest.approx(0.5)
    assert pose_clearance(free, RECT, 6, 5, 45)[0] == pytest.approx(
        2.5 - 3 / np.sqrt(2), abs=1e-12)  # corners at 3/sqrt(2) from the centre row


def test_a_blocked_cell_inside_the_footprint_is_found():
    free = np.ones((12, 12), bool)
    free[6, 6] = False                  # wholly inside the 8 x 3 part of the L
    assert pose_clearance(free, ELL, 6.5, 6.0, 0)[0] == 0.0


def test_a_rotation_that_sweeps_a_corner_is_caught():
    free = np.ones((20, 20), bool)
    free[8, 12] = False                 # at 45 degrees, 2.8 from the robot's centre
    bar = [[-3, -0.4], [3, -0.4], [3, 0.4], [-3, 0.4]]
    ends = pose_clearance(free, bar, [10, 10], [10, 10], [90, 0])
    assert (ends > 1).all()             # both end poses are free
    r = check_motion(free, bar, [10, 10], [10, 10], [90, 0])
    assert not r.ok and r.first_bad_motion == 0 and r.motion_status == "collision"
    assert 0.2 < r.motion_t < 0.35      # near 45 degrees... of the bar's far end
    # turning the other way (through 135 degrees) misses the cell, and is proven
    r = check_motion(free, bar, [10, 10], [10, 10], [90, 180])
    assert r.ok, r.describe()


def test_a_translation_past_a_wall_is_caught_and_a_clear_one_proven():
    free = np.ones((10, 30), bool)
    free[3:7, 15] = False
    r = check_motion(free, RECT, [3, 27], [5, 5], [0, 0])
    assert not r.ok and r.first_bad_motion == 0 and r.first_bad_pose is None
    r = check_motion(free, RECT, [3, 27], [1.5, 1.5], [0, 0])   # y 0.5..2.5, wall from 2.5
    assert not r.ok                     # it touches the wall's top face: clearance 0
    r = check_motion(free, RECT, [3, 27], [1.4, 1.4], [0, 0])
    assert r.ok and r.samples > 2


@pytest.mark.parametrize("seed", range(4))
def test_agrees_with_the_old_ear_clipping_sat_checker(seed):
    rng = np.random.default_rng(seed)
    free = rng.random((30, 30)) > 0.02
    n_hit = n_free = 0
    for poly in (ELL, RECT):
        tris = triangulate(poly)
        xs, ys = rng.uniform(0, 29, 60), rng.uniform(0, 29, 60)
        th = rng.uniform(-180, 180, 60)
        clr = pose_clearance(free, poly, xs, ys, th)
        for i in range(60):
            if 1e-9 < clr[i] < 1e-6:
                continue  # too close to call for a 1e-12 SAT tolerance
            hit = pose_hits(~free, tris, xs[i], ys[i], th[i])
            assert (hit is not None) == (clr[i] == 0.0)
            n_hit += hit is not None
            n_free += hit is None
    assert n_hit > 10 and n_free > 10
