"""The colour map, the path colours and phi's colour scales (fluidplan.overlay.colour)."""

from __future__ import annotations

import numpy as np
import pytest

from fluidplan.errors import InputError
from fluidplan.io.traces import Trace
from fluidplan.overlay.colour import LUT, PALETTE, color_scale, colormap, path_color


def test_colormap_reads_the_256_entry_table():
    assert LUT.shape == (256, 3) and LUT.dtype == np.uint8
    assert not LUT.flags.writeable
    # viridis's ends: dark purple at 0, yellow at 1; NaN and out-of-range clip to the ends
    assert tuple(LUT[0]) == (0x44, 0x01, 0x54) and tuple(LUT[-1]) == (0xFD, 0xE7, 0x25)
    got = colormap(np.array([[0.0, 1.0], [np.nan, 2.0], [-1.0, 0.5]]))
    assert got.shape == (3, 2, 3)
    assert np.array_equal(got[:, 0], LUT[[0, 0, 0]]) and np.array_equal(got[1, 1], LUT[255])
    assert np.array_equal(got[0, 1], LUT[255]) and np.array_equal(got[2, 1], LUT[128])
    # monotone in lightness: the map reads from dark (the sink) to bright
    lum = LUT.astype(float) @ np.array([0.299, 0.587, 0.114])
    assert np.all(np.diff(lum) > -1.0) and lum[-1] - lum[0] > 150


def test_path_colours_come_from_the_palette_unless_given():
    x = np.zeros(2)
    assert [path_color(Trace("p", x, x), i) for i in range(12)] == [
        PALETTE[i % len(PALETTE)] for i in range(12)]
    assert path_color(Trace("q", x, x, color=(1.0, 2.0, 3.0)), 5) == (1, 2, 3)
    assert len(set(PALETTE)) == len(PALETTE)


def test_colour_scale_choice():
    rng = np.random.default_rng(0)
    even = rng.uniform(0, 10, 5000)
    assert color_scale(even).kind == "linear"
    decades = 10.0 ** rng.uniform(-4, 2, 5000)   # orders of magnitude
    assert color_scale(decades).kind == "log"
    clumps = np.concatenate([rng.normal(0, 1e-6, 2500), rng.normal(1, 1e-6, 2500)])
    assert color_scale(clumps).kind == "rank"
    with pytest.raises(InputError):
        color_scale(even, "cubic")


@pytest.mark.parametrize("kind", ["linear", "log", "rank"])
def test_colour_scales_are_monotone_and_invertible(kind):
    rng = np.random.default_rng(1)
    v = np.sort(10.0 ** rng.uniform(-3, 3, 2000))
    cs = color_scale(v, kind)
    t = cs(v)
    assert t[0] == 0.0 and t[-1] == 1.0
    assert np.all(np.diff(t) >= 0)
    back = cs.inverse(t)
    if kind == "rank":
        assert np.all(np.diff(back) >= 0)
    else:
        assert np.allclose(back, v, rtol=1e-9, atol=1e-9)


def test_rank_scale_gives_ties_one_colour():
    v = np.array([0.0, 1.0, 1.0, 1.0, 2.0])
    t = color_scale(v, "rank")(v)
    assert t[1] == t[2] == t[3]
    assert t[0] < t[1] < t[4]


def test_constant_phi_does_not_crash():
    cs = color_scale(np.full(10, 3.0))
    assert np.all(cs(np.full(3, 3.0)) == 0.5)
