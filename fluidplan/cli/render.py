"""``fluidplan render potential.npz``: draw a saved potential and its paths into a PNG."""

from __future__ import annotations

import click

from ..errors import InputError
from ..io.images import save_png
from ..io.traces import load_traces
from ..overlay import DEFAULT_LAYERS, SCALES, parse_layers, render_overlay
from .inputs import potential_and_scenario, refuse_overwrite_inputs
from .options import common, json_option, quiet_option, scenario_option
from .report import emit_json

LEGENDS = ("auto", "inside", "below", "none")

EPILOG = """\b
Examples:
  fluidplan render out/potential.npz --paths out/paths.csv -o overlay.png
  fluidplan render out/potential.npz --layers map,contours,flow --scale 4 -o flow.png
  fluidplan render out/potential.npz --paths out/paths.csv -s configs/demo.yaml \\
      --layers map,paths,robots -o robots.png
"""


def _parse_scale(text: str) -> int | None:
    t = text.strip().lower()
    if t == "auto":
        return None
    try:
        k = int(t)
    except ValueError:
        raise InputError("must be a whole number of pixels per cell (at least 1) or auto",
                         key="--scale", value=text) from None
    if k < 1:
        raise InputError("must be at least 1 pixel per cell", key="--scale", value=text)
    return k


def _choice(text: str, choices, option: str) -> str:
    t = text.strip().lower()
    if t not in choices:
        raise InputError(f"must be one of {', '.join(choices)}", key=option, value=text)
    return t


@click.command("render", epilog=EPILOG)
@click.argument("potential_path", metavar="POTENTIAL.npz",
                type=click.Path(dir_okay=False, path_type=str))
@click.option("--paths", "paths_file", type=click.Path(dir_okay=False, path_type=str),
              default=None, help="A paths.csv written by 'fluidplan plan' or 'fluidplan run' "
                                 "on this potential.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str),
              default="overlay.png", show_default=True, help="The PNG to write.")
@click.option("--layers", default=",".join(DEFAULT_LAYERS), show_default=True,
              metavar="LIST",
              help="Comma list of map, potential, contours, flow, paths, robots (or all); "
                   "drawn in that order.")
@click.option("--scale", "scale_text", default="auto", show_default=True, metavar="K",
              help="Pixels per cell (a W x H map makes a KW x KH image), or auto (about "
                   "1000 pixels across, 1 to 8 per cell).")
@click.option("--color-scale", "color_scale_text", default="auto", show_default=True,
              metavar="|".join(SCALES),
              help="How phi maps to colours; auto picks linear, log or rank from phi's "
                   "spread.")
@click.option("--legend", "legend_text", default="auto", show_default=True,
              metavar="|".join(LEGENDS),
              help="Colour bar and path key: inside the map (auto: only where it fits), "
                   "below it (makes the image taller), or none.")
@scenario_option
@json_option
@quiet_option
@common
def command(potential_path, paths_file, output, layers, scale_text, color_scale_text,
            legend_text, scenario, as_json, quiet):
    """Draw a saved potential, and optionally its paths, into a PNG.

    Layers: the map (free, occupied, unknown), the potential phi in a colour
    map with a colour bar (unsolved free cells hatched red), equipotential
    contours, flow arrows (-grad phi), every path with its start and goal, and
    the footprints of shaped robots along their paths.  paths.csv carries no
    shapes: give the scenario (-s) so the robots layer knows them.  The same
    inputs always give the same PNG bytes.
    """
    names = parse_layers(layers)
    scale = _parse_scale(scale_text)
    color_scale = _choice(color_scale_text, SCALES, "--color-scale")
    legend = _choice(legend_text, LEGENDS, "--legend")
    pot, scen, frame = potential_and_scenario(potential_path, scenario)
    refuse_overwrite_inputs([output], [potential_path, paths_file, scenario])
    traces, warnings = [], []
    if paths_file is not None:
        shapes = {}
        if scen is not None:
            shapes = {r.name: r.shape for r in scen.problem.robots if r.shape is not None}
        traces, warnings = load_traces(paths_file, pot, frame, shapes)
        if shapes and "robots" in names and not any(t.shape is not None for t in traces):
            warnings.append(f"{paths_file}: no path is named after a shaped robot of "
                            f"{scenario}; no footprint drawn")
    info: dict = {}
    image = render_overlay(pot, traces, scale=scale, layers=names, color_scale=color_scale,
                           legend=legend, info=info)
    save_png(image, output)
    if not quiet:
        for w in warnings:
            click.echo(f"fluidplan: warning: {w}", err=True)
    if as_json:
        emit_json({"output": str(output), "width": image.width, "height": image.height,
                   "scale": info["scale"], "layers": list(names),
                   "color_scale": info.get("color_scale"), "paths": len(traces),
                   "footprints": info.get("footprints", 0), "arrows": info.get("arrows", 0),
                   "warnings": warnings})
    elif not quiet:
        detail = [f"{image.width} x {image.height} px", f"{info['scale']} px per cell",
                  "layers " + ",".join(names)]
        if info.get("color_scale"):
            detail.append(f"phi on a {info['color_scale']} scale")
        if paths_file is not None:
            detail.append(f"{len(traces)} path{'s' if len(traces) != 1 else ''}")
        click.echo(f"wrote {output}: " + ", ".join(detail))
    return 0
