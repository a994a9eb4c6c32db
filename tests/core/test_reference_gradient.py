"""The reference gradient Eq. (25)'s speeds are measured against, checked cell by cell."""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fluidplan.core.speed import reference_gradient


def _by_cells(phi: np.ndarray) -> float:
    """Each solved cell's larger difference to a solved neighbour per axis, their hypot, and
    the median of the positive ones (1 with fewer than two solved cells or none positive)."""
    h, w = phi.shape
    ok = np.isfinite(phi)
    if ok.sum() < 2:
        return 1.0
    got = []
    for r in range(h):
        for c in range(w):
            if not ok[r, c]:
                continue
            g = []
            for nbrs in (((r, c - 1), (r, c + 1)), ((r - 1, c), (r + 1, c))):
                d = [abs(phi[r, c] - phi[a, b]) for a, b in nbrs
                     if 0 <= a < h and 0 <= b < w and ok[a, b]]
                g.append(max(d, default=0.0))
            v = math.hypot(*g)
            if v > 0:
                got.append(v)
    return float(np.median(got)) if got else 1.0


values = st.one_of(st.floats(-1e6, 1e6), st.just(np.nan), st.just(np.inf))


@settings(max_examples=80, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 9), st.integers(1, 9)), elements=values))
def test_reference_gradient_is_the_median_of_the_cells_gradients(phi):
    assert reference_gradient(phi) == _by_cells(phi)
