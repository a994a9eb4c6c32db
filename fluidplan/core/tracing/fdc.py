"""The seed's Flow Direction Correction, Eq. (22)-(24).

SFM's steepest drop can be ambiguous: when the best two candidate moves differ
by less than ``ε = |φ(P)| / (ρ M)`` (Eq. 22), FDC stretches each candidate's
line in its own direction and compares the drops again (Eq. 23-24), at most
``⌊M/16⌋`` stretches.  ``φ = 0`` at the sink, so ``|φ(P)|`` is the potential
drop from ``P`` to the goal.
"""

from __future__ import annotations

import numpy as np

from .field import MOVES, XI, DescentField

__all__ = ["fdc_successor"]


def fdc_successor(field: DescentField, flat: np.ndarray, rho: float) -> np.ndarray:
    """The FDC successor of each cell in ``flat`` (-1 where SFM has none)."""
    h, w = field.shape
    rows, cols = np.divmod(flat, w)
    g = field.neighbour_drops(rows, cols)
    best = np.argmax(g, axis=1)
    gbest = g[np.arange(flat.size), best]
    out = np.where(gbest > field.noise_floor, (rows + MOVES[best, 0]) * w + cols + MOVES[best, 1],
                   -1)
    eps = np.abs(field.phi_or_inf[rows, cols]) / (rho * field.size)          # Eq. (22)
    order = np.sort(g, axis=1)
    g2 = order[:, -2]
    ambiguous = (gbest > field.noise_floor) & np.isfinite(g2) & (g2 > field.noise_floor) & (
        gbest - g2 <= eps)
    idx = np.flatnonzero(ambiguous)
    if idx.size == 0:
        return out
    kmax = max(field.size // 16, 1)
    gi = g[idx]
    cand = gi >= (gbest[idx] - eps[idx])[:, None]                   # two or more lines
    cand &= gi > field.noise_floor
    ri, ci = rows[idx], cols[idx]
    here = field.phi_or_inf[ri, ci]
    alive = cand.copy()
    last = np.where(cand, gi, -np.inf)
    decided = np.zeros(idx.size, dtype=bool)
    choice = best[idx].copy()
    for k in range(2, kmax + 1):                                     # Eq. (23)-(24)
        todo = ~decided
        if not todo.any():
            break
        vals = np.full(gi.shape, -np.inf)
        for m in range(8):
            col_alive = alive[:, m] & todo
            if not col_alive.any():
                continue
            dr, dc = MOVES[m]
            rr, cc = ri + k * dr, ci + k * dc
            pr, pc = ri + (k - 1) * dr, ci + (k - 1) * dc
            inb = (rr >= 0) & (rr < h) & (cc >= 0) & (cc < w)
            rr_c, cc_c = np.clip(rr, 0, h - 1), np.clip(cc, 0, w - 1)
            ok = inb & field.solved[rr_c, cc_c]
            if dr and dc:
                ok &= field.solved[np.clip(pr + dr, 0, h - 1), np.clip(pc, 0, w - 1)]
                ok &= field.solved[np.clip(pr, 0, h - 1), np.clip(pc + dc, 0, w - 1)]
            ok &= col_alive
            v = XI[m] * (here - field.phi_or_inf[rr_c, cc_c])
            vals[:, m] = np.where(ok, v, -np.inf)
            alive[:, m] &= ok | ~todo
        live = np.isfinite(vals) & todo[:, None]
        last = np.where(live, vals, last)
        nlive = live.sum(axis=1)
        srt = np.sort(np.where(live, vals, -np.inf), axis=1)
        with np.errstate(invalid="ignore"):
            lead = srt[:, -1] - srt[:, -2]
        win = todo & (((nlive >= 2) & (lead > eps[idx])) | (nlive == 1))
        choice = np.where(win, np.argmax(np.where(live, vals, -np.inf), axis=1), choice)
        decided |= win
        stop = todo & (nlive == 0)
        choice = np.where(stop, np.argmax(last, axis=1), choice)
        decided |= stop
    undecided = ~decided
    choice = np.where(undecided, np.argmax(last, axis=1), choice)
    out[idx] = (ri + MOVES[choice, 0]) * w + ci + MOVES[choice, 1]
    return out
