"""``potential.npz``: save a solved potential, and load it back with every check.

Keys (SPEC.md): ``phi`` (float64 H x W, NaN where not solved), ``free`` (bool
H x W, the free cells as loaded), ``meta`` (a JSON string).  We also store
``state`` (uint8: 0 free, 1 occupied, 2 unknown) so a render can tell unknown
from occupied.  Loading never unpickles and refuses anything truncated,
foreign, tampered with, or inconsistent.
"""

from __future__ import annotations

import json
import math
import zipfile
from pathlib import Path

import numpy as np

from .. import __version__
from ..core.grid import Frame, OccupancyGrid
from ..core.potential import Potential
from ..core.problem import Endpoint
from ..errors import PotentialFileError
from .atomic import atomic_write

__all__ = ["save_potential", "load_potential", "potential_meta", "FORMAT", "FORMAT_VERSION"]

FORMAT = "fluidplan-potential"
FORMAT_VERSION = 1
REQUIRED_META = ("format", "format_version", "map_sha256", "shape", "frame", "sinks",
                 "source_model", "solver", "iterations", "residual")


def _endpoint_json(e: Endpoint, frame: Frame) -> dict:
    x, y = frame.from_grid(e.x, e.y)
    r, c = e.cell
    return {"x": float(x), "y": float(y), "col": c, "row": r, "rate": e.rate}


def potential_meta(pot: Potential, *, map_path=None, extra: dict | None = None) -> dict:
    """The ``meta`` document of a potential (SPEC.md)."""
    frame = pot.frame
    g = pot.grid
    solved = pot.solved
    n_solved = int(solved.sum())
    meta = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "fluidplan_version": __version__,
        "map": None if map_path is None else str(map_path),
        "map_sha256": g.sha256,
        "shape": [g.height, g.width],
        "frame": frame.kind,
        "resolution": g.resolution,
        "origin": list(g.origin),
        "unknown": "free" if g.unknown_is_free else "obstacle",
        "source_model": pot.source_model,
        "sinks": [_endpoint_json(s, frame) for s in pot.sinks],
        "sources": ([_endpoint_json(s, frame) for s in pot.sources]
                    if pot.source_model == "point" else
                    {"distributed": True, "cells": n_solved,
                     "rate_per_cell": (math.fsum(-s.rate for s in pot.sinks) / n_solved
                                       if n_solved else 0.0)}),
        "solved_cells": n_solved,
        **pot.info,
    }
    if extra:
        meta.update(extra)
    return meta


def save_potential(path, pot: Potential, *, map_path=None, extra: dict | None = None) -> dict:
    """Write ``potential.npz`` atomically; returns the meta written."""
    meta = potential_meta(pot, map_path=map_path, extra=extra)
    text = json.dumps(meta, sort_keys=True, allow_nan=False, default=_json_default)
    with atomic_write(path, "wb") as fh:
        np.savez(fh, phi=np.ascontiguousarray(pot.phi, dtype=np.float64),
                 free=np.ascontiguousarray(pot.grid.free, dtype=bool),
                 state=np.ascontiguousarray(pot.grid.state, dtype=np.uint8),
                 meta=np.array(text))
    return meta


def _json_default(o):
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _fail(path, message):
    return PotentialFileError(message, path=path)


