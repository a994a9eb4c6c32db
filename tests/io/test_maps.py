"""Map readers against what each format's own tools do.

Expected occupancy is never computed by calling the loader's own helpers:

* images: a plain-Python per-pixel rule written from ROS 1 ``map_server``
  (``image_loader.cpp``) and Nav2 ``map_io.cpp`` (``loadMapFromFile``), plus
  hand-written literal arrays;
* real ROS maps: the binary PGM (P5) parsed here byte by byte (no Pillow) and
  the map YAML parsed here by a few lines of string handling (no PyYAML);
* MovingAI: the ``.map`` text split here, and the ``.scen`` endpoints checked
  under ``x = column, y = row``.
"""

from __future__ import annotations

import math
import os
import random
import struct
import tempfile
import tracemalloc
import zlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from fluidplan.core.grid import Frame, cell_of
from fluidplan.errors import MapError
from fluidplan.io import maps
from fluidplan.io.maps import MAP_MODES, OccupancyOptions, load_map, map_kind

FIXTURES = Path(__file__).resolve().parent.parent / "fixtures"
ROSMAPS = FIXTURES / "rosmaps"
MOVINGAI = FIXTURES / "movingai"
REPO = Path(__file__).resolve().parents[2]

F, O, U = 0, 1, 2  # FREE, OCCUPIED, UNKNOWN as the grid stores them


# -- the independent per-pixel rule -----------------------------------------------------

def ros_cell(channels, alpha=None, *, top=255, negate=False, occupied_thresh=0.65,
             free_thresh=0.196, mode="trinary"):
    """One pixel -> F/O/U, written from map_server's source (see maps.py for choices).

    ``avg = sum / n`` over the colour channels (ROS 1: ``color_sum / (double)
    n_channels``); ``occ = (top - avg) / top`` (ROS 1: ``(255 - color_avg) /
    255.0``), or ``avg / top`` with negate; occupied if ``occ > occupied_thresh``,
    else free if ``occ < free_thresh``, else unknown.  Scale: in-between is a cost,
    traversable.  Raw (Nav2): ``round(avg * 255 / top)`` percent, > 100 unknown.
    Not fully opaque: unknown (Nav2's scale rule, applied in every mode).
    """
    if alpha is not None and alpha < top:
        return U
    avg = sum(channels) / len(channels)
    if mode == "raw":
        value = math.floor(avg * 255 / top + 0.5)
        if value > 100:
            return U
        occ = value / 100
        if occ > occupied_thresh:
            return O
        return F if occ < free_thresh else U
    occ = avg / top if negate else (top - avg) / top
    if occ > occupied_thresh:
        return O
    if mode == "scale":
        return F
    return F if occ < free_thresh else U


def expected_grey(values, top=255, **kw):
    return np.array([[ros_cell([v], top=top, **kw) for v in row] for row in values],
                    dtype=np.uint8)


def write_pgm(path: Path, values, maxval=255, comment=None) -> Path:
    a = np.asarray(values)
    head = b"P5\n" + (b"# " + comment + b"\n" if comment else b"")
    head += f"{a.shape[1]} {a.shape[0]}\n{maxval}\n".encode()
    data = a.astype(">u2" if maxval > 255 else np.uint8).tobytes()
    path.write_bytes(head + data)
    return path


def write_ros_yaml(path: Path, image: str, **keys) -> Path:
    lines = [f"image: {image}", "resolution: 0.05", "origin: [0.0, 0.0, 0.0]",
             "negate: 0", "occupied_thresh: 0.65", "free_thresh: 0.196"]
    for k, v in keys.items():
        lines = [ln for ln in lines if not ln.startswith(k + ":")]
        if v is not None:
            lines.append(f"{k}: {v}")
    path.write_text("\n".join(lines) + "\n")
    return path


def state_of(path, **kw):
    return np.asarray(load_map(path, **kw).grid.state)


# -- images, mode by mode ------------------------------------------------------------

GREYS = [[0, 1, 89, 90, 165, 166], [204, 205, 206, 250, 254, 255]]


def test_l_mode_png_and_pgm_by_hand(tmp_path):
    # occ = (255 - v) / 255: occupied iff v <= 89 (occ > 0.65), free iff v >= 206.
    hand = np.array([[O, O, O, U, U, U], [U, U, F, F, F, F]], dtype=np.uint8)
    assert np.array_equal(expected_grey(GREYS), hand)
    Image.fromarray(np.array(GREYS, np.uint8), "L").save(tmp_path / "m.png")
    write_pgm(tmp_path / "m.pgm", GREYS)
    assert np.array_equal(state_of(tmp_path / "m.png"), hand)
    assert np.array_equal(state_of(tmp_path / "m.pgm"), hand)
    # 205 (the grey of ROS "unknown") is p = 50/255 = 0.19608 > 0.196: unknown.
    assert state_of(tmp_path / "m.pgm")[1, 1] == U


def test_negate_reads_white_as_occupied(tmp_path):
    vals = [[0, 49, 50, 165, 166, 255]]
    # p = v / 255: 49 -> 0.192 free, 50 -> 0.196078 unknown, 166 -> 0.651 occupied.
    hand = np.array([[F, F, U, U, O, O]], dtype=np.uint8)
    assert np.array_equal(expected_grey(vals, negate=True), hand)
    Image.fromarray(np.array(vals, np.uint8), "L").save(tmp_path / "m.png")
    opts = OccupancyOptions(negate=True)
    assert np.array_equal(state_of(tmp_path / "m.png", options=opts), hand)


def test_mode_1_bilevel(tmp_path):
    img = Image.new("1", (3, 2), 1)
    img.putpixel((1, 0), 0)
    img.putpixel((2, 1), 0)
    img.save(tmp_path / "m.png")
    img.save(tmp_path / "m.pbm")
    hand = np.array([[F, O, F], [F, F, O]], dtype=np.uint8)
    assert np.array_equal(state_of(tmp_path / "m.png"), hand)
    assert np.array_equal(state_of(tmp_path / "m.pbm"), hand)


