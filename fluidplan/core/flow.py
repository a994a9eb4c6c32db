"""The fluid's velocity ``-∇φ``: one definition, for the tracer and the overlay alike.

Seed Eq. (12): the velocity of an ideal fluid is ``-∇φ``; Eq. (8): no fluid
crosses a wall.  On the grid the velocity lives naturally on the faces between
two cells: ``-(φ_b - φ_a)`` across the face from ``a`` to ``b`` when both are
solved, and exactly 0 across a wall face (Eq. 8).  The velocity at a cell
centre is the mean of its two faces along each axis, so beside a wall it is
half the one-sided difference: the normal flow falls to zero at the wall
instead of jumping there.
"""

from __future__ import annotations

import numpy as np

__all__ = ["velocity"]


def velocity(phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(u, v)`` = ``-∇φ`` at the cell centres; ``u`` along +column, ``v`` along +row.

    ``phi`` is NaN on the cells that were not solved (walls, other regions);
    the velocity there is 0.  Units: φ per cell.

    >>> import numpy as np
    >>> u, v = velocity(np.array([[0.0, 1.0, 2.0]]))
    >>> u.tolist()
    [[-0.5, -1.0, -0.5]]
    """
    phi = np.asarray(phi, dtype=np.float64)
    solved = np.isfinite(phi)
    centre = np.where(solved, phi, 0.0)
    pad = np.pad(centre, 1)
    spad = np.pad(solved, 1)

    def side(rows: slice, cols: slice) -> np.ndarray:
        # a blocked neighbour stands in with the centre's own value: no flow across that face
        return np.where(spad[rows, cols], pad[rows, cols], centre)

    inner = slice(1, -1)
    east = side(inner, slice(2, None))
    west = side(inner, slice(None, -2))
    south = side(slice(2, None), inner)
    north = side(slice(None, -2), inner)
    u = np.where(solved, -(east - west) / 2.0, 0.0)
    v = np.where(solved, -(south - north) / 2.0, 0.0)
    return u, v
