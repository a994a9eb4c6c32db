"""Maps the project did not tune on, for ``bench scale`` (issue 15).

The solver's parameters were chosen on :mod:`fluidplan.gallery`'s families.
A speed figure measured only there may be tuned to them, so ``bench scale``
also runs on maps generated here, apart from the gallery, with their own
seed and parameters, and on a real map:

``clutter``
    Axis-aligned rectangles of random sides (2 to ``size / 20`` cells) dropped
    at random until 22% of the map is blocked: shelves, furniture, boxes.
    Unlike the gallery's forest (round trees on a lattice) they overlap into
    irregular blocks and dead ends.
``blobs``
    White noise smoothed by a Gaussian of ``size / 48`` cells and thresholded
    at its 35th percentile: smooth free-form obstacles, islands and bays.
``willow-up``
    The Willow Garage building (``benchmarks/rosmaps/willow-2010-02-18-0.10``,
    a real SLAM map, 566 x 608 cells at 0.1 m) upscaled to ``size`` x ``size``
    by nearest neighbour (each side scaled to ``size``: 3.4-3.6x at 2048², so
    the aspect changes by 7%).  It ships with a checkout, not a wheel; without
    it the map is skipped.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

__all__ = ["HELDOUT", "HELDOUT_SEED", "heldout_map", "WILLOW"]

#: The held-out maps' own seed (the gallery's benches use 1 and 12).
HELDOUT_SEED = 2027
WILLOW = "willow-2010-02-18-0.10"


def clutter(size: int, seed: int = HELDOUT_SEED, blocked: float = 0.22) -> np.ndarray:
    """Random rectangles until ``blocked`` of the map is covered (True = free)."""
    rng = np.random.default_rng(seed)
    free = np.ones((size, size), bool)
    hi = max(3, size // 20)
    target = blocked * size * size
    covered = 0
    while covered < target:
        batch = 64
        h = rng.integers(2, hi + 1, batch)
        w = rng.integers(2, hi + 1, batch)
        r = rng.integers(0, size, batch)
        c = rng.integers(0, size, batch)
        for i in range(batch):
            free[r[i]:r[i] + h[i], c[i]:c[i] + w[i]] = False
        covered = size * size - int(free.sum())
    return free


def blobs(size: int, seed: int = HELDOUT_SEED, blocked: float = 0.35) -> np.ndarray:
    """Smoothed white noise thresholded at its ``blocked`` quantile (True = free)."""
    rng = np.random.default_rng(seed)
    noise = ndimage.gaussian_filter(rng.standard_normal((size, size)), max(size / 48, 1.0),
                                    mode="wrap")
    return noise > np.quantile(noise, blocked)


def willow_up(size: int) -> np.ndarray | None:
    """The Willow Garage map upscaled to ``size`` x ``size`` (None without a checkout)."""
    from .robots import ROS_DIR, read_ros_map

    yaml_path = ROS_DIR / WILLOW / f"{WILLOW}.yaml"
    if not yaml_path.is_file():
        return None
    free = read_ros_map(yaml_path).free
    h, w = free.shape
    up = ndimage.zoom(free.astype(np.uint8), (size / h, size / w), order=0, grid_mode=True,
                      mode="grid-constant")
    return up[:size, :size] > 0


HELDOUT = {"clutter": clutter, "blobs": blobs, "willow-up": willow_up}


def heldout_map(name: str, size: int) -> np.ndarray | None:
    """The held-out map ``name`` at ``size`` x ``size`` (None when its data is absent)."""
    return HELDOUT[name](size)