def load_potential(path) -> tuple[Potential, dict]:
    """Load and validate ``potential.npz``; returns ``(potential, meta)``."""
    path = Path(path)
    if not path.exists():
        raise _fail(path, "potential file not found")
    if path.is_dir():
        raise _fail(path, "potential file is a directory")
    try:
        with np.load(path, allow_pickle=False) as npz:
            keys = set(npz.files)
            for k in ("phi", "free", "meta"):
                if k not in keys:
                    raise _fail(path, f"not a fluidplan potential: key {k!r} is missing")
            phi = npz["phi"]
            free = npz["free"]
            meta_arr = npz["meta"]
            state = npz["state"] if "state" in keys else None
    except PotentialFileError:
        raise
    except (zipfile.BadZipFile, EOFError) as exc:
        raise _fail(path, f"truncated or corrupt potential file ({exc})") from None
    except ValueError as exc:
        raise _fail(path, f"not a readable .npz file ({exc})") from None
    except OSError as exc:
        raise _fail(path, f"cannot read potential file ({exc})") from None
    if meta_arr.dtype.kind not in "US" or meta_arr.ndim != 0:
        raise _fail(path, "key 'meta' must be a JSON string")
    try:
        meta = json.loads(str(meta_arr))
    except json.JSONDecodeError as exc:
        raise _fail(path, f"key 'meta' is not valid JSON ({exc.msg})") from None
    if not isinstance(meta, dict):
        raise _fail(path, "key 'meta' must be a JSON object")
    if meta.get("format") != FORMAT:
        raise _fail(path, f"not a fluidplan potential (meta.format is {meta.get('format')!r})")
    if meta.get("format_version") != FORMAT_VERSION:
        raise _fail(path, f"unsupported potential format version {meta.get('format_version')!r}"
                          f" (this fluidplan reads version {FORMAT_VERSION})")
    for k in REQUIRED_META:
        if k not in meta:
            raise _fail(path, f"meta has no {k!r}")
    if phi.dtype != np.float64 or phi.ndim != 2:
        raise _fail(path, f"'phi' must be a 2D float64 array, found {phi.dtype} {phi.shape}")
    if free.dtype != np.bool_ or free.shape != phi.shape:
        raise _fail(path, f"'free' must be a bool array of phi's shape {phi.shape}, found "
                          f"{free.dtype} {free.shape}")
    shape = meta["shape"]
    if list(phi.shape) != list(shape):
        raise _fail(path, f"'phi' is {phi.shape[0]} x {phi.shape[1]} but meta.shape says "
                          f"{shape}")
    if state is not None:
        if state.dtype != np.uint8 or state.shape != phi.shape or state.max(initial=0) > 2:
            raise _fail(path, "'state' must be a uint8 array of 0/1/2 of phi's shape")
    solved = np.isfinite(phi)
    if np.any(np.isinf(phi)):
        raise _fail(path, "'phi' holds infinite values")
    if np.any(solved & ~free):
        raise _fail(path, "'phi' has values on cells that are not free")
    if not solved.any():
        raise _fail(path, "'phi' has no solved cell")
    unknown_free = meta.get("unknown") == "free"
    if state is None:
        state = np.where(free, 0, 1).astype(np.uint8)
    grid = OccupancyGrid(state, unknown_is_free=unknown_free,
                         resolution=meta.get("resolution"),
                         origin=tuple(meta.get("origin") or (0.0, 0.0, 0.0)), source=str(path))
    if not np.array_equal(grid.free, free):
        raise _fail(path, "'free' does not match 'state' (the file was altered)")
    if grid.sha256 != meta["map_sha256"]:
        raise _fail(path, "the map in the file does not match its meta.map_sha256 "
                          "(the file was altered)")
    try:
        frame = Frame.for_grid(grid, meta["frame"])
        sinks = tuple(_endpoint_from(e, frame) for e in meta["sinks"])
        sources = ()
        if meta["source_model"] == "point" and isinstance(meta.get("sources"), list):
            sources = tuple(_endpoint_from(e, frame) for e in meta["sources"])
    except (KeyError, TypeError, ValueError) as exc:
        raise _fail(path, f"meta sinks/sources are malformed ({exc})") from None
    except Exception as exc:  # an InputError from Frame
        raise _fail(path, f"meta is inconsistent ({exc})") from None
    for s in sinks:
        r, c = s.cell
        if not (grid.in_bounds(r, c) and solved[r, c]):
            raise _fail(path, "a sink of meta lies outside the solved cells")
    info = {k: meta[k] for k in ("solver", "requested", "iterations", "residual", "tol",
                                 "stop", "seconds", "constant", "regions") if k in meta}
    pot = Potential(phi=phi, grid=grid, frame=frame, sinks=sinks, sources=sources,
                    source_model=meta["source_model"], info=info)
    return pot, meta


def _endpoint_from(e: dict, frame: Frame) -> Endpoint:
    col, row = float(e["col"]), float(e["row"])
    return Endpoint(col, row, float(e["rate"]))
