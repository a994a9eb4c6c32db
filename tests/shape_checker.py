"""An independent collision checker for shaped robots (shares no code with the planner).

Footprints are triangulated by ear clipping and each triangle is tested
against each occupied cell's closed square with the separating axis theorem.
Motions between consecutive poses are interpolated finely -- translation
linearly, rotation the shortest way round -- and every sample is tested.
"""

from __future__ import annotations

import math

import numpy as np


def _area2(a, b, c):
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def triangulate(points) -> list[tuple]:
    """Ear clipping of a simple polygon (any orientation)."""
    pts = [tuple(map(float, p)) for p in points]
    area = sum(_area2((0, 0), pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts)))
    if area < 0:
        pts = pts[::-1]
    idx = list(range(len(pts)))
    tris = []
    guard = 0
    while len(idx) > 3 and guard < 10_000:
        guard += 1
        for j in range(len(idx)):
            i0, i1, i2 = idx[j - 1], idx[j], idx[(j + 1) % len(idx)]
            a, b, c = pts[i0], pts[i1], pts[i2]
            if _area2(a, b, c) <= 1e-12:
                continue
            if any(_inside_tri(pts[k], a, b, c) for k in idx if k not in (i0, i1, i2)):
                continue
            tris.append((a, b, c))
            idx.pop(j)
            break
    tris.append(tuple(pts[k] for k in idx))
    return tris


def _inside_tri(p, a, b, c):
    return _area2(a, b, p) >= 0 and _area2(b, c, p) >= 0 and _area2(c, a, p) >= 0


def _tri_hits_square(tri, cx, cy):
    """SAT: does the closed triangle meet the closed unit square centred at (cx, cy)?"""
    xs = [p[0] for p in tri]
    ys = [p[1] for p in tri]
    if max(xs) < cx - 0.5 or min(xs) > cx + 0.5 or max(ys) < cy - 0.5 or min(ys) > cy + 0.5:
        return False
    corners = [(cx - 0.5, cy - 0.5), (cx + 0.5, cy - 0.5), (cx + 0.5, cy + 0.5),
               (cx - 0.5, cy + 0.5)]
    for i in range(3):
        ax, ay = tri[i]
        bx, by = tri[(i + 1) % 3]
        nx, ny = by - ay, ax - bx
        proj_t = [nx * p[0] + ny * p[1] for p in tri]
        proj_s = [nx * p[0] + ny * p[1] for p in corners]
        if max(proj_t) < min(proj_s) - 1e-12 or min(proj_t) > max(proj_s) + 1e-12:
            return False
    return True


def place(points, x, y, theta_deg):
    """Body frame (x forward, y left) -> grid (x = col, y = row, down), theta CCW on screen."""
    t = math.radians(theta_deg)
    c, s = math.cos(t), math.sin(t)
    return [(x + bx * c - by * s, y - bx * s - by * c) for bx, by in points]


def pose_hits(occupied: np.ndarray, body_triangles, x, y, theta):
    """The first occupied (or off-map) cell the footprint touches, or None."""
    h, w = occupied.shape
    for tri_body in body_triangles:
        tri = place(tri_body, x, y, theta)
        xs = [p[0] for p in tri]
        ys = [p[1] for p in tri]
        for r in range(math.floor(min(ys) - 0.5), math.ceil(max(ys) + 0.5) + 1):
            for c in range(math.floor(min(xs) - 0.5), math.ceil(max(xs) + 0.5) + 1):
                off = not (0 <= r < h and 0 <= c < w)
                if (off or occupied[r, c]) and _tri_hits_square(tri, c, r):
                    return (r, c)
    return None


def check_motion(occupied, outline, xs, ys, thetas, *, step=0.05, dtheta=0.5):
    """Every problem with a shaped path: poses and interpolated motions; [] if none."""
    tris = triangulate(outline)
    problems = []
    for i in range(len(xs)):
        hit = pose_hits(occupied, tris, xs[i], ys[i], thetas[i])
        if hit:
            problems.append(f"pose {i} ({xs[i]:.2f},{ys[i]:.2f},{thetas[i]:.1f}) hits {hit}")
    for i in range(len(xs) - 1):
        d = math.hypot(xs[i + 1] - xs[i], ys[i + 1] - ys[i])
        dth = (thetas[i + 1] - thetas[i] + 180.0) % 360.0 - 180.0
        n = max(int(math.ceil(d / step)), int(math.ceil(abs(dth) / dtheta)), 1)
        for j in range(1, n):
            t = j / n
            hit = pose_hits(occupied, tris, xs[i] + t * (xs[i + 1] - xs[i]),
                            ys[i] + t * (ys[i + 1] - ys[i]), thetas[i] + t * dth)
            if hit:
                problems.append(f"motion {i} at t={t:.3f} hits {hit}")
                break
    return problems
