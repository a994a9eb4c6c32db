"""Flexible conjugate gradients (Notay's FCG(1)) for a consistent singular SPD system.

Two versions with one recurrence:

:func:`fcg`
    The textbook form: ``z = B r`` from a preconditioner, ``q = A p`` from a
    product.
:func:`fused_fcg`
    For a preconditioner that also returns ``A z`` (:meth:`Hierarchy.apply_with_product`):
    ``p`` and ``q = A p`` then follow the same recurrence, so no product is
    needed, and the update of ``x`` is folded into the next pass over ``p``.

Both keep the residual free of the null space (the constants) when
``project``: round-off must not push it there.  The vector updates of one step
run chunk by chunk, so that each chunk is read from memory once (``p``, ``q``
and their inner products; then ``r`` and ``|r|``).  Both return
``(x, iterations, relative residual history)``.
"""

from __future__ import annotations

import math

import numpy as np

from ._kernels import dot

__all__ = ["fcg", "fused_fcg", "FCG_CHUNK"]

#: Vector chunk of the step updates: a few such vectors fit in a core's L2 cache.
FCG_CHUNK = 32768


class _Iteration:
    """What both versions share: the start, the chunks, and the residual update."""

    def __init__(self, matvec, b, x0, project: bool, norm, callback):
        n = b.size
        self.n, self.project, self.callback = n, project, callback
        self.x = np.zeros(n) if x0 is None else np.array(x0, dtype=np.float64)
        r = b - matvec(self.x) if x0 is not None else b.astype(np.float64, copy=True)
        if project:
            r -= r.sum() / n
        self.r = r
        self.nb = math.sqrt(dot(b, b)) if norm is None else float(norm)
        self.hist = [math.sqrt(dot(r, r)) / self.nb] if self.nb != 0.0 else [0.0]
        self.tmp = np.empty(min(n, FCG_CHUNK))
        self.chunks = [slice(i, min(i + FCG_CHUNK, n)) for i in range(0, n, FCG_CHUNK)]

    def done_at_start(self, tol: float) -> bool:
        return self.nb == 0.0 or self.hist[0] < tol

    def step(self, it: int, q: np.ndarray, alpha: float, sq: float) -> float:
        """``r -= alpha (q - mean q)`` (the projection keeps ``r`` mean-free); the new
        relative residual, recorded and reported."""
        shift = alpha * sq / self.n if self.project else 0.0
        rr = 0.0
        for c in self.chunks:
            t = self.tmp[:c.stop - c.start]
            rc = self.r[c]
            np.multiply(q[c], alpha, out=t)
            rc -= t
            if shift:
                rc += shift
            rr += dot(rc, rc)
        res = math.sqrt(max(rr, 0.0)) / self.nb
        self.hist.append(res)
        if self.callback is not None:
            self.callback(it, res)
        return res


def fcg(matvec, b: np.ndarray, precond, *, tol: float, maxiter: int, x0=None,
        callback=None, project: bool = True, norm: float | None = None):
    """Flexible CG with ``z = precond(r)`` and ``q = matvec(p)``.

    ``norm`` replaces ``|b|`` as the scale of the relative residual.
    """
    run = _Iteration(matvec, b, x0, project, norm, callback)
    x, r = run.x, run.r
    if run.done_at_start(tol):
        return x, 0, run.hist
    n = b.size
    z, p, q = np.empty(n), np.empty(n), np.empty(n)
    pq_prev = 0.0
    alpha = 0.0       # x += alpha p waits for the next step (or the end)
    it = 0
    for it in range(1, maxiter + 1):
        z[:] = precond(r)
        beta = dot(z, q) / pq_prev if pq_prev > 0.0 else 0.0
        if alpha:
            x += alpha * p
            alpha = 0.0
        if beta == 0.0:
            p[:] = z
        else:
            p *= -beta
            p += z
        q = matvec(p)
        pq = pr = sq = 0.0
        for c in run.chunks:
            pc, qc = p[c], q[c]
            pq += dot(pc, qc)
            pr += dot(pc, r[c])
            sq += float(qc.sum())
        if not pq > 0.0:
            break
        alpha = pr / pq
        if run.step(it, q, alpha, sq) < tol:
            break
        pq_prev = pq
    if alpha:
        x += alpha * p
    return x, it, run.hist


def fused_fcg(matvec, b: np.ndarray, apply_with_product, *, tol: float, maxiter: int,
              x0=None, callback=None, project: bool = True, floor: float | None = None,
              norm: float | None = None):
    """Flexible CG where ``apply_with_product(r, z, w)`` writes ``z = B r`` and ``w = A z``.

    ``matvec`` is used only for the residual of ``x0``.  ``floor``, if given,
    also stops the iteration once the relative residual is below
    ``floor |x| / |b|``: with ``floor`` a fraction of ``eps (|L| |x|) / |x|``
    that is where float64 stops resolving ``L x`` and more steps only move
    rounding noise.  ``norm`` replaces ``|b|`` as the scale of the relative
    residual.
    """
    run = _Iteration(matvec, b, x0, project, norm, callback)
    x, r = run.x, run.r
    if run.done_at_start(tol):
        return x, 0, run.hist
    n = b.size
    z, w, p, q = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    tmp = run.tmp
    pq_prev = 0.0
    alpha = 0.0       # x += alpha p is folded into the next pass over p
    it = 0
    for it in range(1, maxiter + 1):
        apply_with_product(r, z, w)
        beta = dot(z, q) / pq_prev if pq_prev > 0.0 else 0.0
        if beta == 0.0:         # a fresh direction: p = z, q = w (swap the buffers)
            if alpha:
                x += alpha * p
                alpha = 0.0
            p, z = z, p
            q, w = w, q
        pq = pr = sq = xx = 0.0
        for c in run.chunks:
            pc, qc = p[c], q[c]
            if beta != 0.0:
                if alpha:
                    t = tmp[:c.stop - c.start]
                    np.multiply(pc, alpha, out=t)
                    xc = x[c]
                    xc += t
                    if floor is not None:
                        xx += dot(xc, xc)
                pc *= -beta
                pc += z[c]
                qc *= -beta
                qc += w[c]
            pq += dot(pc, qc)
            pr += dot(pc, r[c])
            sq += float(qc.sum())
        alpha = 0.0
        if not pq > 0.0:
            break
        alpha = pr / pq
        res = run.step(it, q, alpha, sq)
        if res < tol:
            break
        if floor is not None and xx > 0.0 and res < floor * math.sqrt(xx) / run.nb:
            break
        pq_prev = pq
    if alpha:
        x += alpha * p
    return x, it, run.hist
