"""``potential.npz``: save a solved potential, and load it back with every check.

Keys (SPEC.md): ``phi`` (float64 H x W, NaN where not solved), ``free`` (bool
H x W, the free cells as loaded), ``meta`` (a JSON string).  We also store
``state`` (uint8: 0 free, 1 occupied, 2 unknown) so a render can tell unknown
from occupied, and ``meta.phi_sha256``, the SHA-256 of ``phi``'s values.
Loading never unpickles, checks every array header against its bytes before
allocating, and refuses anything truncated, foreign, tampered with (the map
against ``meta.map_sha256``, ``phi`` against ``meta.phi_sha256``), or
inconsistent (``phi`` finite exactly on the free regions of its sinks).
"""

from __future__ import annotations

import hashlib
import json
import math
import zipfile
import zlib
from pathlib import Path

import numpy as np
from numpy.lib import format as npformat

from .. import __version__
from ..core.grid import Frame, OccupancyGrid, is_union_of_regions
from ..core.potential import Potential
from ..core.problem import SOURCE_MODELS, Endpoint
from ..errors import InputError, PotentialFileError
from .atomic import atomic_write
from .maps import MAX_CELLS

__all__ = ["save_potential", "load_potential", "potential_meta", "phi_digest", "FORMAT",
           "FORMAT_VERSION"]

FORMAT = "fluidplan-potential"
FORMAT_VERSION = 1
REQUIRED_META = ("format", "format_version", "map_sha256", "phi_sha256", "shape", "frame",
                 "sinks", "source_model", "solver", "iterations", "residual")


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
    meta["phi_sha256"] = phi_digest(pot.phi)    # checked on load: a changed phi is refused
    return meta


def save_potential(path, pot: Potential, *, map_path=None, extra: dict | None = None) -> dict:
    """Write ``potential.npz`` atomically; returns the meta written."""
    meta = potential_meta(pot, map_path=map_path, extra=extra)
    text = json.dumps(meta, sort_keys=True, allow_nan=False, default=json_default)
    with atomic_write(path, "wb") as fh:
        np.savez(fh, phi=np.ascontiguousarray(pot.phi, dtype=np.float64),
                 free=np.ascontiguousarray(pot.grid.free, dtype=bool),
                 state=np.ascontiguousarray(pot.grid.state, dtype=np.uint8),
                 meta=np.array(text))
    return meta


def json_default(o):
    """``json.dumps``'s ``default`` for numpy scalars and arrays; anything else is an error."""
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def _fail(path, message):
    return PotentialFileError(message, path=path)


#: The arrays a potential file may hold, and the dtype each must have.
_ARRAYS = {"phi": np.dtype(np.float64), "free": np.dtype(np.bool_),
           "state": np.dtype(np.uint8), "meta": None}


def phi_digest(phi: np.ndarray) -> str:
    """SHA-256 of ``phi``'s float64 values (little-endian, C order, NaN bits included)."""
    return hashlib.sha256(np.ascontiguousarray(phi, dtype="<f8").tobytes()).hexdigest()


