"""Buildings: rooms joined by doors, a warehouse of shelves, doors in walls, an L corridor."""

from __future__ import annotations

import numpy as np

from ._common import (
    _alternating,
    _block_border,
    _carve_blocks,
    _check_int,
    _check_shape,
    _even_split,
    _spanning_tree,
)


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
