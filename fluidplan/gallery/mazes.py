"""Corridor maps: a serpentine and perfect mazes (Kruskal on random weights)."""

from __future__ import annotations

import numpy as np

from ._common import (
    _alternating,
    _centre,
    _check_int,
    _check_shape,
    _lattice,
    _spanning_tree,
)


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
