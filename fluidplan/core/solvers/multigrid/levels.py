"""The three kinds of level of the multigrid hierarchy, and how each is built.

:class:`SmoothingLevel`
    Multicolour Gauss-Seidel on a graph Laplacian whose nodes are sorted by
    colour; red-black wherever the block lattice still 2-colours the graph.
    Once the next level is known it also holds the fused transfer operators
    of the default cycle (docs/multigrid.md, "The fused red-black cycle").
:class:`EliminationLevel`
    An exact elimination of an independent set of degree-1/2 nodes (its
    Schur complement is the next level).
:class:`DirectLevel`
    The coarsest level, solved by a sparse LU with node 0 pinned.

The builders take an edge list ``(a, b, w)`` of ``n`` nodes; aggregation and
the choice of the eliminated nodes are in :mod:`.coarsen`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from scipy.sparse.linalg import splu

from ...laplacian import edge_laplacian
from .._kernels import Csr, index_dtype, node_priority

__all__ = ["SmoothingLevel", "EliminationLevel", "DirectLevel", "colouring", "smoothing_level",
           "direct_level"]


def colouring(n, a, b, br, bc) -> np.ndarray:
    """A proper colouring: block-lattice parity if it works, else Jones-Plassmann.

    Jones-Plassmann here takes the largest degree first and gives each winner
    the smallest colour its coloured neighbours leave free (first fit), which
    after eliminations needs about half the colours of plain rounds; every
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
class SmoothingLevel:
    """A level with multicolour Gauss-Seidel; nodes are sorted by colour.

    Two colours (``rb``): the red rows are ``[0, nr)``, the black ``[nr, n)``
    and the off-diagonal weights are kept as ``W_br`` and ``D_r⁻¹ W_rb``; the
    fused transfer operators ``rp = P_rᵀ W_rb D_b⁻¹`` and ``m2 = W_br P_r``
    are added by :meth:`finalize` once the next level's numbering is final.
    More colours: one row block ``slabs[k]`` of ``W`` per colour, and its parts
    in the columns of earlier (``lower``) and later (``upper``) colours for the
    fused cycle's forward sweep from zero.
    """

    kind: ClassVar[str] = "smooth"

    n: int
    d: np.ndarray
    invd: np.ndarray
    bounds: np.ndarray          # colour k occupies [bounds[k], bounds[k + 1])
    slabs: list | None = None   # multicolour: row blocks of W, per colour
    lower: list | None = None   # multicolour: the columns of earlier colours of each slab
    upper: list | None = None   # multicolour: the columns of later colours of each slab
    agg: np.ndarray | None = None   # node -> next-level node (aggregation)
    kcycle: bool = False
    wbr: Csr | None = None      # red-black: W_br (black rows, red columns)
    wrbs: Csr | None = None     # red-black: D_r⁻¹ W_rb (red rows, black columns)
    rp: Csr | None = None       # red-black: P_rᵀ W_rb D_b⁻¹ (coarse rows, black columns)
    m2: Csr | None = None       # red-black: W_br P_r (black rows, coarse columns)
    buf: dict = field(default_factory=dict)
    out_perm: np.ndarray | None = None   # a renumbering of the next level not yet applied

    @property
    def rb(self) -> bool:
        return self.wbr is not None

    @property
    def nr(self) -> int:
        return int(self.bounds[1])

    @property
    def colours(self) -> int:
        return len(self.bounds) - 1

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
        ncol = self.colours
        order = range(ncol - 1, -1, -1) if reverse else range(ncol)
        for k in order:
            lo, hi = self.bounds[k], self.bounds[k + 1]
            new = self._colour_update(k, b, x)
            if omega == 1.0:
                x[lo:hi] = new
            else:
                x[lo:hi] += omega * (new - x[lo:hi])

    def galerkin_red_black(self, n_next: int) -> Csr:
        """``W_br P_r`` of a red-black level: each black row's red neighbours, merged per
        aggregate (the half of the Galerkin product that the fused cycle keeps)."""
        wbr = self.wbr
        return Csr.from_coo(self.n - self.nr, n_next, wbr.rows(), self.agg[:self.nr][wbr.indices],
                            wbr.data, merge=True)

    def finalize(self, n_next: int, fused: bool, gamma: float = 1.0) -> None:
        """Fused transfer operators and work vectors, once ``agg`` is final.

        ``gamma`` scales the coarse-grid correction: piecewise-constant
        aggregation undershoots smooth errors, so the fused path over-corrects.
        """
        n = self.n
        if self.agg is None:
            return
        buf = self.buf
        buf["rc"] = np.zeros(n_next)
        buf["xc"] = np.zeros(n_next)
        if self.kcycle:
            nv = n - self.nr if self.rb else n      # red-black: A c is kept for black nodes only
            for key, size in (("v1", nv), ("r2", n), ("c2", n), ("v2", nv)):
                buf[key] = np.zeros(size)
        if self.rb:
            nr = self.nr
            nb = n - nr
            buf["t"] = np.zeros(nb)
            if not fused:
                self.m2 = None
                return
            m2 = self.m2 if self.m2 is not None else self.galerkin_red_black(n_next)
            rows = m2.rows()
            # P_rᵀ W_rb D_b⁻¹ is the transpose of D_b⁻¹ W_br P_r
            self.rp = Csr.from_coo(n_next, nb, m2.indices, rows, m2.data * self.invd[nr:][rows])
            if gamma != 1.0:
                m2.scale(gamma)
            self.m2 = m2
        else:
            buf["r"] = np.zeros(n)
            if not fused:
                return
            last = int(self.bounds[-2])
            # restriction of the residual (its last colour is zero) and the prolongation
            it = index_dtype(n)
            self.rp = Csr.from_coo(n_next, last, self.agg[:last], np.arange(last, dtype=it),
                                   np.ones(last))
            self.m2 = Csr.from_coo(n, n_next, np.arange(n, dtype=it), self.agg,
                                   np.full(n, gamma))


