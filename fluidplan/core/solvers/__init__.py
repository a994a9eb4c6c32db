"""Solvers for ``L φ = f`` on one connected free region (seed §6).

``multigrid``  the hierarchy of :mod:`.multigrid` as a preconditioner for
               flexible CG, K-cycle; the default (``auto``).
``mam``        the seed's MAM: plain multigrid cycles, four grids, three
               sweeps each, for Table I.
``sor``        the seed's GSO, red-black SOR.
``direct``     scipy's sparse LU with one node pinned: the reference.

Every solver reports the relative residual ``||f - L φ|| / ||f||`` it really
reached (recomputed from the result, not taken from a recurrence).  One that
misses its tolerance falls back to a more robust method; if none reaches it,
:class:`~fluidplan.errors.ConvergenceError` is raised.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.sparse.linalg import spsolve

from ...errors import ConvergenceError
from ..laplacian import edge_laplacian
from ..problem import SolverOptions
from . import multigrid as _mg
from .sor import optimal_omega, sor

__all__ = ["SolveInfo", "solve_system", "relative_residual", "residual_floor", "DIRECT_LIMIT",
           "METHODS"]

METHODS = ("multigrid", "mam", "sor", "direct")
#: The largest region the direct solver is tried on as a fallback (cells).
DIRECT_LIMIT = 1_500_000


@dataclass
class SolveInfo:
    """What a solve did; ends up in ``potential.npz``'s ``meta``."""

    solver: str
    requested: str
    iterations: int
    residual: float
    tol: float
    stop: str = "residual"
    update_norm: float | None = None
    seconds: float = 0.0
    attempts: list = field(default_factory=list)
    levels: dict | None = None
    residual_floor: float = 0.0
    converged_by: str = "tolerance"

    def as_dict(self) -> dict:
        upd = self.update_norm
        return {
            "solver": self.solver, "requested": self.requested,
            "iterations": self.iterations, "residual": self.residual, "tol": self.tol,
            "stop": self.stop,
            "update_norm": upd if upd is not None and math.isfinite(upd) else None,
            "seconds": self.seconds,
            "attempts": self.attempts, "levels": self.levels,
            "residual_floor": self.residual_floor, "converged_by": self.converged_by,
        }


def _load_coo_matvec():
    """scipy's compiled ``y += A x`` for a COO matrix, checked once; ``None`` if unusable.

    Private scipy API, so the weighted ``bincount`` stays as the fallback.  On the
    1024² forest (1.6M edges) the two directions of ``W x`` took 4 ms this way and
    36 ms as two weighted bincounts.
    """
    try:
        from scipy.sparse._sparsetools import coo_matvec

        y = np.zeros(2)
        coo_matvec(3, np.array([0, 1, 1], dtype=np.int32), np.array([1, 0, 1], dtype=np.int32),
                   np.ones(3), np.array([2.0, 5.0]), y)
        if y[0] == 5.0 and y[1] == 7.0:
            return coo_matvec
    except Exception:  # pragma: no cover - a changed private API
        pass
    return None  # pragma: no cover


_COO_MATVEC = _load_coo_matvec()


def neighbour_sums(edges: np.ndarray, n: int, vectors) -> tuple[np.ndarray, list[np.ndarray]]:
    """The degree of every node, and ``W v`` for each ``v`` (``W`` the 0/1 adjacency).

    ``(W v)_i`` is the sum of ``v`` over the neighbours of ``i``, straight from the
    edge list (each edge once, both directions counted): the independent check
    of every solver, so no matrix of theirs is used.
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
    out = []
    fast = (_COO_MATVEC is not None and a.dtype == b.dtype
            and a.dtype in (np.dtype(np.int32), np.dtype(np.int64)))
    ones = np.ones(a.size) if fast else None
    for v in vectors:
        if fast:
            y = np.zeros(n)
            _COO_MATVEC(a.size, a, b, ones, v, y)
            _COO_MATVEC(a.size, b, a, ones, v, y)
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


class _Stall:
    """Tells an iteration to stop once its residual has stalled at float64's floor.

    Where the floor lies above the tolerance (large mazes: DESIGN-NOTES §3) the
    residual can never pass the test, and the seed's MAM ran its 2000 cycles
    (425 s on the 1024² maze) at 1.6e-10 under a floor of 2.4e-10.  After
    ``patience`` checks without a 10% gain, the floor is computed (one pass);
    within twice of it the iteration ends and :func:`solve_system` judges the
    result, as it judges every solver's.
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


