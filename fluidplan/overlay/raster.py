"""Cells to pixels: nearest and bilinear upsampling, gap filling, hatching, block means.

At ``k`` pixels per cell, cell ``(row, col)`` covers pixels
``[row k, (row + 1) k) x [col k, (col + 1) k)``; a value given at the cell
centres is interpolated to the pixel centres.  All vectorised with numpy.
"""

from __future__ import annotations

import numpy as np

__all__ = ["upsample", "interp_axis", "fill_nearest", "smooth_field", "hatch", "block_mean"]


def upsample(a: np.ndarray, k: int) -> np.ndarray:
    """``a`` with every cell repeated into a ``k x k`` block of pixels (``a`` itself at 1)."""
    if k == 1:
        return a
    return np.repeat(np.repeat(a, k, axis=0), k, axis=1)


def interp_axis(a: np.ndarray, k: int, axis: int) -> np.ndarray:
    """Linear interpolation from cell centres to the centres of ``k`` pixels per cell."""
    n = a.shape[axis]
    if n == 1:
        return np.repeat(a, k, axis=axis)
    u = (np.arange(n * k, dtype=np.float64) + 0.5) / k - 0.5
    i0 = np.clip(np.floor(u).astype(np.intp), 0, n - 2)
    f = np.clip(u - i0, 0.0, 1.0).astype(np.float32)
    shape = [1, 1]
    shape[axis] = n * k
    f = f.reshape(shape)
    return np.take(a, i0, axis=axis) * (1 - f) + np.take(a, i0 + 1, axis=axis) * f


def fill_nearest(t: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """``t`` with every unsolved cell given the value of its nearest solved cell."""
    if ok.all():
        return t
    from scipy import ndimage

    idx = ndimage.distance_transform_edt(~ok, return_distances=False, return_indices=True)
    return t[idx[0], idx[1]]


def smooth_field(t_cells: np.ndarray, ok: np.ndarray, k: int) -> np.ndarray:
    """``t`` at every pixel: bilinear between cell centres (float32)."""
    t = np.where(ok, t_cells, 0.0).astype(np.float32)
    if k == 1:
        return t  # one pixel per cell: nothing to interpolate, unsolved pixels are masked
    t = fill_nearest(t, ok)
    return interp_axis(interp_axis(t, k, 1), k, 0)


def hatch(shape: tuple[int, int], period: int) -> np.ndarray:
    """Diagonal stripes: True on every other band of ``period // 2`` pixels."""
    yy, xx = np.indices(shape)
    return ((xx + yy) // max(1, period // 2)) % 2 == 0


def block_mean(a: np.ndarray, weight: np.ndarray, k: int) -> np.ndarray:
    """The ``weight``-weighted mean of ``a`` over blocks of ``k x k`` cells (0 where no weight).

    The last blocks of a side that ``k`` does not divide are partial.
    """
    h, w = a.shape
    bh, bw = -(-h // k), -(-w // k)
    pa = np.zeros((bh * k, bw * k))
    pw = np.zeros((bh * k, bw * k))
    pa[:h, :w] = a * weight
    pw[:h, :w] = weight
    s = pa.reshape(bh, k, bw, k).sum(axis=(1, 3))
    n = pw.reshape(bh, k, bw, k).sum(axis=(1, 3))
    return s / np.maximum(n, 1)
