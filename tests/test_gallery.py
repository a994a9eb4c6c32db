"""Tests of the generated map families (fluidplan.gallery)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import ndimage

from fluidplan import gallery as gen
from fluidplan.gallery import (
    FAMILIES,
    caves,
    doors,
    fig1,
    fill_polygon,
    forest,
    l_corridor,
    maze,
    random_free_cells,
    rooms,
    serpentine,
    warehouse,
)
from fluidplan.gallery.draw import FIG1_OBSTACLES

CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)
NAMES = sorted(FAMILIES)

#: Sane free fractions per family at 256 x 256 with the default parameters.
FREE_RANGE = {
    "rooms": (0.80, 0.95),
    "forest": (0.70, 0.88),
    "caves": (0.45, 0.85),
    "warehouse": (0.65, 0.85),
    "serpentine": (0.55, 0.75),
    "maze1": (0.45, 0.52),
    "maze3": (0.65, 0.80),
}

#: Extra generators with their own signatures, as zero-argument calls.
OTHERS = {
    "doors": lambda: doors(150, 170, seed=3),
    "fig1": lambda: fig1(64),
    "fig1_small": lambda: fig1(16),
    "l_corridor": lambda: l_corridor(64),
}


def region_count(free: np.ndarray) -> int:
    return ndimage.label(free, structure=CROSS)[1]


def border_blocked(free: np.ndarray) -> bool:
    return not (free[0].any() or free[-1].any() or free[:, 0].any() or free[:, -1].any())


def edge_count(free: np.ndarray) -> int:
    """Edges of the 4-connected free-cell graph."""
    return int((free[:, 1:] & free[:, :-1]).sum() + (free[1:] & free[:-1]).sum())


def degrees(free: np.ndarray) -> np.ndarray:
    p = np.pad(free, 1).astype(np.int8)
    return (p[:-2, 1:-1] + p[2:, 1:-1] + p[1:-1, :-2] + p[1:-1, 2:])[free]


def maze_cell_graph(free: np.ndarray, corridor: int, wall: int) -> dict:
    """Read a generated maze back as a graph of maze cells.

    Asserts the geometry (cells fully free, wall posts blocked, each wall
    between two cells either fully open or fully closed) and returns the
    lattice size and the open right/down walls.
    """
    rows = np.flatnonzero(free.any(axis=1))
    cols = np.flatnonzero(free.any(axis=0))
    pitch = corridor + wall
    ny = (rows[-1] - rows[0] + 1 + wall) // pitch
    nx = (cols[-1] - cols[0] + 1 + wall) // pitch
    assert rows[-1] - rows[0] + 1 == ny * pitch - wall
    assert cols[-1] - cols[0] + 1 == nx * pitch - wall
    sub = free[rows[0]:rows[0] + ny * pitch, cols[0]:cols[0] + nx * pitch]
    assert sub.shape == (ny * pitch, nx * pitch), "the outer wall is too thin"
    b = sub.reshape(ny, pitch, nx, pitch)
    assert b[:, :corridor, :, :corridor].all(), "a maze cell is not fully free"
    assert not b[:, corridor:, :, corridor:].any(), "a wall post is open"
    gaps = {}
    walls = {"right": b[:, :corridor, :, corridor:], "down": b[:, corridor:, :, :corridor]}
    for name, g in walls.items():
        is_open, is_closed = g.all(axis=(1, 3)), ~g.any(axis=(1, 3))
        assert (is_open | is_closed).all(), f"a {name} wall is partly open"
        gaps[name] = is_open
    assert not gaps["right"][:, -1].any() and not gaps["down"][-1].any(), "outer wall open"
    # Nothing free outside the maze block.
    assert free.sum() == sub.sum()
    return {"ny": ny, "nx": nx, "right": gaps["right"], "down": gaps["down"]}


# -- properties shared by every family ----------------------------------------
@pytest.mark.parametrize("name", NAMES)
def test_family_shape_and_dtype(name):
    free = FAMILIES[name](150, 230, 0)
    assert free.shape == (150, 230)
    assert free.dtype == bool


@pytest.mark.parametrize("name", NAMES)
def test_family_deterministic_per_seed(name):
    a = FAMILIES[name](128, 160, 7)
    b = FAMILIES[name](128, 160, 7)
    np.testing.assert_array_equal(a, b)
    if name != "serpentine":  # the only deterministic family
        assert not np.array_equal(a, FAMILIES[name](128, 160, 8))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("shape", [(64, 64), (150, 230), (257, 131)])
def test_family_one_region_border_blocked(name, shape):
    free = FAMILIES[name](*shape, 1)
    assert region_count(free) == 1
    assert border_blocked(free)


@pytest.mark.parametrize("name", NAMES)
def test_family_free_fraction(name):
    lo, hi = FREE_RANGE[name]
    for seed in (0, 1):
        assert lo <= FAMILIES[name](256, 256, seed).mean() <= hi


def test_family_keys():
    assert set(FAMILIES) == {
        "rooms", "forest", "caves", "warehouse", "serpentine", "maze1", "maze3"
    }


@pytest.mark.parametrize("name", sorted(OTHERS))
def test_other_generators_one_region_border_blocked(name):
    a, b = OTHERS[name](), OTHERS[name]()
    np.testing.assert_array_equal(a, b)
    assert a.dtype == bool
    assert region_count(a) == 1
    assert border_blocked(a)


def test_keep_largest_region():
    free = np.zeros((5, 7), dtype=bool)
    free[1, 1:3] = True
    free[3, 1:6] = True
    kept = gen.keep_largest_region(free)
    np.testing.assert_array_equal(kept, np.isin(np.arange(5), [3])[:, None] & free)
    with pytest.raises(ValueError):
        gen.keep_largest_region(np.zeros((3, 3), dtype=bool))


# -- mazes --------------------------------------------------------------------
@pytest.mark.parametrize("shape", [(256, 256), (1024, 1024), (255, 301), (64, 9)])
def test_maze1_is_a_tree(shape):
    free = maze(*shape, corridor=1, wall=1, seed=4)
    nodes = int(free.sum())
    assert edge_count(free) == nodes - 1
    assert region_count(free) == 1
    assert border_blocked(free)


@pytest.mark.parametrize(
    ("shape", "corridor", "wall"),
    [((256, 256), 3, 1), ((1024, 1024), 3, 1), ((203, 150), 3, 1), ((100, 90), 2, 3),
     ((99, 77), 1, 1)],
)
def test_maze_cell_graph_is_spanning_tree(shape, corridor, wall):
    free = maze(*shape, corridor=corridor, wall=wall, seed=5)
    g = maze_cell_graph(free, corridor, wall)
    assert g["ny"] == (shape[0] - wall) // (corridor + wall)
    assert g["nx"] == (shape[1] - wall) // (corridor + wall)
    openings = int(g["right"].sum() + g["down"].sum())
    assert openings == g["ny"] * g["nx"] - 1  # a tree has n - 1 edges ...
    assert region_count(free) == 1  # ... and is connected


def test_maze3_corridors_are_three_wide():
    free = maze(256, 256, corridor=3, wall=1, seed=6)
    # Every free cell lies in a fully free 3x3 square ...
    opened = ndimage.binary_opening(free, structure=np.ones((3, 3), dtype=bool))
    np.testing.assert_array_equal(opened, free)
    # ... and no 4x4 square is free anywhere (wall posts break every junction).
    assert not ndimage.binary_erosion(free, structure=np.ones((4, 4), dtype=bool)).any()
    # A 3-wide straight corridor: some rows hold runs of free cells exactly 3 long.
    assert (free[:, :-4] & free[:, 1:-3] & free[:, 2:-2] & ~free[:, 3:-1]).any()


def test_maze_seeds_differ_and_single_cell():
    assert not np.array_equal(maze(64, 64, seed=0), maze(64, 64, seed=1))
    one = maze(3, 3)  # one maze cell
    assert one.sum() == 1 and one[1, 1]


# -- rooms --------------------------------------------------------------------
@pytest.mark.parametrize(("extra", "doors_expected"), [(0.0, 5 * 4 - 1), (1.0, 5 * 3 + 4 * 4)])
def test_rooms_door_count_and_width(extra, doors_expected):
    room, door, wall = 10, 3, 2
    free = rooms(wall + 5 * (room + wall), wall + 4 * (room + wall), room=room, door=door,
                 wall=wall, extra=extra, seed=2)
    # 5 x 4 rooms of 10 x 10; each door is door x wall cells of opened wall.
    assert free.sum() == 20 * room * room + doors_expected * door * wall
    assert region_count(free) == 1
    assert free[:wall].sum() == 0 and free[:, :wall].sum() == 0


def test_rooms_door_clipped_to_room():
    free = rooms(40, 40, room=4, door=9, wall=1, seed=0)
    assert region_count(free) == 1


# -- forest, caves, warehouse, serpentine -------------------------------------
def test_forest_density_controls_coverage():
    fractions = [forest(384, 384, density=d, seed=3).mean() for d in (0.05, 0.2, 0.35)]
    assert fractions[0] > fractions[1] > fractions[2]
    # The Boolean model keeps the expected coverage close to density.
    assert 0.74 <= fractions[1] <= 0.82
    assert forest(64, 64, density=0.0).sum() == 62 * 62


def test_forest_radius_sets_tree_size():
    free = forest(256, 256, density=0.02, radius=(4.0, 4.0), seed=1)
    labels, n = ndimage.label(~free[1:-1, 1:-1], structure=CROSS)
    sizes = np.bincount(labels.ravel())[1:]
    # An isolated disc of radius 4 covers about pi * 16 ~ 50 cell centres.
    assert n > 10 and 45 <= np.median(sizes) <= 55


def test_caves_fill_controls_openness():
    assert caves(256, 256, fill=0.40, seed=2).mean() > caves(256, 256, fill=0.50, seed=2).mean()
    raw = caves(64, 64, fill=0.3, steps=0, seed=1)
    assert region_count(raw) == 1 and border_blocked(raw)


def test_warehouse_shelves_are_rectangles():
    free = warehouse(100, 200, shelf_width=2, aisle=4, shelf_length=24, cross_aisle=6,
                     missing=0.0, seed=0)
    labels, n = ndimage.label(~free[1:-1, 1:-1], structure=CROSS)
    assert n == (98 - 4) // 6 * ((198 - 6) // 30)
    for box in ndimage.find_objects(labels):
        assert (box[0].stop - box[0].start, box[1].stop - box[1].start) == (2, 24)
    assert (~free[1:-1, 1:-1]).sum() == n * 2 * 24
    assert warehouse(100, 200, missing=0.5, seed=0).mean() > free.mean()


def test_serpentine_is_a_single_path():
    free = serpentine(41, 30, corridor=1, wall=1)
    assert edge_count(free) == free.sum() - 1
    assert degrees(free).max() == 2
    assert region_count(free) == 1
    wide = serpentine(64, 64, corridor=4, wall=2)
    assert wide[1:5, 1:-1].all() and not wide[5:7, 1:-5].any() and wide[5:7, -5:-1].all()


# -- polygons and figure 1 ----------------------------------------------------
def test_fill_polygon_triangle_by_hand():
    # Hypotenuse x + y = 4.5: centres with row + col <= 4 are inside.
    got = fill_polygon((6, 6), [(-0.5, -0.5), (5.0, -0.5), (-0.5, 5.0)])
    expected = np.array(
        [
            [1, 1, 1, 1, 1, 0],
            [1, 1, 1, 1, 0, 0],
            [1, 1, 1, 0, 0, 0],
            [1, 1, 0, 0, 0, 0],
            [1, 0, 0, 0, 0, 0],
            [0, 0, 0, 0, 0, 0],
        ],
        dtype=bool,
    )
    np.testing.assert_array_equal(got, expected)


def test_fill_polygon_axes_and_concave_by_hand():
    # A U shape in (x=col, y=row) on a non-square grid: x across, y down.
    u = [(0.5, 0.5), (1.5, 0.5), (1.5, 2.5), (3.5, 2.5), (3.5, 0.5), (4.5, 0.5),
         (4.5, 3.5), (0.5, 3.5)]
    expected = np.array(
        [
            [0, 0, 0, 0, 0, 0],
            [0, 1, 0, 0, 1, 0],
            [0, 1, 0, 0, 1, 0],
            [0, 1, 1, 1, 1, 0],
            [0, 0, 0, 0, 0, 0],
        ],
        dtype=bool,
    )
    np.testing.assert_array_equal(fill_polygon((5, 6), u), expected)
    np.testing.assert_array_equal(fill_polygon((5, 6), u[::-1]), expected)  # orientation-free


def test_fill_polygon_boundary_rule_and_clipping():
    # Centres on the top/left boundary are in, on the bottom/right boundary out.
    got = fill_polygon((5, 6), [(1, 1), (4, 1), (4, 3), (1, 3)])
    expected = np.zeros((5, 6), dtype=bool)
    expected[1:3, 1:4] = True
    np.testing.assert_array_equal(got, expected)
    # Partly off the grid: clipped, no error; wholly off: empty.
    big = fill_polygon((4, 4), [(-10, -10), (10, -10), (10, 10), (-10, 10)])
    assert big.all()
    assert not fill_polygon((4, 4), [(10, 10), (12, 10), (12, 12)]).any()
    with pytest.raises(ValueError):
        fill_polygon((4, 4), [(0, 0), (1, 1)])


def pnpoly(x: float, y: float, poly) -> bool:
    inside = False
    for (x0, y0), (x1, y1) in zip(poly, poly[1:] + poly[:1], strict=True):
        if (y0 > y) != (y1 > y) and x < x0 + (y - y0) * (x1 - x0) / (y1 - y0):
            inside = not inside
    return inside


def test_fill_polygon_matches_point_by_point():
    rng = np.random.default_rng(0)
    for _ in range(5):
        poly = [tuple(p) for p in rng.uniform(-2, 14, size=(7, 2))]  # self-intersecting too
        got = fill_polygon((12, 11), poly)
        want = np.array([[pnpoly(c, r, poly) for c in range(11)] for r in range(12)])
        np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("size", [16, 64, 200])
def test_fig1_three_obstacles_in_closed_room(size):
    free = fig1(size)
    assert free.shape == (size, size)
    assert region_count(free) == 1 and border_blocked(free)
    assert free[1:-1, 1:-1].mean() > 0.7
    # Rasterised obstacles can hang together by a corner only: count 8-connected.
    assert ndimage.label(~free[1:-1, 1:-1], structure=np.ones((3, 3)))[1] == 3


def shoelace(poly) -> float:
    x, y = np.asarray(poly, dtype=float).T
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


@pytest.mark.parametrize("size", [64, 256])
def test_fig1_scales_with_size(size):
    area = sum(shoelace(p) for p in FIG1_OBSTACLES)  # in units of size**2
    obstacles = (~fig1(size)[1:-1, 1:-1]).sum() / size**2
    assert abs(obstacles - area) < 0.1 * area


# -- doors and the L corridor -------------------------------------------------
def robot_components(free: np.ndarray, rows: int, cols: int) -> int:
    """Regions of the configuration space of a fixed rows x cols rectangle."""
    cspace = ndimage.binary_erosion(free, structure=np.ones((rows, cols), dtype=bool))
    return region_count(cspace)


def test_doors_force_a_10x3_robot_to_turn():
    free = doors(150, 170, door=6, wall=3, seed=3)
    assert robot_components(free, 10, 3) == 1  # upright: through every door
    assert robot_components(free, 3, 10) > 1  # lengthwise along the corridor: rooms cut off
    # The door is exactly 6 wide: a 7-wide upright block no longer gets in.
    assert robot_components(free, 10, 6) == 1
    assert robot_components(free, 10, 7) > 1


def test_doors_rejects_door_wider_than_room():
    with pytest.raises(ValueError):
        doors(200, 200, door=30, room=24)


@pytest.mark.parametrize("width", [8, 9, 10])
def test_l_corridor_width(width):
    free = l_corridor(80, width=width)
    assert region_count(free) == 1 and border_blocked(free)
    counts_per_row = free.sum(axis=1)
    assert counts_per_row.max() > 4 * width  # the horizontal leg
    assert np.median(counts_per_row[counts_per_row > 0]) == width  # the vertical leg
    assert np.median(free.sum(axis=0)[free.sum(axis=0) > 0]) == width


# -- random free cells --------------------------------------------------------
def test_random_free_cells():
    free = caves(128, 128, seed=1)
    rows, cols = random_free_cells(free, 50, seed=9)
    assert rows.shape == cols.shape == (50,)
    assert free[rows, cols].all()
    assert len(set(zip(rows.tolist(), cols.tolist(), strict=True))) == 50
    again = random_free_cells(free, 50, seed=9)
    np.testing.assert_array_equal(rows, again[0])
    np.testing.assert_array_equal(cols, again[1])
    every = random_free_cells(free, int(free.sum()), seed=0)
    assert len(set(zip(*(a.tolist() for a in every), strict=True))) == free.sum()
    assert random_free_cells(free, 0)[0].size == 0


def test_random_free_cells_too_many():
    free = l_corridor(40, width=8)
    with pytest.raises(ValueError):
        random_free_cells(free, int(free.sum()) + 1, seed=0)
    with pytest.raises(ValueError):
        random_free_cells(free, -1)


# -- bad parameters -----------------------------------------------------------
@pytest.mark.parametrize(
    "call",
    [
        lambda: maze(2, 2),
        lambda: maze(64, 64, corridor=0),
        lambda: rooms(64, 64, wall=0),
        lambda: forest(64, 64, density=1.0),
        lambda: forest(64, 64, radius=(3.0, 2.0)),
        lambda: caves(64, 64, fill=1.5),
        lambda: caves(64, 64, fill=1.0),  # all rock: no free space to return
        lambda: warehouse(8, 8, aisle=4),
        lambda: serpentine(64, 5, corridor=4),
        lambda: fig1(8),
        lambda: l_corridor(12, width=10),
        lambda: doors(40, 200),
    ],
)
def test_bad_parameters_raise(call):
    with pytest.raises(ValueError):
        call()


# -- large maps ---------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", NAMES)
def test_family_at_4096(name):
    free = FAMILIES[name](4096, 4096, 0)
    assert free.shape == (4096, 4096) and free.dtype == bool
    assert region_count(free) == 1
    assert border_blocked(free)
    lo, hi = FREE_RANGE[name]
    assert lo <= free.mean() <= hi


@pytest.mark.slow
@pytest.mark.parametrize("size", [2048, 4096])
@pytest.mark.parametrize("corridor", [1, 3])
def test_maze_perfect_at_large_sizes(size, corridor):
    free = maze(size, size, corridor=corridor, wall=1, seed=1)
    g = maze_cell_graph(free, corridor, 1)
    assert int(g["right"].sum() + g["down"].sum()) == g["ny"] * g["nx"] - 1
    assert region_count(free) == 1
    if corridor == 1:
        assert edge_count(free) == free.sum() - 1
