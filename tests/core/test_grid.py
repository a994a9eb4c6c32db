"""Region labelling: the run-merging labeller against scipy.ndimage, and the load check."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import ndimage

from fluidplan.core.grid import is_union_of_regions, label_regions
from fluidplan.gallery import FAMILIES

grids = st.tuples(st.integers(1, 14), st.integers(1, 14)).flatmap(
    lambda s: arrays(np.bool_, s, elements=st.booleans()))


@settings(max_examples=300, deadline=None)
@given(grids)
def test_labels_match_ndimage(free):
    labels, count = label_regions(free)
    want, n = ndimage.label(free)            # 4-connectivity, row-major numbering
    assert count == n
    assert labels.dtype == np.int32
    np.testing.assert_array_equal(labels, want)


def test_labels_on_the_families():
    for name, make in FAMILIES.items():
        free = make(96, 128, 4) | (np.random.default_rng(1).random((96, 128)) < 0.2)
        labels, count = label_regions(free)
        want, n = ndimage.label(free)
        assert count == n, name
        np.testing.assert_array_equal(labels, want)


@settings(max_examples=200, deadline=None)
@given(grids, st.data())
def test_union_of_regions(free, data):
    labels, count = ndimage.label(free)
    chosen = data.draw(st.sets(st.integers(1, max(count, 1)), max_size=count)) if count else set()
    mask = np.isin(labels, list(chosen))
    seeds = [tuple(np.argwhere(labels == k)[0]) for k in chosen]
    assert is_union_of_regions(mask, free, seeds)
    if chosen:
        k = min(chosen)
        cells = np.argwhere(labels == k)
        if len(cells) > 1:                   # a hole in a region
            holed = mask.copy()
            holed[tuple(cells[-1])] = False
            assert not is_union_of_regions(holed, free, seeds)
        # a region without a seed
        assert not is_union_of_regions(mask, free, [s for s in seeds if labels[s] != k])
