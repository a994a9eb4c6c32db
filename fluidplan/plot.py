"""Drawing a solution and its paths with matplotlib (the optional extra ``fluidplan[plot]``).

:meth:`fluidplan.Solution.plot` calls :func:`plot_solution`.  Everything is drawn in the
map's frame: metres (with the map's origin and yaw) on a ROS map, cells (rows down) on a
plain image, so a path's ``x, y`` and the axes agree.  For the CLI's own pictures (PNG,
no matplotlib) see ``fluidplan render`` and :mod:`fluidplan.overlay`.
"""

from __future__ import annotations

import numpy as np

from .core.grid import FREE, UNKNOWN, Frame
from .core.path import PlannedPath
from .results import MapPath, _frame_like, missing_extra

__all__ = ["plot_solution"]

#: Grey levels of the map: free white, unknown light grey, occupied black.
_FREE_GREY, _UNKNOWN_GREY, _OCCUPIED_GREY = 1.0, 0.75, 0.0


def _map_image(state: np.ndarray) -> np.ndarray:
    img = np.full(state.shape, _OCCUPIED_GREY)
    img[state == FREE] = _FREE_GREY
    img[state == UNKNOWN] = _UNKNOWN_GREY
    return img


def _corners(frame: Frame, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """The map's four outer corners in ``frame``."""
    cols = np.array([-0.5, width - 0.5, width - 0.5, -0.5])
    rows = np.array([-0.5, -0.5, height - 0.5, height - 0.5])
    x, y = frame.from_grid(cols, rows)
    return np.asarray(x), np.asarray(y)


def _draw_map(ax, state: np.ndarray, frame: Frame) -> None:
    h, w = state.shape
    img = _map_image(state)
    style = {"cmap": "gray", "vmin": 0.0, "vmax": 1.0, "interpolation": "nearest",
             "origin": "upper", "zorder": 0}
    if frame.kind == "grid":
        ax.imshow(img, extent=(-0.5, w - 0.5, h - 0.5, -0.5), **style)
        return
    res = float(frame.resolution)  # type: ignore[arg-type]
    ox, oy, yaw = frame.origin
    if yaw == 0.0:
        ax.imshow(img, extent=(ox, ox + w * res, oy, oy + h * res), **style)
        return
    from matplotlib.transforms import Affine2D

    # the image in the map's own axes, then turned by its yaw about the origin
    im = ax.imshow(img, extent=(0.0, w * res, 0.0, h * res), **style)
    im.set_transform(Affine2D().rotate(yaw).translate(ox, oy) + ax.transData)


def _draw_contours(ax, phi: np.ndarray, frame: Frame, levels: int) -> None:
    finite = phi[np.isfinite(phi)]
    if finite.size < 4 or levels < 1:
        return
    # levels on a rank scale (as ``fluidplan render``): the pit at the sink would
    # otherwise take every level of a linear scale
    lv = np.unique(np.quantile(finite, np.linspace(0.0, 1.0, levels + 2)[1:-1]))
    if lv.size < 1:
        return
    rows, cols = np.mgrid[0:phi.shape[0], 0:phi.shape[1]]
    x, y = frame.from_grid(cols, rows)
    ax.contour(x, y, np.ma.masked_invalid(phi), levels=lv, linewidths=0.6,
               cmap="viridis", zorder=1)


def _as_map_path(p, frame: Frame) -> MapPath:
    if isinstance(p, MapPath):
        return p.in_frame(frame)
    if isinstance(p, PlannedPath):          # the planner's own result: grid frame
        return MapPath(p, frame)
    raise TypeError(f"plot takes the paths fluidplan.plan returns, not {type(p).__name__}")


def plot_solution(solution, paths=(), ax=None, *, frame=None, contours: bool = True,
                  levels: int = 20, legend: bool | None = None, **line_kwargs):
    """Draw the map, the potential's contours (``contours=False`` for none) and ``paths``
    (one line each, labelled with its name) on ``ax`` (a new figure's axes when ``None``);
    returns the axes.

    ``frame``: ``"world"`` or ``"grid"``, the solution's own by default; a ROS map is
    drawn in metres.  ``legend``: ``None`` shows it for up to 10 paths.  Other keyword
    arguments go to every path's ``ax.plot``.
    """
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise missing_extra("matplotlib", "plot", "Solution.plot") from None
    fr = _frame_like(solution.frame, frame)
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    grid = solution.grid
    _draw_map(ax, grid.state, fr)
    if contours:
        _draw_contours(ax, solution.point.phi, fr, levels)
    drawn = [_as_map_path(p, fr) for p in paths]
    for p in drawn:
        ax.plot(p.x, p.y, label=p.name, zorder=3, **line_kwargs)
    if drawn:
        sx = [p.x[0] for p in drawn if p.steps]
        sy = [p.y[0] for p in drawn if p.steps]
        ax.scatter(sx, sy, s=16, c="tab:green", marker="o", zorder=4)
    gx, gy = fr.from_grid([s.x for s in solution.point.sinks],
                          [s.y for s in solution.point.sinks])
    ax.scatter(np.atleast_1d(gx), np.atleast_1d(gy), s=60, c="tab:red", marker="*", zorder=4)
    cx, cy = _corners(fr, grid.height, grid.width)
    ax.set_xlim(float(cx.min()), float(cx.max()))
    if fr.kind == "grid":
        ax.set_ylim(float(cy.max()), float(cy.min()))       # rows run down the image
    else:
        ax.set_ylim(float(cy.min()), float(cy.max()))
    ax.set_aspect("equal")
    unit = "m" if fr.kind == "world" else "cells"
    ax.set_xlabel(f"x ({unit})")
    ax.set_ylabel(f"y ({unit})")
    if legend or (legend is None and 0 < len(drawn) <= 10):
        ax.legend(loc="best", fontsize="small")
    return ax
