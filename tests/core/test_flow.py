"""The velocity -grad(phi) of core.flow, against values worked out by hand."""

from __future__ import annotations

import numpy as np

from fluidplan.core.flow import velocity

NAN = np.nan


def test_a_ramp_between_walls_by_hand():
    # phi = column on a 3 x 5 strip whose middle cell of the middle row is a wall
    phi = np.array([[0.0, 1.0, 2.0, 3.0, 4.0],
                    [0.0, 1.0, NAN, 3.0, 4.0],
                    [0.0, 1.0, 2.0, 3.0, 4.0]])
    u, v = velocity(phi)
    # faces carry -(phi_b - phi_a) = -1 between free cells and 0 across a wall or the
    # border; a cell centre takes the mean of its two faces
    assert u.tolist() == [[-0.5, -1.0, -1.0, -1.0, -0.5],
                          [-0.5, -0.5, 0.0, -0.5, -0.5],
                          [-0.5, -1.0, -1.0, -1.0, -0.5]]
    # along the rows phi is constant: no flow, and none into the wall from above/below
    assert v.tolist() == [[0.0] * 5, [0.0] * 5, [0.0] * 5]


def test_flow_toward_a_sink_in_a_column_by_hand():
    phi = np.array([[4.0], [1.0], [0.0], [NAN]])
    u, v = velocity(phi)
    assert u.ravel().tolist() == [0.0, 0.0, 0.0, 0.0]
    # faces (downward +row): -(1-4) = 3, -(0-1) = 1, wall 0
    assert v.ravel().tolist() == [1.5, 2.0, 0.5, 0.0]


def test_no_flow_into_a_wall_face():
    rng = np.random.default_rng(3)
    phi = rng.random((9, 11))
    phi[rng.random((9, 11)) < 0.3] = NAN
    u, v = velocity(phi)
    solved = np.isfinite(phi)
    # on every cell whose east and west neighbours are both walls, u is 0 exactly
    east = np.pad(solved, 1)[1:-1, 2:]
    west = np.pad(solved, 1)[1:-1, :-2]
    assert np.all(u[solved & ~east & ~west] == 0.0)
    assert np.all(u[~solved] == 0.0) and np.all(v[~solved] == 0.0)
