"""Helpers shared by the map generators: argument checks, regions, lattices."""

from __future__ import annotations

import numpy as np
from scipy import ndimage, sparse
from scipy.sparse.csgraph import minimum_spanning_tree

from ..core.grid import FOUR_CONNECTED as _CROSS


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
