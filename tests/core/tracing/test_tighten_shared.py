"""Tightening checks each distinct move once: the rows it shares, and paths to one goal.

Paths to one goal share their ways there, so a batch tries the very same segments and
moves many times; :func:`tighten._distinct` finds the distinct ones.  It must be exact
(bit for bit, hash clashes included), and a batch of paths must still give each path what
it gets alone.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan import gallery
from fluidplan.core.clearance import ClearanceMap
from fluidplan.core.planner import Planner
from fluidplan.core.problem import PlannerOptions
from tests.builders import robots_at, solved_on

tighten = importlib.import_module("fluidplan.core.tracing.tighten")


@st.composite
def keys(draw):
    """Rows drawn from a small pool (so many repeat), with -0.0, inf and nan among them."""
    m = draw(st.integers(1, 10))
    pool = draw(st.lists(st.lists(st.sampled_from([0.0, -0.0, 0.5, 1.0 / 3.0, 1e-300, np.inf,
                                                   np.nan, 7.0]), min_size=m, max_size=m),
                         min_size=1, max_size=6))
    picks = draw(st.lists(st.integers(0, len(pool) - 1), min_size=0, max_size=400))
    return np.array([pool[i] for i in picks], dtype=np.float64).reshape(len(picks), m)


def _rows_bits(a: np.ndarray) -> list[bytes]:
    return [r.tobytes() for r in np.ascontiguousarray(a)]


@settings(max_examples=60, deadline=None)
@given(keys())
def test_distinct_rows_rebuild_the_rows_bit_for_bit(key):
    got = tighten._distinct(key)
    if got is None:
        assert key.shape[0] < tighten._DEDUP_MIN or \
            len(set(_rows_bits(key))) > tighten._DEDUP_SHARE * key.shape[0]
        return
    first, inv = got
    assert _rows_bits(key[first][inv]) == _rows_bits(key)
    # with no clash, one representative per distinct bit pattern
    assert len(set(_rows_bits(key[first]))) == first.size == len(set(_rows_bits(key)))


def test_rows_whose_hashes_clash_stay_their_own(monkeypatch):
    # every row hashes alike: each row that differs from the first is its own representative
    monkeypatch.setattr(tighten, "_MIX", np.zeros(10, dtype=np.uint64))
    key = np.repeat(np.array([[1.0, 2.0], [3.0, 4.0], [1.0, 2.0], [5.0, 6.0]]), 40, axis=0)
    first, inv = tighten._distinct(key)
    np.testing.assert_array_equal(key[first][inv], key)


def _maze_traces(corridor: int):
    free = gallery.maze(121, 121, corridor=corridor, wall=1, seed=3)
    cells = np.argwhere(free)
    sol = solved_on(free, tuple(int(v) for v in cells[len(cells) // 2]))
    starts = robots_at([(float(c), float(r)) for r, c in cells[::23]])
    return free, sol, starts


@pytest.mark.parametrize("clearance", [0.0, 0.4])
def test_paths_sharing_their_way_get_what_each_gets_alone(clearance):
    free, sol, starts = _maze_traces(3)
    opts = PlannerOptions(clearance=clearance)
    batch = Planner(sol, opts).plan(starts)
    planner = Planner(sol, opts)
    for s, p in list(zip(starts, batch, strict=True))[::9]:
        (q,) = planner.plan([s])
        np.testing.assert_array_equal(p.x, q.x)
        np.testing.assert_array_equal(p.y, q.y)


def test_a_batch_of_one_path_repeated_is_that_path_repeated():
    # the same path many times: every check and move is shared, the answer is unchanged
    free, sol, starts = _maze_traces(2)
    cmap = ClearanceMap(free)
    keep = tighten.Keep(cmap, 0.0, 0.3)
    (p,) = Planner(sol, PlannerOptions(tighten=False)).plan(starts[:1])
    x, y = p.x.astype(np.float64), p.y.astype(np.float64)
    assert x.size > 3 * tighten._DEDUP_MIN
    ox, oy = tighten.tighten(cmap.obstacles, [x], [y], keep, relax=True)
    tx, ty = tighten.tighten(cmap.obstacles, [x] * 50, [y] * 50, keep, relax=True)
    for a, b in zip(tx, ty, strict=True):
        np.testing.assert_array_equal(a, ox[0])
        np.testing.assert_array_equal(b, oy[0])
