"""The geometry DiscRoute's half-cell moves along a row or column rely on, checked by brute
force (:func:`tests.helpers.path_clearance`): such a segment keeps exactly the lesser of
its two ends' clearances (no side or corner of a square lies strictly inside it).  And the
route graph, built without numpy's huge-page request, leaves numpy's setting as it was."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan import gallery
from fluidplan.core import pages
from fluidplan.core.tracing.route import route_successor
from tests.helpers import path_clearance


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 10_000), i=st.integers(3, 20), j=st.integers(3, 20),
       along_row=st.booleans(), n=st.integers(1, 4))
def test_a_half_cell_lattice_step_keeps_the_lesser_of_its_ends(seed, i, j, along_row, n):
    x0, y0 = 0.5 * j - 0.5, 0.5 * i - 0.5            # a point of the half-cell lattice
    x1, y1 = (x0 + 0.5, y0) if along_row else (x0, y0 + 0.5)
    # a few blocked cells near the step (the nearest square decides)
    rng = np.random.default_rng(seed)
    free = np.ones((13, 13), bool)
    r = np.clip(np.round(y0) + rng.integers(-2, 3, n), 0, 12).astype(int)
    c = np.clip(np.round(x0) + rng.integers(-2, 3, n), 0, 12).astype(int)
    free[r, c] = False
    ends = min(path_clearance(free, [x0], [y0]), path_clearance(free, [x1], [y1]))
    whole = path_clearance(free, [x0, x1], [y0, y1])
    assert abs(whole - ends) <= 1e-12


def test_the_route_graph_restores_numpys_huge_page_setting():
    switch = pages._HUGE_PAGES
    if switch is None:
        pytest.skip("this numpy has no huge-page switch")
    before = switch[0]()
    free = gallery.rooms(40, 40, seed=3)
    cell = tuple(int(v) for v in np.argwhere(free)[0])
    succ, dist = route_successor(free, [cell])
    assert switch[0]() == before
    assert np.isfinite(dist.reshape(free.shape)[free]).sum() > free.sum() // 2
