"""The held-out maps of ``bench scale`` (issue 15): what each generator promises."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from fluidplan.bench.heldout import HELDOUT, blobs, clutter, heldout_map, willow_up
from fluidplan.bench.robots import ROS_DIR, read_ros_map
from fluidplan.gallery import FAMILIES


@pytest.mark.parametrize("size", [32, 100, 257])
def test_clutter_blocks_about_22_percent_with_rectangles(size):
    free = clutter(size)
    assert free.shape == (size, size)
    blocked = 1 - free.mean()
    # it stops at the first batch of 64 rectangles past 22%
    assert 0.22 <= blocked < 0.22 + 64 * (max(3, size // 20) ** 2) / size**2
    # every blocked component is a union of axis-aligned rectangles at least 2 wide: no
    # blocked cell without a blocked 4-neighbour
    alone = ~free & (ndimage.convolve((~free).astype(int), [[0, 1, 0], [1, 0, 1], [0, 1, 0]],
                                      mode="constant") == 0)
    assert not alone.any()


@pytest.mark.parametrize("size", [48, 200])
def test_blobs_block_35_percent(size):
    free = blobs(size)
    assert free.shape == (size, size)
    assert abs((1 - free.mean()) - 0.35) < 2.0 / size


def test_the_held_out_maps_are_their_own_seeds_and_not_the_gallery():
    for name in ("clutter", "blobs"):
        a, b = heldout_map(name, 64), HELDOUT[name](64)
        assert np.array_equal(a, b)                     # deterministic
        for fam in FAMILIES.values():
            assert not np.array_equal(a, fam(64, 64, 1))


@pytest.mark.skipif(not (ROS_DIR / "willow-2010-02-18-0.10").is_dir(),
                    reason="the ROS maps ship with a checkout")
def test_willow_upscaled_keeps_the_building():
    orig = read_ros_map(ROS_DIR / "willow-2010-02-18-0.10" / "willow-2010-02-18-0.10.yaml").free
    up = willow_up(1024)
    assert up.shape == (1024, 1024)
    # nearest neighbour: the free share is kept, and every cell of the upscaled map is
    # the original cell it falls in
    assert abs(up.mean() - orig.mean()) < 0.01
    h, w = orig.shape
    rr, cc = np.mgrid[0:1024:37, 0:1024:41]
    src = orig[np.minimum((rr + 0.5) * h / 1024, h - 1).astype(int),
               np.minimum((cc + 0.5) * w / 1024, w - 1).astype(int)]
    assert (up[rr, cc] == src).mean() > 0.97
