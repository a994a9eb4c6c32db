"""Streamlines: the flow ``-∇φ`` traced in continuous space (beyond the seed).

The velocity (bilinear on the cell centres, zero normal flux at walls,
:mod:`fluidplan.core.flow`) is followed with half-cell midpoint (RK2) steps of
the normalised flow; any step that would touch a blocked cell, climb, or stall
is replaced by an SFM step to the centre of the cell's SFM successor, and the
seed's escape (Property 2) takes over where SFM has none.
"""

from __future__ import annotations

import numpy as np

from ..collision import segments_valid
from ..grid import cells_of
from ..path import POSE_DECIMALS
from .field import DescentField
from .walk import splice

__all__ = ["walk_streamlines"]


def walk_streamlines(field: DescentField, starts_xy: np.ndarray, max_steps: int,
                     h_step: float = 0.5):
    """Trace ``x' = -∇φ`` from each start; returns per start (xs, ys, fallbacks, ok)."""
    hgt, wid = field.shape
    u, v = field.velocity
    k = starts_xy.shape[0]
    x = starts_xy[:, 0].astype(np.float64).copy()
    y = starts_xy[:, 1].astype(np.float64).copy()
    done = np.zeros(k, dtype=bool)
    failed = np.zeros(k, dtype=bool)
    stall = np.zeros(k, dtype=np.int64)
    fallbacks = np.zeros(k, dtype=np.int64)
    xs = [x.copy()]
    ys = [y.copy()]
    extra: dict[int, dict[int, list[tuple[float, float]]]] = {}   # walker -> row -> points
    succ = field.sfm_successor
    r, c = cells_of(x, y)
    done = field.sink[r, c]
    step = 0
    while not (done | failed).all() and step < max_steps:
        step += 1
        idx = np.flatnonzero(~(done | failed))
        px, py = x[idx], y[idx]
        r, c = cells_of(px, py)
        phi_here = field.phi_or_inf[r, c]
        # midpoint (RK2) step of length h along the normalised flow
        ux, vy = field.interpolate(u, px, py), field.interpolate(v, px, py)
        nrm = np.hypot(ux, vy)
        with np.errstate(invalid="ignore", divide="ignore"):
            mx = px + 0.5 * h_step * ux / nrm
            my = py + 0.5 * h_step * vy / nrm
        stay = ~(np.isfinite(mx) & np.isfinite(my))
        mx[stay], my[stay] = px[stay], py[stay]
        ux2, vy2 = field.interpolate(u, mx, my), field.interpolate(v, mx, my)
        n2 = np.hypot(ux2, vy2)
        with np.errstate(invalid="ignore", divide="ignore"):
            # on the lattice paths.csv writes: the step is checked as it will be written
            nx = np.round(px + h_step * ux2 / n2, POSE_DECIMALS)
            ny = np.round(py + h_step * vy2 / n2, POSE_DECIMALS)
        good = np.isfinite(nx) & np.isfinite(ny) & (nrm > 0) & (n2 > 0)
        nr, nc = cells_of(np.where(good, nx, px), np.where(good, ny, py))
        inb = (nr >= 0) & (nr < hgt) & (nc >= 0) & (nc < wid)
        good &= inb
        nr_c, nc_c = np.clip(nr, 0, hgt - 1), np.clip(nc, 0, wid - 1)
        phi_next = field.phi_or_inf[nr_c, nc_c]
        same = (nr_c == r) & (nc_c == c)
        # never climb from cell to cell; do not linger in one cell
        good &= (phi_next < phi_here) | (same & (stall[idx] < 3))
        gi = np.flatnonzero(good)
        if gi.size:
            ok = segments_valid(field.obstacles, px[gi], py[gi], nx[gi], ny[gi])
            good[gi[~ok]] = False
        # accepted continuous steps
        acc = idx[good]
        x[acc], y[acc] = nx[good], ny[good]
        stall[acc] = np.where(same[good], stall[acc] + 1, 0)
        # SFM fallback: jump to the centre of the SFM successor of the current cell
        bad = np.flatnonzero(~good)
        if bad.size:
            bi = idx[bad]
            flat = r[bad] * wid + c[bad]
            nxt = succ[flat]
            nxt = np.where(field.sink.ravel()[flat], flat, nxt)
            fallbacks[bi] += 1
            stall[bi] = 0
            for j in np.flatnonzero(nxt < 0):  # Property 2 escape: rare
                i = int(bi[j])
                route = field.escape_route(int(flat[j]))
                if route is None:
                    failed[i] = True
                    nxt[j] = flat[j]
                    continue
                # keyed by the history row this step's position will be written to
                extra.setdefault(i, {})[len(xs)] = [(float(q % wid), float(q // wid))
                                                    for q in route[:-1]]
                nxt[j] = route[-1]
            y[bi] = (nxt // wid).astype(np.float64)
            x[bi] = (nxt % wid).astype(np.float64)
        rr, cc = cells_of(x[idx], y[idx])
        arrived = field.sink[np.clip(rr, 0, hgt - 1), np.clip(cc, 0, wid - 1)]
        # finish exactly on the sink's cell centre
        fin = idx[arrived]
        done[fin] = True
        row_x = np.full(k, np.nan)
        row_y = np.full(k, np.nan)
        row_x[idx], row_y[idx] = x[idx], y[idx]
        xs.append(row_x)
        ys.append(row_y)
        if fin.size:
            fx = np.full(k, np.nan)
            fy = np.full(k, np.nan)
            fr, fc = cells_of(x[fin], y[fin])
            fx[fin], fy[fin] = fc.astype(float), fr.astype(float)
            xs.append(fx)
            ys.append(fy)
    failed |= ~done
    tx = np.stack(xs, axis=0)
    ty = np.stack(ys, axis=0)
    out = []
    for i in range(k):
        cx, cy = tx[:, i], ty[:, i]
        keep = np.isfinite(cx)
        cx, cy = cx[keep], cy[keep]
        if i in extra:
            # splice escape routes in before the step that jumped
            pts = splice(list(zip(cx.tolist(), cy.tolist(), strict=True)),
                         np.flatnonzero(keep), extra[i])
            cx = np.array([p[0] for p in pts])
            cy = np.array([p[1] for p in pts])
        # drop repeated points
        if cx.size > 1:
            mv = np.concatenate([[True], (np.diff(cx) != 0) | (np.diff(cy) != 0)])
            cx, cy = cx[mv], cy[mv]
        out.append((cx, cy, int(fallbacks[i]), not bool(failed[i])))
    return out
