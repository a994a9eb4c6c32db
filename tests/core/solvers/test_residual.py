"""The independent residual check: ``L x`` from the edge list, the float64 floor, stalls."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from fluidplan import gallery
from fluidplan.core.laplacian import grid_graph, laplacian_matrix
from fluidplan.core.solvers import _kernels
from fluidplan.core.solvers.residual import (
    StallDetector,
    apply_operator,
    neighbour_sums,
    residual_and_floor,
    residual_floor,
)
from tests.helpers import stencil_laplacian


@pytest.mark.parametrize("compiled", [True, False])
def test_neighbour_sums_match_the_stencil(compiled, monkeypatch):
    """The residual check's ``L x`` (scipy's COO kernel, or bincounts) against array shifts."""
    if compiled:
        assert _kernels.COO_MATVEC is not None, "scipy's COO kernel did not load"
    else:
        monkeypatch.setattr(_kernels, "COO_MATVEC", None)
    free = gallery.caves(60, 70, seed=4)
    g = grid_graph(free)
    x = np.random.default_rng(3).standard_normal(g.n)
    want = stencil_laplacian(g.scatter(x), free)[g.rows, g.cols]
    np.testing.assert_allclose(apply_operator(g.edges, g.n, x), want, atol=1e-12)
    f = np.full(g.n, 1.0 / g.n)
    f[0] -= 1.0
    res, floor = residual_and_floor(g.edges, f, x)
    assert res == pytest.approx(np.linalg.norm(f - want) / np.linalg.norm(f), rel=1e-12)
    assert 0.0 < floor < 1e-12
    for bad in (g.n, -1):
        e = g.edges.copy()
        e[5, 1] = bad
        with pytest.raises(ValueError, match="names"):
            neighbour_sums(e, g.n, [x])
    with pytest.raises(ValueError, match="one value per node"):
        neighbour_sums(g.edges, g.n, [x[:-1]])


def test_stall_detector_waits_for_patience_then_asks_the_floor():
    g = grid_graph(np.ones((6, 6), bool))
    f = np.full(g.n, 1.0 / g.n)
    f[0] -= 1.0
    x = np.zeros(g.n)
    x[1:] = spla.spsolve(laplacian_matrix(g).tocsc()[1:, 1:], f[1:])
    floor = residual_floor(g.edges, f, x)
    stalled = StallDetector(g.edges, f, patience=3)
    assert not stalled(1.0, x)              # an improvement
    assert not stalled(0.95, x)             # less than 10% better: one...
    assert not stalled(0.95, x)             # ...two...
    assert not stalled(0.95, x)             # ...three: the floor is asked, 0.95 is far above
    assert not stalled(1.5 * floor, x)      # an improvement starts the count again
    assert not stalled(1.5 * floor, x)
    assert not stalled(1.5 * floor, x)
    assert stalled(1.5 * floor, x)          # stalled within twice the floor
