"""Figures after Li & Bui (1998), regenerated from bundled maps and scenarios.

``python docs/figures/build.py docs/figures`` (``make figures``) writes:

=============================  ============================================================
``fig01_flow.png``             Fig. 1: the flow (arrows of ``-grad phi``) in a room with
                               three polygonal obstacles, one source S+ and one sink S-
``fig02_contours.png``         Fig. 2: the equipotential contours of the same flow
``fig03_surface.png``          Fig. 3: phi as a 3D mesh (peak at S+, pit at S-), drawn
                               with Pillow alone
``fig07_sfm_near_wall.png``    Fig. 7: the SFM path when S+ is beside a wall
``fig08_sfm_vs_fdc.png``       Fig. 8: SFM against SFM + FDC from the same start
``fig10_reuse.png``            Fig. 10: one solve reused for four robots
``fig19_rigid_robots.png``     Fig. 19: a rectangle and a triangle robot passing obstacles
``fig20_l_shaped_robot.png``   Fig. 20: an L-shaped robot through an S-bend
``index.md``                   what each figure shows, with the numbers behind it
=============================  ============================================================

Everything goes through the public API (:func:`fluidplan.api.load_scenario`,
:func:`fluidplan.api.solve`, :func:`fluidplan.api.plan`,
:func:`fluidplan.overlay.render_overlay`), so the figures show what the
product plans: Figs. 19-20 show the poses of shaped-robot planning (seed §7) as
``fluidplan.plan`` returns them.  The maps are generated
(:mod:`fluidplan.gallery`) and bundled in ``maps/figures/``;
``--write-maps`` regenerates them (and so does any run that finds one
missing).  The output is deterministic: the same code gives the same bytes.

A documentation program, not part of the library: it reads the maps and
scenarios of this source checkout (``ROOT``), so it lives beside the figures
it writes, and runs with the package installed (``make figures`` uses the
project's virtual environment).
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fluidplan import gallery
from fluidplan.api import Solution, load_scenario, plan, solve
from fluidplan.core.path import Status
from fluidplan.io.atomic import atomic_write
from fluidplan.io.images import save_png
from fluidplan.io.traces import Trace
from fluidplan.overlay import add_caption, render_overlay
from fluidplan.overlay.colour import HALO_RGB, color_scale, colormap
from fluidplan.overlay.layers import polygon_at
from fluidplan.overlay.legend import font

__all__ = ["MAPS", "FIGURES", "build", "write_maps", "surface_image", "main"]

#: The source checkout: this file is ROOT/docs/figures/build.py.
ROOT = Path(__file__).resolve().parents[2]
MAP_DIR = ROOT / "maps" / "figures"
CONFIG_DIR = ROOT / "configs" / "figures"


def _room(size: int) -> np.ndarray:
    free = np.ones((size, size), dtype=bool)
    free[0, :] = free[-1, :] = free[:, 0] = free[:, -1] = False
    return free


def _s_bend(size: int) -> np.ndarray:
    """A room cut by two offset walls: an S-shaped passage that makes a robot turn twice."""
    free = _room(size)
    t = max(2, size // 20)
    a, b = int(size * 0.33), int(size * 0.66)
    free[a:a + t, : int(size * 0.69)] = False
    free[b:b + t, int(size * 0.31):] = False
    return free


#: The bundled maps: file name -> generator of the free mask (True = free).
MAPS: dict[str, Callable[[], np.ndarray]] = {
    "fig1.png": lambda: gallery.fig1(64),
    "room.png": lambda: _room(64),
    "rooms.png": lambda: gallery.rooms(96, 96, room=22, door=5, wall=2, seed=3),
    "forest.png": lambda: gallery.forest(96, 96, density=0.12, radius=(3.0, 6.0), seed=4),
    "s_bend.png": lambda: _s_bend(80),
}


def map_image(free: np.ndarray):
    """A free mask as an 8-bit map image: white free, black occupied."""
    from PIL import Image

    return Image.fromarray(np.where(free, 255, 0).astype(np.uint8), "L")


def write_maps(folder: Path = MAP_DIR) -> list[Path]:
    """(Re)generate the bundled maps into ``folder``."""
    out = []
    for name, make in MAPS.items():
        target = Path(folder) / name
        save_png(map_image(make()), target)
        out.append(target)
    return out


# -- helpers ----------------------------------------------------------------------------

@dataclass
class Figure:
    name: str
    seed_figure: str
    build: Callable[[Path], tuple[object, str]]


def _scenario(name: str, config_dir: Path):
    path = Path(config_dir) / name
    if not path.exists():
        raise SystemExit(f"docs/figures/build.py: bundled scenario missing: {path}")
    scen = load_scenario(path)
    return scen, solve(scen.problem)


def _plan(sol: Solution, scen, starts=None, method=None):
    return plan(sol, list(scen.all_starts if starts is None else starts), method=method,
                planner=scen.problem.planner, speed=scen.problem.speed)


def _describe_paths(paths) -> str:
    parts = []
    for p in paths:
        if p.status == Status.REACHED:
            parts.append(f"{p.name}: {p.length():.1f} cells")
        else:
            parts.append(f"{p.name}: {p.status}")
    return "; ".join(parts)


def _overlapping_footprints(grid, paths) -> list[str]:
    """Names of shaped robots some pose of which covers an occupied cell."""
    bad = []
    for p in paths:
        if p.shape is None or not p.reached or p.x.size == 0:
            continue
        outline = p.shape.outline()
        theta = np.asarray(p.theta, dtype=np.float64)
        for j in range(p.x.size):
            th = theta[j] if theta.size == p.x.size and np.isfinite(theta[j]) else 0.0
            poly = polygon_at(outline, p.x[j], p.y[j], th)
            cells = gallery.fill_polygon(grid.shape, poly)
            if (cells & ~grid.free).any():
                bad.append(p.name)
                break
    return bad


# -- the figures ------------------------------------------------------------------------

def fig01_flow(config_dir: Path):
    scen, sol = _scenario("fig01_flow.yaml", config_dir)
    pot = sol.point
    img = render_overlay(pot, [], scale=10, crop=False, layers="map,flow,paths", arrow_spacing=20,
                         legend="none").image
    text = ("Fig. 1 - the flow map: arrows show the direction and relative speed of the "
            "fluid velocity -grad(phi) (Eq. 12) from the source S+ (plus) to the sink S- "
            "(ring), around three polygonal obstacles; no fluid crosses a wall (Eq. 8).")
    return add_caption(img, text), text


def fig02_contours(config_dir: Path):
    scen, sol = _scenario("fig01_flow.yaml", config_dir)
    pot = sol.point
    lo, hi = float(np.nanmin(pot.phi)), float(np.nanmax(pot.phi))
    text = (f"Fig. 2 - equipotential contours of the flow of Fig. 1: 30 equal steps of phi, "
            f"from {lo:.3g} at the sink S- (ring, darkest) to {hi:.3g} at the source S+ "
            f"(plus, brightest).  The lines meet every wall at right angles (Eq. 8).")
    img = render_overlay(pot, [], scale=10, crop=False, layers="map,potential,contours,paths",
                         color_scale="linear", contour_levels=30, legend="below",
                         caption=text).image
    return img, text


def fig03_surface(config_dir: Path):
    scen, sol = _scenario("fig01_flow.yaml", config_dir)
    pot = sol.point
    img = surface_image(pot)
    text = ("Fig. 3 - phi of Fig. 1 as a 3D mesh: the peak is the source S+, the lowest "
            "point the sink S-; the obstacles are holes in the mesh.  No local minimum "
            "but the sink (Property 1), no flat region (Property 2).")
    return add_caption(img, text), text


def _near_wall(config_dir: Path):
    scen, sol = _scenario("fig07_near_wall.yaml", config_dir)
    pot = sol.point
    sfm = _plan(sol, scen, method="sfm")[0]
    robot = scen.all_starts[0]
    from dataclasses import replace

    fdc = _plan(sol, scen, starts=[replace(robot, name="SFM + FDC")], method="fdc")[0]
    return pot, sfm, fdc


def fig07_sfm(config_dir: Path):
    pot, sfm, fdc = _near_wall(config_dir)
    tr = Trace(sfm.name, sfm.x, sfm.y, status=sfm.status, color=(255, 64, 64))
    caption = (f"Fig. 7 - the Steepest Falling Method (Eq. 19-21) from a source S+ beside "
               f"the wall: the flow there is not radial, so the path first runs "
               f"perpendicular to the wall ({sfm.length():.1f} cells).")
    img = render_overlay(pot, [tr], scale=10, crop=False, layers="map,potential,contours,paths",
                         legend="below", caption=caption).image
    return img, caption


def fig08_sfm_fdc(config_dir: Path):
    pot, sfm, fdc = _near_wall(config_dir)
    traces = [Trace(sfm.name, sfm.x, sfm.y, status=sfm.status, color=(255, 64, 64)),
              Trace(fdc.name, fdc.x, fdc.y, status=fdc.status, color=(255, 255, 255))]
    caption = (f"Fig. 8 - SFM ({sfm.length():.1f} cells) against SFM with the Flow Direction "
               f"Correction (Eq. 22-24, rho = 3; {fdc.length():.1f} cells) from the same "
               f"start beside the wall: FDC takes the shorter way.")
    img = render_overlay(pot, traces, scale=10, crop=False, layers="map,potential,contours,paths",
                         legend="below", caption=caption).image
    return img, caption


def fig10_reuse(config_dir: Path):
    scen, sol = _scenario("fig10_reuse.yaml", config_dir)
    pot = sol.point
    paths = _plan(sol, scen)
    caption = (f"Fig. 10 - one solve of the fluid model reused for {len(paths)} robots "
               f"(distributed source, FDC; colours and contours on a rank scale, so each "
               f"colour covers the same area): {_describe_paths(paths)}.")
    img = render_overlay(pot, paths, scale=8, layers="map,potential,contours,flow,paths",
                         crop=False, color_scale="rank", contour_levels=20, arrow_spacing=32,
                         legend="below", caption=caption).image
    return img, caption


def _shaped(config_dir: Path, config: str, label: str):
    scen, sol = _scenario(config, config_dir)
    pot = sol.point
    paths = _plan(sol, scen)
    caption = f"{label}: {_describe_paths(paths)}."
    bad = _overlapping_footprints(pot.grid, paths)
    if bad:
        caption += f"  Some footprints of {', '.join(bad)} overlap obstacles."
    img = render_overlay(pot, paths, scale=8, crop=False, layers="map,contours,paths,robots",
                         legend="below", caption=caption).image
    return img, caption


def fig19_rigid(config_dir: Path):
    return _shaped(config_dir, "fig19_rigid.yaml",
                   "Fig. 19 - rigid robots with 3 DOF (a rectangle and a triangle) passing "
                   "obstacles, footprints drawn along the paths")


def fig20_l_shape(config_dir: Path):
    return _shaped(config_dir, "fig20_l_shape.yaml",
                   "Fig. 20 - an L-shaped robot through an S-shaped passage, turning twice; "
                   "footprints drawn along the path")


FIGURES = (
    Figure("fig01_flow.png", "Fig. 1", fig01_flow),
    Figure("fig02_contours.png", "Fig. 2", fig02_contours),
    Figure("fig03_surface.png", "Fig. 3", fig03_surface),
    Figure("fig07_sfm_near_wall.png", "Fig. 7", fig07_sfm),
    Figure("fig08_sfm_vs_fdc.png", "Fig. 8", fig08_sfm_fdc),
    Figure("fig10_reuse.png", "Fig. 10", fig10_reuse),
    Figure("fig19_rigid_robots.png", "Fig. 19", fig19_rigid),
    Figure("fig20_l_shaped_robot.png", "Fig. 20", fig20_l_shape),
)


# -- Fig. 3: a 3D mesh with Pillow ------------------------------------------------------

def surface_image(pot, *, size: tuple[int, int] = (720, 560), azimuth: float = 35.0,
                  elevation: float = 32.0, max_side: int = 72):
    """phi as a shaded 3D mesh (painter's algorithm), Pillow only.

    Heights are phi on a linear scale; obstacles and unsolved cells are holes.
    The map is seen from above its bottom-right corner, turned by ``azimuth``
    degrees and tilted ``elevation`` degrees.
    """
    from PIL import Image, ImageDraw

    phi = np.asarray(pot.phi, dtype=np.float64)
    h, w = phi.shape
    step = max(1, int(math.ceil(max(h, w) / max_side)))
    sub = phi[::step, ::step]
    ok = np.isfinite(sub)
    cs = color_scale(sub[ok], "linear")
    t = np.where(ok, cs(np.where(ok, sub, cs.lo)), 0.0)
    n_r, n_c = sub.shape
    side = max(n_r, n_c)
    rr, cc = np.mgrid[0:n_r, 0:n_c].astype(np.float64)
    X = (cc - (n_c - 1) / 2.0) / side
    Y = -(rr - (n_r - 1) / 2.0) / side          # north (row 0) is away from the viewer
    Z = 0.6 * t
    az, el = math.radians(azimuth), math.radians(elevation)
    xr = X * math.cos(az) - Y * math.sin(az)
    yr = X * math.sin(az) + Y * math.cos(az)    # larger = farther
    sx = xr
    sy = yr * math.sin(el) + Z * math.cos(el)
    depth = yr * math.cos(el) - Z * math.sin(el)
    W, H = size
    lo_y, hi_y = float(sy[ok].min()), float(sy[ok].max())
    span_x = float(sx[ok].max() - sx[ok].min())
    S = 0.9 * min(W / span_x, H / (hi_y - lo_y))
    px = W / 2.0 + (sx - (sx[ok].max() + sx[ok].min()) / 2.0) * S
    py = H / 2.0 - (sy - (hi_y + lo_y) / 2.0) * S
    # quads between four neighbouring vertices
    q_ok = ok[:-1, :-1] & ok[1:, :-1] & ok[:-1, 1:] & ok[1:, 1:]
    q_depth = (depth[:-1, :-1] + depth[1:, :-1] + depth[:-1, 1:] + depth[1:, 1:]) / 4.0
    q_t = (t[:-1, :-1] + t[1:, :-1] + t[:-1, 1:] + t[1:, 1:]) / 4.0
    # Lambert shading from the surface normal, light from the upper left
    dzdx = ((Z[:-1, 1:] + Z[1:, 1:]) - (Z[:-1, :-1] + Z[1:, :-1])) / 2.0 * side
    dzdy = ((Z[:-1, :-1] + Z[:-1, 1:]) - (Z[1:, :-1] + Z[1:, 1:])) / 2.0 * side
    nrm = np.stack([-dzdx, -dzdy, np.ones_like(dzdx)], axis=-1)
    nrm /= np.linalg.norm(nrm, axis=-1, keepdims=True)
    light = np.array([-0.5, 0.6, 1.0])
    light /= np.linalg.norm(light)
    shade = 0.55 + 0.45 * np.clip(nrm @ light, 0.0, 1.0)
    rgb = colormap(q_t).astype(np.float64) * shade[..., None]
    img = Image.new("RGB", (W, H), (255, 255, 255))
    d = ImageDraw.Draw(img)
    order = np.argsort(-q_depth, axis=None, kind="stable")
    order = order[q_ok.ravel()[order]]  # obstacles are holes in the mesh
    for flat in order.tolist():
        i, j = divmod(flat, n_c - 1)
        quad = [(px[i, j], py[i, j]), (px[i, j + 1], py[i, j + 1]),
                (px[i + 1, j + 1], py[i + 1, j + 1]), (px[i + 1, j], py[i + 1, j])]
        c = rgb[i, j]
        d.polygon(quad, fill=tuple(int(v) for v in np.rint(c)),
                  outline=tuple(int(v) for v in np.rint(c * 0.62)))
    # label the source and the sink
    face = font(18)
    for ends, label in ((pot.sources if pot.source_model == "point" else (), "S+"),
                        (pot.sinks, "S-")):
        for e in ends:
            i = min(n_r - 1, int(round(e.y / step)))
            j = min(n_c - 1, int(round(e.x / step)))
            x, y = float(px[i, j]), float(py[i, j])
            top = y - 60
            d.line([(x, y), (x, top)], fill=HALO_RGB, width=2)
            box = d.textbbox((x + 5, top - 10), label, font=face)
            d.rectangle([box[0] - 3, box[1] - 2, box[2] + 3, box[3] + 2], fill=(255, 255, 255),
                        outline=HALO_RGB)
            d.text((x + 5, top - 10), label, fill=HALO_RGB, font=face)
    # trim the empty margins, keep 16 pixels
    from PIL import ImageChops

    box = ImageChops.difference(img, Image.new("RGB", img.size, (255, 255, 255))).getbbox()
    if box:
        img = img.crop((max(0, box[0] - 16), max(0, box[1] - 16), min(W, box[2] + 16),
                        min(H, box[3] + 16)))
    return img


# -- entry point ------------------------------------------------------------------------

def build(outdir: Path, *, config_dir: Path = CONFIG_DIR, only=None, echo=print) -> list[dict]:
    """Write every figure (or those named in ``only``) and ``index.md`` into ``outdir``."""
    outdir = Path(outdir)
    done = []
    for fig in FIGURES:
        if only and fig.name not in only and fig.name.removesuffix(".png") not in only:
            continue
        img, text = fig.build(Path(config_dir))
        save_png(img, outdir / fig.name)
        done.append({"file": fig.name, "seed": fig.seed_figure, "text": text,
                     "size": img.size})
        echo(f"wrote {outdir / fig.name} ({img.size[0]} x {img.size[1]})")
    if not only:
        lines = ["# Figures after Li & Bui (1998)", "",
                 "Regenerated by `make figures` (`python docs/figures/build.py docs/figures`) "
                 "from the maps in `maps/figures/` and the scenarios in `configs/figures/`.",
                 ""]
        for item in done:
            lines += [f"## {item['seed']}: `{item['file']}`", "",
                      f"![{item['seed']}]({item['file']})", "", item["text"], ""]
        with atomic_write(outdir / "index.md", "w") as fh:
            fh.write("\n".join(lines))
        echo(f"wrote {outdir / 'index.md'}")
    return done


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python docs/figures/build.py",
                                     description="Regenerate the seed-style figures.")
    parser.add_argument("outdir", nargs="?", default="docs/figures", type=Path)
    parser.add_argument("--only", nargs="*", default=None,
                        help="figure file names (e.g. fig08_sfm_vs_fdc) to build")
    parser.add_argument("--configs", type=Path, default=CONFIG_DIR,
                        help="folder of the figure scenarios [configs/figures]")
    parser.add_argument("--write-maps", action="store_true",
                        help="regenerate the bundled maps in maps/figures/ first")
    args = parser.parse_args(argv)
    missing = [n for n in MAPS if not (MAP_DIR / n).exists()]
    if args.write_maps or missing:
        if missing and not args.write_maps:
            print(f"docs/figures/build.py: regenerating bundled maps missing in {MAP_DIR}: "
                  f"{', '.join(missing)}", file=sys.stderr)
        for p in write_maps():
            print(f"wrote {p}")
    build(args.outdir, config_dir=args.configs, only=args.only)
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
