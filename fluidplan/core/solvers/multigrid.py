"""Multigrid for the Neumann-Poisson problem on a masked grid (seed §6, MAM).

The seed's MAM visits four grids ``h -> 2h -> 4h -> 8h -> 4h -> 2h -> h`` with
three relaxation sweeps on each.  On a *masked* grid a coarse cell must not
let fluid through a wall that its children do not (DESIGN-NOTES §2), so the
hierarchy here is built from the free-cell graph itself:

* **Aggregation levels.**  The cells of each ``2 x 2`` block (of the level's
  block lattice) are split into their connected components *inside the
  block*; each component becomes one coarse node.  The coarse operator is the
  Galerkin product ``Pᵀ A P`` with piecewise-constant ``P``, which for a graph
  Laplacian is again a graph Laplacian whose edge weight between two
  aggregates is the number of fine faces between them ("conductance
  coarsening").  Two corridors that share a block but not a door stay two
  nodes, so no flux leaks through thin walls.  On coarse levels the block
  lattice is shifted by one (per axis) where that cuts fewer edges, so blocks
  line up with a maze's walls instead of straddling them (:func:`_best_shift`).
* **Elimination levels** (beyond the seed, after Livne & Brandt's LAMG).
  Nodes of degree 1 or 2 (dead-end tips and the cells of 1-wide corridors)
  are eliminated exactly, an independent set at a time: the Schur complement
  of a Laplacian is a Laplacian, a degree-2 node becomes one edge of series
  conductance ``w1 w2 / (w1 + w2)``.  This is what keeps mazes, whose
  corridors are long chains, as easy as open maps.
* **Smoothing** is symmetric multicolour Gauss-Seidel (red-black on the fine
  grid and wherever the block lattice still 2-colours the graph).
* **Cycles.**  ``V`` as in the seed; ``K`` (Notay's K-cycle: two steps of
  flexible CG on each coarse level that coarsens fast enough) as the robust
  default.  The hierarchy is a preconditioner for flexible CG
  (:func:`.krylov.fused_fcg`), or runs as plain cycles for Table I.

How the default cycle is made cheap.  With numpy/scipy only, every cost is
memory traffic or a Python-level call, so both are counted:

* On a red-black level one cycle (forward sweep from zero, coarse
  correction, backward sweep) is four sparse products and three vector
  passes, because the operators are fused at setup::

      t   = b_b + W_br D_r⁻¹ b_r            (forward sweep: x_r = D_r⁻¹ b_r, x_b = D_b⁻¹ t)
      r_c = (P_rᵀ W_rb D_b⁻¹) t             (the residual is W_rb x_b on red, 0 on black)
      u   = t + γ (W_br P_r) x_c            (coarse correction, then the black update)
      x_b = D_b⁻¹ u,   x_r = D_r⁻¹ b_r + (D_r⁻¹ W_rb) x_b

  and ``A x`` costs half a product more: ``(A x)_r = b_r`` exactly and
  ``(A x)_b = u - W_br x_r``.  Flexible CG and the K-cycle take ``A x`` from
  there instead of a full product, and the K-cycle's inner products use the
  exact red part.  ``W_br P_r`` (merged per aggregate) also yields the coarse
  graph at setup.
* The outer flexible CG runs on the black Schur complement of the fine level
  (:class:`_Reduced`, ``S = D_b - W_br D_r⁻¹ W_rb``): the fine cycle already
  is "eliminate red, act on black, back-substitute", so on ``S`` it needs
  three products and a half (its first product multiplies ``b_r = 0``) and
  every Krylov vector is half as long; the iterations are the same.
* ``γ`` (:data:`GAMMA`) over-corrects the coarse-grid correction, which
  piecewise-constant aggregation undershoots: fewer iterations on rooms,
  mazes and serpentines at no cost.
* Elimination levels number their kept nodes first, so restriction and
  back-substitution are one product each on contiguous slices; multicolour
  levels use first-fit Jones-Plassmann (4-5 colours, not 9-10).
* Sparse products call scipy's compiled ``csr_matvec`` kernel directly
  (``y += A x`` in place, int32 indices) when it is available; every level
  owns its work vectors; flexible CG updates its vectors chunk by chunk.
* Inner products avoid multithreaded BLAS (:func:`._kernels.dot`): on a shared
  machine one threaded ``ddot`` was measured at 8 ms instead of 0.5 ms.
* Setup works on int32 triplets with scipy's linear COO-to-CSR kernel; on the
  full grid graph the fine level's aggregates come from the cells alone
  (:func:`_cell_blocks`), not from a graph search.

Everything is vectorised with numpy/scipy.sparse; nothing loops in Python over
cells.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from ..laplacian import edge_laplacian
from ._kernels import Csr, dot, index_dtype, node_priority, setup_without_huge_pages

__all__ = ["Hierarchy", "build_hierarchy"]

#: A level is solved directly once it has at most this many nodes.
COARSE_SIZE = 600
#: Eliminate low-degree nodes while they are at least this fraction of a level.
ELIMINATE_MIN_FRACTION = 0.2
#: Use the K-cycle on a level when it is at least this many times smaller than
#: the previous smoothing level (keeps the work of a cycle O(n)).
KCYCLE_MIN_RATIO = 2.8
#: The K-cycle skips its second inner step when the first one reduced the
#: residual of its level by this factor (Notay's ``t``).
KCYCLE_T = 0.25
AGG_SHIFT = 1
#: Over-correction of the coarse-grid correction on the fused path (measured on
#: 512² maps: 1.5 cut iterations 18 -> 14 on rooms, 19 -> 15 on 3-wide mazes and
#: 32 -> 21 on serpentines, none lost on open maps; 2.0 starts to lose).
GAMMA = 1.5


def _coloring(n, a, b, br, bc) -> np.ndarray:
    """A proper colouring: block-lattice parity if it works, else Jones-Plassmann.

    Jones-Plassmann here takes the largest degree first and gives each winner
    the smallest colour its coloured neighbours leave free (first fit): after
    eliminations that is 4-5 colours where plain rounds gave 9-10, and every
    colour costs a few calls per sweep.
    """
    if br is not None:
        parity = ((br + bc) & 1).astype(np.int32)
        if a.size == 0 or np.all(parity[a] != parity[b]):
            return parity
    deg = np.bincount(a, minlength=n) + np.bincount(b, minlength=n)
    prio = deg.astype(np.float64) * 2.0**32 + node_priority(n).astype(np.float64)
    first_fit = n == 0 or int(deg.max()) < 62
    color = np.full(n, -1, dtype=np.int64)
    used = np.zeros(n, dtype=np.int64)      # bit c set: a coloured neighbour has colour c
    # directed edges between uncoloured nodes only: each round drops the edges of its
    # winners, so a round costs what is left of the graph, not all of it
    aa, bb = np.concatenate([a, b]), np.concatenate([b, a])
    c = 0
    while True:
        un = color < 0
        if not un.any():
            return color.astype(np.int32)
        win = un.copy()
        win[aa[prio[aa] < prio[bb]]] = False     # a node loses to a higher neighbour
        wi = np.flatnonzero(win)
        if first_fit:
            free = ~used[wi]
            color[wi] = np.log2((free & -free).astype(np.float64)).astype(np.int64)
            e = win[aa]                           # a winner's uncoloured neighbours
            np.bitwise_or.at(used, bb[e], np.left_shift(1, color[aa[e]]))
        else:  # pragma: no cover - degree >= 62 never happens on grid graphs
            color[wi] = c
            c += 1
        keep = ~(win[aa] | win[bb])
        aa, bb = aa[keep], bb[keep]


@dataclass(eq=False)
class _Smooth:
    """A level with multicolour Gauss-Seidel; nodes are sorted by colour.

    Two colours (``rb``): the red rows are ``[0, nr)``, the black ``[nr, n)``
    and the off-diagonal weights are kept as ``W_br`` and ``D_r⁻¹ W_rb``; the
    fused transfer operators ``rp = P_rᵀ W_rb D_b⁻¹`` and ``m2 = W_br P_r``
    are added once the next level's numbering is final.  More colours: one
    row block ``slabs[k]`` of ``W`` per colour, and its parts in the columns of
    earlier (``lower``) and later (``upper``) colours for the sweep from zero.
    """

    n: int
    d: np.ndarray
    invd: np.ndarray
    bounds: np.ndarray          # colour k occupies [bounds[k], bounds[k + 1])
    slabs: list | None = None   # multicolour: row blocks of W, per colour
    lower: list | None = None   # multicolour: the columns of earlier colours of each slab
    upper: list | None = None   # multicolour: the columns of later colours of each slab
    agg: np.ndarray | None = None   # node -> next-level node (aggregation)
    kcycle: bool = False
    wbr: Csr | None = None     # red-black: W_br (black rows, red columns)
    wrbs: Csr | None = None    # red-black: D_r⁻¹ W_rb (red rows, black columns)
    rp: Csr | None = None      # red-black: P_rᵀ W_rb D_b⁻¹ (coarse rows, black columns)
    m2: Csr | None = None      # red-black: W_br P_r (black rows, coarse columns)
    buf: dict = field(default_factory=dict)
    out_perm: np.ndarray | None = None   # a renumbering of the next level not yet applied

    @property
    def rb(self) -> bool:
        return self.wbr is not None

    @property
    def nr(self) -> int:
        return int(self.bounds[1])

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """``A x = d x - W x``."""
        if self.rb:
            nr = self.nr
            y = np.empty(self.n)
            t = self.wrbs.matmul(x[nr:])
            np.subtract(x[:nr], t, out=y[:nr])
            y[:nr] *= self.d[:nr]
            yb = y[nr:]
            np.multiply(self.d[nr:], x[nr:], out=yb)
            yb -= self.wbr.matmul(x[:nr])
            return y
        y = self.d * x
        for k, slab in enumerate(self.slabs):
            y[self.bounds[k]:self.bounds[k + 1]] -= slab.matmul(x)
        return y

    def _colour_update(self, k: int, b: np.ndarray, x: np.ndarray) -> np.ndarray:
        """The Gauss-Seidel value of colour ``k`` given the others (a new array)."""
        lo, hi = self.bounds[k], self.bounds[k + 1]
        if self.rb:
            nr = self.nr
            if k == 0:
                new = b[:nr] * self.invd[:nr]
                self.wrbs.addmul(x[nr:], new)
            else:
                new = b[nr:].copy()
                self.wbr.addmul(x[:nr], new)
                new *= self.invd[nr:]
            return new
        new = b[lo:hi].copy()
        self.slabs[k].addmul(x, new)
        new *= self.invd[lo:hi]
        return new

    def sweep(self, b: np.ndarray, x: np.ndarray, reverse: bool = False,
              omega: float = 1.0) -> None:
        """One Gauss-Seidel (SOR if ``omega != 1``) sweep over the colours, in place."""
        ncol = len(self.bounds) - 1
        order = range(ncol - 1, -1, -1) if reverse else range(ncol)
        for k in order:
            lo, hi = self.bounds[k], self.bounds[k + 1]
            new = self._colour_update(k, b, x)
            if omega == 1.0:
                x[lo:hi] = new
            else:
                x[lo:hi] += omega * (new - x[lo:hi])

    def sweep_from_zero(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A forward sweep from ``x = 0``; returns ``(x, b - A x)``."""
        x = np.zeros(self.n)
        self.sweep(b, x)
        return x, b - self.matvec(x)


