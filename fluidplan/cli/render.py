"""``fluidplan render potential.npz``: draw a saved potential and its paths into a PNG, an
SVG or an animated GIF, picked by the output's extension."""

from __future__ import annotations

import os

import click

from ..errors import InputError
from ..io.atomic import output_batch, preflight_outputs
from ..io.images import save_gif, save_png, save_svg
from ..io.traces import load_traces
from ..overlay import DEFAULT_LAYERS, LEGENDS, SCALES, parse_layers, render_overlay
from ..overlay.animate import DEFAULT_FPS, DEFAULT_FRAMES, GIF_LAYERS, MAX_FPS, MAX_FRAMES
from .console import emit_json, result, warn
from .inputs import refuse_overwrite_inputs, solution_and_scenario
from .options import _special_file, debug_option, json_option, quiet_option, scenario_option
from .planning import picture_of

EPILOG = f"""\b
Examples:
  fluidplan render out/potential.npz --paths out/paths.csv -o overlay.png
  fluidplan render out/potential.npz --layers map,contours,flow --scale 4 -o flow.png
  fluidplan render out/potential.npz --paths out/paths.csv -s configs/demo.yaml \\
      --layers map,paths,robots -o robots.png
  fluidplan render out/potential.npz --paths out/paths.csv -o paths.svg
  fluidplan render out/potential.npz --paths out/paths.csv -s configs/demo.yaml \\
      -o movie.gif --frames 80 --fps 16
  fluidplan render out/potential.npz --no-crop -o whole-map.png
\b
The format follows the extension: .png, .svg (the map as an embedded picture,
the paths as polylines, the legend as text) or .gif (every robot moving by
paths.csv's time column, {DEFAULT_FRAMES} frames at {DEFAULT_FPS} fps unless asked).
"""

#: The option of each parameter of render_overlay that the command passes on.
FLAGS = {"scale": "--scale", "layers": "--layers", "color_scale": "--color-scale",
         "legend": "--legend", "frames": "--frames", "fps": "--fps"}
#: The picture formats written, by extension.
FORMATS = {".png": "png", ".svg": "svg", ".gif": "gif"}


def picture_output(ctx, param, value):
    """The output's path: its extension picks the format (:data:`FORMATS`); a FIFO, a
    terminal or a null device without one gets a PNG."""
    if value is None:
        return None
    ext = os.path.splitext(value)[1].lower()
    if ext not in FORMATS and not _special_file(value):
        raise click.BadParameter(f"unknown picture format {ext or '(no extension)'!r}; name "
                                 f"the file *.png, *.svg or *.gif (got {value!r})")
    return value


def picture_format(path) -> str:
    return FORMATS.get(os.path.splitext(str(path))[1].lower(), "png")


def _layers(ctx, param, value) -> tuple[str, ...] | None:
    if value is None:
        return None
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
              default="overlay.png", show_default=True, callback=picture_output,
              help="The picture to write: .png, .svg or .gif (an animation).")
@click.option("--layers", default=None, metavar="LIST", callback=_layers,
              help="Comma list of map, potential, contours, flow, paths, robots (or all); "
                   f"drawn in that order.  [default: {','.join(DEFAULT_LAYERS)}; for a "
                   f"GIF {','.join(GIF_LAYERS)}]")
@click.option("--scale", default="auto", show_default=True, metavar="K", callback=_scale,
              help="Pixels per cell (W x H cells drawn make a KW x KH image), or auto "
                   "(about 1000 pixels across, 640 for a GIF; 1 to 8 per cell).")
@click.option("--color-scale", type=click.Choice(SCALES, case_sensitive=False),
              default="auto", show_default=True,
              help="How phi maps to colours; auto picks linear, log or rank from phi's "
                   "spread.")
@click.option("--legend", type=click.Choice(LEGENDS, case_sensitive=False),
              default="auto", show_default=True,
              help="Colour bar and path key: inside the map (auto: where it hides no path "
                   "and the least of the map, else below), below it (makes the image "
                   "taller), or none.")
@click.option("--crop/--no-crop", default=True, show_default=True,
              help="Draw only the free area, the paths and the goal with a margin (5% of "
                   "the area's longer side, at least 3 cells), or the whole map.")
@click.option("--frames", type=click.IntRange(1, MAX_FRAMES), default=None, metavar="N",
              help=f"GIF only: frames, spread evenly from time 0 to the last arrival "
                   f"[default: {DEFAULT_FRAMES}; at most {MAX_FRAMES}].")