def _direct(edges, f):
    n = f.size
    if n == 1:
        return np.zeros(1)
    L = edge_laplacian(n, edges[:, 0], edges[:, 1]).tocsc()
    x = np.zeros(n)
    # pin node 0: the constant of a connected region is free (DESIGN-NOTES §1)
    x[1:] = spsolve(L[1:, 1:], f[1:])
    return x


def _multigrid(rows, cols, edges, f, tol, maxiter, callback):
    h = _mg.build_hierarchy(rows, cols, edges)
    rhs = h.to_fine(f)
    nf = math.sqrt(_mg._dot(rhs, rhs)) or 1.0
    eps = float(np.finfo(np.float64).eps)
    dmax = h.max_degree()
    # |L x| <= 2 dmax |x|: the rounding floor is at most eps 2 dmax |x| / |f| (+ eps); FCG
    # may stop at 0.4 of that bound, where the true residual is rounding noise (measured on
    # serpentines and mazes: the recurrence runs on, the true residual has stalled)
    floor = 0.4 * eps * 2.0 * dmax if dmax else None
    # on a red-black fine level FCG runs on the black Schur complement (half the vectors,
    # one product less per step); its residual is the full residual (the red one is zero)
    red = h.reduced()
    if red is not None:
        system = (red.matvec, red.rhs(rhs), red.apply, red.apply_ax)
    else:
        system = (h.matvec, rhs, h.apply, h.apply_ax)
    matvec, b, apply, apply_ax = system
    y = None
    x = None
    total = 0
    # the FCG recurrence matches the true residual to two digits down to the rounding floor
    # (measured); restart from the true residual until the truth agrees
    inner_tol = tol * 0.8
    for _ in range(4):
        y, it, hist = _mg.fcg(matvec, b, apply, tol=inner_tol, maxiter=maxiter - total, x0=y,
                              callback=callback, precond_ax=apply_ax, floor=floor, norm=nf)
        total += it
        x = red.expand(y, rhs) if red is not None else y
        # the true residual with the hierarchy's own (fused) operator, which rounds
        # differently from relative_residual by at most a few times the rounding floor
        # (bounded here by eps (2 dmax |x| + |f|) / |f|): a clear pass needs no more,
        # anything closer is decided exactly as solve_system will decide it
        r = rhs - h.matvec(x)
        res = math.sqrt(_mg._dot(r, r)) / nf
        del r
        if dmax is not None:
            bound = eps * (2.0 * dmax * math.sqrt(_mg._dot(x, x)) + nf) / nf
            if res + 4.0 * bound < 0.9 * tol:
                break
        xu = h.from_fine(x)
        res = relative_residual(edges, f, xu)
        if res < tol or total >= maxiter:
            break
        floor_exact = residual_floor(edges, f, xu)
        if res <= floor_exact:
            break
        inner_tol = max(min(inner_tol, res) * 0.1, 1e-16)
        floor = None if floor is None else floor * 0.25
    return h.from_fine(x), total, h.info