def test_mode_p_palette_colours_and_transparency(tmp_path):
    palette = [0, 0, 0, 255, 255, 255, 255, 0, 0, 255, 255, 0, 250, 250, 200, 128, 128, 128]
    idx = np.array([[0, 1, 2], [3, 4, 5]], np.uint8)
    img = Image.fromarray(idx, "P")
    img.putpalette(palette)
    img.save(tmp_path / "m.png")
    colours = [palette[3 * i:3 * i + 3] for i in range(6)]
    exp = np.array([[ros_cell(colours[i]) for i in row] for row in idx], np.uint8)
    # black O; white F; red avg 85 -> occ 0.667 O; yellow avg 170 -> 0.333 U;
    # cream avg 233.3 -> 0.085 F; grey 128 -> 0.498 U.
    hand = np.array([[O, F, O], [U, F, U]], np.uint8)
    assert np.array_equal(exp, hand)
    assert np.array_equal(state_of(tmp_path / "m.png"), hand)
    # One transparent palette entry (the cream one): those pixels become unknown.
    img.save(tmp_path / "t.png", transparency=4)
    assert Image.open(tmp_path / "t.png").info.get("transparency") == 4
    hand_t = hand.copy()
    hand_t[1, 1] = U
    assert np.array_equal(state_of(tmp_path / "t.png"), hand_t)
    # Per-entry alpha (tRNS with several values): entry 1 half transparent -> unknown.
    img.save(tmp_path / "a.png", transparency=bytes([255, 128, 255, 255, 255, 255]))
    hand_a = hand.copy()
    hand_a[0, 1] = U
    assert np.array_equal(state_of(tmp_path / "a.png"), hand_a)


def test_mode_la_alpha_is_transparency_only(tmp_path):
    px = [[(0, 255), (0, 0), (255, 128)], [(255, 255), (255, 254), (210, 255)]]
    Image.fromarray(np.array(px, np.uint8), "LA").save(tmp_path / "m.png")
    assert Image.open(tmp_path / "m.png").mode == "LA"
    exp = np.array([[ros_cell([g], a) for g, a in row] for row in px], np.uint8)
    hand = np.array([[O, U, U], [F, U, F]], np.uint8)
    assert np.array_equal(exp, hand)
    assert np.array_equal(state_of(tmp_path / "m.png"), hand)


def test_mode_rgb_averages_channels(tmp_path):
    px = [[(255, 255, 255), (0, 0, 0), (255, 0, 0)],
          [(255, 255, 0), (250, 250, 200), (80, 80, 80)]]
    Image.fromarray(np.array(px, np.uint8), "RGB").save(tmp_path / "m.png")
    exp = np.array([[ros_cell(c) for c in row] for row in px], np.uint8)
    hand = np.array([[F, O, O], [U, F, O]], np.uint8)
    assert np.array_equal(exp, hand)
    assert np.array_equal(state_of(tmp_path / "m.png"), hand)
    Image.fromarray(np.array(px, np.uint8), "RGB").save(tmp_path / "m.bmp")
    assert np.array_equal(state_of(tmp_path / "m.bmp"), hand)


def test_colour_key_transparency_rgb_and_l(tmp_path):
    px = np.array([[(255, 255, 255), (10, 20, 30), (0, 0, 0)]], np.uint8)
    Image.fromarray(px, "RGB").save(tmp_path / "rgb.png", transparency=(10, 20, 30))
    assert np.array_equal(state_of(tmp_path / "rgb.png"), [[F, U, O]])
    grey = np.array([[255, 0, 128, 0]], np.uint8)
    Image.fromarray(grey, "L").save(tmp_path / "l.png", transparency=0)
    assert Image.open(tmp_path / "l.png").info.get("transparency") == 0
    assert np.array_equal(state_of(tmp_path / "l.png"), [[F, U, U, U]])


def test_mode_rgba_transparent_is_unknown_alpha_not_averaged(tmp_path):
    px = [[(80, 80, 80, 255), (0, 0, 0, 0), (255, 255, 255, 254)],
          [(255, 255, 255, 255), (0, 0, 0, 255), (255, 255, 255, 0)]]
    Image.fromarray(np.array(px, np.uint8), "RGBA").save(tmp_path / "m.png")
    exp = np.array([[ros_cell(c[:3], c[3]) for c in row] for row in px], np.uint8)
    hand = np.array([[O, U, U], [F, O, U]], np.uint8)
    assert np.array_equal(exp, hand)
    assert np.array_equal(state_of(tmp_path / "m.png"), hand)
    # The deliberate difference: ROS 1 and Nav2 trinary average alpha in, so the
    # opaque dark grey (80, 80, 80, 255) would be (255 - 123.75) / 255 = 0.515: unknown.
    ros_avg = (80 * 3 + 255) / 4
    assert 0.196 <= (255 - ros_avg) / 255 <= 0.65
    assert ros_cell([80, 80, 80]) == O


def test_16_bit_png_pgm_and_tiff_use_the_full_range(tmp_path):
    vals = [[0, 22937, 22938, 52690], [52691, 65535, 200, 255]]
    # occ = (65535 - v) / 65535 > 0.65 iff v <= 22937; < 0.196 iff v >= 52691.
    hand = np.array([[O, O, U, U], [F, F, O, O]], np.uint8)
    assert np.array_equal(expected_grey(vals, top=65535), hand)
    Image.fromarray(np.array(vals, np.uint16)).save(tmp_path / "m.png")
    Image.fromarray(np.array(vals, np.uint16)).save(tmp_path / "m.tif")
    write_pgm(tmp_path / "m.pgm", vals, maxval=65535)
    assert Image.open(tmp_path / "m.pgm").mode == "I"
    assert Image.open(tmp_path / "m.png").mode in ("I;16", "I")
    for name in ("m.png", "m.tif", "m.pgm"):
        # A dark 16-bit pixel (200, 255) stays dark: never rescaled as if 8-bit.
        assert np.array_equal(state_of(tmp_path / name), hand), name


def test_pgm_with_other_maxval_reads_v_over_maxval(tmp_path):
    # Nav2/ImageMagick: shade = v / maxval.  Pillow rescales to 8 bits on decoding
    # (35 -> round(89.25) = 89, p = 0.651: occupied); we undo that: p = 0.65, unknown.
    vals = [[0, 34, 35, 80, 81, 100]]
    hand = np.array([[O, O, U, U, F, F]], np.uint8)
    assert np.array_equal(expected_grey(vals, top=100), hand)
    write_pgm(tmp_path / "m.pgm", vals, maxval=100)
    assert np.array_equal(state_of(tmp_path / "m.pgm"), hand)
    (tmp_path / "p2.pgm").write_bytes(b"P2\n# plain\n6 1\n100\n0 34 35 80 81 100\n")
    assert np.array_equal(state_of(tmp_path / "p2.pgm"), hand)
    (tmp_path / "c.ppm").write_bytes(b"P6\n2 1\n100\n" + bytes([35, 35, 35, 100, 90, 95]))
    assert np.array_equal(state_of(tmp_path / "c.ppm"), [[U, F]])
    vals16 = [[0, 349, 350, 1000]]  # maxval 1000: p = 0.651 O, 0.65 U, 0 F
    write_pgm(tmp_path / "w.pgm", vals16, maxval=1000)
    assert np.array_equal(state_of(tmp_path / "w.pgm"), [[O, O, U, F]])


