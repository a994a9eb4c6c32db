"""Natural-looking maps: a forest of round trees, caves grown by a cellular automaton."""

from __future__ import annotations

import math

import numpy as np

from ._common import (
    _block_border,
    _check_int,
    _check_shape,
    keep_largest_region,
)


# -- 2. forest ----------------------------------------------------------------
def forest(
    height: int,
    width: int,
    density: float = 0.2,
    radius: tuple[float, float] = (2.0, 6.0),
    seed: int = 0,
) -> np.ndarray:
    """Random disc-shaped trees in an open field.

    Parameters
    ----------
    height, width : int
        Map shape in cells.
    density : float
        Expected fraction of the map covered by trees, in ``[0, 1)``.  Discs
        may overlap; the number of discs is chosen so that the *expected*
        covered fraction of a Boolean disc model is ``density``.
    radius : (float, float)
        Disc radii are uniform in ``[lo, hi]`` cells.
    seed : int
        Seed of ``np.random.default_rng``.

    Returns
    -------
    ndarray of bool, shape (height, width)

    Notes
    -----
    A cell is a tree if its centre lies in a disc.  Centres are uniform over
    the map.  One region by *keeping the largest 4-connected component*
    (clusters of trees can enclose small clearings).
    """
    height, width = _check_shape(height, width)
    lo, hi = (float(r) for r in radius)
    if not 0.0 < lo <= hi:
        raise ValueError(f"radius must be (lo, hi) with 0 < lo <= hi, got {radius!r}")
    if not 0.0 <= density < 1.0:
        raise ValueError(f"density must be in [0, 1), got {density!r}")
    rng = np.random.default_rng(seed)
    # Boolean model: covered fraction = 1 - exp(-intensity * E[disc area]).
    mean_area = math.pi * (lo * lo + lo * hi + hi * hi) / 3.0
    count = round(-math.log1p(-density) * height * width / mean_area)
    cy = rng.uniform(-0.5, height - 0.5, count)
    cx = rng.uniform(-0.5, width - 0.5, count)
    r = rng.uniform(lo, hi, count)
    trees = np.zeros((height, width), dtype=bool)
    _stamp_discs(trees, cy, cx, r)
    return keep_largest_region(_block_border(~trees))


def _stamp_discs(mask: np.ndarray, cy: np.ndarray, cx: np.ndarray, r: np.ndarray) -> None:
    """Set every cell whose centre lies in a disc, vectorised per box size."""
    half = np.ceil(r).astype(np.int64)
    for k in np.unique(half):
        pick = half == k
        offsets = np.arange(-k, k + 1)
        # Chunk so the (discs x box) index arrays stay around a few million cells.
        chunk = max(1, 4_000_000 // offsets.size**2)
        group = np.flatnonzero(pick)
        for s in range(0, group.size, chunk):
            sel = group[s:s + chunk]
            _stamp_chunk(mask, cy[sel], cx[sel], r[sel], offsets)


def _stamp_chunk(
    mask: np.ndarray, cy: np.ndarray, cx: np.ndarray, r: np.ndarray, offsets: np.ndarray
) -> None:
    """Stamp discs whose radii all fit the square box ``offsets x offsets``."""
    rows = np.rint(cy).astype(np.int64)[:, None, None] + offsets[None, :, None]
    cols = np.rint(cx).astype(np.int64)[:, None, None] + offsets[None, None, :]
    inside = (rows - cy[:, None, None]) ** 2 + (cols - cx[:, None, None]) ** 2
    inside = inside <= (r * r)[:, None, None]
    inside &= (rows >= 0) & (rows < mask.shape[0]) & (cols >= 0) & (cols < mask.shape[1])
    rows, cols = np.broadcast_arrays(rows, cols)
    mask[rows[inside], cols[inside]] = True


# -- 3. caves -----------------------------------------------------------------
def caves(
    height: int, width: int, fill: float = 0.45, steps: int = 5, seed: int = 0
) -> np.ndarray:
    """Cellular-automaton caves.

    Parameters
    ----------
    height, width : int
        Map shape in cells.
    fill : float
        Initial probability that a cell is rock.
    steps : int
        Smoothing steps of the 4-5 rule: a cell becomes rock when at least 5
        of the 9 cells of its 3x3 block (itself included) are rock.  Cells
        off the map count as rock, so the caves close off along the edges
        instead of running into the border.
    seed : int
        Seed of ``np.random.default_rng``.

    Returns
    -------
    ndarray of bool, shape (height, width)

    Notes
    -----
    One region by *keeping the largest 4-connected component*.
    """
    height, width = _check_shape(height, width)
    steps = _check_int("steps", steps, minimum=0)
    if not 0.0 <= fill <= 1.0:
        raise ValueError(f"fill must be in [0, 1], got {fill!r}")
    rng = np.random.default_rng(seed)
    rock = rng.random((height, width)) < fill
    for _ in range(steps):
        rock = _automaton_step(rock)
    return keep_largest_region(_block_border(~rock))


def _automaton_step(rock: np.ndarray) -> np.ndarray:
    """One 4-5 rule step, as a separable 3x3 box sum in uint8."""
    p = np.pad(rock, 1, constant_values=True).view(np.uint8)
    rows = p[:-2] + p[1:-1] + p[2:]
    total = rows[:, :-2] + rows[:, 1:-1] + rows[:, 2:]
    return total >= 5
