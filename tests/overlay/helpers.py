"""Maps, potentials and pixel helpers shared by the overlay tests."""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.potential import Potential
from fluidplan.core.problem import Endpoint
from fluidplan.overlay import render_overlay
from tests.builders import solved_on


def solved(free, goal, **kw) -> Potential:
    """The point potential of ``free`` with one sink at ``goal = (x, y)`` (column, row)."""
    return solved_on(free, (goal[1], goal[0]), **kw).point


def room_with_a_block() -> Potential:
    """A 40 x 30 room (W != H, to catch transposition) with one block in the middle."""
    free = np.ones((30, 40), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[10:20, 15:22] = False
    return solved(free, (35, 24))


def ramp(h=12, w=40, *, wall=True) -> Potential:
    """A synthetic potential phi = col on an open room (flow toward -col)."""
    free = np.ones((h, w), dtype=bool)
    if wall:
        free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    phi = np.where(free, np.arange(w, dtype=np.float64)[None, :], np.nan)
    phi = phi - np.nanmin(phi)
    grid = OccupancyGrid.from_free(free)
    return Potential(phi=phi, grid=grid, frame=Frame.for_grid(grid),
                         sinks=(Endpoint(1.0, h // 2, -1.0),))


def draw(potential, paths=(), **kw):
    """The image of :func:`render_overlay`."""
    return render_overlay(potential, paths, **kw).image


def px(image) -> np.ndarray:
    return np.asarray(image.convert("RGB"))


def changed_cells(a, b, k) -> np.ndarray:
    """The cells (at ``k`` pixels per cell) where images ``a`` and ``b`` differ."""
    diff = np.any(px(a) != px(b), axis=2)
    h, w = diff.shape[0] // k, diff.shape[1] // k
    return diff[:h * k, :w * k].reshape(h, k, w, k).any(axis=(1, 3))


def polyline_cells(x, y, shape, step=0.1) -> np.ndarray:
    """Every cell the polyline ``(x, y)`` crosses (sampled every ``step`` cells)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    s = np.arange(0.0, arc[-1] + step, step)
    xs, ys = np.interp(s, arc, x), np.interp(s, arc, y)
    out = np.zeros(shape, dtype=bool)
    out[np.floor(ys + 0.5).astype(int), np.floor(xs + 0.5).astype(int)] = True
    return out


def dilate(mask, n=1) -> np.ndarray:
    return ndimage.binary_dilation(mask, structure=np.ones((3, 3), bool), iterations=n)
