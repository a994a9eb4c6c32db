"""``potential.npz``: save a solution, and load it back with every check.

Keys (SPEC.md): ``phi`` (float64 H x W, NaN where not solved), ``free`` (bool
H x W, the free cells as loaded), ``meta`` (a JSON string).  We also store
``state`` (uint8: 0 free, 1 occupied, 2 unknown) so a render can tell unknown
from occupied, and ``meta.phi_sha256``, the SHA-256 of ``phi``'s values.

Each robot shape the solution was solved for adds ``shape<i>_cfree`` (bool
H x W, its configuration space) and, when a goal cell lies in it,
``shape<i>_phi`` (its potential); ``meta.shapes[i]`` says which shape (in
cells, and in frame units), the hashes of both arrays, its sinks and how its
solve went.  ``plan --reuse`` needs nothing else.

A file may hold several goals of one map (robots with their own goals): the
first is the one above; each further goal ``j`` adds ``goal<j>_phi`` (its
point potential) and ``goal<j>_shape<i>_phi`` (shape ``i``'s, on the same
configuration space, which is stored once).  ``meta.goals`` lists every goal,
the first included: where it was asked for (``asked``; ``null`` when the
sink is the goal itself), its sinks, and for the further ones their hashes and
solve facts.  A file without ``meta.goals`` is a one-goal file, as written
before; a reader that does not know ``goal<j>`` members sees the first goal.

Loading never unpickles, reads every array header before any data, refuses a
member that declares another shape than ``meta.shape`` before allocating it,
and refuses anything truncated, foreign, tampered with (the map against
``meta.map_sha256``, each array against its hash), or inconsistent (``phi``
finite exactly on the free regions of its sinks).
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import zipfile
import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np
from numpy.lib import format as npformat

from .. import __version__
from ..core.grid import Frame, OccupancyGrid, cell_of, is_union_of_regions
from ..core.potential import Potential
from ..core.problem import SOURCE_MODELS, Endpoint
from ..core.shapes.cspace import CspaceTables
from ..core.shapes.footprint import Lattice
from ..core.shapes.shape import Shape
from ..core.solution import ShapeSpace, Solution
from ..errors import InputError, PotentialFileError
from ..system import available_memory, memory_limit_source
from .atomic import atomic_write
from .files import open_input
from .maps import MAX_CELLS

__all__ = ["save_solution", "load_solution", "solution_meta", "potential_meta", "phi_digest",
           "json_default", "FORMAT", "FORMAT_VERSION"]

FORMAT = "fluidplan-potential"
FORMAT_VERSION = 1
REQUIRED_META = ("format", "format_version", "map_sha256", "phi_sha256", "shape", "frame",
                 "sinks", "source_model", "solver", "iterations", "residual")
#: The largest ``meta`` document read (bytes of its UTF-32 array).
MAX_META_BYTES = 64 * 2**20
#: The solve facts kept from meta in a loaded potential's ``info``.
INFO_KEYS = ("solver", "requested", "iterations", "residual", "tol", "stop", "seconds",
             "constant", "regions")
_SHAPE_MEMBER = re.compile(r"shape(\d+)_(cfree|phi|open|band|bits)")
_GOAL_MEMBER = re.compile(r"goal([1-9]\d*)_(?:shape(\d+)_)?phi")
#: The members of a shape that are map-sized (the others are sized by meta).
_MAP_SIZED = ("cfree", "phi")


def _endpoint_json(e: Endpoint, frame: Frame) -> dict:
    """An endpoint as meta keeps it: frame ``x, y``, its cell ``col, row``, and the exact
    grid point ``grid_x, grid_y`` (a goal asked off its cell's centre is reported as
    asked by a reuse of the file, as by the run that solved it)."""
    x, y = frame.from_grid(e.x, e.y)
    r, c = e.cell
    return {"x": float(x), "y": float(y), "col": c, "row": r, "rate": e.rate,
            "grid_x": float(e.x), "grid_y": float(e.y)}


def potential_meta(pot: Potential, *, map_path=None, extra: dict | None = None,
                   grid: OccupancyGrid | None = None) -> dict:
    """The ``meta`` document of a point potential (SPEC.md) on the map ``grid`` (the
    potential's own grid by default)."""
    frame = pot.frame
    g = grid if grid is not None else pot.grid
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
        "angle_unit": frame.angle_unit,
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


def _shape_meta(index: int, space: ShapeSpace, frame: Frame) -> dict:
    entry = {
        "index": index,
        "shape": space.shape.scaled(frame.cell_size).describe(),   # frame units, for people
        "shape_cells": space.shape.describe(),                     # exact, for matching
        "solved": space.potential is not None,
        "reason": space.reason,
        "cfree_sha256": mask_digest(space.cfree),
        "cfree_cells": int(np.count_nonzero(space.cfree)),
    }
    if space.tables is not None:
        t = space.tables
        entry["lattice"] = {"sub": t.sub, "headings": t.headings, "margin": t.margin,
                            "band_positions": int(t.band.size),
                            "tables_sha256": _tables_digest(t.open, t.band, t.bits)}
    if space.potential is not None:
        pot = space.potential
        entry.update(sinks=[_endpoint_json(s, frame) for s in pot.sinks],
                     phi_sha256=phi_digest(pot.phi), solved_cells=int(pot.solved.sum()),
                     **{k: pot.info[k] for k in INFO_KEYS if k in pot.info})
    return entry


def solution_meta(solution: Solution, *, map_path=None, extra: dict | None = None) -> dict:
    """The ``meta`` document of a solution: the point potential's, and ``shapes``."""
    meta = potential_meta(solution.point, map_path=map_path, extra=extra, grid=solution.grid)
    meta["robot_radius"] = solution.radius * solution.frame.cell_size
    meta["robot_radius_cells"] = solution.radius
    if solution.radius > 0:
        meta["point_cfree_sha256"] = mask_digest(solution.point.grid.free)
    meta["shapes"] = [_shape_meta(i, space, solution.frame)
                      for i, space in enumerate(solution.shapes.values())]
    meta["goal_tolerance"] = solution.tolerance * solution.frame.cell_size
    meta["goals"] = [_goal_meta(j, sol, solution) for j, sol in enumerate(solution.by_goal)]
    return meta


def _goal_meta(j: int, sol: Solution, first: Solution) -> dict:
    """One goal's entry of ``meta.goals``: where it was asked for and where its sinks are;
    a further goal's also the hashes and solve facts of its potentials."""
    frame = sol.frame
    entry: dict = {"index": j, "sinks": [_endpoint_json(e, frame) for e in sol.point.sinks],
                   "asked": None}
    if sol.requested is not None:
        x, y = frame.from_grid(*sol.requested)
        entry["asked"] = {"x": float(x), "y": float(y), "col": sol.requested[0],
                              "row": sol.requested[1]}
    gx, gy = frame.from_grid(*sol.goal)
    entry["goal"] = [float(gx), float(gy)]
    if sol.goal_theta is not None:
        entry["yaw"] = float(frame.theta_from_grid(sol.goal_theta))
    if j == 0:
        return entry
    pot = sol.point
    entry.update(phi_sha256=phi_digest(pot.phi), solved_cells=int(pot.solved.sum()),
                 **{k: pot.info[k] for k in INFO_KEYS if k in pot.info})
    shapes = []
    for i, key in enumerate(first.shapes):
        space = sol.shapes[key]
        item = {"index": i, "solved": space.potential is not None, "reason": space.reason}
        if space.potential is not None:
            sp = space.potential
            item.update(sinks=[_endpoint_json(e, frame) for e in sp.sinks],
                        phi_sha256=phi_digest(sp.phi), solved_cells=int(sp.solved.sum()),
                        **{k: sp.info[k] for k in INFO_KEYS if k in sp.info})
        shapes.append(item)
    entry["shapes"] = shapes
    return entry


def save_solution(path, solution: Solution, *, map_path=None, extra: dict | None = None) -> dict:
    """Write ``potential.npz`` atomically; returns the meta written."""
    meta = solution_meta(solution, map_path=map_path, extra=extra)
    text = json.dumps(meta, sort_keys=True, allow_nan=False, default=json_default)
    grid = solution.grid
    arrays = {"phi": np.ascontiguousarray(solution.point.phi, dtype=np.float64),
              "free": np.ascontiguousarray(grid.free, dtype=bool),
              "state": np.ascontiguousarray(grid.state, dtype=np.uint8)}
    if solution.radius > 0:
        arrays["point_cfree"] = np.ascontiguousarray(solution.point.grid.free, dtype=bool)
    for i, space in enumerate(solution.shapes.values()):
        arrays[f"shape{i}_cfree"] = np.ascontiguousarray(space.cfree, dtype=bool)
        if space.tables is not None:
            arrays[f"shape{i}_open"] = np.ascontiguousarray(space.tables.open, dtype=bool)
            arrays[f"shape{i}_band"] = np.ascontiguousarray(space.tables.band, dtype=np.int64)
            arrays[f"shape{i}_bits"] = np.ascontiguousarray(space.tables.bits, dtype=np.uint8)
        if space.potential is not None:
            arrays[f"shape{i}_phi"] = np.ascontiguousarray(space.potential.phi,
                                                           dtype=np.float64)
    for j, sol in enumerate(solution.alternates, start=1):
        arrays[f"goal{j}_phi"] = np.ascontiguousarray(sol.point.phi, dtype=np.float64)
        for i, key in enumerate(solution.shapes):
            space = sol.shapes[key]
            if space.potential is not None:
                arrays[f"goal{j}_shape{i}_phi"] = np.ascontiguousarray(space.potential.phi,
                                                                       dtype=np.float64)
    with atomic_write(path, "wb") as fh:
        np.savez(fh, **arrays, meta=np.array(text))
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


def phi_digest(phi: np.ndarray) -> str:
    """SHA-256 of ``phi``'s float64 values (little-endian, C order, NaN bits included)."""
    return hashlib.sha256(np.ascontiguousarray(phi, dtype="<f8").tobytes()).hexdigest()


def _tables_digest(open_: np.ndarray, band: np.ndarray, bits: np.ndarray) -> str:
    h = hashlib.sha256(mask_digest(open_.reshape(-1, open_.shape[-1])).encode())
    h.update(np.ascontiguousarray(band, dtype="<i8").tobytes())
    h.update(np.ascontiguousarray(bits, dtype=np.uint8).tobytes())
    return h.hexdigest()


def mask_digest(mask: np.ndarray) -> str:
    """SHA-256 of a boolean mask's shape and bits."""
    mask = np.asarray(mask, dtype=bool)
    h = hashlib.sha256(f"{mask.shape[0]}x{mask.shape[1]}:".encode())
    h.update(np.packbits(mask, axis=None).tobytes())
    return h.hexdigest()


# -- reading ---------------------------------------------------------------------------------

def _fail(path, message):
    return PotentialFileError(message, path=path)


#: The arrays a potential file may hold besides the shape members, and the dtype of each.
_ARRAYS = {"phi": np.dtype(np.float64), "free": np.dtype(np.bool_),
           "state": np.dtype(np.uint8), "point_cfree": np.dtype(np.bool_), "meta": None}
_SHAPE_DTYPES = {"cfree": np.dtype(np.bool_), "phi": np.dtype(np.float64),
                 "open": np.dtype(np.bool_), "band": np.dtype(np.int64),
                 "bits": np.dtype(np.uint8)}


class _Member:
    """One ``.npy`` member of the archive, its header read and checked, its data not yet."""

    def __init__(self, path: Path, zf: zipfile.ZipFile, name: str, key: str, want) -> None:
        self.path, self.zf, self.name, self.key = path, zf, name, key
        with _reading(path, key):
            with zf.open(name) as fh:
                version = npformat.read_magic(fh)
                if version == (1, 0):
                    shape, fortran, dtype = npformat.read_array_header_1_0(fh)
                elif version == (2, 0):
                    shape, fortran, dtype = npformat.read_array_header_2_0(fh)
                else:
                    raise _fail(path, f"{key!r}: unsupported .npy version {version}")
                offset = fh.tell()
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
        self.shape, self.fortran, self.dtype, self.offset = shape, fortran, dtype, offset
        self.nbytes = count * dtype.itemsize
        have = zf.getinfo(name).file_size - offset
        if have != self.nbytes:
            raise _fail(path, f"truncated or corrupt potential file: {key!r} should hold "
                              f"{self.nbytes} bytes for shape {shape}, the file has {have}")

    def read(self) -> np.ndarray:
        buf = bytearray(self.nbytes)
        view = memoryview(buf)
        got = 0
        with _reading(self.path, self.key):
            with self.zf.open(self.name) as fh:
                fh.read(self.offset)                     # the header, checked before
                while got < self.nbytes:
                    n = fh.readinto(view[got:])
                    if not n:
                        break
                    got += n
        if got != self.nbytes:
            raise _fail(self.path, f"truncated or corrupt potential file: {self.key!r} ends "
                                   "early")
        arr = np.frombuffer(buf, dtype=self.dtype)
        return arr.reshape(self.shape, order="F" if self.fortran else "C")


class _reading:
    """Turns the ways reading an archive member can fail into one-line file errors."""

    def __init__(self, path: Path, key: str) -> None:
        self.path, self.key = path, key

    def __enter__(self):
        return self

    def __exit__(self, kind, exc, tb):
        if exc is None or isinstance(exc, PotentialFileError):
            return False
        path = self.path
        if isinstance(exc, (zipfile.BadZipFile, EOFError, zlib.error)):
            raise _fail(path, f"truncated or corrupt potential file ({exc})") from None
        if isinstance(exc, (ValueError, TypeError, SyntaxError)):   # a malformed .npy header
            raise _fail(path, f"{self.key!r} is not a readable .npy array ({exc})") from None
        if isinstance(exc, NotImplementedError):           # e.g. an unsupported compression
            raise _fail(path, f"cannot read potential file ({exc})") from None
        if isinstance(exc, OSError):
            raise _fail(path, f"cannot read potential file ({exc.strerror or exc})") from None
        return False


def _members(path: Path, zf: zipfile.ZipFile) -> dict[str, _Member]:
    """Every member the format knows, headers checked; the shape members keyed ``i_kind``."""
    names = {n[:-4]: n for n in zf.namelist() if n.endswith(".npy")}
    for k in ("phi", "free", "meta"):
        if k not in names:
            raise _fail(path, f"not a fluidplan potential: key {k!r} is missing")
    out = {}
    for key, name in names.items():
        if key in _ARRAYS:
            out[key] = _Member(path, zf, name, key, _ARRAYS[key])
        elif (m := _SHAPE_MEMBER.fullmatch(key)) is not None:
            out[key] = _Member(path, zf, name, key, _SHAPE_DTYPES[m.group(2)])
        elif _GOAL_MEMBER.fullmatch(key) is not None:
            out[key] = _Member(path, zf, name, key, np.dtype(np.float64))
    return out


def _meta_number(path, meta, key, *, integer=False, minimum=None, where="meta"):
    v = meta[key]
    ok = isinstance(v, int) if integer else isinstance(v, (int, float))
    if isinstance(v, bool) or not ok or not math.isfinite(v) or (
            minimum is not None and v < minimum):
        kind = "a non-negative integer" if integer else "a finite number"
        raise _fail(path, f"{where}.{key} must be {kind} (got {v!r:.40})")


def _check_endpoints(path, points, where: str) -> None:
    for e in points:
        if not isinstance(e, dict):
            raise _fail(path, f"{where} must be {{col, row, rate}} objects")
        for k in ("col", "row", "rate"):
            v = e.get(k)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise _fail(path, f"{where}: {k!r} must be a finite number "
                                  f"(got {v!r:.40})")


def _check_meta(path, meta: dict) -> None:
    """Types and values of the meta keys that loading and reporting rely on."""
    for k in REQUIRED_META:
        if k not in meta:
            hint = " (written before fluidplan checked phi; solve again)" if (
                k == "phi_sha256") else ""
            raise _fail(path, f"meta has no {k!r}{hint}")
    shape = meta["shape"]
    if (not isinstance(shape, list) or len(shape) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0
                       for v in shape)):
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
    _check_endpoints(path, points, "meta sinks/sources")
    if any(e["rate"] >= 0 for e in sinks):
        raise _fail(path, "meta.sinks: a sink's rate must be negative")
    shapes = meta.get("shapes", [])
    if not isinstance(shapes, list):
        raise _fail(path, "meta.shapes must be a list")
    for i, entry in enumerate(shapes):
        where = f"meta.shapes[{i}]"
        if not isinstance(entry, dict) or entry.get("index") != i:
            raise _fail(path, f"{where} must be an object with index {i}")
        if not isinstance(entry.get("solved"), bool):
            raise _fail(path, f"{where}.solved must be true or false")
        for k in ("cfree_sha256", "reason") + (("phi_sha256",) if entry["solved"] else ()):
            if not isinstance(entry.get(k), str):
                raise _fail(path, f"{where}.{k} must be a string")
        if not isinstance(entry.get("shape_cells"), dict):
            raise _fail(path, f"{where}.shape_cells must be a shape")
        if entry["solved"]:
            got = entry.get("sinks")
            if not isinstance(got, list) or not got:
                raise _fail(path, f"{where}.sinks must be a non-empty list")
            _check_endpoints(path, got, f"{where}.sinks")
            _meta_number(path, entry, "iterations", integer=True, minimum=0, where=where)
            _meta_number(path, entry, "residual", minimum=0, where=where)


