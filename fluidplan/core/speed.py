"""Speed control from the potential (seed §5, Eq. 25).

``v = α / |φ(p) - φ(p_prev)|``, clamped to ``[v_min, v_max]``.  Two
normalisations make ``α`` a plain speed:

* the drop is taken per unit length of the step, ``g = |Δφ| / Δs`` (steps of a
  traced path differ in length: axis, diagonal, sub-cell, tightened);
* ``g`` is measured in units of ``g_ref``, the median of ``|∇φ|`` over the
  solved cells, stored with the potential.  So ``α = 1`` means "speed 1 where
  the flow is typical", faster where it is slower (open space, far from the
  goal) and slower where it is faster (narrow channels, which carry the same
  flux through less width, and the sink, where ``|∇φ|`` grows like ``1/r``).

The seed also wants the robot to start gently.  With the distributed source a
start sits in moving water, so Eq. (25) alone does not slow the start; an
acceleration limit does: ``v(s) <= sqrt(v_min^2 + 2 a s)`` from the start and
the same toward the goal.  ``a`` defaults to ``v_max^2 / (2 * 5 cells)``.
"""

from __future__ import annotations

import numpy as np

from .problem import SpeedOptions

__all__ = ["reference_gradient", "speed_profile", "speed_profiles", "RAMP_CELLS"]

#: Default length (cells) over which the robot accelerates from v_min to v_max.
RAMP_CELLS = 5.0


def reference_gradient(phi: np.ndarray) -> float:
    """Median ``|∇φ|`` over solved cells (one-sided where a neighbour is not solved)."""
    solved = np.isfinite(phi)
    if np.count_nonzero(solved) < 2:
        return 1.0
    p = np.where(solved, phi, np.nan)
    # each cell's larger difference to its two neighbours along an axis; a difference with
    # an unsolved side is NaN, which fmax passes over (0 where both are)
    g = []
    with np.errstate(invalid="ignore"):
        for axis in (1, 0):
            a = np.abs(np.diff(p, axis=axis))
            ga = np.zeros(phi.shape)
            lo = (slice(None), slice(None, -1)) if axis else (slice(None, -1), slice(None))
            hi = (slice(None), slice(1, None)) if axis else (slice(1, None), slice(None))
            np.fmax(ga[lo], a, out=ga[lo])
            np.fmax(ga[hi], a, out=ga[hi])
            g.append(ga)
            del a
    gx, gy = g
    g = np.hypot(gx, gy, out=gx)[solved]
    g = g[g > 0]
    return float(np.median(g)) if g.size else 1.0


def speed_profile(x: np.ndarray, y: np.ndarray, phi: np.ndarray, options: SpeedOptions,
                  g_ref: float, cell_size: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Speed at every pose and the time of arrival there (Eq. 25).

    ``x, y`` in cells, ``phi`` the potential at each pose.  Speeds and the
    acceleration limit are in frame units (``cell_size`` frame units per
    cell).  The speed of pose ``i > 0`` is that of the step arriving at it; pose
    0 starts at ``v_min``.  ``time`` integrates ``ds / v``.
    """
    return speed_profiles(x, y, phi, np.array([0, x.size]), options, g_ref, cell_size)


def speed_profiles(x: np.ndarray, y: np.ndarray, phi: np.ndarray, bounds: np.ndarray,
                   options: SpeedOptions, g_ref: float, cell_size: float = 1.0
                   ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`speed_profile` for many paths at once.

    ``x, y, phi`` hold the poses of every path one after the other; path ``j``
    is ``[bounds[j], bounds[j + 1])``.
    """
    n = x.size
    speed = np.full(n, options.min)
    time = np.zeros(n)
    if n < 2:
        return speed, time
    bounds = np.asarray(bounds, dtype=np.int64)
    lengths = np.diff(bounds)
    inner = np.ones(n - 1, dtype=bool)            # segment i joins poses i, i+1 of one path
    inner[bounds[1:-1] - 1] = False
    ds = np.hypot(np.diff(x), np.diff(y)) * cell_size     # frame units
    ds[~inner] = 0.0
    dphi = np.abs(np.diff(phi))
    with np.errstate(divide="ignore", invalid="ignore"):
        g = dphi / (ds / cell_size) / g_ref                # Eq. (25), per unit length
        v = np.where(g > 0, options.alpha / g, options.max)
    accel = options.accel or options.max ** 2 / (2.0 * RAMP_CELLS * cell_size)
    cs = np.concatenate([[0.0], np.cumsum(ds)])
    s = cs[:n] - np.repeat(cs[bounds[:-1]], lengths)      # distance from each path's start
    total = np.repeat(cs[bounds[1:] - 1] - cs[bounds[:-1]], lengths)
    ramp_up = np.sqrt(options.min ** 2 + 2.0 * accel * s[1:])
    ramp_down = np.sqrt(options.min ** 2 + 2.0 * accel * np.maximum(total[:-1] - s[:-1], 0.0))
    v = np.minimum(np.clip(v, options.min, options.max), np.minimum(ramp_up, ramp_down))
    v = np.clip(v, options.min, options.max)
    speed[1:] = np.where(inner, v, speed[1:])
    with np.errstate(divide="ignore", invalid="ignore"):
        dt = np.where(inner & (ds > 0), ds / v, 0.0)
    ct = np.concatenate([[0.0], np.cumsum(dt)])
    time[:] = ct[:n] - np.repeat(ct[bounds[:-1]], lengths)
    return speed, time
