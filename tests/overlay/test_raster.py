"""Cells to pixels (fluidplan.overlay.raster), on arrays small enough to work by hand."""

from __future__ import annotations

import numpy as np

from fluidplan.overlay.raster import (
    block_mean,
    fill_nearest,
    hatch,
    interp_axis,
    smooth_field,
    upsample,
)


def test_upsample_repeats_each_cell_into_a_block():
    a = np.array([[1, 2], [3, 4]])
    assert upsample(a, 1) is a
    assert upsample(a, 2).tolist() == [[1, 1, 2, 2], [1, 1, 2, 2], [3, 3, 4, 4], [3, 3, 4, 4]]
    rgb = np.arange(12, dtype=np.uint8).reshape(2, 2, 3)
    assert np.array_equal(upsample(rgb, 3)[4, 5], rgb[1, 1])  # pixel (4, 5) is in cell (1, 1)


def test_interp_axis_is_linear_between_cell_centres_and_flat_beyond():
    # pixel centres of 2 cells at 2 pixels per cell sit at -0.25, 0.25, 0.75, 1.25 cells
    got = interp_axis(np.array([[0.0, 1.0]]), 2, axis=1)
    assert np.allclose(got, [[0.0, 0.25, 0.75, 1.0]])
    col = interp_axis(np.array([[0.0], [4.0], [8.0]]), 4, axis=0)
    assert col.shape == (12, 1)
    assert np.allclose(col[:, 0], [0, 0, 0.5, 1.5, 2.5, 3.5, 4.5, 5.5, 6.5, 7.5, 8, 8])
    assert np.array_equal(interp_axis(np.array([[5.0]]), 3, axis=0), [[5.0], [5.0], [5.0]])


def test_fill_nearest_copies_the_closest_solved_cell():
    t = np.array([[1.0, 0.0, 0.0, 2.0]])
    ok = np.array([[True, False, False, True]])
    assert fill_nearest(t, ok).tolist() == [[1.0, 1.0, 2.0, 2.0]]
    everywhere = np.ones_like(ok)
    assert fill_nearest(t, everywhere) is t


def test_smooth_field_masks_at_one_pixel_and_interpolates_above():
    t = np.array([[0.0, 1.0], [np.nan, 1.0]])
    ok = np.isfinite(t)
    one = smooth_field(t, ok, 1)
    assert one.dtype == np.float32 and one.tolist() == [[0.0, 1.0], [0.0, 1.0]]
    two = smooth_field(t, ok, 2)
    assert two.dtype == np.float32 and two.shape == (4, 4)
    # the unsolved cell takes its nearest solved neighbour's value before interpolating
    assert np.allclose(two[0], [0.0, 0.25, 0.75, 1.0])
    assert np.isfinite(two).all()


def test_hatch_draws_diagonal_stripes():
    h = hatch((4, 6), 4)  # bands of 2 pixels across the diagonals
    assert h.tolist() == [[True, True, False, False, True, True],
                          [True, False, False, True, True, False],
                          [False, False, True, True, False, False],
                          [False, True, True, False, False, True]]
    # a period below 2 still makes bands of one pixel: a checkerboard
    checker = (np.add.outer(np.arange(3), np.arange(3)) % 2 == 0)
    assert np.array_equal(hatch((3, 3), 1), checker)
    assert np.array_equal(hatch((3, 3), 0), checker)


def test_block_mean_weights_and_keeps_partial_blocks():
    a = np.array([[1.0, 3.0, 5.0],
                  [7.0, 9.0, 11.0]])
    w = np.array([[1.0, 1.0, 0.0],
                  [0.0, 1.0, 1.0]])
    got = block_mean(a, w, 2)
    assert got.shape == (1, 2)
    assert np.allclose(got, [[(1 + 3 + 9) / 3, 11.0]])
    assert block_mean(a, np.zeros_like(w), 2).tolist() == [[0.0, 0.0]]