def _read_meta(path: Path, member: _Member) -> dict:
    if member.nbytes > MAX_META_BYTES:
        raise _fail(path, f"key 'meta' is {member.nbytes} bytes, more than the "
                          f"{MAX_META_BYTES} a potential's meta may have")
    try:
        meta = json.loads(str(member.read()))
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
    return meta


def _check_solved(path, phi: np.ndarray, free: np.ndarray, sinks, grid: OccupancyGrid,
                  digest: str, what: str) -> np.ndarray:
    """Check ``phi`` against ``digest``, and that it is finite exactly on the regions of
    ``free`` that hold ``sinks``; returns the solved mask."""
    if phi_digest(phi) != digest:
        raise _fail(path, f"{what} does not match its meta.phi_sha256 (the file was altered "
                          "or damaged)")
    solved = np.isfinite(phi)
    if np.any(np.isinf(phi)):
        raise _fail(path, f"{what} holds infinite values")
    if np.any(solved & ~free):
        raise _fail(path, f"{what} has values on cells that are not free")
    if not solved.any():
        raise _fail(path, f"{what} has no solved cell")
    for s in sinks:
        r, c = s.cell
        if not (grid.in_bounds(r, c) and solved[r, c]):
            raise _fail(path, f"a sink of {what} lies outside the solved cells")
    # the solved cells are exactly the free regions that hold a sink (finite there, NaN
    # everywhere else): a hole or an island of values means the file is not a solve
    if not is_union_of_regions(solved, free, [s.cell for s in sinks]):
        raise _fail(path, f"{what} is not finite on exactly the free regions of its sinks "
                          "(the file was altered)")
    return solved


