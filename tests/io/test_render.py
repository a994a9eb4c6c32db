"""The overlay renderer: sizes, layers, colours, footprints, determinism, bad input."""

from __future__ import annotations

import io
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from PIL import Image

from fluidplan import gallery
from fluidplan.api import solve
from fluidplan.core.grid import Frame, OccupancyGrid
from fluidplan.core.path import PlannedPath
from fluidplan.core.planner import plan
from fluidplan.core.potential import Potential as CorePotential
from fluidplan.core.problem import Endpoint, Problem, Robot
from fluidplan.core.shapes import Shape
from fluidplan.core.solution import Solution
from fluidplan.errors import InputError
from fluidplan.io import render as R
from fluidplan.io.paths_csv import write_paths_csv

# -- fixtures ---------------------------------------------------------------------------


def _solved(free, goal, **kw) -> CorePotential:
    grid = OccupancyGrid.from_free(free)
    return solve(Problem(grid=grid, frame=Frame.for_grid(grid),
                         sinks=(Endpoint(float(goal[0]), float(goal[1]), -1.0),), **kw)).point


@pytest.fixture(scope="module")
def room():
    """A 40 x 30 room (W != H, to catch transposition) with one block in the middle."""
    free = np.ones((30, 40), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[10:20, 15:22] = False
    return _solved(free, (35, 24))


@pytest.fixture(scope="module")
def room_paths(room):
    starts = [Robot("a", 3.0, 3.0), Robot("b", 4.0, 26.0), Robot("c", 30.0, 4.0)]
    paths = plan(Solution(room), starts)
    assert all(p.reached for p in paths)
    return paths


def _ramp(h=12, w=40, *, wall=True) -> CorePotential:
    """A synthetic potential phi = col on an open room (flow toward -col)."""
    free = np.ones((h, w), dtype=bool)
    if wall:
        free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    phi = np.where(free, np.arange(w, dtype=np.float64)[None, :], np.nan)
    phi = phi - np.nanmin(phi)
    grid = OccupancyGrid.from_free(free)
    return CorePotential(phi=phi, grid=grid, frame=Frame.for_grid(grid),
                         sinks=(Endpoint(1.0, h // 2, -1.0),))


def _px(image) -> np.ndarray:
    return np.asarray(image.convert("RGB"))


def _changed_cells(a, b, k) -> np.ndarray:
    diff = np.any(_px(a) != _px(b), axis=2)
    h, w = diff.shape[0] // k, diff.shape[1] // k
    return diff[:h * k, :w * k].reshape(h, k, w, k).any(axis=(1, 3))


def _polyline_cells(x, y, shape, step=0.1) -> np.ndarray:
    x, y = np.asarray(x, float), np.asarray(y, float)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    s = np.arange(0.0, arc[-1] + step, step)
    xs, ys = np.interp(s, arc, x), np.interp(s, arc, y)
    out = np.zeros(shape, dtype=bool)
    out[np.floor(ys + 0.5).astype(int), np.floor(xs + 0.5).astype(int)] = True
    return out


def _dilate(mask, n=1) -> np.ndarray:
    from scipy import ndimage

    return ndimage.binary_dilation(mask, structure=np.ones((3, 3), bool), iterations=n)


# -- size and scale ---------------------------------------------------------------------

@pytest.mark.parametrize("legend", ["auto", "inside", "none"])
def test_scale_3_gives_exactly_3w_by_3h(room, room_paths, legend):
    img = R.render_overlay(room, room_paths, scale=3, legend=legend)
    assert img.size == (3 * 40, 3 * 30)
    assert img.mode == "RGB"


@pytest.mark.parametrize("k", [1, 2, 5])
def test_every_layer_alone_keeps_the_size(room, room_paths, k):
    for layer in R.LAYERS:
        assert R.render_overlay(room, room_paths, scale=k, layers=[layer]).size == (40 * k,
                                                                                    30 * k)


def test_auto_scale_aims_at_about_1000_pixels():
    assert R.auto_scale((30, 40)) == 8
    assert R.auto_scale((200, 100)) == 5
    assert R.auto_scale((2048, 2048)) == 1
    assert R.auto_scale((1, 1)) == 8


def test_default_render_uses_auto_scale(room):
    assert R.render_overlay(room).size == (40 * 8, 30 * 8)


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "3"])
def test_bad_scale_is_an_input_error(room, bad):
    with pytest.raises(InputError, match="--scale"):
        R.render_overlay(room, scale=bad)


def test_an_absurd_image_is_refused_before_allocating(room):
    with pytest.raises(InputError, match="smaller --scale"):
        R.render_overlay(room, scale=100_000)


# -- layers -----------------------------------------------------------------------------

def test_parse_layers_orders_and_validates():
    assert R.parse_layers("paths, map") == ("map", "paths")
    assert R.parse_layers(["robots", "MAP"]) == ("map", "robots")
    assert R.parse_layers("all") == R.LAYERS
    assert R.parse_layers(None) == R.DEFAULT_LAYERS
    with pytest.raises(InputError, match="unknown layer 'flows'"):
        R.parse_layers("map,flows")
    with pytest.raises(InputError, match="--layers"):
        R.parse_layers(" , ")


def test_map_layer_shows_free_occupied_unknown_distinctly():
    state = np.zeros((8, 10), dtype=np.uint8)
    state[0, :] = state[-1, :] = state[:, 0] = state[:, -1] = 1
    state[3:5, 6:8] = 2
    grid = OccupancyGrid(state)
    pot = solve(Problem(grid=grid, frame=Frame.for_grid(grid),
                        sinks=(Endpoint(2, 2, -1.0),))).point
    img = _px(R.render_overlay(pot, scale=2, layers="map", legend="none"))
    free_c, occ_c, unk_c = (tuple(img[2 * r, 2 * c]) for r, c in ((2, 2), (0, 0), (3, 6)))
    assert len({free_c, occ_c, unk_c}) == 3
    cells = img[::2, ::2]
    assert np.all(np.all(cells[state == 0] == free_c, axis=1))
    assert np.all(np.all(cells[state == 1] == occ_c, axis=1))
    assert np.all(np.all(cells[state == 2] == unk_c, axis=1))


def test_potential_layer_shows_many_colours_over_free_space(room):
    img = _px(R.render_overlay(room, scale=3, layers="potential", legend="none"))
    mask = np.repeat(np.repeat(room.grid.free, 3, 0), 3, 1)
    colours = {tuple(c) for c in img[mask].reshape(-1, 3).tolist()}
    assert len(colours) >= 100
    # and they are the colour map's own colours, dark at the goal
    lut = {tuple(c) for c in R.LUT.tolist()}
    assert colours <= lut
    gx, gy = 35, 24
    assert tuple(img[3 * gy + 1, 3 * gx + 1]) == tuple(R.LUT[0])


def test_unsolved_free_cells_are_hatched_and_named_in_the_legend():
    free = np.ones((20, 30), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    free[:, 14:16] = False  # two regions: only the left one holds the goal
    pot = _solved(free, (5, 10))
    assert np.isnan(pot.phi[10, 20])
    img = _px(R.render_overlay(pot, scale=4, layers="potential", legend="none"))
    right = img[4:76, 4 * 17:4 * 29].reshape(-1, 3)
    got = {tuple(c) for c in right.tolist()}
    assert got == {R.UNSOLVED_RGB[0], R.UNSOLVED_RGB[1]}
    assert not got & {tuple(c) for c in R.LUT.tolist()}
    with_legend = R.render_overlay(pot, scale=4, layers="potential", legend="below")
    assert with_legend.height > 80  # the strip with the colour bar and the hatch swatch


def test_paths_layer_changes_path_cells_and_almost_nothing_else(room, room_paths):
    for k in (1, 3, 6):
        base = R.render_overlay(room, room_paths, scale=k, layers="map", legend="none")
        drawn = R.render_overlay(room, room_paths, scale=k, layers="map,paths", legend="none")
        changed = _changed_cells(base, drawn, k)
        at_pose = np.zeros(room.grid.shape, dtype=bool)  # the cells the path visits
        on_path = np.zeros(room.grid.shape, dtype=bool)  # every cell its segments cross
        for p in room_paths:
            at_pose[np.floor(p.y + 0.5).astype(int), np.floor(p.x + 0.5).astype(int)] = True
            on_path |= _polyline_cells(p.x, p.y, room.grid.shape)
        covered = (changed & at_pose).sum() / at_pose.sum()
        assert covered >= 0.9, (k, covered)
        # the markers: a start dot per path, the goal ring, at most 6 pixels across
        markers = np.zeros_like(on_path)
        for x, y in [(p.x[0], p.y[0]) for p in room_paths] + [(35, 24)]:
            markers[int(round(y)), int(round(x))] = True
        allowed = _dilate(on_path, 1) | _dilate(markers, math.ceil(6 / k))
        stray = (changed & ~allowed).sum()
        assert stray <= 0.01 * on_path.size, (k, stray)


def test_each_path_gets_its_own_colour(room, room_paths):
    img = _px(R.render_overlay(room, room_paths, scale=6, layers="paths", legend="none"))
    for i, p in enumerate(room_paths):
        j = len(p.x) // 2
        # a pixel on the middle of a segment of the path
        mx, my = (p.x[j] + p.x[j - 1]) / 2, (p.y[j] + p.y[j - 1]) / 2
        c = img[int((my + 0.5) * 6), int((mx + 0.5) * 6)]
        assert tuple(c) == R.PALETTE[i]


def test_unreached_start_is_marked_with_a_cross(room):
    lost = PlannedPath(name="lost", status="unreachable", x=np.array([8.0]), y=np.array([8.0]),
                       theta=np.array([0.0]), phi=np.zeros(1), speed=np.zeros(1),
                       time=np.zeros(1), start=(8.0, 8.0))
    base = R.render_overlay(room, [], scale=4, layers="map,paths", legend="none")
    img = R.render_overlay(room, [lost], scale=4, layers="map,paths", legend="none")
    changed = _changed_cells(base, img, 4)
    assert changed[8, 8]
    ys, xs = np.nonzero(changed)
    assert max(abs(ys - 8).max(), abs(xs - 8).max()) <= 2


def test_contours_of_a_ramp_are_vertical_lines():
    pot = _ramp(12, 40)
    k, levels = 4, 8
    img = _px(R.render_overlay(pot, scale=k, layers="contours", legend="none",
                               color_scale="linear", contour_levels=levels))
    line = np.any(img != R.FREE_RGB, axis=2)
    cols = np.flatnonzero(line.any(axis=0))
    assert len(cols) == levels - 1
    interior = slice(k, 11 * k)
    assert line[interior][:, cols].all()  # each line crosses the whole room


def test_contours_over_the_potential_stay_visible(room):
    plain = _px(R.render_overlay(room, scale=3, layers="potential", legend="none"))
    lined = _px(R.render_overlay(room, scale=3, layers="potential,contours", legend="none"))
    diff = np.any(plain != lined, axis=2)
    assert diff.sum() > 50
    # a contour pixel differs clearly from the colour below it
    delta = np.abs(plain[diff].astype(int) - lined[diff].astype(int)).sum(axis=1)
    assert np.median(delta) > 60


# -- flow -------------------------------------------------------------------------------

def test_flow_arrows_point_downhill():
    pot = _ramp(12, 40)
    k = 8
    info: dict = {}
    img = _px(R.render_overlay(pot, scale=k, layers="flow", legend="none",
                               arrow_spacing=32, info=info))
    assert info["arrows"] > 10
    ink = np.any(img != R.FREE_RGB, axis=2)
    ink[:, :k] = ink[:, -k:] = False  # the walls are not ink here (no map layer), but be safe
    ys, xs = np.nonzero(ink)
    block = 4 * k
    rel = (xs % block) - block / 2.0  # position inside each arrow's block, 0 at its centre
    # the heads (the mass of the triangles) sit on the downhill (-x) side
    assert rel.mean() < -1.0


def test_arrow_and_footprint_counts_are_bounded_on_large_maps():
    pot = _ramp(600, 600, wall=False)
    info: dict = {}
    x = np.linspace(5, 590, 400)
    traces = [R.Trace(f"t{i}", x, np.full_like(x, 5.0 + i), shape=Shape("rectangle", 3, 2))
              for i in range(300)]
    img = R.render_overlay(pot, traces, scale=1, info=info)
    assert img.size == (600, 600)
    assert 0 < info["arrows"] <= 6000
    assert 0 < info["footprints"] <= 4000 + 2 * len(traces)


# -- colour scales ----------------------------------------------------------------------

def test_colour_scale_choice():
    rng = np.random.default_rng(0)
    even = rng.uniform(0, 10, 5000)
    assert R.color_scale(even).kind == "linear"
    decades = 10.0 ** rng.uniform(-4, 2, 5000)   # orders of magnitude
    assert R.color_scale(decades).kind == "log"
    clumps = np.concatenate([rng.normal(0, 1e-6, 2500), rng.normal(1, 1e-6, 2500)])
    assert R.color_scale(clumps).kind == "rank"
    with pytest.raises(InputError):
        R.color_scale(even, "cubic")


@pytest.mark.parametrize("kind", ["linear", "log", "rank"])
def test_colour_scales_are_monotone_and_invertible(kind):
    rng = np.random.default_rng(1)
    v = np.sort(10.0 ** rng.uniform(-3, 3, 2000))
    cs = R.color_scale(v, kind)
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
    t = R.color_scale(v, "rank")(v)
    assert t[1] == t[2] == t[3]
    assert t[0] < t[1] < t[4]


def test_constant_phi_does_not_crash():
    cs = R.color_scale(np.full(10, 3.0))
    assert np.all(cs(np.full(3, 3.0)) == 0.5)


# -- robots -----------------------------------------------------------------------------

def test_footprint_follows_the_spec_frame():
    box = np.array([[1.0, 0.0], [0.0, 1.0]])  # body: ahead, left
    # theta = 0 faces +column and the robot's left is toward row 0
    assert np.allclose(R.footprint(box, 10, 20, 0), [[11, 20], [10, 19]])
    # theta = 90 points toward row 0; its left is -column
    assert np.allclose(R.footprint(box, 10, 20, 90), [[10, 19], [9, 20]])
    assert np.allclose(R.footprint(box, 10, 20, 180), [[9, 20], [10, 21]])
    assert np.allclose(R.footprint(box, 10, 20, -90), [[10, 21], [11, 20]])


@settings(max_examples=60, deadline=None)
@given(theta=st.floats(-720, 720), bx=st.floats(-20, 20), by=st.floats(-20, 20),
       x=st.floats(-50, 50), y=st.floats(-50, 50))
def test_footprint_matches_a_rotation_in_the_y_up_screen_frame(theta, bx, by, x, y):
    # independent derivation: on screen with y up, (col, -row), CCW by theta is the
    # standard rotation and body y (left) is 90 degrees CCW from body x (heading)
    z = complex(x, -y) + complex(bx, by) * complex(math.cos(math.radians(theta)),
                                                   math.sin(math.radians(theta)))
    got = R.footprint(np.array([[bx, by]]), x, y, theta)[0]
    assert got == pytest.approx([z.real, -z.imag], abs=1e-9)


def test_footprint_poses_sample_by_arc_length_and_turn_the_short_way():
    x = np.array([0.0, 10.0, 10.0, 10.0])
    y = np.array([0.0, 0.0, 0.0, 10.0])
    th = np.array([350.0, 350.0, 10.0, 10.0])  # a turn on the spot at (10, 0)
    poses = R.footprint_poses(x, y, th, spacing=2.5)
    assert np.allclose(poses[0], [0, 0, 350]) and np.allclose(poses[-1], [10, 10, 10])
    step = np.hypot(np.diff(poses[:, 0]), np.diff(poses[:, 1]))
    assert np.allclose(step, 2.5)
    assert len(poses) == 9
    assert np.allclose(poses[1:4, 2], 350.0)  # straight moves keep their heading
    # between the two poses of the turn the heading moves through 0, not 180
    turn = R.footprint_poses([0.0, 4.0], [0.0, 0.0], [350.0, 10.0], spacing=2.0)
    assert np.allclose(turn[1], [2.0, 0.0, 360.0])
    assert len(R.footprint_poses(np.arange(1000.0), np.zeros(1000), np.zeros(1000), 1.0,
                                 max_count=50)) <= 50
    assert R.footprint_poses([], [], [], 1.0).shape == (0, 3)
    assert np.allclose(R.footprint_poses([3.0], [4.0], [5.0], 1.0), [[3, 4, 5]])


def test_robots_layer_draws_footprints_where_the_robot_is(room):
    shape = Shape("rectangle", length=6.0, width=2.0)
    x = np.array([4.0, 12.0, 12.0])
    y = np.array([4.0, 4.0, 8.0])
    tr = R.Trace("box", x, y, theta=np.array([0.0, 0.0, -90.0]), shape=shape)
    k = 6
    base = R.render_overlay(room, [tr], scale=k, layers="map", legend="none")
    info: dict = {}
    img = R.render_overlay(room, [tr], scale=k, layers="map,robots", legend="none", info=info)
    changed = _changed_cells(base, img, k)
    assert info["footprints"] >= 3
    cover = np.zeros(room.grid.shape, dtype=bool)
    for px_, py_, th in R.footprint_poses(x, y, tr.theta, 1.2 * shape.circumradius):
        cover |= gallery.fill_polygon(room.grid.shape, R.footprint(shape.outline(), px_,
                                                                   py_, th))
    assert (changed & cover).sum() >= 0.9 * cover.sum()
    assert (changed & ~_dilate(cover, 1)).sum() == 0
    # at the start the robot faces +column: its 6-cell length lies along the row
    assert changed[4, 2:7].all() and not changed[8:11, 4].any()
    # a point robot has no footprint
    point = R.Trace("dot", x, y)
    same = R.render_overlay(room, [point], scale=k, layers="map,robots", legend="none")
    assert np.array_equal(_px(same), _px(base))


# -- legend -----------------------------------------------------------------------------

def test_legend_below_adds_a_strip_and_keeps_the_map(room, room_paths):
    none = R.render_overlay(room, room_paths, scale=4, legend="none")
    below = R.render_overlay(room, room_paths, scale=4, legend="below", caption="a caption")
    assert below.width == none.width and below.height > none.height
    assert np.array_equal(_px(below)[:none.height], _px(none))
    captioned = R.add_caption(none, "word " * 80)
    assert captioned.width == none.width and captioned.height > none.height + 40


def test_legend_inside_stays_in_one_corner_off_the_paths(room, room_paths):
    left = room_paths[1:2]  # along the bottom to the goal: the top corners are free
    none = R.render_overlay(room, left, scale=8, legend="none")
    inside = R.render_overlay(room, left, scale=8, legend="auto")
    assert inside.size == none.size
    diff = np.any(_px(inside) != _px(none), axis=2)
    assert diff.any()
    ys, xs = np.nonzero(diff)
    assert xs.max() - xs.min() + 1 < 0.6 * none.width
    assert ys.max() - ys.min() + 1 < 0.6 * none.height
    assert ys.min() <= 3 and (xs.max() >= none.width - 4 or xs.min() <= 3)  # a top corner
    on_path = np.zeros(room.grid.shape, dtype=bool)
    for p in left:
        on_path |= _polyline_cells(p.x, p.y, room.grid.shape)
    assert not (_changed_cells(none, inside, 8) & on_path).any()


def test_auto_legend_gives_way_when_the_whole_border_is_busy(room):
    # a path round the room close to its walls: every place for the box would hide it
    loop = R.Trace("loop", np.array([2.0, 37.0, 37.0, 2.0, 2.0]),
                   np.array([2.0, 2.0, 27.0, 27.0, 3.0]))
    none = R.render_overlay(room, [loop], scale=8, legend="none")
    auto = R.render_overlay(room, [loop], scale=8, legend="auto")
    assert np.array_equal(_px(auto), _px(none))
    forced = R.render_overlay(room, [loop], scale=8, legend="inside")
    assert not np.array_equal(_px(forced), _px(none))


def test_auto_legend_finds_room_between_paths_on_the_edge(room, room_paths):
    # a start near three corners and the goal in the fourth: the box goes between them
    none = R.render_overlay(room, room_paths, scale=8, legend="none")
    auto = R.render_overlay(room, room_paths, scale=8, legend="auto")
    changed = _changed_cells(none, auto, 8)
    assert changed.any()
    on_path = np.zeros(room.grid.shape, dtype=bool)
    for p in room_paths:
        on_path |= _polyline_cells(p.x, p.y, room.grid.shape)
    assert not (changed & on_path).any()


def test_bad_legend_is_refused(room):
    with pytest.raises(InputError):
        R.render_overlay(room, legend="left")


# -- determinism and files --------------------------------------------------------------

def test_two_identical_calls_give_identical_bytes(room, room_paths, tmp_path):
    shaped = [R.Trace(p.name, p.x, p.y, theta=p.theta, shape=Shape("rectangle", 4, 2))
              for p in room_paths]
    for n in (1, 2):
        R.save_png(R.render_overlay(room, shaped, scale=3), tmp_path / f"{n}.png")
    a, b = (tmp_path / "1.png").read_bytes(), (tmp_path / "2.png").read_bytes()
    assert a == b
    assert a[:8] == b"\x89PNG\r\n\x1a\n"
    assert Image.open(io.BytesIO(a)).size == (120, 90)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["1.png", "2.png"]  # no temporaries


def test_save_png_refuses_a_directory(room, tmp_path):
    with pytest.raises(InputError, match="directory"):
        R.save_png(R.render_overlay(room, scale=1), tmp_path)


def test_load_traces_reads_back_what_plan_wrote(room, room_paths, tmp_path):
    csv = tmp_path / "paths.csv"
    write_paths_csv(csv, room_paths, room.frame)
    shape = Shape("circle", radius=1.5)
    traces, warnings = R.load_traces(csv, room, shapes={"b": shape})
    assert warnings == []
    assert [t.name for t in traces] == [p.name for p in room_paths]
    for t, p in zip(traces, room_paths, strict=True):
        assert np.allclose(t.x, p.x, atol=1e-3) and np.allclose(t.y, p.y, atol=1e-3)
    assert traces[1].shape is shape and traces[0].shape is None


def _write_csv(path, rows):
    head = "path_id,step,x,y,theta,col,row,phi,speed,time\n"
    path.write_text(head + "".join(",".join(str(v) for v in r) + "\n" for r in rows))


def test_load_traces_refuses_a_file_of_another_map(room, tmp_path):
    off = tmp_path / "off.csv"
    _write_csv(off, [("p", 0, 5, 5, 0, 5, 5, 1, 1, 0), ("p", 1, 55, 5, 0, 55, 5, 1, 1, 1)])
    with pytest.raises(InputError, match=r"off\.csv.*off the potential's 40 x 30 map"):
        R.load_traces(off, room)
    skew = tmp_path / "skew.csv"
    _write_csv(skew, [("p", 0, 5, 7, 0, 5, 5, 1, 1, 0)])
    with pytest.raises(InputError, match=r"skew\.csv.*does not match col,row"):
        R.load_traces(skew, room)
    wall = tmp_path / "wall.csv"
    _write_csv(wall, [("p", 0, 0, 0, 0, 0, 0, 1, 1, 0), ("p", 1, 3, 3, 0, 3, 3, 1, 1, 1)])
    traces, warnings = R.load_traces(wall, room)
    assert len(traces) == 1 and "obstacle" in warnings[0]


# -- the bundled figure inputs ----------------------------------------------------------

def test_bundled_figure_maps_are_the_generators_output():
    from fluidplan import figures
    from fluidplan.io.maps import load_map

    for name, make in figures.MAPS.items():
        loaded = load_map(figures.MAP_DIR / name)
        assert np.array_equal(loaded.grid.free, make()), name
    for cfg in sorted(figures.CONFIG_DIR.glob("*.yaml")):
        from fluidplan.io.scenario import load_scenario

        load_scenario(cfg)  # every bundled scenario is valid


def test_figures_build_deterministically(tmp_path):
    from fluidplan import figures

    for out in ("a", "b"):
        done = figures.build(tmp_path / out, only=["fig08_sfm_vs_fdc", "fig03_surface"],
                             echo=lambda *_: None)
        assert [d["file"] for d in done] == ["fig03_surface.png", "fig08_sfm_vs_fdc.png"]
    for name in ("fig03_surface.png", "fig08_sfm_vs_fdc.png"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
