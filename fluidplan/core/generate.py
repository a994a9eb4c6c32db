"""Generated map families for tests, benchmarks and figures.

Every generator returns a boolean array ``free`` of shape ``(height, width)``,
indexed ``[row, col]``, ``True`` = free.  The outer ring of cells is blocked
unless a docstring says otherwise, and the free cells always form exactly ONE
4-connected region, because the fluid model solves the potential on one region
(SPEC: the 5-point Laplacian couples 4-neighbours only).  Each docstring says
how that is guaranteed: *by construction*, by *carving connections* (a random
spanning tree), or by *keeping the largest 4-connected component*.

Random generators take ``seed`` and draw everything from
``np.random.default_rng(seed)``, so the same arguments give the same array.
All families are vectorised (no per-cell Python loops) so that a 4096 x 4096
map takes a few seconds on one core; mazes use Kruskal's algorithm through
:func:`scipy.sparse.csgraph.minimum_spanning_tree` on random edge weights.

Only numpy, scipy and the standard library are used here: no file I/O.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy import ndimage, sparse
from scipy.sparse.csgraph import minimum_spanning_tree

__all__ = [
    "FAMILIES",
    "caves",
    "doors",
    "fig1",
    "fill_polygon",
    "forest",
    "keep_largest_region",
    "l_corridor",
    "maze",
    "random_free_cells",
    "rooms",
    "serpentine",
    "warehouse",
]

#: 4-connectivity, the neighbourhood of the 5-point Laplacian.
_CROSS = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)


# -- shared helpers -----------------------------------------------------------
def _check_int(name: str, value: int, minimum: int = 1) -> int:
    """Return ``value`` as an int, or raise ``ValueError`` if it is below ``minimum``."""
    if isinstance(value, bool) or int(value) != value:
        raise ValueError(f"{name} must be an integer, got {value!r}")
    value = int(value)
    if value < minimum:
        raise ValueError(f"{name} must be >= {minimum}, got {value}")
    return value


def _check_shape(height: int, width: int, minimum: int = 3) -> tuple[int, int]:
    # Three cells is the least that leaves an interior inside a blocked border.
    return _check_int("height", height, minimum), _check_int("width", width, minimum)


def _block_border(free: np.ndarray) -> np.ndarray:
    """Block the outer ring of cells in place and return ``free``."""
    free[0, :] = free[-1, :] = False
    free[:, 0] = free[:, -1] = False
    return free


def keep_largest_region(free: np.ndarray) -> np.ndarray:
    """Keep only the largest 4-connected free region.

    Parameters
    ----------
    free : ndarray of bool
        Free mask, ``True`` = free.

    Returns
    -------
    ndarray of bool
        A new mask holding the largest region only (ties go to the lowest
        label, i.e. the region met first in row-major order).

    Raises
    ------
    ValueError
        If there are no free cells at all.
    """
    labels, count = ndimage.label(free, structure=_CROSS)
    if count == 0:
        raise ValueError("the generated map has no free cells; relax the parameters")
    if count == 1:
        return labels == 1
    sizes = np.bincount(labels.ravel(), minlength=count + 1)
    sizes[0] = 0  # label 0 is the obstacles
    return labels == int(np.argmax(sizes))


def _alternating(walls: int, cells: np.ndarray) -> np.ndarray:
    """Run lengths ``[wall, cell_0, wall, cell_1, ..., cell_n-1, wall]``."""
    runs = np.full(2 * len(cells) + 1, walls, dtype=np.int64)
    runs[1::2] = cells
    return runs


def _centre(block: np.ndarray, height: int, width: int) -> np.ndarray:
    """Place ``block`` in the middle of a blocked ``height x width`` canvas."""
    out = np.zeros((height, width), dtype=bool)
    top = (height - block.shape[0]) // 2
    left = (width - block.shape[1]) // 2
    out[top:top + block.shape[0], left:left + block.shape[1]] = block
    return out


def _lattice_graph(ny: int, nx: int) -> tuple[np.ndarray, np.ndarray]:
    """CSR ``(indptr, indices)`` of the ``ny x nx`` 4-connected lattice, upper triangle.

    Node ``(i, j)`` is ``i * nx + j``; each node stores its right neighbour,
    then the one below.  Building CSR directly skips a COO round trip (and its
    duplicate summing), which matters at 4 million nodes.
    """
    n = ny * nx
    node = np.arange(n, dtype=np.int64)
    has_right = (node % nx) < nx - 1
    has_down = node < n - nx
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(has_right.astype(np.int64) + has_down, out=indptr[1:])
    indices = np.empty(int(indptr[-1]), dtype=np.int64)
    start = indptr[:-1]
    indices[start[has_right]] = node[has_right] + 1
    indices[(start + has_right)[has_down]] = node[has_down] + nx
    return indptr, indices


def _spanning_tree(ny: int, nx: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """A random spanning tree of the ``ny x nx`` 4-connected lattice (Kruskal).

    Returns
    -------
    right : ndarray of bool, shape (ny, nx - 1)
        ``right[i, j]``: the tree joins node ``(i, j)`` to ``(i, j + 1)``.
    down : ndarray of bool, shape (ny - 1, nx)
        ``down[i, j]``: the tree joins node ``(i, j)`` to ``(i + 1, j)``.
    """
    right = np.zeros((ny, nx - 1), dtype=bool)
    down = np.zeros((ny - 1, nx), dtype=bool)
    indptr, indices = _lattice_graph(ny, nx)
    if indices.size == 0:  # a single node is already a tree
        return right, down
    # i.i.d. weights = a uniformly random edge order, which is Kruskal's maze;
    # they lie in [1, 2) because csgraph reads an explicit 0 as "no edge".
    weights = rng.random(indices.size) + 1.0
    n = ny * nx
    itype = np.int32 if n < 2**31 else np.int64
    graph = sparse.csr_matrix((weights, indices.astype(itype), indptr.astype(itype)),
                              shape=(n, n))
    tree = minimum_spanning_tree(graph, overwrite=True).tocoo()
    a = np.minimum(tree.row, tree.col).astype(np.int64)
    b = np.maximum(tree.row, tree.col).astype(np.int64)
    horizontal = (b == a + 1) & (a // nx == b // nx)
    ah, av = a[horizontal], a[~horizontal]
    right[ah // nx, ah % nx] = True
    down[av // nx, av % nx] = True
    return right, down


def _lattice(right: np.ndarray, down: np.ndarray) -> np.ndarray:
    """The ``(2ny+1) x (2nx+1)`` wall/cell lattice of a graph on an ``ny x nx`` grid.

    Nodes sit at odd/odd positions, an edge between two nodes at the position
    between them, walls everywhere else (including the outer ring).
    """
    ny, nx = down.shape[0] + 1, right.shape[1] + 1
    lat = np.zeros((2 * ny + 1, 2 * nx + 1), dtype=bool)
    lat[1::2, 1::2] = True
    lat[1::2, 2:-1:2] = right
    lat[2:-1:2, 1::2] = down
    return lat


def _even_split(total: int, parts: int) -> np.ndarray:
    """``parts`` integers that differ by at most one and sum to ``total``."""
    sizes = np.full(parts, total // parts, dtype=np.int64)
    sizes[: total % parts] += 1
    return sizes


def _carve_blocks(
    free: np.ndarray, rows0: np.ndarray, nrows: int, cols0: np.ndarray, ncols: int
) -> None:
    """Set ``free[r0:r0+nrows, c0:c0+ncols] = True`` for every pair, in one shot."""
    if len(rows0) == 0:
        return
    rr = np.asarray(rows0)[:, None, None] + np.arange(nrows)[None, :, None]
    cc = np.asarray(cols0)[:, None, None] + np.arange(ncols)[None, None, :]
    free[rr, cc] = True


# -- 1. rooms -----------------------------------------------------------------
def rooms(
    height: int,
    width: int,
    room: int = 16,
    door: int = 4,
    wall: int = 1,
    extra: float = 0.25,
    seed: int = 0,
) -> np.ndarray:
    """A grid of rooms separated by walls, with doors between neighbours.

    Parameters
    ----------
    height, width : int
        Map shape in cells.
    room : int
        Target interior side of a room; the actual sides differ by at most one
        cell so that the rooms tile the map exactly.
    door : int
        Door width in cells (clipped to the smallest room side).  A door runs
        through the whole wall thickness.
    wall : int
        Wall thickness, also used for the outer wall.
    extra : float
        Probability that a wall not needed for connectivity still gets a door;
        0 gives a tree of rooms, 1 puts a door in every wall.
    seed : int
        Seed of ``np.random.default_rng``.

    Returns
    -------
    ndarray of bool, shape (height, width)
        ``True`` = free.

    Notes
    -----
    One region by *carving connections*: the doors always include a random
    spanning tree of the room lattice, so every room is reachable.  Door
    positions along each wall are uniform.
    """
    height, width = _check_shape(height, width)
    room, door = _check_int("room", room), _check_int("door", door)
    wall = _check_int("wall", wall)
    if not 0.0 <= extra <= 1.0:
        raise ValueError(f"extra must be in [0, 1], got {extra!r}")
    rng = np.random.default_rng(seed)
    ny = max(1, round((height - wall) / (room + wall)))
    nx = max(1, round((width - wall) / (room + wall)))
    row_sizes = _even_split(height - (ny + 1) * wall, ny)
    col_sizes = _even_split(width - (nx + 1) * wall, nx)
    if row_sizes.min() < 1 or col_sizes.min() < 1:
        raise ValueError(f"a {height}x{width} map is too small for wall={wall}")
    right, down = _spanning_tree(ny, nx, rng)
    # Extra doors make loops, so a planner sees more than one way round.
    right |= rng.random(right.shape) < extra
    down |= rng.random(down.shape) < extra
    row_runs, col_runs = _alternating(wall, row_sizes), _alternating(wall, col_sizes)
    cells = np.zeros((2 * ny + 1, 2 * nx + 1), dtype=bool)
    cells[1::2, 1::2] = True
    free = np.repeat(np.repeat(cells, row_runs, axis=0), col_runs, axis=1)
    row_start = (np.cumsum(row_runs) - row_runs)[1::2]  # first row of each room
    col_start = (np.cumsum(col_runs) - col_runs)[1::2]
    _carve_doors(free, right, row_start, row_sizes, col_start + col_sizes, door, wall, rng)
    _carve_doors(free.T, down.T, col_start, col_sizes, row_start + row_sizes, door, wall, rng)
    return free


def _carve_doors(
    free: np.ndarray,
    edges: np.ndarray,
    along_start: np.ndarray,
    along_size: np.ndarray,
    wall_start: np.ndarray,
    door: int,
    wall: int,
    rng: np.random.Generator,
) -> None:
    """Open a door in each wall between left/right room pairs flagged in ``edges``.

    Written for vertical walls (doors run along rows); pass transposed views
    for horizontal walls.
    """
    door = int(min(door, along_size.min()))
    i, j = np.nonzero(edges)
    offset = rng.integers(0, along_size[i] - door + 1)
    _carve_blocks(free, along_start[i] + offset, door, wall_start[j], wall)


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


# -- 4. warehouse -------------------------------------------------------------
def warehouse(
    height: int,
    width: int,
    shelf_width: int = 2,
    aisle: int = 4,
    shelf_length: int = 24,
    cross_aisle: int = 6,
    missing: float = 0.1,
    seed: int = 0,
) -> np.ndarray:
    """Rows of long shelves (along the columns) with aisles and cross aisles.

    Parameters
    ----------
    height, width : int
        Map shape in cells.
    shelf_width : int
        Shelf thickness (rows).
    aisle : int
        Aisle width between shelf rows, and the margin above the first and
        below the last row.
    shelf_length : int
        Length (columns) of one shelf segment between cross aisles.
    cross_aisle : int
        Cross-aisle width between segments, and the margin left and right.
    missing : float
        Probability that a shelf segment is absent (an open floor patch).
    seed : int
        Seed of ``np.random.default_rng`` (used for the missing segments).

    Returns
    -------
    ndarray of bool, shape (height, width)

    Notes
    -----
    One region *by construction*: shelves are disjoint rectangles, each ringed
    by free aisles that reach a free margin along the blocked border.  The
    shelf pattern is centred; leftover cells widen the margins.
    """
    height, width = _check_shape(height, width)
    shelf_width, aisle = _check_int("shelf_width", shelf_width), _check_int("aisle", aisle)
    shelf_length = _check_int("shelf_length", shelf_length)
    cross_aisle = _check_int("cross_aisle", cross_aisle)
    if not 0.0 <= missing <= 1.0:
        raise ValueError(f"missing must be in [0, 1], got {missing!r}")
    rng = np.random.default_rng(seed)
    row_band, n_rows = _bands(height, shelf_width, aisle, "height")
    col_band, n_cols = _bands(width, shelf_length, cross_aisle, "width")
    present = rng.random((n_rows, n_cols)) >= missing
    # -1 marks "not in a shelf"; index with a padded table so -1 maps to False.
    table = np.zeros((n_rows + 1, n_cols + 1), dtype=bool)
    table[:-1, :-1] = present
    shelves = table[row_band[:, None], col_band[None, :]]
    return _block_border(~shelves)


def _bands(size: int, band: int, gap: int, name: str) -> tuple[np.ndarray, int]:
    """Index of the band each position belongs to (-1 in gaps), and the band count.

    Bands of ``band`` cells are separated by ``gap`` cells, with a ``gap``
    margin inside the one-cell border at both ends, centred.
    """
    inner = size - 2
    count = (inner - gap) // (band + gap)
    if count < 1:
        raise ValueError(f"{name}={size} is too small for one shelf ({band}) and margins ({gap})")
    used = gap + count * (band + gap)
    first = 1 + (inner - used) // 2 + gap
    t = np.arange(size) - first
    pitch = band + gap
    inside = (t >= 0) & (t % pitch < band) & (t // pitch < count)
    return np.where(inside, t // pitch, -1), count


# -- 5. serpentine ------------------------------------------------------------
def serpentine(height: int, width: int, corridor: int = 4, wall: int = 2) -> np.ndarray:
    """One long boustrophedon corridor.

    Parameters
    ----------
    height, width : int
        Map shape in cells.
    corridor : int
        Corridor width; also the width of each U-turn opening.
    wall : int
        Thickness of the walls between corridor legs.

    Returns
    -------
    ndarray of bool, shape (height, width)

    Notes
    -----
    Deterministic (no seed).  Horizontal legs run the full interior width; the
    wall under leg ``k`` opens at the right end for even ``k``, at the left end
    for odd ``k``, so there is a single path from the top-left to the end of
    the last leg.  One region *by construction*.  Rows left over at the bottom
    are blocked.
    """
    height, width = _check_shape(height, width)
    corridor, wall = _check_int("corridor", corridor), _check_int("wall", wall)
    if width - 2 <= corridor:
        raise ValueError(f"width={width} leaves no wall beside a {corridor}-wide turn")
    pitch = corridor + wall
    legs = (height - 2 + wall) // pitch
    if legs < 1:
        raise ValueError(f"height={height} is too small for a {corridor}-wide corridor")
    t = np.arange(height) - 1
    leg = t // pitch
    in_leg = (t >= 0) & (t % pitch < corridor) & (leg < legs)
    in_turn = (t >= 0) & (t % pitch >= corridor) & (leg < legs - 1)
    col = np.arange(width)
    interior = (col >= 1) & (col < width - 1)
    right_gap = (col >= width - 1 - corridor) & interior
    left_gap = (col >= 1) & (col < 1 + corridor)
    free = in_leg[:, None] & interior[None, :]
    free |= (in_turn & (leg % 2 == 0))[:, None] & right_gap[None, :]
    free |= (in_turn & (leg % 2 == 1))[:, None] & left_gap[None, :]
    return free


# -- 6. maze ------------------------------------------------------------------
def maze(height: int, width: int, corridor: int = 1, wall: int = 1, seed: int = 0) -> np.ndarray:
    """A perfect maze: exactly one path between any two maze cells.

    Parameters
    ----------
    height, width : int
        Map shape in cells.
    corridor : int
        Corridor width (the side of a maze cell).
    wall : int
        Wall thickness, also of the outer wall.
    seed : int
        Seed of ``np.random.default_rng``.

    Returns
    -------
    ndarray of bool, shape (height, width)

    Notes
    -----
    Kruskal's maze: a minimum spanning tree of the ``ny x nx`` lattice of maze
    cells under uniform random edge weights, with ``ny = (height - wall) //
    (corridor + wall)`` (same for ``nx``).  Each tree edge opens the wall
    between two cells over the full corridor width.  With ``corridor = wall =
    1`` the 4-connected free-cell graph itself is a tree.  One region by
    *carving connections* (a spanning tree).  The maze is centred; leftover
    rows and columns widen the outer wall.
    """
    height, width = _check_shape(height, width)
    corridor, wall = _check_int("corridor", corridor), _check_int("wall", wall)
    pitch = corridor + wall
    ny, nx = (height - wall) // pitch, (width - wall) // pitch
    if ny < 1 or nx < 1:
        raise ValueError(f"a {height}x{width} map is too small for corridor={corridor}, "
                         f"wall={wall}")
    rng = np.random.default_rng(seed)
    lat = _lattice(*_spanning_tree(ny, nx, rng))
    if corridor > 1 or wall > 1:
        lat = np.repeat(lat, _alternating(wall, np.full(ny, corridor)), axis=0)
        lat = np.repeat(lat, _alternating(wall, np.full(nx, corridor)), axis=1)
    return _centre(lat, height, width)


# -- 7. figure 1 --------------------------------------------------------------
def fill_polygon(shape: tuple[int, int], vertices: Sequence[Sequence[float]]) -> np.ndarray:
    """Rasterise a polygon by the cell-centre-inside test.

    Parameters
    ----------
    shape : (int, int)
        ``(height, width)`` of the output.
    vertices : sequence of (x, y)
        Polygon vertices in grid coordinates, ``x`` = column, ``y`` = row,
        cell centres at integers; the polygon closes itself.

    Returns
    -------
    ndarray of bool, shape ``shape``
        ``True`` where the cell centre lies inside the polygon.

    Notes
    -----
    Even-odd rule with a ray towards ``+x`` (PNPOLY), evaluated for all cells
    of the polygon's bounding box at once, one edge at a time.  An edge counts
    for the rows ``y`` with ``min(y0, y1) <= y < max(y0, y1)`` and for the
    centres strictly left of it (half-open), so a centre exactly on the top or
    left boundary is in, on the bottom or right boundary out, and two polygons
    sharing an edge never both claim a centre on it.
    Self-intersecting polygons follow the even-odd rule.
    """
    height, width = (int(s) for s in shape)
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise ValueError("vertices must be a sequence of at least three (x, y) pairs")
    if not np.isfinite(v).all():
        raise ValueError("vertices must be finite")
    out = np.zeros((height, width), dtype=bool)
    x, y = v[:, 0], v[:, 1]
    r0, r1 = max(0, math.ceil(y.min())), min(height - 1, math.floor(y.max()))
    c0, c1 = max(0, math.ceil(x.min())), min(width - 1, math.floor(x.max()))
    if r0 > r1 or c0 > c1:
        return out
    rows = np.arange(r0, r1 + 1, dtype=np.float64)[:, None]
    cols = np.arange(c0, c1 + 1, dtype=np.float64)[None, :]
    inside = np.zeros((len(rows), cols.shape[1]), dtype=bool)
    for (x0, y0), (x1, y1) in zip(v, np.roll(v, -1, axis=0), strict=True):
        if y0 == y1:
            continue  # a horizontal edge is never crossed by a horizontal ray
        spans = (y0 > rows) != (y1 > rows)
        x_cross = x0 + (rows - y0) * (x1 - x0) / (y1 - y0)
        inside ^= spans & (cols < x_cross)
    out[r0:r1 + 1, c0:c1 + 1] = inside
    return out


#: The three obstacles of :func:`fig1`, in fractions of the room side (x, y).
_FIG1_OBSTACLES = (
    ((0.14, 0.20), (0.42, 0.14), (0.26, 0.44)),  # triangle
    ((0.56, 0.24), (0.84, 0.16), (0.88, 0.44), (0.60, 0.48)),  # quadrilateral
    ((0.30, 0.62), (0.50, 0.56), (0.64, 0.72), (0.50, 0.88), (0.28, 0.80)),  # pentagon
)


def fig1(size: int = 64) -> np.ndarray:
    """A closed square room with three polygonal obstacles, after Fig. 1 of Li & Bui.

    Parameters
    ----------
    size : int
        Side of the square map in cells (at least 16).

    Returns
    -------
    ndarray of bool, shape (size, size)

    Notes
    -----
    A triangle, a quadrilateral and a pentagon, defined in fractions of the
    side and scaled with ``size``; rasterised with :func:`fill_polygon`.  The
    obstacles are at least ~0.07 of the side from each other and from the
    walls, so the free space is one region by construction; the largest
    4-connected component is kept anyway as a guard against rasterisation
    at small sizes.
    """
    size = _check_int("size", size, minimum=16)
    obstacles = np.zeros((size, size), dtype=bool)
    for poly in _FIG1_OBSTACLES:
        # Fractions measure from the room's outer edge (x = -0.5) to the far edge.
        obstacles |= fill_polygon((size, size), np.asarray(poly) * size - 0.5)
    return keep_largest_region(_block_border(~obstacles))


# -- 8. doors and the L corridor ----------------------------------------------
_WALL, _ROOM, _CORRIDOR = 0, 1, 2


def doors(
    height: int,
    width: int,
    door: int = 6,
    wall: int = 3,
    corridor: int = 14,
    room: int = 24,
    seed: int = 0,
) -> np.ndarray:
    """Corridors lined with rooms; each room opens on its corridor by one door.

    Parameters
    ----------
    height, width : int
        Map shape in cells.
    door : int
        Door width (must be <= ``room``).  Doors go through the whole wall.
    wall : int
        Thickness of every wall, the outer wall included.
    corridor : int
        Corridor width.  The default 14 lets a 10 x 3 robot (diagonal ~10.4)
        turn on the spot.
    room : int
        Room side.
    seed : int
        Seed of ``np.random.default_rng`` (door positions along the walls).

    Returns
    -------
    ndarray of bool, shape (height, width)

    Notes
    -----
    Layout: a vertical spine corridor on the left; horizontal corridors leave
    it to the right, with a row of ``room x room`` rooms on either side.
    With the defaults a 10 x 3 rectangle travelling along a corridor must
    turn to pass a 6-wide door in the 3-thick wall.  One region *by
    construction*: every room has a door onto a corridor and every corridor
    meets the spine.  The layout is centred; leftover rows and columns
    thicken the outer wall.
    """
    height, width = _check_shape(height, width)
    door, wall = _check_int("door", door), _check_int("wall", wall)
    corridor, room = _check_int("corridor", corridor), _check_int("room", room)
    if door > room:
        raise ValueError(f"door={door} is wider than room={room}")
    rng = np.random.default_rng(seed)
    row_kind, row_len = _door_rows(height, wall, room, corridor)
    n_cols = (width - corridor - 2 * wall) // (room + wall)
    if n_cols < 1:
        raise ValueError(f"width={width} is too small for the spine and one room")
    col_kind = [_WALL, _CORRIDOR] + [_WALL, _ROOM] * n_cols + [_WALL]
    col_len = _pad_ends([wall, corridor] + [wall, room] * n_cols + [wall], width)
    rk = np.repeat(row_kind, row_len)
    ck = np.repeat(col_kind, col_len)
    interior_rows = np.arange(height) >= row_len[0]
    interior_rows &= np.arange(height) < height - row_len[-1]
    corridor_cols = np.arange(width) >= col_len[0]
    corridor_cols &= np.arange(width) < width - col_len[-1]
    free = (rk == _CORRIDOR)[:, None] & corridor_cols[None, :]
    free |= interior_rows[:, None] & (ck == _CORRIDOR)[None, :]
    free |= (rk == _ROOM)[:, None] & (ck == _ROOM)[None, :]
    _carve_room_doors(free, row_kind, row_len, col_kind, col_len, room, door, wall, rng)
    return free


def _door_rows(height: int, wall: int, room: int, corridor: int) -> tuple[list, list]:
    """Row segments ``W [R W C W R W]* ...``: every room row touches one corridor."""
    kinds, lens = [_WALL], [wall]
    band = [_ROOM, _WALL, _CORRIDOR, _WALL, _ROOM, _WALL]
    band_len = [room, wall, corridor, wall, room, wall]
    half, half_len = band[:4], band_len[:4]
    while height - sum(lens) >= sum(band_len):
        kinds += band
        lens += band_len
    if height - sum(lens) >= sum(half_len):
        kinds += half  # rooms above the last corridor only
        lens += half_len
    if _CORRIDOR not in kinds:
        raise ValueError(f"height={height} is too small for one room row and a corridor")
    return kinds, _pad_ends(lens, height)


def _pad_ends(lens: list, total: int) -> list:
    """Thicken the first and last segments (walls) so the lengths sum to ``total``."""
    extra = total - sum(lens)
    return [lens[0] + extra // 2, *lens[1:-1], lens[-1] + extra - extra // 2]


def _carve_room_doors(
    free: np.ndarray,
    row_kind: list,
    row_len: list,
    col_kind: list,
    col_len: list,
    room: int,
    door: int,
    wall: int,
    rng: np.random.Generator,
) -> None:
    """Open one door per room in the wall between the room and its corridor."""
    row_start = np.concatenate([[0], np.cumsum(row_len)])
    col_start = np.concatenate([[0], np.cumsum(col_len)])
    wall_rows = []
    for s, kind in enumerate(row_kind):
        if kind != _ROOM:
            continue
        below = s + 2 < len(row_kind) and row_kind[s + 2] == _CORRIDOR
        wall_rows.append(row_start[s + 1] if below else row_start[s - 1])
    room_cols = np.array([col_start[s] for s, k in enumerate(col_kind) if k == _ROOM])
    r0 = np.repeat(wall_rows, len(room_cols))
    c0 = np.tile(room_cols, len(wall_rows))
    c0 = c0 + rng.integers(0, room - door + 1, size=c0.size)
    _carve_blocks(free, r0, wall, c0, door)


def l_corridor(size: int = 64, width: int = 9) -> np.ndarray:
    """An L-shaped corridor in a square map.

    Parameters
    ----------
    size : int
        Side of the square map.
    width : int
        Corridor width (8-10 suits the 10 x 3 robot tests).

    Returns
    -------
    ndarray of bool, shape (size, size)

    Notes
    -----
    A vertical leg down the left side and a horizontal leg along the bottom,
    both ``width`` wide, inside a margin of ``max(2, size // 8)`` blocked
    cells.  Deterministic; one region by construction.
    """
    size = _check_int("size", size, minimum=3)
    width = _check_int("width", width)
    margin = max(2, size // 8)
    if size - 2 * margin < width + 1:
        raise ValueError(f"size={size} is too small for a {width}-wide L corridor")
    free = np.zeros((size, size), dtype=bool)
    free[margin:size - margin, margin:margin + width] = True
    free[size - margin - width:size - margin, margin:size - margin] = True
    return free


# -- 9. random free cells -----------------------------------------------------
def random_free_cells(
    free: np.ndarray, n: int, seed: int = 0
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` distinct free cells drawn uniformly at random.

    Parameters
    ----------
    free : ndarray of bool, shape (height, width)
        Free mask.
    n : int
        Number of cells.
    seed : int
        Seed of ``np.random.default_rng``.

    Returns
    -------
    rows, cols : ndarray of int64, shape (n,)
        Cell indices, in random order.

    Raises
    ------
    ValueError
        If ``n`` is negative or there are fewer than ``n`` free cells.
    """
    free = np.asarray(free, dtype=bool)
    if free.ndim != 2:
        raise ValueError(f"free must be a 2D array, got shape {free.shape}")
    n = _check_int("n", n, minimum=0)
    cells = np.flatnonzero(free)
    if cells.size < n:
        raise ValueError(f"asked for {n} free cells but the map has only {cells.size}")
    rng = np.random.default_rng(seed)
    pick = cells[rng.choice(cells.size, size=n, replace=False)]
    rows, cols = np.divmod(pick, free.shape[1])
    return rows.astype(np.int64), cols.astype(np.int64)


# -- 10. registry -------------------------------------------------------------
#: Map families with one signature ``(height, width, seed) -> free`` and their
#: default parameters.  ``serpentine`` is deterministic and ignores the seed.
FAMILIES: dict[str, Callable[[int, int, int], np.ndarray]] = {
    "rooms": lambda height, width, seed: rooms(height, width, seed=seed),
    "forest": lambda height, width, seed: forest(height, width, seed=seed),
    "caves": lambda height, width, seed: caves(height, width, seed=seed),
    "warehouse": lambda height, width, seed: warehouse(height, width, seed=seed),
    "serpentine": lambda height, width, seed: serpentine(height, width),
    "maze1": lambda height, width, seed: maze(height, width, corridor=1, wall=1, seed=seed),
    "maze3": lambda height, width, seed: maze(height, width, corridor=3, wall=1, seed=seed),
}