def _shape_spaces(path: Path, members: dict[str, _Member], meta: dict, point: Potential,
                  grid: OccupancyGrid) -> dict[tuple, ShapeSpace]:
    spaces: dict[tuple, ShapeSpace] = {}
    frame = point.frame
    for i, entry in enumerate(meta.get("shapes", [])):
        where = f"meta.shapes[{i}]"
        try:
            d = dict(entry["shape_cells"])
            kind = d.pop("type", None)
            shape = Shape(kind, **d)
        except (InputError, TypeError, ValueError) as exc:
            raise _fail(path, f"{where}.shape_cells is not a shape "
                              f"({getattr(exc, 'message', exc)})") from None
        cfree_key, phi_key = f"shape{i}_cfree", f"shape{i}_phi"
        if cfree_key not in members:
            raise _fail(path, f"{where} has no array {cfree_key!r}")
        if entry["solved"] != (phi_key in members):
            raise _fail(path, f"{where}.solved is {entry['solved']} but the array {phi_key!r} "
                              f"is {'missing' if entry['solved'] else 'there'}")
        cfree = members[cfree_key].read()
        if mask_digest(cfree) != entry["cfree_sha256"]:
            raise _fail(path, f"{cfree_key!r} does not match its cfree_sha256 (the file was "
                              "altered or damaged)")
        if np.any(cfree & ~grid.free):
            raise _fail(path, f"{cfree_key!r} has cells that are not free on the map")
        potential = None
        if entry["solved"]:
            phi = members[phi_key].read()
            sinks = tuple(_endpoint_from(e) for e in entry["sinks"])
            cgrid = grid.with_free(cfree)
            _check_solved(path, phi, cfree, sinks, cgrid, entry["phi_sha256"], repr(phi_key))
            potential = Potential(phi=phi, grid=cgrid, frame=frame, sinks=sinks,
                                  source_model="distributed",
                                  info={k: entry[k] for k in INFO_KEYS if k in entry})
        if shape.key in spaces:
            raise _fail(path, f"{where} repeats the shape of an earlier entry")
        tables = _tables(path, members, i, entry, where, grid, cfree, shape)
        spaces[shape.key] = ShapeSpace(shape, cfree, potential, entry["reason"], tables)
    return spaces