def test_mode_i_out_of_16_bit_range_is_refused(tmp_path):
    Image.fromarray(np.array([[0, 70000]], np.int32)).save(tmp_path / "m.tif")
    assert Image.open(tmp_path / "m.tif").mode == "I"
    with pytest.raises(MapError, match="m.tif.*8- or 16-bit"):
        load_map(tmp_path / "m.tif")


def test_mode_f_holds_shades_in_unit_interval(tmp_path):
    vals = [[0.0, 0.3, 0.5, 0.9, 1.0]]
    Image.fromarray(np.array(vals, np.float32)).save(tmp_path / "m.tif")
    assert Image.open(tmp_path / "m.tif").mode == "F"
    # occ = 1 - shade: 1 O, 0.7 O, 0.5 U, 0.1 F, 0 F
    assert np.array_equal(state_of(tmp_path / "m.tif"), [[O, O, U, F, F]])
    Image.fromarray(np.array([[0.0, 255.0]], np.float32)).save(tmp_path / "big.tif")
    with pytest.raises(MapError, match=r"big.tif.*\[0, 1\]"):
        load_map(tmp_path / "big.tif")
    Image.fromarray(np.array([[1.0, np.nan]], np.float32)).save(tmp_path / "nan.tif")
    with pytest.raises(MapError, match="nan.tif.*NaN"):
        load_map(tmp_path / "nan.tif")


def test_every_mode_of_the_same_picture_loads_the_same(tmp_path):
    rng = np.random.default_rng(7)
    grey = rng.integers(0, 256, size=(9, 11), dtype=np.uint8)
    grey[0, 0] = 255
    expected = expected_grey(grey.tolist())
    files = {}
    base = Image.fromarray(grey, "L")
    files["L.png"] = base
    files["RGB.png"] = base.convert("RGB")
    files["RGBA.png"] = base.convert("RGBA")
    files["LA.png"] = base.convert("LA")
    files["P.png"] = base.convert("RGB").quantize(256, method=Image.Quantize.MAXCOVERAGE)
    files["L.tif"] = base
    files["L.gif"] = base
    files["I16.png"] = Image.fromarray(grey.astype(np.uint16) * 257)
    for name, img in files.items():
        img.save(tmp_path / name)
    write_pgm(tmp_path / "L.pgm", grey)
    for name in [*files, "L.pgm"]:
        if name == "P.png":
            pal = np.asarray(Image.open(tmp_path / name).convert("L"))
            exp = expected_grey(pal.tolist())
        else:
            exp = expected
        assert np.array_equal(state_of(tmp_path / name), exp), name


def test_scale_mode_in_between_is_traversable(tmp_path):
    vals = [[0, 89, 100, 205, 255]]
    Image.fromarray(np.array(vals, np.uint8), "L").save(tmp_path / "m.png")
    hand = np.array([[O, O, F, F, F]], np.uint8)
    assert np.array_equal(expected_grey(vals, mode="scale"), hand)
    assert np.array_equal(state_of(tmp_path / "m.png", options=OccupancyOptions(mode="scale")),
                          hand)
    # Nav2 scale: a pixel that is not opaque is unknown.
    px = np.array([[(100, 100, 100, 255), (100, 100, 100, 200), (255, 255, 255, 255)]],
                  np.uint8)
    Image.fromarray(px, "RGBA").save(tmp_path / "a.png")
    got = state_of(tmp_path / "a.png", options=OccupancyOptions(mode="scale"))
    assert np.array_equal(got, [[F, U, F]])


def test_raw_mode_values_are_percent_and_negate_does_not_apply(tmp_path):
    vals = [[0, 19, 20, 65, 66, 100, 101, 255]]
    # p = v / 100: 19 -> F (0.19 < 0.196), 20 U, 65 U (not > 0.65), 66 O, 100 O,
    # 101 and 255 are not percentages: unknown.
    hand = np.array([[F, F, U, U, O, O, U, U]], np.uint8)
    assert np.array_equal(expected_grey(vals, mode="raw"), hand)
    Image.fromarray(np.array(vals, np.uint8), "L").save(tmp_path / "m.png")
    for negate in (False, True):
        opts = OccupancyOptions(mode="raw", negate=negate)
        assert np.array_equal(state_of(tmp_path / "m.png", options=opts), hand)
    px = [[(10, 20, 30), (0, 0, 1), (1, 1, 0), (100, 100, 101)]]
    Image.fromarray(np.array(px, np.uint8), "RGB").save(tmp_path / "c.png")
    exp = np.array([[ros_cell(c, mode="raw") for c in px[0]]], np.uint8)
    assert np.array_equal(exp, [[U, F, F, O]])
    assert np.array_equal(state_of(tmp_path / "c.png", options=OccupancyOptions(mode="raw")),
                          exp)


def test_pixel_exactly_on_a_threshold_is_decided_as_ros1_does(tmp_path):
    # free_thresh 0.2 and v = 204: p = 51/255 = 0.2 exactly.  ROS 1 computes
    # (255 - 204) / 255.0 == 0.2, not < 0.2: unknown.  Nav2 computes
    # 1.0 - 204/255.0 = 0.19999999999999996 < 0.2: free.  We follow ROS 1 (exact).
    assert (255 - 204) / 255.0 == 0.2
    assert 1.0 - 204 / 255.0 < 0.2
    Image.fromarray(np.array([[204, 255]], np.uint8), "L").save(tmp_path / "m.png")
    opts = OccupancyOptions(free_thresh=0.2)
    assert np.array_equal(state_of(tmp_path / "m.png", options=opts), [[U, F]])


def test_options_for_a_plain_image_are_validated(tmp_path):
    Image.fromarray(np.array([[255, 0]], np.uint8), "L").save(tmp_path / "m.png")
    with pytest.raises(MapError, match="occupancy.free_thresh: free_thresh must not exceed"):
        load_map(tmp_path / "m.png", options=OccupancyOptions(free_thresh=0.9))
    with pytest.raises(MapError, match="occupancy.mode: must be one of"):
        load_map(tmp_path / "m.png", overrides={"mode": "quaternary"})


