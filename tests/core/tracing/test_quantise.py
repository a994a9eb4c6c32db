"""Point paths valid as written: rounded to paths.csv's 3 decimals, and checked again."""

from __future__ import annotations

import numpy as np

from fluidplan.core.collision import blocked_features
from fluidplan.core.path import POSE_DECIMALS
from fluidplan.core.tracing import quantise_paths
from tests.helpers import check_path


def _corridor(length: int = 10) -> np.ndarray:
    """A one-cell-wide corridor along row 2 of a 5-row map."""
    free = np.zeros((5, length), dtype=bool)
    free[2, 1:-1] = True
    return free


def test_a_pose_that_rounds_onto_a_wall_is_moved_to_the_lattice_point_inside():
    free = _corridor()
    obs = blocked_features(free)
    x = np.array([1.0, 4.3, 8.0])
    y = np.array([2.49996, 1.50004, 2.0])        # 2.500 and 1.500 touch rows 3 and 1
    assert check_path(free, x, y) == []           # valid in float64 ...
    assert check_path(free, np.round(x, 3), np.round(y, 3)) != []    # ... not as written
    (qx,), (qy,), (ok,) = quantise_paths(obs, [x], [y])
    assert ok and check_path(free, qx, qy) == []
    np.testing.assert_array_equal(qy, [2.499, 1.501, 2.0])
    np.testing.assert_array_equal(qx, np.round(x, POSE_DECIMALS))


def test_paths_already_on_the_lattice_are_left_alone():
    free = _corridor()
    obs = blocked_features(free)
    x, y = np.arange(1.0, 9.0), np.full(8, 2.0)
    (qx,), (qy,), (ok,) = quantise_paths(obs, [x], [y])
    assert ok and np.array_equal(qx, x) and np.array_equal(qy, y)
    assert quantise_paths(obs, [], []) == ([], [], [])


def test_random_paths_grazing_the_walls_of_a_corridor_are_valid_as_written():
    """Poses up to 1e-5 cells from the walls of a one-cell corridor: every path comes
    back valid after rounding, by the independent segment check."""
    rng = np.random.default_rng(7)
    free = _corridor(30)
    obs = blocked_features(free)
    xs, ys = [], []
    for _ in range(200):
        n = int(rng.integers(2, 12))
        x = np.sort(rng.uniform(1.0, 28.0, n))
        y = 2.0 + rng.choice([-1, 1], n) * rng.uniform(0.4990, 0.49999, n)
        assert check_path(free, x, y) == []
        xs.append(x)
        ys.append(y)
    qx, qy, ok = quantise_paths(obs, xs, ys)
    assert all(ok)
    for a, b in zip(qx, qy, strict=True):
        assert np.array_equal(a, np.round(a, 3)) and np.array_equal(b, np.round(b, 3))
        assert check_path(free, a, b) == []