@click.option("--fps", type=click.IntRange(1, MAX_FPS), default=None, metavar="N",
              help=f"GIF only: frames per second of the playback [default: {DEFAULT_FPS}; "
                   f"at most {MAX_FPS}].")
@scenario_option
@json_option
@quiet_option
@debug_option
def command(potential_path, paths_file, output, layers, scale, color_scale, legend, crop,
            frames, fps, scenario, as_json, quiet):
    """Draw a saved potential, and optionally its paths, into a PNG, an SVG or a GIF.

    Layers: the map (free, occupied, unknown), the potential phi in a colour
    map with a colour bar (unsolved free cells hatched red), equipotential
    contours, flow arrows (-grad phi), every path with its start and goal, and
    the footprints of shaped robots along their paths.  The picture is cropped
    to the free area unless --no-crop; the legend goes where it hides no path
    and the least of the map, or below it, and names every path (up to 10;
    beyond, it counts them by outcome and robot shape).

    A .gif shows every robot moving by the time column of paths.csv: its
    footprint for a shaped robot, a disc for robots of a radius (from the
    potential), a dot for a point robot, with a fading trail.  paths.csv
    carries no shapes: give the scenario (-s) so footprints are known.  The
    same inputs always give the same bytes.
    """
    fmt = picture_format(output)
    if layers is None:
        layers = GIF_LAYERS if fmt == "gif" else DEFAULT_LAYERS
    if fmt != "gif" and (frames is not None or fps is not None):
        flag = "--frames" if frames is not None else "--fps"
        raise click.BadParameter(f"is for an animation only; name the output *.gif "
                                 f"(got {output!r})", param_hint=f"'{flag}'")
    solution, scen, frame = solution_and_scenario(potential_path, scenario)
    pot = picture_of(solution)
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
    options = {"scale": scale, "layers": layers, "color_scale": color_scale,
               "legend": legend, "crop": crop}
    try:
        if fmt == "gif":
            from ..overlay.animate import render_animation

            drawn = render_animation(pot, traces, frames=frames or DEFAULT_FRAMES,
                                     fps=fps or DEFAULT_FPS, radius=solution.radius, **options)
        elif fmt == "svg":
            from ..overlay.svg import render_svg

            drawn = render_svg(pot, traces, **options)
        else:
            drawn = render_overlay(pot, traces, **options)
    except InputError as exc:
        if exc.key not in FLAGS:
            raise
        raise click.BadParameter(exc.message, param_hint=f"'{FLAGS[exc.key]}'") from None
    with output_batch():                 # stdout first: a full stdout leaves no picture either
        if fmt == "gif":
            save_gif(drawn.frames, drawn.durations, output)
        elif fmt == "svg":
            save_svg(drawn.text, output)
        else:
            save_png(drawn.image, output)
        _report(drawn, fmt, traces, warnings, output, paths_file, frame, as_json=as_json,
                quiet=quiet)
    return 0


def _size(drawn, fmt) -> tuple[int, int]:
    if fmt == "gif":
        return drawn.size
    if fmt == "svg":
        return drawn.width, drawn.height
    return drawn.image.size


def _report(drawn, fmt, traces, warnings, output, paths_file, frame, *, as_json,
            quiet) -> None:
    width, height = _size(drawn, fmt)
    if not quiet:
        for w in warnings:
            warn(w)
    if as_json:
        doc = {"output": str(output), "frame": frame.kind, "format": fmt, "width": width,
               "height": height,
               "scale": drawn.scale, "layers": list(drawn.layers),
               "crop": drawn.box.as_list(), "legend": drawn.legend, "paths": len(traces),
               "warnings": warnings}
        if fmt == "gif":
            doc.update(frames=len(drawn.frames), fps=drawn.fps,
                       seconds=round(float(drawn.times[-1]), 4))
        else:
            doc.update(color_scale=drawn.color_scale, footprints=drawn.footprints,
                       arrows=drawn.arrows)
        emit_json(doc)
    elif not quiet:
        detail = [f"{width} x {height} px", f"{drawn.scale} px per cell",
                  "layers " + ",".join(drawn.layers)]
        if fmt == "gif":
            detail.append(f"{len(drawn.frames)} frames at {drawn.fps} fps over "
                          f"{float(drawn.times[-1]):.4g} s of travel")
        elif drawn.color_scale:
            detail.append(f"phi on a {drawn.color_scale} scale")
        if paths_file is not None:
            detail.append(f"{len(traces)} path{'s' if len(traces) != 1 else ''}")
        result(f"wrote {output}: " + ", ".join(detail))