def test_unknown_is_an_obstacle_by_default(tmp_path):
    Image.fromarray(np.array([[255, 128, 0]], np.uint8), "L").save(tmp_path / "m.png")
    grid = load_map(tmp_path / "m.png").grid
    assert grid.unknown_is_free is False
    assert grid.free.tolist() == [[True, False, False]]
    grid = load_map(tmp_path / "m.png", overrides={"unknown_is_free": True}).grid
    assert grid.free.tolist() == [[True, True, False]]


# -- real ROS maps, against an independent PGM/YAML reading ----------------------------

def parse_p5(path: Path) -> np.ndarray:
    """Binary PGM by hand: magic, width, height, maxval (comments allowed), bytes."""
    data = path.read_bytes()
    assert data[:2] == b"P5"
    pos, fields = 2, []
    while len(fields) < 3:
        c = data[pos:pos + 1]
        if c == b"#":
            pos = data.index(b"\n", pos) + 1
        elif c.isspace():
            pos += 1
        else:
            end = pos
            while not data[end:end + 1].isspace():
                end += 1
            fields.append(int(data[pos:end]))
            pos = end
    pos += 1  # exactly one whitespace byte after maxval
    width, height, maxval = fields
    assert maxval == 255
    body = data[pos:pos + width * height]
    assert len(body) == width * height
    return np.frombuffer(body, dtype=np.uint8).reshape(height, width)


def parse_ros_yaml(path: Path) -> dict:
    """The flat ``key: value`` map YAML by hand."""
    out = {}
    for line in path.read_text().splitlines():
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        key, _, value = line.partition(":")
        value = value.strip()
        if value.startswith("["):
            out[key.strip()] = [float(v) for v in value.strip("[]").split(",")]
        else:
            try:
                out[key.strip()] = float(value)
            except ValueError:
                out[key.strip()] = value
    return out


ROS_FIXTURES = {
    # name: (width, height, free, occupied, unknown) as the fixture READMEs state them
    "tb3_sandbox": (384, 384, 7903, 870, 138683),
    "depot": (604, 307, 179481, 5947, 0),
    "willow-2010-02-18-0.10": (566, 608, 109207, 544, 234377),
    "willow-full": (584, 526, 134715, 6961, 165508),
}


@pytest.mark.parametrize("name", sorted(ROS_FIXTURES))
def test_real_ros_map_matches_independent_reading(name):
    yaml_path = ROSMAPS / name / f"{name}.yaml"
    meta = parse_ros_yaml(yaml_path)
    pixels = parse_p5(yaml_path.parent / meta["image"])
    ot, ft = meta["occupied_thresh"], meta["free_thresh"]
    negate = bool(meta["negate"])
    assert meta.get("mode", "trinary") == "trinary"
    expected = np.full(pixels.shape, U, np.uint8)
    for v in np.unique(pixels):  # the rule per grey value, in plain Python floats
        expected[pixels == v] = ros_cell([int(v)], negate=negate, occupied_thresh=ot,
                                         free_thresh=ft)
    loaded = load_map(yaml_path)
    assert loaded.kind == "ros" and loaded.default_frame == "world"
    assert np.array_equal(loaded.grid.state, expected)
    w, h, n_free, n_occ, n_unk = ROS_FIXTURES[name]
    assert loaded.grid.shape == (h, w)
    counts = [int((loaded.grid.state == k).sum()) for k in (F, O, U)]
    assert counts == [n_free, n_occ, n_unk]
    assert loaded.grid.resolution == meta["resolution"]
    assert loaded.grid.origin == tuple(meta["origin"])
    assert not loaded.grid.unknown_is_free
    assert int(loaded.grid.free.sum()) == n_free


@pytest.mark.parametrize("name", ["willow-2010-02-18-0.10", "willow-full"])
def test_willow_grey_walls_are_blocked(name):
    yaml_path = ROSMAPS / name / f"{name}.yaml"
    pixels = parse_p5(yaml_path.parent / f"{name}.pgm")
    grid = load_map(yaml_path).grid
    free_px = pixels >= 206  # p < 0.196
    black_px = pixels <= 89  # p > 0.65
    mid_grey = (pixels >= 90) & (pixels <= 204)  # between the thresholds: unknown
    pad = np.pad(free_px, 1)
    touches_free = pad[:-2, 1:-1] | pad[2:, 1:-1] | pad[1:-1, :-2] | pad[1:-1, 2:]
    boundary = touches_free & ~free_px  # what keeps the free space in
    grey_walls = boundary & mid_grey
    black_walls = boundary & black_px
    # Most of the wall around the free space is mid-grey, not black...
    assert grey_walls.sum() > 2 * black_walls.sum()
    assert grey_walls.sum() > 4000
    # ...and every bit of it is blocked: unknown, read as an obstacle.
    assert (grid.state[grey_walls] == U).all()
    assert not grid.free[boundary].any()
    assert grid.free.sum() == free_px.sum()
    # With unknown counted as free the grey walls open up: the danger is real.
    open_grid = load_map(yaml_path, overrides={"unknown_is_free": True}).grid
    assert open_grid.free[grey_walls].all()


def test_depot_grey_is_free_under_its_own_free_thresh():
    pixels = parse_p5(ROSMAPS / "depot" / "depot.pgm")
    grid = load_map(ROSMAPS / "depot" / "depot.yaml").grid
    assert set(np.unique(pixels).tolist()) == {0, 205, 254}
    assert (grid.state[pixels == 205] == F).all()  # p = 0.196 < free_thresh 0.25


def test_scenario_overrides_apply_on_top_of_the_ros_yaml():
    tb3 = ROSMAPS / "tb3_sandbox" / "tb3_sandbox.yaml"
    pixels = parse_p5(tb3.parent / "tb3_sandbox.pgm")
    grid = load_map(tb3, overrides={"free_thresh": 0.25}).grid
    assert (grid.state[pixels == 205] == F).all()
    with pytest.raises(MapError, match="tb3_sandbox.yaml:6: free_thresh"):
        load_map(tb3, overrides={"free_thresh": 0.9})


