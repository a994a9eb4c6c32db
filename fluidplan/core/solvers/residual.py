"""The independent check of every solver: ``L x`` from the edge list, the relative
residual, float64's rounding floor, and the stall detector built on them.

Nothing here uses a solver's matrices: ``L x = deg x - W x`` is summed straight
from the caller's edges, so a solver cannot grade itself.
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels

__all__ = ["neighbour_sums", "apply_operator", "relative_residual", "residual_floor",
           "residual_and_floor", "StallDetector"]


def neighbour_sums(edges: np.ndarray, n: int, vectors) -> tuple[np.ndarray, list[np.ndarray]]:
    """The degree of every node, and ``W v`` for each ``v`` (``W`` the 0/1 adjacency).

    ``(W v)_i`` is the sum of ``v`` over the neighbours of ``i``, straight from the
    edge list (each edge once, both directions counted).  scipy's compiled COO
    product does it when it loaded (two weighted ``bincount`` passes otherwise).
    """
    a = np.ascontiguousarray(edges[:, 0])
    b = np.ascontiguousarray(edges[:, 1])
    # the compiled kernel checks nothing: every index must name a node, every vector fit
    if a.size:
        lo, hi = min(int(a.min()), int(b.min())), max(int(a.max()), int(b.max()))
        if lo < 0 or hi >= n:
            raise ValueError(f"an edge names node {lo if lo < 0 else hi} of a {n}-node graph")
    deg = np.bincount(a, minlength=n) + np.bincount(b, minlength=n)
    vectors = [np.ascontiguousarray(v, dtype=np.float64) for v in vectors]
    if any(v.shape != (n,) for v in vectors):
        raise ValueError(f"a vector does not have one value per node ({n})")
    coo_matvec = _kernels.COO_MATVEC
    compiled = (coo_matvec is not None and a.dtype == b.dtype
                and a.dtype in (np.dtype(np.int32), np.dtype(np.int64)))
    ones = np.ones(a.size) if compiled else None
    out = []
    for v in vectors:
        if compiled:
            y = np.zeros(n)
            coo_matvec(a.size, a, b, ones, v, y)
            coo_matvec(a.size, b, a, ones, v, y)
        else:
            y = np.bincount(a, weights=v[b], minlength=n)
            y += np.bincount(b, weights=v[a], minlength=n)
        out.append(y)
    return deg, out


def apply_operator(edges: np.ndarray, n: int, x: np.ndarray) -> np.ndarray:
    """``L x`` from the edge list (no matrix kept): ``deg x - W x`` (Eq. 10's 5-point stencil)."""
    deg, (wx,) = neighbour_sums(edges, n, [x])
    y = deg * x
    y -= wx
    return y


def relative_residual(edges: np.ndarray, f: np.ndarray, x: np.ndarray) -> float:
    """``||f - L x|| / ||f||`` (the stopping test reported in ``meta``)."""
    nf = float(np.linalg.norm(f))
    if nf == 0.0:
        return 0.0
    return float(np.linalg.norm(f - apply_operator(edges, f.size, x))) / nf


def residual_floor(edges: np.ndarray, f: np.ndarray, x: np.ndarray) -> float:
    """The smallest relative residual float64 can certify for ``x``.

    Rounding ``φ`` to float64 alone perturbs each ``(L φ)_i`` by up to about
    ``ε (|L| |φ|)_i``; summed over a large maze with ``φ`` spanning orders of
    magnitude (DESIGN-NOTES §3, "dynamic range") this exceeds ``1e-10 ||f||``.
    A residual at or below this floor is as converged as float64 allows; the
    per-cell emission error it implies is still ``~ε |φ|``, far below any
    cell's emission.
    """
    return residual_and_floor(edges, f, x)[1]


def residual_and_floor(edges: np.ndarray, f: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """:func:`relative_residual` and :func:`residual_floor` at once, sharing the passes."""
    nf = float(np.linalg.norm(f))
    if nf == 0.0:
        return 0.0, 0.0
    ax = np.abs(x)
    deg, (wx, wax) = neighbour_sums(edges, f.size, [x, ax])
    lx = deg * x
    lx -= wx
    res = float(np.linalg.norm(f - lx)) / nf
    bound = deg * ax
    bound += wax
    bound += np.abs(f)
    return res, float(np.finfo(np.float64).eps * np.linalg.norm(bound) / nf)


class StallDetector:
    """Tells an iteration to stop once its residual has stalled at float64's floor.

    Where the floor lies above the tolerance (large mazes: DESIGN-NOTES §3) the
    residual can never pass the test, and a plain iteration would run to its
    iteration limit for nothing.  After ``patience`` checks without a 10% gain,
    the floor is computed (one pass); within twice of it the iteration ends and
    the dispatcher judges the result, as it judges every solver's.
    """

    def __init__(self, edges, f, patience: int = 5):
        self.edges, self.f, self.patience = edges, f, patience
        self.best, self.since = math.inf, 0

    def __call__(self, res: float, x: np.ndarray) -> bool:
        if res < 0.9 * self.best:
            self.best, self.since = res, 0
            return False
        self.since += 1
        if self.since < self.patience:
            return False
        self.since = 0
        return res <= 2.0 * residual_floor(self.edges, self.f, x)
