"""The multigrid hierarchy: its cycles, the black Schur complement, and its solve.

A :class:`Hierarchy` is built by :func:`.build.build_hierarchy` from the
free-cell graph of one connected region (seed §6: MAM's grids, made
wall-aware; see docs/multigrid.md for the design).  It is a preconditioner,
one cycle from a zero guess per application, and :meth:`Hierarchy.solve` runs
flexible CG with it to a tolerance, as pyamg's ``MultilevelSolver.solve`` does.

Two implementations of a cycle:

* the **fused** one (``fused_*``) for the default schedule (a K- or V-cycle
  with one sweep): smoothing, restriction and prolongation folded into a few
  precomputed sparse products, ``A x`` a by-product of the last half-sweep;
* the **general** one (``general_*``): the textbook cycle for every other
  schedule (the seed's, W-cycles, several sweeps).

Vectors inside the hierarchy are in its internal (colour-sorted) node order:
:meth:`Hierarchy.to_internal_order` and :meth:`Hierarchy.to_caller_order` convert.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .._kernels import Csr, dot
from ..krylov import fused_fcg
from ..residual import relative_residual, residual_floor
from .levels import DirectLevel, EliminationLevel, SmoothingLevel

__all__ = ["Hierarchy", "BlackSchurComplement", "Schedule", "DEFAULT_SCHEDULE",
           "SEED_SCHEDULE", "KCYCLE_T", "COARSE_SIZE"]

#: A level is solved directly once it has at most this many nodes.
COARSE_SIZE = 600
#: The K-cycle skips its second inner step when the first one reduced the
#: residual of its level by this factor (Notay's ``t``).
KCYCLE_T = 0.25
#: Restarts of :meth:`Hierarchy.solve` from the true residual.
RESTARTS = 4


@dataclass(frozen=True)
class Schedule:
    """How deep a hierarchy is built and how it cycles.

    ``cycle`` is ``"K"`` (the default), ``"V"`` or ``"W"``; ``sweeps`` the
    Gauss-Seidel sweeps down and up on each visit.  ``coarse_sweeps`` ``None``
    solves the coarsest level; a number relaxes it that many times instead
    (the seed's schedule).  ``max_levels`` caps the smoothing (grid) levels,
    as the seed's "four levels" do; ``eliminate`` allows elimination levels;
    a level of at most ``coarse_size`` nodes is solved directly.
    """

    cycle: str = "K"
    sweeps: int = 1
    coarse_sweeps: int | None = None
    max_levels: int | None = None
    eliminate: bool = True
    coarse_size: int = COARSE_SIZE

    def __post_init__(self) -> None:
        if self.cycle not in ("K", "V", "W"):
            raise ValueError(f"cycle must be 'K', 'V' or 'W', not {self.cycle!r}")
        if self.sweeps < 1 or (self.coarse_sweeps is not None and self.coarse_sweeps < 1):
            raise ValueError("sweeps and coarse_sweeps must be at least 1")
        if self.max_levels is not None and self.max_levels < 1:
            raise ValueError("max_levels must be at least 1")

    @property
    def fused(self) -> bool:
        """The default schedule (K- or V-cycle, one sweep) runs the fused code path."""
        return self.cycle in ("K", "V") and self.sweeps == 1 and self.coarse_sweeps is None


#: The default: K-cycles with one sweep, as deep as the graph allows, the coarsest solved.
DEFAULT_SCHEDULE = Schedule()
#: The seed's MAM schedule: four grids, V-cycles, three sweeps on each, the coarsest relaxed.
SEED_SCHEDULE = Schedule(cycle="V", sweeps=3, coarse_sweeps=3, max_levels=4, eliminate=False)


@dataclass(eq=False)
class Hierarchy:
    """A multigrid hierarchy for the graph Laplacian of one connected region.

    ``perm`` maps the caller's node order to the fine level's (colour-sorted)
    order: ``internal = caller[perm]``.  ``edges`` is the caller's edge list,
    kept for the independent residual check of :meth:`solve`.  ``info`` (the
    number, sizes and kinds of the levels) goes into ``potential.npz``.
    """

    levels: list
    perm: np.ndarray
    inv_perm: np.ndarray
    schedule: Schedule = DEFAULT_SCHEDULE
    info: dict = field(default_factory=dict)
    A0: Csr | None = None              # the fine operator, when level 0 cannot apply it
    dmax: float | None = None          # the fine operator's largest degree
    edges: np.ndarray | None = None    # the caller's edges (node pairs, caller's order)

    def __repr__(self) -> str:
        grids = self.info.get("grids", 0)
        cycle = self.schedule.cycle
        lines = [f"Hierarchy: {cycle}-cycle, {self.schedule.sweeps} sweep(s), "
                 f"{len(self.levels)} levels ({grids} grids), "
                 f"{'fused' if self.fused else 'general'} path",
                 "  level  kind       nodes  smoother"]
        for k, lv in enumerate(self.levels):
            smoother = ""
            if isinstance(lv, SmoothingLevel):
                smoother = "red-black" if lv.rb else f"{lv.colours} colours"
                smoother += ", K-cycle" if lv.kcycle and cycle == "K" else ""
            lines.append(f"  {k:5d}  {lv.kind:9s} {lv.n:6d}  {smoother}".rstrip())
        return "\n".join(lines)

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """The fine operator ``A x`` (internal order)."""
        if self.A0 is not None:
            return self.A0.matmul(x)
        return self.levels[0].matvec(x)

    @property
    def fused(self) -> bool:
        """The schedule runs the fused code path (:attr:`Schedule.fused`)."""
        return self.schedule.fused

    def to_internal_order(self, v: np.ndarray) -> np.ndarray:
        """A vector in the caller's node order, permuted to the hierarchy's."""
        return v[self.perm]

    def to_caller_order(self, v: np.ndarray) -> np.ndarray:
        """A vector in the hierarchy's node order, permuted back to the caller's."""
        return v[self.inv_perm]

    # -- solve -------------------------------------------------------------------------
    def solve(self, b: np.ndarray, *, tol: float, maxiter: int, callback=None,
              residuals: list | None = None) -> tuple[np.ndarray, int]:
        """Solve ``A x = b`` (caller's order) to ``||b - A x|| / ||b|| < tol``, or as close as
        float64 allows.

        Flexible CG preconditioned by one cycle per step, on the black Schur
        complement when the fine level is red-black (half the vectors, one
        product less per step; its residual is the full one, the red part being
        zero).  The recurrence tracks the true residual only down to the
        rounding floor, so up to :data:`RESTARTS` runs restart from the true
        residual until the truth agrees.  ``callback(iteration, residual)`` sees
        every step; ``residuals``, if given, is extended with the relative
        residual history (initial value first).  Returns ``(x, iterations)``
        in the caller's order.
        """
        rhs = self.to_internal_order(b)
        nf = math.sqrt(dot(rhs, rhs)) or 1.0
        eps = float(np.finfo(np.float64).eps)
        dmax = self.dmax
        # |L x| <= 2 dmax |x|: the rounding floor is at most eps 2 dmax |x| / |f| (+ eps); FCG
        # may stop at 0.4 of that bound, where the true residual is rounding noise (the
        # recurrence runs on while the true residual has stalled)
        floor = 0.4 * eps * 2.0 * dmax if dmax else None
        red = self.black_schur_complement()
        if red is not None:
            system = (red.matvec, red.rhs(rhs), red.apply_with_product)
        else:
            system = (self.matvec, rhs, self.apply_with_product)
        y = x = None
        total = 0
        inner_tol = tol * 0.8
        for run in range(RESTARTS):
            y, it, hist = fused_fcg(*system, tol=inner_tol, maxiter=maxiter - total, x0=y,
                                    callback=callback, floor=floor, norm=nf)
            if residuals is not None:
                residuals.extend(hist[1:] if run else hist)
            total += it
            x = red.expand(y, rhs) if red is not None else y
            if self._clearly_converged(x, rhs, nf, tol):
                break
            xu = self.to_caller_order(x)
            res = relative_residual(self.edges, b, xu)
            if res < tol or total >= maxiter or res <= residual_floor(self.edges, b, xu):
                break
            inner_tol = max(min(inner_tol, res) * 0.1, 1e-16)
            floor = None if floor is None else floor * 0.25
        return self.to_caller_order(x), total

    def _clearly_converged(self, x: np.ndarray, rhs: np.ndarray, nf: float, tol: float) -> bool:
        """The true residual with the hierarchy's own (fused) operator passes with room.

        It rounds differently from :func:`.relative_residual` by at most a few
        times the rounding floor (bounded here by ``eps (2 dmax |x| + |f|) / |f|``):
        a clear pass needs no more; anything closer is decided by the
        independent check, exactly as the dispatcher will decide it.
        """
        if self.dmax is None:
            return False
        r = rhs - self.matvec(x)
        res = math.sqrt(dot(r, r)) / nf
        del r
        eps = float(np.finfo(np.float64).eps)
        bound = eps * (2.0 * self.dmax * math.sqrt(dot(x, x)) + nf) / nf
        return res + 4.0 * bound < 0.9 * tol

    # -- one preconditioner application -----------------------------------------
    def apply(self, b: np.ndarray) -> np.ndarray:
        """Approximate ``A⁻¹ b`` with one cycle from a zero guess (internal order)."""
        if self.fused:
            x = np.empty(b.size)
            self.fused_cycle(0, b, x, None)
            return x
        return self.general_cycle(0, b)

    def apply_with_product(self, b: np.ndarray, x: np.ndarray, ax: np.ndarray) -> None:
        """``x = B b`` (one cycle, as :meth:`apply`) and ``ax = A x``, into the given arrays.

        On a red-black fine level ``A x`` costs half a product (docs/multigrid.md).
        """
        lv = self.levels[0]
        if self.fused and isinstance(lv, SmoothingLevel):
            if lv.rb:
                ax[:lv.nr] = b[:lv.nr]          # (A x)_r = b_r exactly
                self.fused_cycle(0, b, x, ax[lv.nr:])
            else:
                self.fused_cycle(0, b, x, ax)
            return
        x[:] = self.apply(b)
        ax[:] = self.matvec(x)

    def black_schur_complement(self) -> BlackSchurComplement | None:
        """The black Schur complement of a red-black fine level on the fused path, else None."""
        lv = self.levels[0]
        if self.fused and isinstance(lv, SmoothingLevel) and lv.rb and lv.agg is not None:
            return BlackSchurComplement(self, lv)
        return None

    # -- the fused path (default schedule) ------------------------------------------
    def fused_visit(self, k: int, b: np.ndarray, out: np.ndarray) -> None:
        """``out ≈ A_k⁻¹ b`` as the level above asks for it: the K-cycle's two Krylov steps
        on a K-cycle level, one cycle elsewhere."""
        lv = self.levels[k]
        if self.schedule.cycle == "K" and isinstance(lv, SmoothingLevel) and lv.kcycle:
            self.fused_kcycle(k, b, out)
        else:
            self.fused_cycle(k, b, out, None)

    def fused_cycle(self, k: int, b: np.ndarray, x: np.ndarray, ax: np.ndarray | None) -> None:
        """``x = B_k b``; with ``ax`` also ``A_k x`` (smoothing levels only).

        On a red-black level ``ax`` is the black part only: the red part is ``b_r``.
        """
        lv = self.levels[k]
        if isinstance(lv, DirectLevel):
            lv.solve(b, x)
            return
        buf = lv.buf
        if isinstance(lv, EliminationLevel):
            bc = buf["bc"]
            lv.restrict(b, bc)
            self.fused_visit(k + 1, bc, x[:lv.n_next])
            lv.prolong(b, None, x)
            return
        if lv.rb:
            self._fused_red_black_cycle(k, lv, b, x, ax)
        else:
            self._fused_multicolour_cycle(k, lv, b, x, ax)

    def _fused_red_black_cycle(self, k, lv, b, x, ax) -> None:
        """Red-black levels: four products and three vector passes (docs/multigrid.md)."""
        nr = lv.nr
        buf = lv.buf
        t, rc, xc = buf["t"], buf["rc"], buf["xc"]
        br, bb = b[:nr], b[nr:]
        xr, xb = x[:nr], x[nr:]
        invd = lv.invd
        # forward sweep from zero: x_r = D_r⁻¹ b_r (kept in x_r), t = b_b + W_br x_r
        np.multiply(br, invd[:nr], out=xr)
        np.copyto(t, bb)
        lv.wbr.addmul(xr, t)
        # restricted residual (red part only; the black residual is zero)
        rc.fill(0.0)
        lv.rp.addmul(t, rc)
        self.fused_visit(k + 1, rc, xc)
        # coarse correction folded into the backward sweep (black, then red)
        lv.m2.addmul(xc, t)
        np.multiply(t, invd[nr:], out=xb)
        lv.wrbs.addmul(xb, xr)
        if ax is not None:
            # (A x)_r = b_r (the red update came last); (A x)_b = d_b x_b - W_br x_r
            ax.fill(0.0)
            lv.wbr.addmul(xr, ax)
            np.subtract(t, ax, out=ax)

    def _fused_multicolour_cycle(self, k, lv, b, x, ax) -> None:
        """Multicolour levels: forward sweep, coarse correction, backward sweep."""
        bounds, invd, d = lv.bounds, lv.invd, lv.d
        ncol = len(bounds) - 1
        buf = lv.buf
        r, rc, xc = buf["r"], buf["rc"], buf["xc"]
        x.fill(0.0)
        for c in range(ncol):      # forward sweep from zero: only earlier colours are set
            lo, hi = bounds[c], bounds[c + 1]
            xs = x[lo:hi]
            np.copyto(xs, b[lo:hi])
            if c:
                lv.lower[c].addmul(x, xs)
            xs *= invd[lo:hi]
        last = bounds[ncol - 1]
        for c in range(ncol - 1):  # residual: b - d x + L x = 0 by the update, so r = U x
            lo, hi = bounds[c], bounds[c + 1]
            rs = r[lo:hi]
            rs.fill(0.0)
            lv.upper[c].addmul(x, rs)
        rc.fill(0.0)
        lv.rp.addmul(r[:last], rc)
        self.fused_visit(k + 1, rc, xc)
        lv.m2.addmul(xc, x)
        for c in range(ncol - 1, -1, -1):
            lo, hi = bounds[c], bounds[c + 1]
            new = b[lo:hi].copy()
            lv.slabs[c].addmul(x, new)
            np.multiply(new, invd[lo:hi], out=x[lo:hi])
        if ax is not None:
            lo, hi = bounds[0], bounds[1]
            ax[lo:hi] = b[lo:hi]
            for c in range(1, ncol):
                lo, hi = bounds[c], bounds[c + 1]
                s = ax[lo:hi]
                s.fill(0.0)
                lv.slabs[c].addmul(x, s)
                np.subtract(d[lo:hi] * x[lo:hi], s, out=s)

    def fused_kcycle(self, k: int, r: np.ndarray, out: np.ndarray) -> None:
        """Two steps of flexible CG on level ``k`` (Notay 2008), the K-cycle, into ``out``."""
        lv = self.levels[k]
        if lv.rb:
            self._fused_kcycle_red_black(k, lv, r, out)
            return
        buf = lv.buf
        c1, v1 = out, buf["v1"]
        self.fused_cycle(k, r, c1, v1)
        rho1 = dot(c1, v1)
        a1 = dot(c1, r)
        if not rho1 > 0.0:
            return
        alpha = a1 / rho1
        r2 = buf["r2"]
        np.multiply(v1, -alpha, out=r2)
        r2 += r
        if dot(r2, r2) <= KCYCLE_T * KCYCLE_T * dot(r, r):
            c1 *= alpha
            return
        c2, v2 = buf["c2"], buf["v2"]
        self.fused_cycle(k, r2, c2, v2)
        g = dot(c2, v1)
        rho2 = dot(c2, v2) - g * g / rho1
        a2 = dot(c2, r2)
        if not rho2 > 0.0:
            c1 *= alpha
            return
        c1 *= alpha - g * a2 / (rho1 * rho2)
        c2 *= a2 / rho2
        c1 += c2

    def _fused_kcycle_red_black(self, k: int, lv: SmoothingLevel, r: np.ndarray,
                                out: np.ndarray) -> None:
        """The K-cycle on a red-black level: ``(A c)_r = r_r``, so only black parts are formed."""
        nr = lv.nr
        buf = lv.buf
        rr, rb = r[:nr], r[nr:]
        c1, v1 = out, buf["v1"]
        self.fused_cycle(k, r, c1, v1)
        cr = dot(c1[:nr], rr)
        rho1 = cr + dot(c1[nr:], v1)
        a1 = cr + dot(c1[nr:], rb)
        if not rho1 > 0.0:
            return
        alpha = a1 / rho1
        r2 = buf["r2"]
        r2r, r2b = r2[:nr], r2[nr:]
        np.multiply(rr, 1.0 - alpha, out=r2r)
        np.multiply(v1, -alpha, out=r2b)
        r2b += rb
        nrr = dot(rr, rr)
        if ((1.0 - alpha) ** 2 * nrr + dot(r2b, r2b)
                <= KCYCLE_T * KCYCLE_T * (nrr + dot(rb, rb))):
            c1 *= alpha
            return
        c2, v2 = buf["c2"], buf["v2"]
        self.fused_cycle(k, r2, c2, v2)
        c2r = dot(c2[:nr], rr)
        c2b = c2[nr:]
        g = c2r + dot(c2b, v1)
        rho2 = (1.0 - alpha) * c2r + dot(c2b, v2) - g * g / rho1
        a2 = (1.0 - alpha) * c2r + dot(c2b, r2b)
        if not rho2 > 0.0:
            c1 *= alpha
            return
        c2 *= a2 / rho2
        c1 *= alpha - g * a2 / (rho1 * rho2)
        c1 += c2

    # -- the general path (the seed's schedule, W-cycles, several sweeps) -----------
    def general_visit(self, k: int, b: np.ndarray) -> np.ndarray:
        """``≈ A_k⁻¹ b`` as the level above asks for it: a K-cycle, two cycles (W) or one."""
        lv = self.levels[k]
        if isinstance(lv, SmoothingLevel) and lv.kcycle and self.schedule.cycle == "K":
            return self.general_kcycle(k, b)
        if isinstance(lv, SmoothingLevel) and self.schedule.cycle == "W":
            x = self.general_cycle(k, b)
            return x + self.general_cycle(k, b - lv.matvec(x))
        return self.general_cycle(k, b)

    def general_cycle(self, k: int, b: np.ndarray) -> np.ndarray:
        """One textbook cycle on level ``k`` from zero: ``sweeps`` forward sweeps, the
        coarse correction, ``sweeps`` backward sweeps (a new array)."""
        lv = self.levels[k]
        if isinstance(lv, DirectLevel):
            return lv.solve(b)
        if isinstance(lv, EliminationLevel):
            return lv.prolong(b, self.general_visit(k + 1, lv.restrict(b)))
        x = np.zeros(lv.n)
        if lv.agg is None:  # the seed's schedule: relax the coarsest grid instead of solving
            for _ in range(self.schedule.coarse_sweeps or 1):
                lv.sweep(b, x)
            lv.sweep(b, x, reverse=True)
            return x
        for _ in range(self.schedule.sweeps):
            lv.sweep(b, x)
        r = b - lv.matvec(x)
        rc = np.bincount(lv.agg, weights=r, minlength=self.levels[k + 1].n)
        x += self.general_visit(k + 1, rc)[lv.agg]
        for _ in range(self.schedule.sweeps):
            lv.sweep(b, x, reverse=True)
        return x

    def general_kcycle(self, k: int, r: np.ndarray) -> np.ndarray:
        """The K-cycle written out with full products (Notay 2008)."""
        lv = self.levels[k]
        c1 = self.general_cycle(k, r)
        v1 = lv.matvec(c1)
        rho1 = dot(c1, v1)
        a1 = dot(c1, r)
        if rho1 <= 0.0:
            return c1
        r2 = r - (a1 / rho1) * v1
        if dot(r2, r2) <= KCYCLE_T * KCYCLE_T * dot(r, r):
            return (a1 / rho1) * c1
        c2 = self.general_cycle(k, r2)
        v2 = lv.matvec(c2)
        g = dot(c2, v1)
        rho2 = dot(c2, v2) - g * g / rho1
        a2 = dot(c2, r2)
        if rho2 <= 0.0:
            return (a1 / rho1) * c1
        return (a1 / rho1 - g * a2 / (rho1 * rho2)) * c1 + (a2 / rho2) * c2


class BlackSchurComplement:
    """Flexible CG on the black Schur complement of a red-black fine level.

    Red nodes are coupled to black nodes only, so eliminating them is exact:
    ``S x_b = g`` with ``S = D_b - W_br D_r⁻¹ W_rb`` (again a Laplacian, on
    half the nodes) and ``g = b_b + W_br D_r⁻¹ b_r``, then
    ``x_r = D_r⁻¹ (b_r + W_rb x_b)``.  The red residual of that ``x`` is zero,
    so its residual is ``S``'s.  The fine cycle already is "reduce, act on the
    black nodes, back-substitute", so as a preconditioner of ``S`` it loses its
    first product (``b_r = 0``) and still gives ``S z`` for half a product,
    and every vector of the Krylov iteration is half as long.
    """

    def __init__(self, h: Hierarchy, lv: SmoothingLevel):
        self.h, self.lv = h, lv
        self.nr = lv.nr
        self.nb = lv.n - lv.nr
        self.xr = np.zeros(self.nr)

    def rhs(self, b: np.ndarray) -> np.ndarray:
        """``g = b_b + W_br D_r⁻¹ b_r``."""
        lv, nr = self.lv, self.nr
        s = b[:nr] * lv.invd[:nr]
        g = b[nr:].copy()
        lv.wbr.addmul(s, g)
        return g

    def matvec(self, xb: np.ndarray) -> np.ndarray:
        """``S x_b = D_b x_b - W_br (D_r⁻¹ W_rb x_b)``."""
        lv = self.lv
        xr = self.xr
        xr.fill(0.0)
        lv.wrbs.addmul(xb, xr)
        y = np.zeros(self.nb)
        lv.wbr.addmul(xr, y)
        np.subtract(lv.d[self.nr:] * xb, y, out=y)
        return y

    def apply_with_product(self, r: np.ndarray, z: np.ndarray, w: np.ndarray) -> None:
        """``z = B_S r`` (the fine cycle with ``b_r = 0``) and ``w = S z``."""
        lv, h = self.lv, self.h
        buf = lv.buf
        rc, xc = buf["rc"], buf["xc"]
        np.copyto(w, r)                   # w holds t = r (+ the coarse correction)
        rc.fill(0.0)
        lv.rp.addmul(w, rc)
        h.fused_visit(1, rc, xc)
        lv.m2.addmul(xc, w)
        np.multiply(w, lv.invd[self.nr:], out=z)
        xr = self.xr
        xr.fill(0.0)
        lv.wrbs.addmul(z, xr)
        # S z = D_b z - W_br D_r⁻¹ W_rb z = t - W_br x_r
        t = buf["t"]
        t.fill(0.0)
        lv.wbr.addmul(xr, t)
        w -= t

    def expand(self, xb: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The fine-level vector: ``x_b`` and its exact red part."""
        lv, nr = self.lv, self.nr
        x = np.empty(lv.n)
        np.multiply(b[:nr], lv.invd[:nr], out=x[:nr])
        lv.wrbs.addmul(xb, x[:nr])
        x[nr:] = xb
        return x