def _read_arrays(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an ``.npz``, each header checked against its bytes before reading.

    ``np.load`` would allocate whatever shape a (damaged or hostile) header
    claims before finding the data missing; here a header must describe
    exactly the bytes its member holds, within the size a map may have.
    """
    try:
        zf = zipfile.ZipFile(path)
    except zipfile.BadZipFile as exc:
        raise _fail(path, f"truncated or corrupt potential file ({exc})") from None
    except OSError as exc:
        raise _fail(path, f"cannot read potential file ({exc.strerror or exc})") from None
    out: dict[str, np.ndarray] = {}
    with zf:
        members = {n[:-4]: n for n in zf.namelist() if n.endswith(".npy")}
        for k in ("phi", "free", "meta"):
            if k not in members:
                raise _fail(path, f"not a fluidplan potential: key {k!r} is missing")
        for key, want in _ARRAYS.items():
            if key in members:
                out[key] = _read_member(path, zf, members[key], key, want)
    return out


def _read_member(path: Path, zf: zipfile.ZipFile, name: str, key: str, want):
    info = zf.getinfo(name)
    try:
        with zf.open(info) as fh:
            version = npformat.read_magic(fh)
            if version == (1, 0):
                shape, fortran, dtype = npformat.read_array_header_1_0(fh)
            elif version == (2, 0):
                shape, fortran, dtype = npformat.read_array_header_2_0(fh)
            else:
                raise _fail(path, f"{key!r}: unsupported .npy version {version}")
            if dtype.hasobject:
                raise _fail(path, f"{key!r} holds Python objects; a potential never does")
            if want is not None and dtype != want:
                raise _fail(path, f"{key!r} must be {want}, found {dtype}")
            if want is None and (dtype.kind not in "US" or shape != ()):
                raise _fail(path, f"key {key!r} must be a JSON string")
            count = math.prod(shape)
            if count > MAX_CELLS:
                raise _fail(path, f"{key!r} claims shape {shape}, more than the {MAX_CELLS} "
                                  "cells a map may have")
            need = count * dtype.itemsize
            have = info.file_size - fh.tell()
            if have != need:
                raise _fail(path, f"truncated or corrupt potential file: {key!r} should hold "
                                  f"{need} bytes for shape {shape}, the file has {have}")
            buf = bytearray(need)
            view = memoryview(buf)
            got = 0
            while got < need:
                n = fh.readinto(view[got:])
                if not n:
                    break
                got += n
            if got != need:
                raise _fail(path, f"truncated or corrupt potential file: {key!r} ends early")
    except PotentialFileError:
        raise
    except (zipfile.BadZipFile, EOFError, zlib.error) as exc:
        raise _fail(path, f"truncated or corrupt potential file ({exc})") from None
    except (ValueError, TypeError, SyntaxError) as exc:   # a malformed .npy header
        raise _fail(path, f"{key!r} is not a readable .npy array ({exc})") from None
    except NotImplementedError as exc:                  # e.g. an unsupported compression
        raise _fail(path, f"cannot read potential file ({exc})") from None
    except OSError as exc:
        raise _fail(path, f"cannot read potential file ({exc.strerror or exc})") from None
    arr = np.frombuffer(buf, dtype=dtype)
    return arr.reshape(shape, order="F" if fortran else "C")


def _meta_number(path, meta, key, *, integer=False, minimum=None):
    v = meta[key]
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or not math.isfinite(v) or (
            minimum is not None and v < minimum):
        kind = "a non-negative integer" if integer else "a finite number"
        raise _fail(path, f"meta.{key} must be {kind} (got {v!r:.40})")


def _check_meta(path, meta: dict) -> None:
    """Types and values of the meta keys that loading and reporting rely on."""
    for k in REQUIRED_META:
        if k not in meta:
            hint = " (written before fluidplan checked phi; solve again)" if (
                k == "phi_sha256") else ""
            raise _fail(path, f"meta has no {k!r}{hint}")
    shape = meta["shape"]
    if (not isinstance(shape, list) or len(shape) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) for v in shape)):
        raise _fail(path, f"meta.shape must be [height, width] (got {shape!r:.40})")
    if meta["source_model"] not in SOURCE_MODELS:
        raise _fail(path, f"meta.source_model must be one of {', '.join(SOURCE_MODELS)} "
                          f"(got {meta['source_model']!r:.40})")
    if meta["frame"] not in ("grid", "world"):
        raise _fail(path, f"meta.frame must be grid or world (got {meta['frame']!r:.40})")
    if meta.get("unknown", "obstacle") not in ("free", "obstacle"):
        raise _fail(path, f"meta.unknown must be free or obstacle (got {meta['unknown']!r:.40})")
    if not isinstance(meta["solver"], str):
        raise _fail(path, "meta.solver must be a string")
    _meta_number(path, meta, "iterations", integer=True, minimum=0)
    _meta_number(path, meta, "residual", minimum=0)
    if not isinstance(meta["phi_sha256"], str):
        raise _fail(path, "meta.phi_sha256 must be a string")
    sinks = meta["sinks"]
    if not isinstance(sinks, list) or not sinks:
        raise _fail(path, "meta.sinks must be a non-empty list")
    points = list(sinks)
    if meta["source_model"] == "point" and isinstance(meta.get("sources"), list):
        points += meta["sources"]
    for e in points:
        if not isinstance(e, dict):
            raise _fail(path, "meta sinks/sources must be {col, row, rate} objects")
        for k in ("col", "row", "rate"):
            v = e.get(k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise _fail(path, f"meta sinks/sources: {k!r} must be a finite number "
                                  f"(got {v!r:.40})")
    if any(e["rate"] >= 0 for e in sinks):
        raise _fail(path, "meta.sinks: a sink's rate must be negative")


def load_potential(path) -> tuple[Potential, dict]:
    """Load and validate ``potential.npz``; returns ``(potential, meta)``."""
    path = Path(path)
    if not path.exists():
        raise _fail(path, "potential file not found")
    if path.is_dir():
        raise _fail(path, "potential file is a directory")
    arrays = _read_arrays(path)
    phi, free, meta_arr = arrays["phi"], arrays["free"], arrays["meta"]
    state = arrays.get("state")
    try:
        meta = json.loads(str(meta_arr))
    except json.JSONDecodeError as exc:
        raise _fail(path, f"key 'meta' is not valid JSON ({exc.msg})") from None
    except RecursionError:
        raise _fail(path, "key 'meta' is not valid JSON (nested too deeply)") from None
    if not isinstance(meta, dict):
        raise _fail(path, "key 'meta' must be a JSON object")
    if meta.get("format") != FORMAT:
        raise _fail(path, f"not a fluidplan potential (meta.format is "
                          f"{meta.get('format')!r:.40})")
    if meta.get("format_version") != FORMAT_VERSION:
        raise _fail(path, f"unsupported potential format version "
                          f"{meta.get('format_version')!r:.20} (this fluidplan reads version "
                          f"{FORMAT_VERSION})")
    _check_meta(path, meta)
    if phi.ndim != 2:
        raise _fail(path, f"'phi' must be a 2D float64 array, found {phi.dtype} {phi.shape}")
    if free.shape != phi.shape:
        raise _fail(path, f"'free' must be a bool array of phi's shape {phi.shape}, found "
                          f"{free.dtype} {free.shape}")
    shape = meta["shape"]
    if list(phi.shape) != list(shape):
        raise _fail(path, f"'phi' is {phi.shape[0]} x {phi.shape[1]} but meta.shape says "
                          f"{shape}")
    if state is not None:
        if state.shape != phi.shape or state.max(initial=0) > 2:
            raise _fail(path, "'state' must be a uint8 array of 0/1/2 of phi's shape")
    if phi_digest(phi) != meta["phi_sha256"]:
        raise _fail(path, "'phi' does not match its meta.phi_sha256 (the file was altered "
                          "or damaged)")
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
    try:
        grid = OccupancyGrid(state, unknown_is_free=unknown_free,
                             resolution=meta.get("resolution"),
                             origin=tuple(meta.get("origin") or (0.0, 0.0, 0.0)),
                             source=str(path))
    except InputError as exc:
        raise _fail(path, f"meta is inconsistent ({exc.message})") from None
    except (TypeError, ValueError) as exc:
        raise _fail(path, f"meta.resolution/origin are malformed ({exc})") from None
    if not np.array_equal(grid.free, free):
        raise _fail(path, "'free' does not match 'state' (the file was altered)")
    if grid.sha256 != meta["map_sha256"]:
        raise _fail(path, "the map in the file does not match its meta.map_sha256 "
                          "(the file was altered)")
    try:
        frame = Frame.for_grid(grid, meta["frame"])
    except InputError as exc:
        raise _fail(path, f"meta is inconsistent ({exc.message})") from None
    sinks = tuple(_endpoint_from(e) for e in meta["sinks"])
    sources = ()
    if meta["source_model"] == "point" and isinstance(meta.get("sources"), list):
        sources = tuple(_endpoint_from(e) for e in meta["sources"])
    for s in sinks:
        r, c = s.cell
        if not (grid.in_bounds(r, c) and solved[r, c]):
            raise _fail(path, "a sink of meta lies outside the solved cells")
    # the solved cells are exactly the free regions that hold a sink (finite there, NaN
    # everywhere else): a hole or an island of values means the file is not a solve
    if not is_union_of_regions(solved, free, [s.cell for s in sinks]):
        raise _fail(path, "'phi' is not finite on exactly the free regions of its sinks "
                          "(the file was altered)")
    info = {k: meta[k] for k in ("solver", "requested", "iterations", "residual", "tol",
                                 "stop", "seconds", "constant", "regions") if k in meta}
    pot = Potential(phi=phi, grid=grid, frame=frame, sinks=sinks, sources=sources,
                    source_model=meta["source_model"], info=info)
    return pot, meta


def _endpoint_from(e: dict) -> Endpoint:
    return Endpoint(float(e["col"]), float(e["row"]), float(e["rate"]))