def _mam(rows, cols, edges, f, *, levels, sweeps, tol, maxiter, stop, mu, callback):
    """The seed's MAM: h -> 2h -> 4h -> 8h -> 4h -> 2h -> h with ``sweeps`` each (see .mam)."""
    from .mam import build_mam

    h = build_mam(rows, cols, edges, levels=levels, sweeps=sweeps)
    a = h.a
    nf = max(float(np.linalg.norm(f)), 1e-300)
    x = np.zeros_like(f)
    upd = math.inf
    it = 0
    stalled = _Stall(edges, f)
    for it in range(1, maxiter + 1):
        old = x.copy()
        x = h.cycle(f, x)
        x -= x.mean()        # the constant is free; keep the iteration from drifting
        if stop == "update":
            upd = float(np.linalg.norm(x - old))      # Eq. (26)
            if upd < mu:                              # Eq. (27)
                break
        else:
            res = float(np.linalg.norm(f - a @ x)) / nf
            if callback is not None:
                callback(it, res)
            if res < tol or stalled(res, x):
                break
    info = {"levels": len(h.levels), "sizes": [lv.n for lv in h.levels],
            "kinds": ["smoothed-aggregation"] * (len(h.levels) - 1)
            + ["direct" if h.coarse_lu is not None else "relaxed"]}
    return x, it, upd, info


def _sink_node(f: np.ndarray) -> int:
    return int(np.argmin(f))


def solve_system(rows, cols, edges, f, options: SolverOptions | None = None, *,
                 grid_shape=None, callback=None) -> tuple[np.ndarray, SolveInfo]:
    """Solve ``L φ = f`` on one connected region; ``φ`` is 0 at the strongest sink.

    ``rows, cols`` are the cells of the nodes, ``edges`` the 4-connected node
    pairs, ``f`` the emission per node (sums to zero).  Returns ``(φ, info)``.
    """
    options = options or SolverOptions()
    n = int(f.size)
    t0 = time.perf_counter()
    method = options.method
    if method == "auto":
        method = "multigrid"
    tol = options.tol
    chain = {"multigrid": ["multigrid", "direct"], "mam": ["mam", "multigrid", "direct"],
             "sor": ["sor", "multigrid", "direct"], "direct": ["direct", "multigrid"]}[method]
    attempts = []
    x = None
    info_levels = None
    iterations = 0
    upd = None
    used = None
    res = math.inf
    for k, name in enumerate(chain):
        if name == "direct" and n > DIRECT_LIMIT and k > 0:
            continue
        maxiter = options.max_iter if (k == 0 and options.max_iter) else None
        if name == "multigrid":
            x, iterations, info_levels = _multigrid(rows, cols, edges, f, tol,
                                                    maxiter or 300, callback)
        elif name == "direct":
            x = _direct(edges, f)
            iterations = 1
        elif name == "sor":
            omega = options.omega or optimal_omega(*(grid_shape or (rows.max() + 1,
                                                                    cols.max() + 1)))
            x, iterations, _, upd = sor(
                rows, cols, edges, f, omega=omega, tol=tol, maxiter=maxiter or 20000,
                stop=options.stop, mu=options.mu or 1e-3, callback=callback,
                residual=lambda v: relative_residual(edges, f, v), stalled=_Stall(edges, f))
        elif name == "mam":
            x, iterations, upd, info_levels = _mam(
                rows, cols, edges, f, levels=options.levels or 4, sweeps=3, tol=tol,
                maxiter=maxiter or 2000, stop=options.stop, mu=options.mu or 1e-3,
                callback=callback)
        res, floor = residual_and_floor(edges, f, x)
        finite = bool(np.all(np.isfinite(x)))
        if finite and res < tol:
            converged_by = "tolerance"
        elif finite and res <= floor:
            converged_by = "rounding floor"
        elif (finite and k == 0 and options.stop == "update" and upd is not None
              and options.mu is not None and upd < options.mu):
            converged_by = "update norm (Eq. 27)"
        else:
            converged_by = None
        attempts.append({"solver": name, "iterations": int(iterations), "residual": res,
                         "residual_floor": floor})
        if converged_by:
            used = name
            break
    if used is None:
        raise ConvergenceError("the potential did not converge", residual=res, tol=tol,
                               solver=" then ".join(a["solver"] for a in attempts))
    x = x - x[_sink_node(f)]
    info = SolveInfo(solver=used, requested=options.method, iterations=int(iterations),
                     residual=res, tol=tol, stop=options.stop, update_norm=upd,
                     seconds=time.perf_counter() - t0, attempts=attempts, levels=info_levels,
                     residual_floor=floor, converged_by=converged_by)
    return x, info