@dataclass(eq=False)
class EliminationLevel:
    """An exact elimination of an independent set F of degree-1/2 nodes.

    The level's nodes are numbered kept-first: ``C = [0, nk)`` in the next
    level's order, ``F = [nk, n)``.  The Schur complement's right-hand side is
    ``b_C + W_CF D_F⁻¹ b_F`` and the back-substitution
    ``x_F = D_F⁻¹ b_F + D_F⁻¹ W_FC x_C``, both one product on contiguous slices.
    """

    kind: ClassVar[str] = "eliminate"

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
        """The restriction and back-substitution operators and the work vector, once the
        next level's numbering is final."""
        nk, nf = self.n_next, self.n - self.n_next
        one = self.wt[:, 1] > 0.0            # degree-2 nodes have a second neighbour
        f = np.arange(nf, dtype=index_dtype(nf))
        r = np.concatenate([f, f[one]])
        c = np.concatenate([self.nbr[:, 0], self.nbr[one, 1]])
        v = np.concatenate([self.wt[:, 0] * self.invd, self.wt[one, 1] * self.invd[one]])
        self.qmat = Csr.from_coo(nf, nk, r, c, v)
        self.emat = Csr.from_coo(nk, nf, c, r, v)
        self.buf["bc"] = np.zeros(nk)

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
class DirectLevel:
    """The coarsest level: a sparse LU of the Laplacian with node 0 pinned."""

    kind: ClassVar[str] = "direct"

    n: int
    lu: object = None

    def solve(self, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        if out is None:
            out = np.empty(self.n)
        out[0] = 0.0
        if self.n > 1:
            out[1:] = self.lu.solve(b[1:])
        return out


def smoothing_level(n, a, b, w, br, bc, d=None):
    """A smoothing level from an edge list; returns (level, order, inv, a, b).

    Nodes are colour-sorted: ``order`` lists the old node of each new one,
    ``inv`` the new node of each old one, and ``a, b`` are the renumbered edges
    (red endpoint first on a red-black level).  ``d``, if given, is the
    weighted degree in the old numbering.
    """
    it = index_dtype(n)
    color = colouring(n, a, b, br, bc)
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
        return (SmoothingLevel(n=n, d=d, invd=invd, bounds=bounds[:3], wbr=wbr, wrbs=wrbs),
                order, inv, a, b)
    W = Csr.from_coo(n, n, np.concatenate([a, b]), np.concatenate([b, a]), np.concatenate([w, w]))
    slabs = [W.row_slice(int(bounds[k]), int(bounds[k + 1])) for k in range(ncol)]
    lower, upper = [], []
    for k, slab in enumerate(slabs):
        r = slab.rows()
        low = slab.indices < bounds[k]
        for part, keep in ((lower, low), (upper, ~low)):
            part.append(Csr.from_coo(slab.m, n, r[keep], slab.indices[keep], slab.data[keep]))
    return (SmoothingLevel(n=n, d=d, invd=invd, bounds=bounds, slabs=slabs, lower=lower,
                           upper=upper), order, inv, a, b)


def direct_level(n, a, b, w, d=None) -> DirectLevel:
    """The coarsest level of the edge list ``(a, b, w)``: ``L`` without node 0, factored."""
    if d is None:
        d = np.bincount(a, weights=w, minlength=n) + np.bincount(b, weights=w, minlength=n)
    L = edge_laplacian(n, a, b, w, d)
    return DirectLevel(n=n, lu=splu(L[1:, 1:].tocsc()) if n > 1 else None)