def test_world_frame_of_real_maps_by_hand():
    tb3 = load_map(ROSMAPS / "tb3_sandbox" / "tb3_sandbox.yaml").grid
    fr = Frame.for_grid(tb3, "world")
    # origin (-10, -10), 0.05 m, 384 rows: bottom-left cell centre is half a cell in.
    cases = {(0, 383): (-9.975, -9.975), (0, 0): (-9.975, 9.175),
             (383, 0): (9.175, 9.175), (383, 383): (9.175, -9.975),
             (200, 100): (-10 + 200.5 * 0.05, -10 + (383 - 100 + 0.5) * 0.05)}
    for (col, row), (x, y) in cases.items():
        gx, gy = fr.from_grid(col, row)
        assert gx == pytest.approx(x, abs=1e-12) and gy == pytest.approx(y, abs=1e-12)
        c2, r2 = fr.to_grid(x, y)
        assert c2 == pytest.approx(col, abs=1e-9) and r2 == pytest.approx(row, abs=1e-9)
    # The origin is the lower-left corner of the lower-left pixel.
    c, r = fr.to_grid(-10.0, -10.0)
    assert (float(c), float(r)) == pytest.approx((-0.5, 383.5))
    willow = load_map(ROSMAPS / "willow-2010-02-18-0.10" / "willow-2010-02-18-0.10.yaml").grid
    fw = Frame.for_grid(willow, "world")
    assert tuple(map(float, fw.from_grid(0, 607))) == pytest.approx((0.05, 0.05))
    assert tuple(map(float, fw.from_grid(565, 0))) == pytest.approx((56.55, 60.75))
    # A world point 0.09 m right, 0.01 m up of the origin lies in the bottom-left cell.
    assert cell_of(*fw.to_grid(0.09, 0.01)) == (607, 0)
    assert cell_of(*fw.to_grid(56.59, 60.79)) == (0, 565)


def test_world_frame_with_yaw(tmp_path):
    Image.fromarray(np.array([[255, 255], [255, 255], [0, 255]], np.uint8), "L").save(
        tmp_path / "m.png")
    y = write_ros_yaml(tmp_path / "m.yaml", "m.png", resolution=2.0,
                       origin=f"[1.0, 2.0, {math.pi / 2!r}]")
    grid = load_map(y).grid
    assert grid.origin == (1.0, 2.0, math.pi / 2)
    fr = Frame.for_grid(grid, "world")
    # Bottom-left cell (row 2, col 0): local (1, 1) m, turned 90 degrees: (-1, 1).
    x, y_ = fr.from_grid(0, 2)
    assert (float(x), float(y_)) == pytest.approx((0.0, 3.0))
    # Top-right cell (row 0, col 1): local (3, 5) m -> (-5, 3).
    x, y_ = fr.from_grid(1, 0)
    assert (float(x), float(y_)) == pytest.approx((-4.0, 5.0))
    assert cell_of(*fr.to_grid(-4.0, 5.0)) == (0, 1)


def test_world_frame_round_trips_on_every_real_map():
    rnd = random.Random(3)
    for name in ROS_FIXTURES:
        grid = load_map(ROSMAPS / name / f"{name}.yaml").grid
        fr = Frame.for_grid(grid, "world")
        h, w = grid.shape
        res, (ox, oy, _) = grid.resolution, grid.origin
        for _ in range(50):
            col, row = rnd.randrange(w), rnd.randrange(h)
            x, y = fr.from_grid(col, row)
            assert float(x) == pytest.approx(ox + (col + 0.5) * res)
            assert float(y) == pytest.approx(oy + (h - 1 - row + 0.5) * res)
            assert cell_of(*fr.to_grid(x, y)) == (row, col)


def test_bundled_ros_example_is_the_fixture():
    bundled = REPO / "maps" / "ros" / "tb3_sandbox.yaml"
    a = load_map(bundled).grid
    b = load_map(ROSMAPS / "tb3_sandbox" / "tb3_sandbox.yaml").grid
    assert np.array_equal(a.state, b.state) and a.origin == b.origin
    assert (REPO / "maps" / "ros" / "README.md").is_file()


def test_ros_yaml_yaml_cpp_scalars(tmp_path):
    Image.fromarray(np.array([[255, 0]], np.uint8), "L").save(tmp_path / "m.png")
    # PyYAML reads 5e-2 as a string (YAML 1.1); yaml-cpp's as<double> reads a number.
    y = write_ros_yaml(tmp_path / "m.yaml", "m.png", resolution="5e-2",
                       origin='["1.5", 2, 0]', negate='"0"', mode=None)
    grid = load_map(y).grid
    assert grid.resolution == 0.05 and grid.origin == (1.5, 2.0, 0.0)
    assert grid.state.tolist() == [[F, O]]
    # negate and the thresholds may be missing (map_server's command-line defaults).
    y = tmp_path / "min.yaml"
    y.write_text("image: m.png\nresolution: 0.1\norigin: [0, 0, 0]\n")
    loaded = load_map(y)
    assert loaded.options == OccupancyOptions()
    # An absolute image path is used as is; extra keys are ignored as ROS ignores them.
    y.write_text(f"image: {tmp_path / 'm.png'}\nresolution: 0.1\norigin: [0, 0, 0]\n"
                 "elevation_image: x.pgm\n")
    assert load_map(y).image_path == tmp_path / "m.png"
    # negate: 1 (or true) flips the reading: white occupied, black free.
    for value in ("1", "true"):
        y = write_ros_yaml(tmp_path / "n.yaml", "m.png", negate=value)
        assert load_map(y).grid.state.tolist() == [[O, F]]


# -- MovingAI --------------------------------------------------------------------------

MOVINGAI_FIXTURES = ["arena", "den312d", "Berlin_0_256", "ht_chantry", "den520d"]


def parse_movingai(path: Path):
    text = path.read_bytes().decode("ascii")
    lines = text.splitlines()
    assert lines[0].split() == ["type", "octile"]
    height = int(lines[1].split()[1])
    width = int(lines[2].split()[1])
    assert lines[1].split()[0] == "height" and lines[2].split()[0] == "width"
    assert lines[3].strip() == "map"
    rows = lines[4:4 + height]
    assert len(rows) == height and all(len(r) == width for r in rows)
    return height, width, rows


@pytest.mark.parametrize("name", MOVINGAI_FIXTURES)
def test_movingai_fixture_matches_independent_reading(name):
    path = MOVINGAI / f"{name}.map"
    h, w, rows = parse_movingai(path)
    expected = np.array([[F if ch in ".GS" else O for ch in row] for row in rows], np.uint8)
    loaded = load_map(path)
    assert loaded.kind == "movingai" and loaded.default_frame == "grid"
    assert loaded.grid.shape == (h, w)
    assert np.array_equal(loaded.grid.state, expected)
    assert loaded.grid.resolution is None


