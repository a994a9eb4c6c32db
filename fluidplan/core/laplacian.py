"""The discrete Poisson problem of the fluid model on a masked grid.

Seed Eq. (5)-(8): ``Δφ = -f`` on the free space with ``∂φ/∂n = 0`` on the map
border and on every obstacle face.  On the grid this is the 5-point Laplacian
of the 4-connected free-cell graph: a wall face contributes no flux, it simply
has no edge (DESIGN-NOTES §1).  We solve ``L φ = f`` with the graph Laplacian
``L = D - W`` (``D`` the degree, ``W`` the adjacency), i.e. ``L = -Δ_h`` with
``h = 1``, which is symmetric positive semi-definite with the constants of each
connected region as its null space.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .indexing import index_dtype

__all__ = ["GridGraph", "grid_graph", "apply_laplacian", "laplacian_matrix", "edge_laplacian"]


@dataclass(frozen=True, eq=False)
class GridGraph:
    """The 4-connected graph of a set of cells, numbered in row-major order.

    ``index[r, c]`` is the node of cell ``(r, c)`` or ``-1``; ``rows, cols``
    the cell of each node; ``edges`` an ``(m, 2)`` array of node pairs
    ``i < j``, each edge once.
    """

    mask: np.ndarray
    index: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    edges: np.ndarray

    @property
    def n(self) -> int:
        return int(self.rows.size)

    def scatter(self, values: np.ndarray, fill: float = np.nan) -> np.ndarray:
        """Node values -> an ``H x W`` array, ``fill`` elsewhere."""
        out = np.full(self.mask.shape, fill, dtype=np.float64)
        out[self.rows, self.cols] = values
        return out

    def gather(self, field: np.ndarray) -> np.ndarray:
        """An ``H x W`` array -> its node values."""
        return field[self.rows, self.cols]

    def subgraph(self, keep: np.ndarray) -> GridGraph:
        """The graph of the nodes where ``keep`` is True (a union of whole components)."""
        keep = np.asarray(keep, dtype=bool)
        if keep.all():
            return self
        new = np.cumsum(keep, dtype=np.int64) - 1
        rows, cols = self.rows[keep], self.cols[keep]
        mask = np.zeros_like(self.mask)
        mask[rows, cols] = True
        index = np.full(self.mask.shape, -1, dtype=self.index.dtype)
        index[rows, cols] = np.arange(rows.size, dtype=self.index.dtype)
        e = self.edges[keep[self.edges[:, 0]] & keep[self.edges[:, 1]]]
        return GridGraph(mask=mask, index=index, rows=rows, cols=cols,
                         edges=new[e].astype(self.edges.dtype))


def grid_graph(mask: np.ndarray) -> GridGraph:
    """Build the 4-connected graph of the ``True`` cells of ``mask``."""
    mask = np.ascontiguousarray(mask, dtype=bool)
    rows, cols = np.nonzero(mask)
    n = rows.size
    itype = index_dtype(n)
    index = np.full(mask.shape, -1, dtype=itype)
    index[rows, cols] = np.arange(n, dtype=itype)
    h = mask[:, :-1] & mask[:, 1:]
    v = mask[:-1, :] & mask[1:, :]
    i = np.concatenate([index[:, :-1][h], index[:-1, :][v]])
    j = np.concatenate([index[:, 1:][h], index[1:, :][v]])
    edges = np.stack([i, j], axis=1)
    return GridGraph(mask=mask, index=index, rows=rows.astype(itype),
                     cols=cols.astype(itype), edges=edges)


def laplacian_matrix(graph: GridGraph, weights: np.ndarray | None = None) -> sp.csr_matrix:
    """The graph Laplacian ``L = D - W`` as CSR (``-Δ_h``, Eq. (6) with h = 1)."""
    return edge_laplacian(graph.n, graph.edges[:, 0], graph.edges[:, 1], weights)


def edge_laplacian(n: int, a: np.ndarray, b: np.ndarray, weights: np.ndarray | None = None,
                   degree: np.ndarray | None = None) -> sp.csr_matrix:
    """``L = D - W`` as CSR for the ``n`` nodes and edges ``(a[k], b[k])``.

    ``weights`` default to 1 (the 5-point stencil); ``degree`` (the row sums
    of ``W``) is computed unless the caller already has it.
    """
    w = np.ones(a.size) if weights is None else np.asarray(weights, dtype=np.float64)
    if degree is None:
        degree = np.bincount(a, weights=w, minlength=n) + np.bincount(b, weights=w, minlength=n)
    idx = np.arange(n)
    return sp.csr_matrix((np.concatenate([-w, -w, degree]),
                          (np.concatenate([a, b, idx]), np.concatenate([b, a, idx]))),
                         shape=(n, n))


def apply_laplacian(phi: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """``(L φ)`` on the ``True`` cells of ``mask``, straight from the stencil.

    Written independently of :func:`laplacian_matrix` (array shifts, no graph)
    so it can check a solution: every neighbour inside ``mask`` contributes
    ``φ(P) - φ(N)``; walls and the border contribute nothing (zero flux, Eq. (8)).
    Cells outside ``mask`` come back as NaN.
    """
    mask = np.asarray(mask, dtype=bool)
    p = np.where(mask, phi, 0.0)
    out = np.zeros(mask.shape, dtype=np.float64)
    for axis in (0, 1):
        for shift in (1, -1):
            nb_mask = np.zeros_like(mask)
            nb_val = np.zeros_like(p)
            src = [slice(None)] * 2
            dst = [slice(None)] * 2
            if shift == 1:
                src[axis], dst[axis] = slice(1, None), slice(None, -1)
            else:
                src[axis], dst[axis] = slice(None, -1), slice(1, None)
            nb_mask[tuple(dst)] = mask[tuple(src)]
            nb_val[tuple(dst)] = p[tuple(src)]
            both = mask & nb_mask
            out[both] += p[both] - nb_val[both]
    out[~mask] = np.nan
    return out
