"""``fluidplan render potential.npz``: draw a saved potential and its paths into a PNG."""

from __future__ import annotations

import click

from ..errors import InputError
from ..io.atomic import output_batch, preflight_outputs
from ..io.images import save_png
from ..io.traces import load_traces
from ..overlay import DEFAULT_LAYERS, LEGENDS, SCALES, parse_layers, render_overlay
from .console import emit_json, result, warn
from .inputs import refuse_overwrite_inputs, solution_and_scenario
from .options import debug_option, json_option, png_output, quiet_option, scenario_option

EPILOG = """\b
Examples:
  fluidplan render out/potential.npz --paths out/paths.csv -o overlay.png
  fluidplan render out/potential.npz --layers map,contours,flow --scale 4 -o flow.png
  fluidplan render out/potential.npz --paths out/paths.csv -s configs/demo.yaml \\
      --layers map,paths,robots -o robots.png
"""

#: The option of each parameter of render_overlay that the command passes on.
FLAGS = {"scale": "--scale", "layers": "--layers", "color_scale": "--color-scale",
         "legend": "--legend"}


def _layers(ctx, param, value) -> tuple[str, ...]:
    try:
        return parse_layers(value)
    except InputError as exc:
        raise click.BadParameter(exc.message) from None


def _scale(ctx, param, value) -> int | None:
    text = value.strip().lower()
    if text == "auto":
        return None
    try:
        k = int(text)
    except ValueError:
        raise click.BadParameter(f"{value!r} is not a whole number of pixels per cell "
                                 "(at least 1) or auto") from None
    if k < 1:
        raise click.BadParameter(f"{value!r} is less than 1 pixel per cell")
    return k


@click.command("render", epilog=EPILOG)
@click.argument("potential_path", metavar="POTENTIAL.npz",
                type=click.Path(dir_okay=False, path_type=str))
@click.option("--paths", "paths_file", type=click.Path(dir_okay=False, path_type=str),
              default=None, help="A paths.csv written by 'fluidplan plan' or 'fluidplan run' "
                                 "on this potential.")
@click.option("-o", "--output", type=click.Path(dir_okay=False, path_type=str),
              default="overlay.png", show_default=True, callback=png_output,
              help="The PNG to write.")
@click.option("--layers", default=",".join(DEFAULT_LAYERS), show_default=True,
              metavar="LIST", callback=_layers,
              help="Comma list of map, potential, contours, flow, paths, robots (or all); "
                   "drawn in that order.")
@click.option("--scale", default="auto", show_default=True, metavar="K", callback=_scale,
              help="Pixels per cell (a W x H map makes a KW x KH image), or auto (about "
                   "1000 pixels across, 1 to 8 per cell).")
@click.option("--color-scale", type=click.Choice(SCALES, case_sensitive=False),
              default="auto", show_default=True,
              help="How phi maps to colours; auto picks linear, log or rank from phi's "
                   "spread.")
@click.option("--legend", type=click.Choice(LEGENDS, case_sensitive=False),
              default="auto", show_default=True,
              help="Colour bar and path key: inside the map (auto: only where it fits), "
                   "below it (makes the image taller), or none.")
@scenario_option
@json_option
@quiet_option
@debug_option
def command(potential_path, paths_file, output, layers, scale, color_scale, legend, scenario,
            as_json, quiet):
    """Draw a saved potential, and optionally its paths, into a PNG.

    Layers: the map (free, occupied, unknown), the potential phi in a colour
    map with a colour bar (unsolved free cells hatched red), equipotential
    contours, flow arrows (-grad phi), every path with its start and goal, and
    the footprints of shaped robots along their paths.  paths.csv carries no
    shapes: give the scenario (-s) so the robots layer knows them.  The same
    inputs always give the same PNG bytes.
    """
    solution, scen, frame = solution_and_scenario(potential_path, scenario)
    pot = solution.point
    refuse_overwrite_inputs([output], [potential_path, paths_file, scen])
    preflight_outputs([output])
    traces, warnings = [], []
    if paths_file is not None:
        shapes = {}
        if scen is not None:
            shapes = {r.name: r.shape for r in scen.problem.robots if r.shape is not None}
        traces, warnings = load_traces(paths_file, pot, frame, shapes)
        if shapes and "robots" in layers and not any(t.shape is not None for t in traces):
            warnings.append(f"{paths_file}: no path is named after a shaped robot of "
                            f"{scenario}; no footprint drawn")
    try:
        drawn = render_overlay(pot, traces, scale=scale, layers=layers,
                               color_scale=color_scale, legend=legend)
    except InputError as exc:
        if exc.key not in FLAGS:
            raise
        raise click.BadParameter(exc.message, param_hint=f"'{FLAGS[exc.key]}'") from None
    image = drawn.image
    with output_batch():                 # stdout first: a full stdout leaves no PNG either
        save_png(image, output)
        _report(drawn, traces, warnings, output, paths_file, as_json=as_json, quiet=quiet)
    return 0


def _report(drawn, traces, warnings, output, paths_file, *, as_json, quiet) -> None:
    image = drawn.image
    if not quiet:
        for w in warnings:
            warn(w)
    if as_json:
        emit_json({"output": str(output), "width": image.width, "height": image.height,
                   "scale": drawn.scale, "layers": list(drawn.layers),
                   "color_scale": drawn.color_scale, "paths": len(traces),
                   "footprints": drawn.footprints, "arrows": drawn.arrows,
                   "warnings": warnings})
    elif not quiet:
        detail = [f"{image.width} x {image.height} px", f"{drawn.scale} px per cell",
                  "layers " + ",".join(drawn.layers)]
        if drawn.color_scale:
            detail.append(f"phi on a {drawn.color_scale} scale")
        if paths_file is not None:
            detail.append(f"{len(traces)} path{'s' if len(traces) != 1 else ''}")
        result(f"wrote {output}: " + ", ".join(detail))