def test_berlin_is_crlf_and_still_256_wide():
    raw = (MOVINGAI / "Berlin_0_256.map").read_bytes()
    assert raw.count(b"\r\n") >= 255 + 4 and raw.count(b"\n") == raw.count(b"\r\n")
    assert load_map(MOVINGAI / "Berlin_0_256.map").grid.shape == (256, 256)


def read_scen(path: Path):
    lines = path.read_text().splitlines()
    assert lines[0].split()[0] == "version"
    out = []
    for line in lines[1:]:
        if not line.strip():
            continue
        f = line.split()
        assert len(f) == 9
        out.append((int(f[2]), int(f[3]), int(f[4]), int(f[5]), int(f[6]), int(f[7]),
                    float(f[8])))
    return out


@pytest.mark.parametrize("name", MOVINGAI_FIXTURES)
def test_scenario_endpoints_are_passable_with_x_column_y_row(name):
    grid = load_map(MOVINGAI / f"{name}.map").grid
    h, w = grid.shape
    problems = read_scen(MOVINGAI / f"{name}.map.scen")
    assert len(problems) >= 100
    swapped_bad = 0
    for mw, mh, sx, sy, gx, gy, length in problems:
        assert (mw, mh) == (w, h)
        assert grid.free[sy, sx] and grid.free[gy, gx]
        assert length >= max(abs(sx - gx), abs(sy - gy)) - 1e-6  # octile >= Chebyshev
        for x, y in ((sx, sy), (gx, gy)):
            if not (0 <= x < h and 0 <= y < w) or not grid.free[x, y]:
                swapped_bad += 1
    if name != "arena":
        # Reading the endpoints as (row, col) instead lands on walls: the test can tell.
        assert swapped_bad > 0


def test_movingai_symbols_and_line_endings(tmp_path):
    body = [".GS@OTW", "x.....#", "......."]
    hand = np.array([[F, F, F, O, O, O, O], [O, F, F, F, F, F, O], [F] * 7], np.uint8)
    for eol in ("\n", "\r\n", "\r"):
        for trailing in (True, False):
            text = eol.join(["type octile", "height 3", "width 7", "map", *body])
            p = tmp_path / f"m{len(eol)}{trailing}.map"
            p.write_bytes((text + (eol if trailing else "")).encode())
            assert np.array_equal(state_of(p), hand), (eol, trailing)


def movingai_text(h, w, rows=None, head=None):
    rows = rows if rows is not None else ["." * w] * h
    head = head if head is not None else f"type octile\nheight {h}\nwidth {w}\nmap\n"
    return head + "".join(r + "\n" for r in rows)


@pytest.mark.parametrize("text, pattern", [
    (movingai_text(3, 4, ["....", "...."]), r"3 rows of 4 cells .*holds only 10 bytes"),
    (movingai_text(3, 2, ["..", "..", "", ""]), r"m.map:7: header says height 3 but .* 2 rows"),
    (movingai_text(2, 4, ["....", "....", "...."]), r"height 2 but the map has 3 rows"),
    (movingai_text(3, 4, ["....", "...", "...."]), r"m.map:6: map row 1 has 3 cells.*width 4"),
    (movingai_text(2, 4, ["....", "....."]), r"m.map:6: map row 1 has 5 cells"),
    (movingai_text(1, 2, ["..", ".."]), "height 1 but the map has 2 rows"),
    ("type octile\nheight two\nwidth 4\nmap\n....\n", "height is not an integer"),
    ("type octile\nheight 0\nwidth 4\nmap\n", "height must be positive"),
    ("type octile\nheight -3\nwidth 4\nmap\n....\n", "height must be positive"),
    ("type octile\nheight 1\nmap\n....\n", "no 'width' line"),
    ("type octile\nheight 1\nwidth 4\n....\n", r"m.map:4: not a MovingAI map header line"),
    ("type octile\nheight 1\nwidth 4\n", "no 'map' line"),
    ("type octile\nheight 1\nwidth 4\nmap\n..\x01.\n", r"m.map:5: .*non-text byte 0x01"),
    ("type octile\nheight 1\nwidth 3\nmap\n@@@\n", "no free cell"),
])
def test_movingai_header_and_body_checked(tmp_path, text, pattern):
    p = tmp_path / "m.map"
    p.write_bytes(text.encode("latin-1"))
    with pytest.raises(MapError, match=pattern):
        load_map(p)


@pytest.mark.parametrize("h, w", [(10**9, 10), (10**9, 10**9), (10, 10**12)])
def test_absurd_movingai_header_refused_before_allocating(tmp_path, h, w):
    p = tmp_path / "absurd.map"
    p.write_text(f"type octile\nheight {h}\nwidth {w}\nmap\n" + "." * 10 + "\n")
    assert p.stat().st_size < 100
    tracemalloc.start()
    try:
        with pytest.raises(MapError) as info:
            load_map(p)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # The refusal comes from the file size alone, and says so.
    assert "holds only 11 bytes of map" in str(info.value)
    assert str(p) in str(info.value)
    assert peak < 1 << 20  # nothing near h * w bytes was ever allocated


def test_movingai_larger_than_max_cells_refused(tmp_path, monkeypatch):
    p = tmp_path / "m.map"
    p.write_text(movingai_text(4, 5))
    monkeypatch.setattr(maps, "MAX_CELLS", 19)
    with pytest.raises(MapError, match=r"4 x 5 = 20 cells, more than the 19"):
        load_map(p)


def test_movingai_far_larger_file_than_header_refused(tmp_path):
    p = tmp_path / "m.map"
    p.write_text(movingai_text(1, 2) + "..\n" * 5000)
    with pytest.raises(MapError, match="far more than its 1 x 2 header"):
        load_map(p)


# -- bad input: one MapError naming the file ----------------------------------------------

def png_bytes(values=((255, 0),)) -> bytes:
    import io
    buf = io.BytesIO()
    Image.fromarray(np.array(values, np.uint8), "L").save(buf, "PNG")
    return buf.getvalue()


def png_chunk(kind: bytes, data: bytes) -> bytes:
    return struct.pack(">I", len(data)) + kind + data + struct.pack(
        ">I", zlib.crc32(kind + data) & 0xFFFFFFFF)


def huge_png_header(w, h) -> bytes:
    ihdr = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + png_chunk(b"IHDR", ihdr)
            + png_chunk(b"IDAT", zlib.compress(b"\0" * 16)) + png_chunk(b"IEND", b""))