def _tables(path: Path, members: dict[str, _Member], i: int, entry: dict, where: str,
            grid: OccupancyGrid, cfree: np.ndarray, shape: Shape) -> CspaceTables | None:
    """A shape's lattice tables, each member's declared shape checked against its entry
    before it is read, then the values against their hash and the configuration space."""
    lat = entry.get("lattice")
    keys = [f"shape{i}_{k}" for k in ("open", "band", "bits")]
    if lat is None:
        if any(k in members for k in keys):
            raise _fail(path, f"{where} has lattice tables but no 'lattice' entry")
        return None
    if not isinstance(lat, dict):
        raise _fail(path, f"{where}.lattice must be an object")
    for k in ("sub", "headings", "band_positions"):
        v = lat.get(k)
        if isinstance(v, bool) or not isinstance(v, int) or v < (0 if k == "band_positions"
                                                               else 1):
            raise _fail(path, f"{where}.lattice.{k} must be a positive integer (got {v!r:.40})")
    _meta_number(path, lat, "margin", minimum=0, where=f"{where}.lattice")
    if not isinstance(lat.get("tables_sha256"), str):
        raise _fail(path, f"{where}.lattice.tables_sha256 must be a string")
    sub, kk, n = lat["sub"], lat["headings"], lat["band_positions"]
    mine = Lattice.for_radius(shape.circumradius)
    if (sub, kk) != (mine.sub, mine.headings) or abs(lat["margin"] - mine.margin) > 1e-12:
        raise _fail(path, f"{where} was solved on another pose lattice ({sub} positions per "
                          f"cell, {kk} headings) than this fluidplan uses ({mine.sub}, "
                          f"{mine.headings}); solve it again")
    h, w = grid.shape
    want = {keys[0]: (sub * sub, h, w), keys[1]: (n,), keys[2]: (n, (kk + 7) // 8)}
    for key, shape in want.items():
        if key not in members:
            raise _fail(path, f"{where} has no array {key!r}")
        if members[key].shape != shape:
            raise _fail(path, f"{key!r} must have shape {shape}, found {members[key].shape}")
    open_, band, bits = (members[k].read() for k in keys)
    if _tables_digest(open_, band, bits) != lat["tables_sha256"]:
        raise _fail(path, f"{where}'s lattice tables do not match their tables_sha256 (the "
                          "file was altered or damaged)")
    if band.size and (band[0] < 0 or band[-1] >= sub * sub * h * w
                      or np.any(np.diff(band) <= 0)):
        raise _fail(path, f"{keys[1]!r} must list increasing positions on the lattice")
    tables = CspaceTables(sub=sub, headings=kk, margin=float(lat["margin"]), open=open_,
                          band=band, bits=bits)
    if not np.array_equal(tables.cfree(), cfree):
        raise _fail(path, f"{where}'s lattice tables do not give its configuration space "
                          "(the file was altered)")
    return tables


def load_solution(path, *, expect=None) -> tuple[Solution, dict]:
    """Load and validate ``potential.npz``; returns ``(solution, meta)``.

    ``expect(meta)``, if given, judges the meta before any array is read (e.g.
    against the scenario's map) and raises to refuse the file.  Every array's
    declared size is checked against meta and against the memory this process
    may still allocate before the first one is read; the map (1 byte a cell)
    is read and checked against ``meta.map_sha256`` before ``phi`` (8).
    """
    path = Path(path)
    fh = open_input(path, PotentialFileError, "potential file")    # a regular file only
    try:
        zf = zipfile.ZipFile(fh)
    except zipfile.BadZipFile as exc:
        fh.close()
        raise _fail(path, f"truncated or corrupt potential file ({exc})") from None
    except OSError as exc:
        fh.close()
        raise _fail(path, f"cannot read potential file ({exc.strerror or exc})") from None
    with fh, zf:
        members = _members(path, zf)
        meta = _read_meta(path, members.pop("meta"))
        if expect is not None:
            expect(meta)
        h, w = meta["shape"]
        for key, m in members.items():
            kind = _SHAPE_MEMBER.fullmatch(key)
            if kind is not None and kind.group(2) not in _MAP_SIZED:
                continue                       # sized by its meta.shapes entry (checked there)
            if m.shape != (h, w):
                if key == "phi" and len(m.shape) == 2:
                    raise _fail(path, f"'phi' is {m.shape[0]} x {m.shape[1]} but meta.shape "
                                      f"says {meta['shape']}")
                raise _fail(path, f"{key!r} must be a {h} x {w} array like the map, found "
                                  f"shape {m.shape}")
        _check_memory(path, members)
        free = members["free"].read()
        state = members["state"].read() if "state" in members else None
        grid, point, radius = _point_potential(path, meta, members["phi"], free, state,
                                               members)
        spaces = _shape_spaces(path, members, meta, point, grid)
        first = Solution(point, spaces, radius=radius, map_grid=grid if radius > 0 else None,
                         requested=_requested(path, meta, 0),
                         tolerance=_tolerance(path, meta, point.frame),
                         goal_theta=_goal_yaw(path, meta, 0, point.frame))
        others = _goal_solutions(path, members, meta, first)
    return replace(first, alternates=others), meta


def _goals_meta(path, meta: dict) -> list:
    goals = meta.get("goals")
    if goals is None:
        return []
    if not isinstance(goals, list) or not goals:
        raise _fail(path, "meta.goals must be a non-empty list")
    for j, g in enumerate(goals):
        if not isinstance(g, dict) or g.get("index") != j:
            raise _fail(path, f"meta.goals[{j}] must be an object with index {j}")
    return goals


def _requested(path, meta: dict, j: int) -> tuple[float, float] | None:
    goals = _goals_meta(path, meta)
    if not goals:
        return None
    req = goals[j].get("asked")
    if req is None:
        return None
    if not isinstance(req, dict):
        raise _fail(path, f"meta.goals[{j}].asked must be an object or null")
    for k in ("col", "row"):
        v = req.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _fail(path, f"meta.goals[{j}].asked.{k} must be a finite number")
    return float(req["col"]), float(req["row"])


def _goal_yaw(path, meta: dict, j: int, frame: Frame) -> float | None:
    """The heading asked at goal ``j`` (``meta.goals[j].yaw``, frame units) in grid degrees."""
    goals = _goals_meta(path, meta)
    if not goals or goals[j].get("yaw") is None:
        return None
    _meta_number(path, goals[j], "yaw", where=f"meta.goals[{j}]")
    return float(frame.theta_to_grid(goals[j]["yaw"]))


def _tolerance(path, meta: dict, frame: Frame) -> float:
    if meta.get("goal_tolerance") is None:
        return 0.0
    _meta_number(path, meta, "goal_tolerance", minimum=0)
    return float(meta["goal_tolerance"]) / frame.cell_size


def _goal_solutions(path: Path, members: dict[str, _Member], meta: dict, first: Solution
                    ) -> tuple[Solution, ...]:
    """The further goals of the file (``meta.goals[1:]``), each array checked against its
    hash and to be finite exactly on the free regions of its sinks."""
    goals = _goals_meta(path, meta)
    extra = {k for k in members if _GOAL_MEMBER.fullmatch(k)}
    shapes = list(first.shapes.values())
    out = []
    used = set()
    for j in range(1, len(goals)):
        g, where = goals[j], f"meta.goals[{j}]"
        key = f"goal{j}_phi"
        if key not in members:
            raise _fail(path, f"{where} has no array {key!r}")
        if not isinstance(g.get("phi_sha256"), str):
            raise _fail(path, f"{where}.phi_sha256 must be a string")
        sinks_json = g.get("sinks")
        if not isinstance(sinks_json, list) or not sinks_json:
            raise _fail(path, f"{where}.sinks must be a non-empty list")
        _check_endpoints(path, sinks_json, f"{where}.sinks")
        sinks = tuple(_endpoint_from(e) for e in sinks_json)
        pgrid = first.point.grid
        phi = members[key].read()
        used.add(key)
        _check_solved(path, phi, pgrid.free, sinks, pgrid, g["phi_sha256"], repr(key))
        point = Potential(phi=phi, grid=pgrid, frame=first.frame, sinks=sinks,
                          source_model=first.point.source_model,
                          info={k: g[k] for k in INFO_KEYS if k in g})
        entries = g.get("shapes", [])
        if not isinstance(entries, list) or len(entries) != len(shapes):
            raise _fail(path, f"{where}.shapes must list the file's {len(shapes)} shapes")
        spaces = {}
        for i, (base, e) in enumerate(zip(shapes, entries, strict=True)):
            if not isinstance(e, dict) or e.get("index") != i or not isinstance(
                    e.get("solved"), bool) or not isinstance(e.get("reason"), str):
                raise _fail(path, f"{where}.shapes[{i}] must be {{index: {i}, solved, reason}}")
            potential = None
            skey = f"goal{j}_shape{i}_phi"
            if e["solved"] != (skey in members):
                raise _fail(path, f"{where}.shapes[{i}].solved is {e['solved']} but the array "
                                  f"{skey!r} is {'missing' if e['solved'] else 'there'}")
            if e["solved"]:
                got = e.get("sinks")
                if not isinstance(got, list) or not got or not isinstance(
                        e.get("phi_sha256"), str):
                    raise _fail(path, f"{where}.shapes[{i}] needs sinks and phi_sha256")
                _check_endpoints(path, got, f"{where}.shapes[{i}].sinks")
                ssinks = tuple(_endpoint_from(x) for x in got)
                cgrid = first.grid.with_free(base.cfree)
                sphi = members[skey].read()
                used.add(skey)
                _check_solved(path, sphi, base.cfree, ssinks, cgrid, e["phi_sha256"],
                              repr(skey))
                potential = Potential(phi=sphi, grid=cgrid, frame=first.frame, sinks=ssinks,
                                      source_model="distributed",
                                      info={k: e[k] for k in INFO_KEYS if k in e})
            spaces[base.shape.key] = ShapeSpace(base.shape, base.cfree, potential,
                                                e["reason"], base.tables)
        out.append(Solution(point, spaces, radius=first.radius, map_grid=first.map_grid,
                            requested=_requested(path, meta, j), tolerance=first.tolerance,
                            goal_theta=_goal_yaw(path, meta, j, first.frame)))
    if extra - used:
        raise _fail(path, f"{sorted(extra - used)[0]!r} belongs to no goal of meta.goals")
    return tuple(out)


def _check_memory(path: Path, members: dict[str, _Member]) -> None:
    """Refuse a file whose arrays, as declared, would not fit in the memory left."""
    need = sum(m.nbytes for m in members.values())
    avail = available_memory()
    if avail is not None and need > avail:
        raise _fail(path, f"its arrays declare {need / 2**30:.3g} GiB but only "
                          f"{avail / 2**30:.3g} GiB can be allocated ({memory_limit_source()})")


def _point_potential(path: Path, meta: dict, phi_member: _Member, free, state, members
                     ) -> tuple[OccupancyGrid, Potential, float]:
    """The map, the point robots' potential on it, and their radius (cells)."""
    if state is not None and state.max(initial=0) > 2:
        raise _fail(path, "'state' must be a uint8 array of 0/1/2 of phi's shape")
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
    radius = meta.get("robot_radius_cells", 0.0)
    if isinstance(radius, bool) or not isinstance(radius, (int, float)) or not (
            math.isfinite(radius) and radius >= 0):
        raise _fail(path, f"meta.robot_radius_cells must be a number of at least 0 "
                          f"(got {radius!r:.40})")
    space, space_grid = free, grid
    if radius > 0:
        if "point_cfree" not in members or not isinstance(meta.get("point_cfree_sha256"), str):
            raise _fail(path, "a potential for robots of a radius needs 'point_cfree' and "
                              "meta.point_cfree_sha256")
        space = members["point_cfree"].read()
        if mask_digest(space) != meta["point_cfree_sha256"]:
            raise _fail(path, "'point_cfree' does not match its meta.point_cfree_sha256 "
                              "(the file was altered or damaged)")
        if np.any(space & ~free):
            raise _fail(path, "'point_cfree' has cells that are not free on the map")
        space_grid = grid.with_free(space)
    phi = phi_member.read()                   # 8 bytes a cell: only once the map checks out
    _check_solved(path, phi, space, sinks, space_grid, meta["phi_sha256"], "'phi'")
    info = {k: meta[k] for k in INFO_KEYS if k in meta}
    return grid, Potential(phi=phi, grid=space_grid, frame=frame, sinks=sinks, sources=sources,
                           source_model=meta["source_model"], info=info), float(radius)


def _endpoint_from(e: dict) -> Endpoint:
    """The endpoint of a checked meta entry: at its exact grid point when the file has it
    (and it lies in the entry's cell), else at the cell's centre (files before it)."""
    gx, gy = e.get("grid_x"), e.get("grid_y")
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
           for v in (gx, gy)) and cell_of(float(gx), float(gy)) == (int(e["row"]),
                                                                    int(e["col"])):
        return Endpoint(float(gx), float(gy), float(e["rate"]))
    return Endpoint(float(e["col"]), float(e["row"]), float(e["rate"]))