@dataclass(eq=False)
class _Eliminate:
    """An exact elimination of an independent set F of degree-1/2 nodes.

    The level's nodes are numbered kept-first: ``C = [0, nk)`` in the next
    level's order, ``F = [nk, n)``.  The Schur complement's right-hand side is
    ``b_C + W_CF D_F⁻¹ b_F`` and the back-substitution
    ``x_F = D_F⁻¹ b_F + D_F⁻¹ W_FC x_C``, both one product on contiguous slices.
    """

    n: int
    nbr: np.ndarray         # (|F|, 2) next-level neighbours of each F node (dup. for degree 1)
    wt: np.ndarray          # (|F|, 2) weights (0 for the padding of degree-1 nodes)
    invd: np.ndarray        # 1 / d_f
    n_next: int = 0
    prev: object = None     # the level before (its output numbering is this level's input)
    emat: Csr | None = None    # (nk, |F|): W_CF D_F⁻¹
    qmat: Csr | None = None    # (|F|, nk): D_F⁻¹ W_FC
    buf: dict = field(default_factory=dict)
    out_perm: np.ndarray | None = None   # a renumbering of the next level not yet applied

    def finalize(self) -> None:
        nk, nf = self.n_next, self.n - self.n_next
        one = self.wt[:, 1] > 0.0            # degree-2 nodes have a second neighbour
        f = np.arange(nf, dtype=index_dtype(nf))
        r = np.concatenate([f, f[one]])
        c = np.concatenate([self.nbr[:, 0], self.nbr[one, 1]])
        v = np.concatenate([self.wt[:, 0] * self.invd, self.wt[one, 1] * self.invd[one]])
        self.qmat = Csr.from_coo(nf, nk, r, c, v)
        self.emat = Csr.from_coo(nk, nf, c, r, v)

    def restrict(self, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Right-hand side of the Schur complement: b_C + A_CF D_FF⁻¹ b_F (signs of L)."""
        nk = self.n_next
        if out is None:
            out = np.empty(nk)
        np.copyto(out, b[:nk])
        self.emat.addmul(b[nk:], out)
        return out

    def prolong(self, b: np.ndarray, xc: np.ndarray | None, out: np.ndarray | None = None
                ) -> np.ndarray:
        """Back-substitution: x_F = D_FF⁻¹ (b_F + W_FC x_C); ``xc = None``: already in out."""
        nk = self.n_next
        if out is None:
            out = np.empty(self.n)
        if xc is not None:
            out[:nk] = xc
        xf = out[nk:]
        np.multiply(b[nk:], self.invd, out=xf)
        self.qmat.addmul(out[:nk], xf)
        return out


@dataclass(eq=False)
class _Direct:
    """The coarsest level: a sparse LU of the Laplacian with node 0 pinned."""

    n: int
    lu: object = None
    L: sp.csr_matrix | None = None

    def solve(self, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        if out is None:
            out = np.empty(self.n)
        out[0] = 0.0
        if self.n > 1:
            out[1:] = self.lu.solve(b[1:])
        return out

    def matvec(self, x: np.ndarray) -> np.ndarray:
        return self.L @ x


@dataclass(eq=False)
class Hierarchy:
    """A multigrid hierarchy for the graph Laplacian of one connected region.

    ``perm`` maps the caller's node order to the fine level's (colour-sorted)
    order: ``fine = user[perm]``.
    """

    levels: list
    perm: np.ndarray
    inv_perm: np.ndarray
    cycle: str = "K"
    sweeps: int = 1
    coarse_sweeps: int | None = None   # the seed's schedule relaxes the coarsest level
    info: dict = field(default_factory=dict)
    A0: Csr | None = None             # the fine operator, when level 0 cannot apply it
    dmax: float | None = None          # the fine operator's largest degree

    def matvec(self, x: np.ndarray) -> np.ndarray:
        """The fine operator ``A x`` (in fine-level order)."""
        if self.A0 is not None:
            return self.A0.matmul(x)
        return self.levels[0].matvec(x)

    @property
    def fine(self):
        return self.levels[0]

    def max_degree(self) -> float | None:
        """The largest weighted degree of the fine operator."""
        return self.dmax

    @property
    def fast(self) -> bool:
        """The default schedule (K- or V-cycle, one sweep) runs the fused code path."""
        return self.cycle in ("K", "V") and self.sweeps == 1 and self.coarse_sweeps is None

    def to_fine(self, v: np.ndarray) -> np.ndarray:
        return v[self.perm]

    def from_fine(self, v: np.ndarray) -> np.ndarray:
        return v[self.inv_perm]

    # -- one preconditioner application -----------------------------------------
    def apply(self, b: np.ndarray) -> np.ndarray:
        """Approximate ``A⁻¹ b`` with one cycle from a zero guess (fine-level order)."""
        if self.fast:
            x = np.empty(b.size)
            self._fcycle(0, b, x, None)
            return x
        return self._cycle(0, b)

    def apply_ax(self, b: np.ndarray, x: np.ndarray, ax: np.ndarray) -> None:
        """``x = B b`` (one cycle, as :meth:`apply`) and ``ax = A x``, into the given arrays.

        On a red-black fine level ``A x`` costs half a product (see the module notes).
        """
        lv = self.levels[0]
        if self.fast and isinstance(lv, _Smooth):
            if lv.rb:
                ax[:lv.nr] = b[:lv.nr]          # (A x)_r = b_r exactly
                self._fcycle(0, b, x, ax[lv.nr:])
            else:
                self._fcycle(0, b, x, ax)
            return
        x[:] = self.apply(b)
        ax[:] = self.matvec(x)

    def reduced(self) -> _Reduced | None:
        """The black Schur complement of a red-black fine level (see :class:`_Reduced`)."""
        lv = self.levels[0]
        if self.fast and isinstance(lv, _Smooth) and lv.rb and lv.agg is not None:
            return _Reduced(self, lv)
        return None

    # -- the fused path (default schedule) ------------------------------------------
    def _fvisit(self, k: int, b: np.ndarray, out: np.ndarray) -> None:
        lv = self.levels[k]
        if self.cycle == "K" and isinstance(lv, _Smooth) and lv.kcycle:
            self._kcycle(k, b, out)
        else:
            self._fcycle(k, b, out, None)

    def _fcycle(self, k: int, b: np.ndarray, x: np.ndarray, ax: np.ndarray | None) -> None:
        """``x = B_k b``; with ``ax`` also ``A_k x`` (smoothing levels only).

        On a red-black level ``ax`` is the black part only: the red part is ``b_r``.
        """
        lv = self.levels[k]
        if isinstance(lv, _Direct):
            lv.solve(b, x)
            return
        buf = lv.buf
        if isinstance(lv, _Eliminate):
            bc = buf["bc"]
            lv.restrict(b, bc)
            self._fvisit(k + 1, bc, x[:lv.n_next])
            lv.prolong(b, None, x)
            return
        if lv.rb:
            self._rb_cycle(k, lv, b, x, ax)
        else:
            self._mc_cycle(k, lv, b, x, ax)

    def _rb_cycle(self, k, lv, b, x, ax) -> None:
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
        self._fvisit(k + 1, rc, xc)
        # coarse correction folded into the backward sweep (black, then red)
        lv.m2.addmul(xc, t)
        np.multiply(t, invd[nr:], out=xb)
        lv.wrbs.addmul(xb, xr)
        if ax is not None:
            # (A x)_r = b_r (the red update came last); (A x)_b = d_b x_b - W_br x_r
            ax.fill(0.0)
            lv.wbr.addmul(xr, ax)
            np.subtract(t, ax, out=ax)

    def _mc_cycle(self, k, lv, b, x, ax) -> None:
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
        self._fvisit(k + 1, rc, xc)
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

    def _kcycle(self, k: int, r: np.ndarray, out: np.ndarray) -> None:
        """Two steps of flexible CG on level ``k`` (Notay 2008), the K-cycle, into ``out``."""
        lv = self.levels[k]
        if lv.rb:
            self._kcycle_rb(k, lv, r, out)
            return
        buf = lv.buf
        c1, v1 = out, buf["v1"]
        self._fcycle(k, r, c1, v1)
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
        self._fcycle(k, r2, c2, v2)
        g = dot(c2, v1)
        rho2 = dot(c2, v2) - g * g / rho1
        a2 = dot(c2, r2)
        if not rho2 > 0.0:
            c1 *= alpha
            return
        c1 *= alpha - g * a2 / (rho1 * rho2)
        c2 *= a2 / rho2
        c1 += c2

    def _kcycle_rb(self, k: int, lv: _Smooth, r: np.ndarray, out: np.ndarray) -> None:
        """The K-cycle on a red-black level: ``(A c)_r = r_r``, so only black parts are formed."""
        nr = lv.nr
        buf = lv.buf
        rr, rb = r[:nr], r[nr:]
        c1, v1 = out, buf["v1"]
        self._fcycle(k, r, c1, v1)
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
        self._fcycle(k, r2, c2, v2)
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
    def _visit(self, k: int, b: np.ndarray) -> np.ndarray:
        lv = self.levels[k]
        if isinstance(lv, _Smooth) and lv.kcycle and self.cycle == "K":
            return self._kcycle_general(k, b)
        if isinstance(lv, _Smooth) and self.cycle == "W":
            x = self._cycle(k, b)
            return x + self._cycle(k, b - lv.matvec(x))
        return self._cycle(k, b)

    def _cycle(self, k: int, b: np.ndarray) -> np.ndarray:
        lv = self.levels[k]
        if isinstance(lv, _Direct):
            return lv.solve(b)
        if isinstance(lv, _Eliminate):
            return lv.prolong(b, self._visit(k + 1, lv.restrict(b)))
        x = np.zeros(lv.n)
        if lv.agg is None:  # the seed's schedule: relax the coarsest grid instead of solving
            for _ in range(self.coarse_sweeps or 1):
                lv.sweep(b, x)
            lv.sweep(b, x, reverse=True)
            return x
        for _ in range(self.sweeps):
            lv.sweep(b, x)
        r = b - lv.matvec(x)
        rc = np.bincount(lv.agg, weights=r, minlength=_size(self.levels[k + 1]))
        x += self._visit(k + 1, rc)[lv.agg]
        for _ in range(self.sweeps):
            lv.sweep(b, x, reverse=True)
        return x

    def _kcycle_general(self, k: int, r: np.ndarray) -> np.ndarray:
        lv = self.levels[k]
        c1 = self._cycle(k, r)
        v1 = lv.matvec(c1)
        rho1 = dot(c1, v1)
        a1 = dot(c1, r)
        if rho1 <= 0.0:
            return c1
        r2 = r - (a1 / rho1) * v1
        if dot(r2, r2) <= KCYCLE_T * KCYCLE_T * dot(r, r):
            return (a1 / rho1) * c1
        c2 = self._cycle(k, r2)
        v2 = lv.matvec(c2)
        g = dot(c2, v1)
        rho2 = dot(c2, v2) - g * g / rho1
        a2 = dot(c2, r2)
        if rho2 <= 0.0:
            return (a1 / rho1) * c1
        return (a1 / rho1 - g * a2 / (rho1 * rho2)) * c1 + (a2 / rho2) * c2


class _Reduced:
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

    def __init__(self, h: Hierarchy, lv: _Smooth):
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

    def apply_ax(self, r: np.ndarray, z: np.ndarray, w: np.ndarray) -> None:
        """``z = B_S r`` (the fine cycle with ``b_r = 0``) and ``w = S z``."""
        lv, h = self.lv, self.h
        buf = lv.buf
        rc, xc = buf["rc"], buf["xc"]
        np.copyto(w, r)                   # w holds t = r (+ the coarse correction)
        rc.fill(0.0)
        lv.rp.addmul(w, rc)
        h._fvisit(1, rc, xc)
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

    def apply(self, r: np.ndarray) -> np.ndarray:
        z = np.empty(self.nb)
        w = np.empty(self.nb)
        self.apply_ax(r, z, w)
        return z

    def expand(self, xb: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The fine-level vector: ``x_b`` and its exact red part."""
        lv, nr = self.lv, self.nr
        x = np.empty(lv.n)
        np.multiply(b[:nr], lv.invd[:nr], out=x[:nr])
        lv.wrbs.addmul(xb, x[:nr])
        x[nr:] = xb
        return x


def _size(lv) -> int:
    return lv.n


def _smooth_level(n, a, b, w, br, bc, d=None):
    """A smoothing level from an edge list; returns (level, order, inv, a, b).

    Nodes are colour-sorted: ``order`` lists the old node of each new one,
    ``inv`` the new node of each old one, and ``a, b`` are the renumbered edges
    (red endpoint first on a red-black level).  ``d``, if given, is the
    weighted degree in the old numbering.
    """
    it = index_dtype(n)
    color = _coloring(n, a, b, br, bc)
    ncol = int(color.max()) + 1 if n else 1
    if ncol <= 2:
        order = np.concatenate([np.flatnonzero(color == 0), np.flatnonzero(color == 1)])
    else:
        order = np.argsort(color, kind="stable")
    order = order.astype(it, copy=False)
    inv = np.empty(n, dtype=it)
    inv[order] = np.arange(n, dtype=it)
    counts = np.bincount(color, minlength=2)
    bounds = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    if ncol <= 2:
        nr = int(bounds[1])
        # orient every edge red -> black in the old numbering, then renumber
        red_a = color[a] == 0
        lo = inv[np.where(red_a, a, b)]
        hi = inv[np.where(red_a, b, a)]
        del red_a
        a, b = lo, hi
    else:
        a, b = inv[a], inv[b]
    if d is None:
        d = np.bincount(a, weights=w, minlength=n)
        d += np.bincount(b, weights=w, minlength=n)
    else:
        d = d[order].astype(np.float64)
    invd = np.divide(1.0, d, out=np.zeros(n), where=d > 0)
    if ncol <= 2:
        hi = b - nr
        wbr = Csr.from_coo(n - nr, nr, hi, a, w)
        ws = invd[a]
        ws *= w
        wrbs = Csr.from_coo(nr, n - nr, a, hi, ws)
        del hi, ws
        lv = _Smooth(n=n, d=d, invd=invd, bounds=bounds[:3], wbr=wbr, wrbs=wrbs)
    else:
        W = Csr.from_coo(n, n, np.concatenate([a, b]), np.concatenate([b, a]),
                          np.concatenate([w, w]))
        slabs = [W.row_slice(int(bounds[k]), int(bounds[k + 1])) for k in range(ncol)]
        lower, upper = [], []
        for k, slab in enumerate(slabs):
            r = slab.rows()
            low = slab.indices < bounds[k]
            for part, keep in ((lower, low), (upper, ~low)):
                part.append(Csr.from_coo(slab.m, n, r[keep], slab.indices[keep],
                                          slab.data[keep]))
        lv = _Smooth(n=n, d=d, invd=invd, bounds=bounds, slabs=slabs, lower=lower, upper=upper)
    return lv, order, inv, a, b


def _finalize_smooth(lv: _Smooth, n_next: int, fast: bool, gamma: float = 1.0) -> None:
    """Fused transfer operators and work vectors, once ``lv.agg`` is final.

    ``gamma`` scales the coarse-grid correction (over-correction, measured:
    piecewise-constant aggregation undershoots smooth errors).
    """
    n = lv.n
    if lv.agg is None:
        return
    lv.buf["rc"] = np.zeros(n_next)
    lv.buf["xc"] = np.zeros(n_next)
    if lv.kcycle:
        nv = n - lv.nr if lv.rb else n      # red-black: A c is kept for black nodes only
        for key, size in (("v1", nv), ("r2", n), ("c2", n), ("v2", nv)):
            lv.buf[key] = np.zeros(size)
    if lv.rb:
        nr = lv.nr
        nb = n - nr
        lv.buf["t"] = np.zeros(nb)
        if not fast:
            lv.m2 = None
            return
        m2 = lv.m2 if lv.m2 is not None else _galerkin_rb(lv, n_next)
        rows = m2.rows()
        # P_rᵀ W_rb D_b⁻¹ is the transpose of D_b⁻¹ W_br P_r
        lv.rp = Csr.from_coo(n_next, nb, m2.indices, rows, m2.data * lv.invd[nr:][rows])
        if gamma != 1.0:
            m2.scale(gamma)
        lv.m2 = m2
    else:
        lv.buf["r"] = np.zeros(n)
        if not fast:
            return
        last = int(lv.bounds[-2])
        # restriction of the residual (its last colour is zero) and the prolongation
        it = index_dtype(n)
        lv.rp = Csr.from_coo(n_next, last, lv.agg[:last], np.arange(last, dtype=it),
                              np.ones(last))
        lv.m2 = Csr.from_coo(n, n_next, np.arange(n, dtype=it), lv.agg, np.full(n, gamma))


def _eliminate(n, a, b, w, cnt=None):
    """Pick an independent set of degree-1/2 nodes and form the Schur complement.

    Returns ``None`` when too few nodes qualify, else
    ``(level, a', b', w', keep, order)`` with ``order`` the level's own
    numbering (kept nodes first).
    """
    if cnt is None:
        cnt = _degree_count(n, a, b)
    cand = (cnt >= 1) & (cnt <= 2)
    if n <= 2 or cand.sum() < ELIMINATE_MIN_FRACTION * n:
        return None
    prio = node_priority(n)
    sel = cand.copy()
    both = cand[a] & cand[b]
    ea, eb = a[both], b[both]
    sel[np.where(prio[ea] < prio[eb], ea, eb)] = False
    nsel = int(sel.sum())
    if nsel < ELIMINATE_MIN_FRACTION * n or nsel >= n - 1:
        return None
    it = index_dtype(n)
    keep = np.flatnonzero(~sel).astype(it)
    elim = np.flatnonzero(sel).astype(it)
    nk, nf = keep.size, elim.size
    newid = np.full(n, -1, dtype=it)
    newid[keep] = np.arange(nk, dtype=it)
    fid = np.full(n, -1, dtype=it)
    fid[elim] = np.arange(nf, dtype=it)
    # incident edges of F nodes (an edge has at most one endpoint in F), by F node
    ia, ib = sel[a], sel[b]
    inc = Csr.from_coo(nf, nk, np.concatenate([fid[a[ia]], fid[b[ib]]]),
                        np.concatenate([newid[b[ia]], newid[a[ib]]]),
                        np.concatenate([w[ia], w[ib]]))
    start = inc.indptr[:-1]
    deg = np.diff(inc.indptr)
    nbr = np.empty((nf, 2), dtype=it)
    wt = np.zeros((nf, 2))
    nbr[:, 0] = inc.indices[start]
    wt[:, 0] = inc.data[start]
    two = deg == 2
    nbr[:, 1] = nbr[:, 0]
    nbr[two, 1] = inc.indices[start[two] + 1]
    wt[two, 1] = inc.data[start[two] + 1]
    dsum = wt.sum(axis=1)
    lv = _Eliminate(n=n, nbr=nbr, wt=wt, invd=1.0 / dsum, n_next=nk)
    # the remaining graph: untouched edges plus one series edge per degree-2 node
    rest = ~(ia | ib)
    fa, fb = nbr[two, 0], nbr[two, 1]
    fw = wt[two, 0] * wt[two, 1] / dsum[two]
    a2 = np.concatenate([newid[a[rest]], fa])
    b2 = np.concatenate([newid[b[rest]], fb])
    w2 = np.concatenate([w[rest], fw])
    a2, b2, w2 = _merge_edges(nk, a2, b2, w2)
    # the level's own numbering: kept nodes first (see _Eliminate)
    return lv, a2, b2, w2, keep, np.concatenate([keep, elim])


def _degree_count(n, a, b) -> np.ndarray:
    """The number of neighbours of every node."""
    cnt = np.bincount(a, minlength=n)
    cnt += np.bincount(b, minlength=n)
    return cnt


def _merge_edges(n, a, b, w):
    """Sum parallel edges and drop self-loops; returns edges with a < b."""
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    ok = lo != hi
    if not ok.all():
        lo, hi, w = lo[ok], hi[ok], w[ok]
    m = Csr.from_coo(n, n, lo, hi, w, merge=True)
    return m.rows(), m.indices, m.data


def _aggregate(n, a, b, w, br, bc):
    """Connected components inside each 2 x 2 block of the block lattice."""
    nc, agg, nbr_, nbc_ = _block_components(n, a, b, br, bc, _best_shift(a, b, br, bc))
    a2, b2, w2 = _merge_edges(nc, agg[a], agg[b], w)
    return nc, agg, a2, b2, w2, nbr_, nbc_


def _block_key(br, bc, shift=(0, 0)):
    cbr, cbc = (br + shift[0]) >> AGG_SHIFT, (bc + shift[1]) >> AGG_SHIFT
    width = int(cbc.max()) + 1 if cbc.size else 1
    height = int(cbr.max()) + 1 if cbr.size else 1
    key = cbr.astype(index_dtype(height * width))
    key *= width
    key += cbc
    return key, cbr, cbc, height * width


#: Shift the block lattice only if that keeps this much more of the edges inside blocks.
SHIFT_GAIN = 1.05


def _best_shift(a, b, br, bc) -> tuple[int, int]:
    """The offset (0 or 1 per axis) of the block lattice that keeps the most edges in blocks.

    A coarse level's blocks should follow the map's own walls.  In a maze with
    3-wide corridors and 1-wide walls (period 4) the ``4 x 4`` cell blocks of
    the second aggregation either hold one maze cell each or straddle a wall
    and split in two: on the 1024² maze of ``bench scale`` the unshifted lattice
    gave 130,052 aggregates, the shifted one 65,025 (one per maze cell, which
    then form a tree that elimination removes), and the solve took 0.67 s
    instead of 1.23 s; the shift kept twice the edges inside blocks.  On the
    other generated families (512²) the four offsets differ by at most 2.4%,
    so the lattice stays put unless an offset keeps :data:`SHIFT_GAIN` times
    the edges of the unshifted one.
    """
    if a.size == 0:
        return (0, 0)
    ra, rb_, ca, cb = br[a], br[b], bc[a], bc[b]
    scores = {}
    for sr in (0, 1):
        same_r = ((ra + sr) >> AGG_SHIFT) == ((rb_ + sr) >> AGG_SHIFT)
        for sc in (0, 1):
            same = same_r & (((ca + sc) >> AGG_SHIFT) == ((cb + sc) >> AGG_SHIFT))
            scores[(sr, sc)] = int(np.count_nonzero(same))
    best = max(scores, key=lambda k: (scores[k], k == (0, 0)))
    return best if scores[best] >= SHIFT_GAIN * scores[(0, 0)] else (0, 0)


def _block_components(n, a, b, br, bc, shift=(0, 0)):
    """Aggregates: the components of the intra-block edges ``(a, b)``.

    The blocks are those of the lattice offset by ``shift`` (see :func:`_best_shift`).
    """
    key, cbr, cbc, _ = _block_key(br, bc, shift)
    intra = key[a] == key[b]
    del key
    ia, ib = a[intra], b[intra]
    g = Csr.from_coo(n, n, ia, ib, np.ones(ia.size)).scipy()
    del ia, ib
    nc, agg = connected_components(g, directed=False)
    del g
    agg = agg.astype(index_dtype(n), copy=False)
    nbr_ = np.empty(nc, dtype=cbr.dtype)
    nbc_ = np.empty(nc, dtype=cbc.dtype)
    nbr_[agg] = cbr
    nbc_[agg] = cbc
    return nc, agg, nbr_, nbc_


def _cell_blocks(n, br, bc):
    """Aggregates of a level whose nodes are distinct grid cells, from the cells alone.

    The free cells of a 2 x 2 block are connected (through the block) unless
    they are exactly one diagonal pair, which becomes two aggregates: on a
    4-connected grid graph this is :func:`_block_components` without a graph
    search.  (Any aggregation gives a valid Galerkin operator, so a graph
    that is not a full grid graph only costs convergence, never correctness.)
    """
    key, cbr, cbc, nblk = _block_key(br, bc)
    slot = ((br & 1) << 1) | (bc & 1)                 # 0 (0,0), 1 (0,1), 2 (1,0), 3 (1,1)
    occ = np.bincount(key, weights=np.left_shift(1, slot), minlength=nblk).astype(np.int8)
    present = occ != 0
    cid = np.cumsum(present, dtype=np.int64) - 1
    nmain = int(cid[-1]) + 1 if nblk else 0
    occ_n = occ[key]
    split = ((occ_n == 9) & (slot == 3)) | ((occ_n == 6) & (slot == 2))
    del occ_n
    it = index_dtype(n)
    agg = cid[key].astype(it)
    ns = int(split.sum())
    agg[split] = nmain + np.arange(ns, dtype=it)
    nc = nmain + ns
    blocks = np.flatnonzero(present)
    width = int(cbc.max()) + 1 if n else 1
    nbr_ = np.empty(nc, dtype=cbr.dtype)
    nbc_ = np.empty(nc, dtype=cbc.dtype)
    nbr_[:nmain] = blocks // width
    nbc_[:nmain] = blocks % width
    nbr_[nmain:] = cbr[split]
    nbc_[nmain:] = cbc[split]
    return nc, agg, nbr_, nbc_


def _is_grid_graph(rows, cols, n_edges: int) -> bool:
    """Whether ``n_edges`` edges can only be the full 4-connected graph of these cells.

    The cells must be distinct and as many as there are 4-adjacent pairs
    among them (the caller's edges are 4-adjacent pairs, each once): then the
    edge set is the grid graph and :func:`_cell_blocks` equals the components
    of each block.  Measured: on a grid graph with 5-10% of the edges removed
    the cell blocks took 2-3x the iterations of true components, so anything
    else takes the graph search.
    """
    if rows.size == 0:
        return False
    h, w = int(rows.max()) + 1, int(cols.max()) + 1
    if h * w > 64 * rows.size + 4096:      # a sparse scatter of cells: not worth a mask
        return False
    mask = np.zeros((h, w), dtype=bool)
    mask[rows, cols] = True
    if int(np.count_nonzero(mask)) != rows.size:
        return False
    pairs = np.count_nonzero(mask[:, :-1] & mask[:, 1:]) + np.count_nonzero(mask[:-1] & mask[1:])
    return int(pairs) == n_edges


def _galerkin_rb(lv: _Smooth, nc: int) -> Csr:
    """``W_br P_r`` of a red-black level: each black row's red neighbours, merged per aggregate."""
    wbr = lv.wbr
    return Csr.from_coo(lv.n - lv.nr, nc, wbr.rows(), lv.agg[:lv.nr][wbr.indices], wbr.data,
                         merge=True)


def _aggregate_rb(lv: _Smooth, a, b, br, bc, cells: bool):
    """Aggregation of a red-black level, and the coarse graph ``Pᵀ A P`` from ``W_br P_r``.

    Every edge is one entry of ``W_br``; merging ``W_br P_r`` (which the cycle
    needs anyway, kept as ``lv.m2``) and then its rows by the black node's
    aggregate gives the coarse edge weights with one pass less over the edges.
    """
    n, nr = lv.n, lv.nr
    if cells:
        nc, agg, nbr_, nbc_ = _cell_blocks(n, br, bc)
    else:
        nc, agg, nbr_, nbc_ = _block_components(n, a, b, br, bc, _best_shift(a, b, br, bc))
    lv.agg = agg
    m2 = _galerkin_rb(lv, nc)
    ra = agg[nr:][m2.rows()]
    inter = ra != m2.indices
    a2, b2, w2 = _merge_edges(nc, ra[inter], m2.indices[inter], m2.data[inter])
    lv.m2 = m2
    return nc, agg, a2, b2, w2, nbr_, nbc_


def _direct_level(n, a, b, w, d=None) -> _Direct:
    if d is None:
        d = np.bincount(a, weights=w, minlength=n) + np.bincount(b, weights=w, minlength=n)
    L = edge_laplacian(n, a, b, w, d)
    lu = splu(L[1:, 1:].tocsc()) if n > 1 else None
    return _Direct(n=n, lu=lu, L=L)


def build_hierarchy(rows: np.ndarray, cols: np.ndarray, edges: np.ndarray, *,
                    max_levels: int | None = None, eliminate: bool = True,
                    coarse_size: int = COARSE_SIZE, cycle: str = "K", sweeps: int = 1,
                    coarse_sweeps: int | None = None) -> Hierarchy:
    """Build the hierarchy for the graph with node cells ``(rows, cols)`` and ``edges``.

    ``max_levels`` counts smoothing (grid) levels, as the seed's "four levels"
    do; with ``coarse_sweeps`` set, the last one is relaxed rather than solved
    (the seed's schedule).  The graph must be connected.
    """
    with setup_without_huge_pages():
        return _build(rows, cols, edges, max_levels=max_levels, eliminate=eliminate,
                      coarse_size=coarse_size, cycle=cycle, sweeps=sweeps,
                      coarse_sweeps=coarse_sweeps)


def _build(rows, cols, edges, *, max_levels, eliminate, coarse_size, cycle, sweeps,
           coarse_sweeps) -> Hierarchy:
    n = int(rows.size)
    it = index_dtype(n)
    a = np.ascontiguousarray(edges[:, 0], dtype=it)
    b = np.ascontiguousarray(edges[:, 1], dtype=it)
    w = np.ones(a.size)
    a0, b0 = a, b
    br = rows.astype(it)
    bc = cols.astype(it)
    levels: list = []
    # the level whose map into the next level must follow that level's numbering
    pending = None
    holder = {"perm": np.arange(n, dtype=it)}
    smooth_sizes: list[int] = []
    n_smooth = 0
    unit = True     # all edge weights are 1 (the fine level)
    cells = _is_grid_graph(br, bc, a.size)    # the full grid graph of distinct cells
    dmax = None
    while True:
        last_grid = max_levels is not None and n_smooth + 1 >= max_levels
        if n <= coarse_size and coarse_sweeps is None or (n <= 1):
            levels.append(_direct_level(n, a, b, w))
            break
        cnt = _degree_count(n, a, b) if eliminate or unit else None
        if dmax is None:
            dmax = float(cnt.max()) if n and cnt is not None else 0.0
        if eliminate and not last_grid:
            res = _eliminate(n, a, b, w, cnt)
            if res is not None:
                lv, a, b, w, keep, order = res
                _renumber_next(pending, order, holder)
                lv.prev = pending
                levels.append(lv)
                pending = lv
                br, bc = br[keep], bc[keep]
                n = keep.size
                unit = cells = False
                continue
        lv, order, inv, a, b = _smooth_level(n, a, b, w, br, bc, cnt if unit else None)
        edges_lv = (a, b, w)
        _renumber_next(pending, order, holder)
        br, bc = br[order], bc[order]
        if smooth_sizes and n * KCYCLE_MIN_RATIO <= smooth_sizes[-1]:
            lv.kcycle = True
        smooth_sizes.append(n)
        n_smooth += 1
        levels.append(lv)
        if last_grid or n <= 1:
            if coarse_sweeps is None:
                # solve the last grid directly
                levels.pop()
                levels.append(_direct_level(n, a, b, w, lv.d))
            break
        if lv.rb:
            nc, agg, a, b, w, br, bc = _aggregate_rb(lv, a, b, br, bc, cells)
        else:
            nc, agg, a, b, w, br, bc = _aggregate(n, a, b, w, br, bc)
        unit = cells = False
        lv.agg = agg
        pending = lv
        if nc >= n:  # cannot coarsen (should not happen on a connected graph)
            levels.pop()
            levels.append(_direct_level(n, *edges_lv))
            break
        n = nc
    _apply_renumbering(levels, holder)
    perm = holder["perm"]
    inv_perm = np.empty_like(perm)
    inv_perm[perm] = np.arange(perm.size)
    h = Hierarchy(levels=levels, perm=perm, inv_perm=inv_perm, cycle=cycle, sweeps=sweeps,
                  coarse_sweeps=coarse_sweeps, dmax=dmax)
    fast = h.fast
    for k, lv in enumerate(levels):
        if isinstance(lv, _Smooth):
            _finalize_smooth(lv, _size(levels[k + 1]) if lv.agg is not None else 0, fast, GAMMA)
        elif isinstance(lv, _Eliminate):
            lv.finalize()
            lv.buf["bc"] = np.zeros(lv.n_next)
    if not isinstance(levels[0], _Smooth):
        n0 = int(rows.size)
        pa, pb = inv_perm[a0], inv_perm[b0]
        diag = np.arange(n0, dtype=pa.dtype)
        deg = _degree_count(n0, pa, pb).astype(np.float64)
        m = pa.size
        h.A0 = Csr.from_coo(n0, n0, np.concatenate([pa, pb, diag]),
                             np.concatenate([pb, pa, diag]),
                             np.concatenate([np.full(2 * m, -1.0), deg]))
    h.info = {
        "levels": len(levels),
        "sizes": [_size(lv) for lv in levels],
        "kinds": [type(lv).__name__.strip("_").lower() for lv in levels],
        "grids": n_smooth,
    }
    return h


def _renumber_next(lv, order, holder: dict) -> None:
    """The level after ``lv`` renumbered its nodes (``new = old[order]``): follow suit.

    Recorded now, applied by :func:`_apply_renumbering` once the hierarchy is
    complete (a chain of elimination levels would otherwise pass every
    renumbering up the whole chain again).  ``lv = None``: the caller's order.
    """
    if lv is None:
        holder["perm"] = holder["perm"][order]
    else:
        lv.out_perm = order if lv.out_perm is None else lv.out_perm[order]


def _apply_renumbering(levels, holder: dict) -> None:
    """Apply the recorded renumberings, coarsest first.

    An elimination level keeps its kept nodes first, in the next level's
    order, so a renumbering of its output renumbers its own input in turn,
    which goes up to the level before (or, above level 0, into ``perm``).
    """
    for lv in reversed(levels):
        order = getattr(lv, "out_perm", None)
        if order is None:
            continue
        lv.out_perm = None
        inv = np.empty_like(order)
        inv[order] = np.arange(order.size, dtype=order.dtype)
        if isinstance(lv, _Smooth):
            lv.agg = inv[lv.agg]
            if lv.m2 is not None:
                lv.m2.remap_columns(inv)
            continue
        lv.nbr = inv[lv.nbr]
        own = np.concatenate([order, np.arange(lv.n_next, lv.n, dtype=order.dtype)])
        _renumber_next(lv.prev, own, holder)