def bad_image_cases():
    good = png_bytes(((255, 0, 128, 255),) * 20)
    noisy = png_bytes(np.random.default_rng(0).integers(0, 256, (64, 64)).tolist())
    corrupt_crc = bytearray(good)
    corrupt_crc[40] ^= 0xFF
    return {
        "empty.png": (b"", "empty"),
        "noise.png": (bytes(random.Random(1).randrange(256) for _ in range(300)),
                      "not an image"),
        "text.png": (b"hello, I am not a picture\n", "not an image"),
        "truncated.png": (good[: len(good) // 2], "corrupt"),
        "truncated2.png": (noisy[: 2 * len(noisy) // 3], "corrupt or truncated"),
        "crc.png": (bytes(corrupt_crc), "corrupt"),
        "truncated.pgm": (b"P5\n10 10\n255\n" + bytes(20), "corrupt or truncated"),
        "black.png": (png_bytes(((0, 0), (0, 0))), "no free cell"),
        "grey.pgm": (b"P5\n2 1\n255\n\x80\x80", "no free cell"),
        "huge.png": (huge_png_header(100_000, 100_000), "more than"),
        "huge.pgm": (b"P5\n100000 100000\n255\n\0\0", "more than"),
        "zero.pgm": (b"P5\n0 0\n255\n", "not an image|no pixels"),
    }


@pytest.mark.parametrize("name", sorted(bad_image_cases()))
def test_bad_images(tmp_path, name):
    data, pattern = bad_image_cases()[name]
    p = tmp_path / name
    p.write_bytes(data)
    with pytest.raises(MapError, match=pattern) as info:
        load_map(p)
    assert str(p) in str(info.value)
    assert "\n" not in str(info.value)


def test_image_over_max_cells_refused_from_header(tmp_path, monkeypatch):
    p = tmp_path / "m.png"
    p.write_bytes(png_bytes(((255,) * 5,) * 4))
    monkeypatch.setattr(maps, "MAX_CELLS", 19)
    with pytest.raises(MapError, match=r"5 x 4 = 20 cells, more than the 19"):
        load_map(p)


def test_pillow_size_guard_is_ours_not_pillows(tmp_path):
    # An image above Pillow's own 89 Mpx bomb warning but within MAX_CELLS opens;
    # Pillow's global limit is left as it was.
    saved = Image.MAX_IMAGE_PIXELS
    p = tmp_path / "big.png"
    p.write_bytes(huge_png_header(10_000, 10_000))  # 1e8 px, header only
    with pytest.raises(MapError, match="corrupt or truncated"):
        load_map(p)  # gets past the size checks, then finds the data missing
    assert Image.MAX_IMAGE_PIXELS == saved


def test_corrupt_files_leak_no_warnings(tmp_path):
    import io
    import warnings

    buf = io.BytesIO()
    Image.fromarray(np.full((8, 8), 255, np.uint8)).save(buf, "TIFF")
    data = buf.getvalue()
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a stray Pillow warning fails the test
        for cut in range(8, len(data), 7):
            p = tmp_path / "cut.tif"
            p.write_bytes(data[:cut])
            try:
                load_map(p)
            except MapError as exc:
                assert str(p) in str(exc)


def test_missing_files_and_directories(tmp_path):
    for name in ("nope.png", "nope.pgm", "nope.yaml", "nope.map", "nope"):
        with pytest.raises(MapError, match="not found") as info:
            load_map(tmp_path / name)
        assert str(tmp_path / name) in str(info.value)
    for name in ("dir.png", "dir.yaml", "dir.map"):
        (tmp_path / name).mkdir()
        with pytest.raises(MapError, match="is a directory") as info:
            load_map(tmp_path / name)
        assert str(tmp_path / name) in str(info.value)


def test_binary_files_as_map_or_yaml(tmp_path):
    (tmp_path / "png.map").write_bytes(png_bytes())
    with pytest.raises(MapError, match="png.map.*not a MovingAI map"):
        load_map(tmp_path / "png.map")
    (tmp_path / "zeros.map").write_bytes(bytes(64))
    with pytest.raises(MapError, match="zeros.map.*binary"):
        load_map(tmp_path / "zeros.map")
    (tmp_path / "empty.map").write_bytes(b"")
    with pytest.raises(MapError, match="empty.map.*empty"):
        load_map(tmp_path / "empty.map")
    (tmp_path / "png.yaml").write_bytes(png_bytes())
    with pytest.raises(MapError, match="png.yaml"):
        load_map(tmp_path / "png.yaml")


def ros_case(tmp_path, text, image=True):
    if image:
        Image.fromarray(np.array([[255, 0]], np.uint8), "L").save(tmp_path / "m.png")
    p = tmp_path / "m.yaml"
    p.write_text(text)
    return p


BASE = "image: m.png\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n" \
       "occupied_thresh: 0.65\nfree_thresh: 0.196\n"


@pytest.mark.parametrize("text, pattern", [
    (BASE.replace("0.05", "-0.05"), r"m.yaml:2: resolution: must be positive \(got -0.05\)"),
    (BASE.replace("0.05", "0"), r"m.yaml:2: resolution: must be positive"),
    (BASE.replace("0.05", "fine"), r"m.yaml:2: resolution: must be a number"),
    (BASE.replace("0.05", ".nan"), r"m.yaml:2: resolution: must be a finite"),
    (BASE.replace("0.05", "1" + "0" * 400), r"m.yaml:2: resolution: must be a finite"),
    (BASE.replace("image: m.png", 'image: "m\\0.png"'), r"m.yaml:1: image: must be the image"),
    (BASE.replace("0.65", "high"), r"m.yaml:5: occupied_thresh: must be a number"),
    (BASE.replace("0.196", "[0.1]"), r"m.yaml:6: free_thresh: must be a number"),
    (BASE.replace("0.196", "0.7"), r"m.yaml:6: free_thresh: free_thresh must not exceed"),
    (BASE.replace("0.65", "1.5"), r"m.yaml:5: occupied_thresh: must be a number between 0"),
    (BASE.replace("[0, 0, 0]", "[0, 0]"), r"m.yaml:3: origin: must be a list of three"),
    (BASE.replace("[0, 0, 0]", "[0, x, 0]"), r"m.yaml:3: origin\[1\]: must be a number"),
    (BASE.replace("negate: 0", "negate: 2"), r"m.yaml:4: negate: must be 0 or 1"),
    (BASE + "mode: ternary\n", r"m.yaml:7: mode: must be one of trinary, scale, raw"),
    (BASE.replace("image: m.png", "image: gone.png"), r"m.yaml:1: image: .*gone.png.*not exist"),
    (BASE.replace("image: m.png", "image: ''"), r"m.yaml:1: image: must be the image file"),
    (BASE.replace("image: m.png\n", ""), r"m.yaml:1: missing required key 'image'"),
    (BASE.replace("origin: [0, 0, 0]\n", ""), r"missing required key 'origin'"),
    (BASE.replace("origin: [0, 0, 0]", "origin: [0, 0, 0"), r"m.yaml:\d+: YAML syntax error"),
    ("image: m.png\nresolution: 0.05\n  bad indent: 1\n", r"m.yaml:3: YAML syntax error"),
    (BASE + "resolution: 0.1\n", r"m.yaml:7: resolution: duplicate key"),
    ("- image: m.png\n", r"m.yaml:1: a ROS map YAML must be a mapping"),
    ("", r"m.yaml: ROS map YAML is empty"),
])
def test_bad_ros_yaml(tmp_path, text, pattern):
    p = ros_case(tmp_path, text)
    with pytest.raises(MapError, match=pattern):
        load_map(p)


def test_ros_yaml_image_problems_name_both_files(tmp_path):
    (tmp_path / "m.png").write_bytes(b"\x89PNG\r\n\x1a\nbroken")
    p = tmp_path / "m.yaml"
    p.write_text(BASE)
    with pytest.raises(MapError) as info:
        load_map(p)
    msg = str(info.value)
    assert msg.startswith(str(tmp_path / "m.png") + ": ")
    assert f"the image of {p}:1" in msg
    (tmp_path / "m.png").unlink()
    (tmp_path / "m.png").mkdir()
    with pytest.raises(MapError, match="is a directory"):
        load_map(p)
    p.write_bytes(b"image: m.png\nresolution: \xff\n")
    with pytest.raises(MapError, match="m.yaml: ROS map YAML is not UTF-8"):
        load_map(p)


def test_ros_yaml_no_free_cell_names_the_yaml(tmp_path):
    Image.fromarray(np.array([[0, 128]], np.uint8), "L").save(tmp_path / "m.png")
    p = tmp_path / "m.yaml"
    p.write_text(BASE)
    with pytest.raises(MapError, match=r"m.yaml: map has no free cell"):
        load_map(p)


def test_map_kind():
    assert map_kind(Path("a.YAML")) == "ros" and map_kind(Path("a.yml")) == "ros"
    assert map_kind(Path("a.MAP")) == "movingai"
    assert map_kind(Path("a.pgm")) == map_kind(Path("a")) == "image"
    assert MAP_MODES == ("trinary", "scale", "raw")


# -- properties ------------------------------------------------------------------------

thresholds = st.tuples(st.floats(0, 1), st.floats(0, 1)).map(sorted)
PROPS = settings(max_examples=40, deadline=None,
                 suppress_health_check=[HealthCheck.too_slow])


@st.composite
def grey_cases(draw):
    h, w = draw(st.integers(1, 6)), draw(st.integers(1, 6))
    values = draw(st.lists(st.lists(st.integers(0, 255), min_size=w, max_size=w),
                           min_size=h, max_size=h))
    ft, ot = draw(thresholds)
    return values, dict(free_thresh=ft, occupied_thresh=ot,
                        negate=draw(st.booleans()), mode=draw(st.sampled_from(MAP_MODES)))


@PROPS
@given(grey_cases(), st.sampled_from(["pgm", "png"]))
def test_property_grey_images_round_trip(case, fmt):
    values, kw = case
    expected = expected_grey(values, **kw)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / f"m.{fmt}"
        if fmt == "pgm":
            write_pgm(p, values, comment=b"made by hand")
        else:
            Image.fromarray(np.array(values, np.uint8), "L").save(p)
        if not (expected == F).any():
            with pytest.raises(MapError, match="no free cell"):
                load_map(p, options=OccupancyOptions(**kw))
        else:
            assert np.array_equal(state_of(p, options=OccupancyOptions(**kw)), expected)


@PROPS
@given(st.integers(1, 5), st.integers(1, 5), st.data(), thresholds,
       st.sampled_from(MAP_MODES))
def test_property_rgba_png_round_trips(h, w, data, th, mode):
    px = data.draw(st.lists(st.tuples(*[st.integers(0, 255)] * 3, st.sampled_from(
        [0, 1, 128, 254, 255, 255, 255])), min_size=h * w, max_size=h * w))
    ft, ot = th
    kw = dict(free_thresh=ft, occupied_thresh=ot, mode=mode)
    expected = np.array([ros_cell(c[:3], c[3], **kw) for c in px], np.uint8).reshape(h, w)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.png"
        Image.fromarray(np.array(px, np.uint8).reshape(h, w, 4), "RGBA").save(p)
        if not (expected == F).any():
            with pytest.raises(MapError):
                load_map(p, options=OccupancyOptions(**kw))
        else:
            assert np.array_equal(state_of(p, options=OccupancyOptions(**kw)), expected)


@PROPS
@given(st.integers(1, 7), st.integers(1, 7), st.data(),
       st.sampled_from(["\n", "\r\n", "\r"]), st.booleans())
def test_property_movingai_round_trips(h, w, data, eol, trailing):
    rows = ["".join(data.draw(st.lists(st.sampled_from(".GS@OTW"), min_size=w, max_size=w)))
            for _ in range(h)]
    text = eol.join(["type octile", f"height {h}", f"width {w}", "map", *rows])
    text += eol if trailing else ""
    expected = np.array([[F if ch in ".GS" else O for ch in row] for row in rows], np.uint8)
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.map"
        p.write_bytes(text.encode())
        if not (expected == F).any():
            with pytest.raises(MapError, match="no free cell"):
                load_map(p)
        else:
            assert np.array_equal(state_of(p), expected)


@settings(max_examples=60, deadline=None)
@given(st.binary(max_size=300), st.sampled_from([".png", ".pgm", ".map", ".yaml", ".gif"]))
def test_property_garbage_only_ever_raises_map_error(blob, suffix):
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / f"g{suffix}"
        p.write_bytes(blob)
        try:
            load_map(p)
        except MapError as exc:
            assert str(p) in str(exc)


def test_loaders_leave_no_open_files(tmp_path):
    Image.fromarray(np.array([[255, 0]], np.uint8), "L").save(tmp_path / "m.png")
    fd_dir = Path("/proc/self/fd")
    if not fd_dir.exists():
        pytest.skip("no /proc")
    before = len(os.listdir(fd_dir))
    for _ in range(20):
        load_map(tmp_path / "m.png")
        load_map(MOVINGAI / "arena.map")
    assert len(os.listdir(fd_dir)) <= before
