"""Map readers: images (Pillow), ROS map_server YAML, MovingAI ``.map``.

Each reader gives a map the meaning its own tools give it.

Images, as ROS ``map_server``/Nav2 ``map_io`` read them
    ``shade`` = mean of the colour channels scaled to [0, 1] (16-bit images
    use their full range); occupancy ``p = 1 - shade``, or ``shade`` with
    ``negate``.  ``trinary`` (the default): ``p > occupied_thresh`` is
    occupied, ``p < free_thresh`` free, anything else unknown.  ``scale``:
    the same, but in-between values are traversable costs (free for us), as
    Nav2's costmap reads them.  ``raw``: the pixel value is the occupancy in
    percent (0-100); values above 100 are unknown; thresholds apply to
    ``value / 100``.  Pixels that are not fully opaque are unknown (Nav2's
    scale mode; Nav2 averages alpha into the colour in trinary mode, a
    backwards-compatibility quirk we do not copy).
ROS YAML
    ``image`` (relative to the YAML), ``resolution``, ``origin [x, y, yaw]``,
    ``negate``, ``occupied_thresh``, ``free_thresh``, ``mode``.  Row 0 of the
    image is the top of the map (largest world y).
MovingAI
    ``type``/``height``/``width``/``map`` header, then ``height`` rows of
    ``width`` characters; ``.``, ``G`` and ``S`` are passable, everything
    else is blocked.  CRLF tolerated.  The header is checked against the file
    size before anything is allocated.
"""

from __future__ import annotations

import math
import os
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..core.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from ..errors import MapError
from .yamlio import load_yaml

__all__ = ["OccupancyOptions", "LoadedMap", "load_map", "classify_shade", "MAX_CELLS",
           "MAP_MODES"]

#: The largest map we agree to read (cells).  A solve needs roughly 200 bytes
#: per free cell, so anything bigger than this could not be solved anyway.
MAX_CELLS = 1 << 30
MAP_MODES = ("trinary", "scale", "raw")
ROS_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
PASSABLE = b".GS"


@dataclass(frozen=True)
class OccupancyOptions:
    """How a pixel becomes free / occupied / unknown (scenario ``occupancy:``)."""

    negate: bool = False
    occupied_thresh: float = 0.65
    free_thresh: float = 0.196
    mode: str = "trinary"
    unknown_is_free: bool = False

    def validate(self, error) -> None:
        """Check ranges; ``error(message, key, value)`` builds the exception to raise."""
        for key in ("occupied_thresh", "free_thresh"):
            v = getattr(self, key)
            if not (isinstance(v, float) and math.isfinite(v) and 0.0 <= v <= 1.0):
                raise error("must be a number between 0 and 1", key, v)
        if self.free_thresh > self.occupied_thresh:
            raise error("free_thresh must not exceed occupied_thresh", "free_thresh",
                        self.free_thresh)
        if self.mode not in MAP_MODES:
            raise error(f"must be one of {', '.join(MAP_MODES)}", "mode", self.mode)


@dataclass(frozen=True)
class LoadedMap:
    """A map as read from disk: the grid plus where it came from."""

    grid: OccupancyGrid
    path: Path
    kind: str  # "image" | "ros" | "movingai"
    image_path: Path | None = None
    options: OccupancyOptions = OccupancyOptions()

    @property
    def default_frame(self) -> str:
        """ROS maps put every coordinate in their world frame; others in the grid frame."""
        return "world" if self.kind == "ros" else "grid"


# -- images ---------------------------------------------------------------------------

def classify_shade(shade: np.ndarray, opaque: np.ndarray | None,
                   options: OccupancyOptions) -> np.ndarray:
    """Shade in [0, 1] (1 = white) -> cell states, with map_server's rules."""
    occ = shade if options.negate else 1.0 - shade
    state = np.full(shade.shape, UNKNOWN, dtype=np.uint8)
    if options.mode == "raw":
        # Nav2 raw: the pixel value itself is the occupancy percent; > 100 is unknown.
        value = np.rint(shade * 255.0)
        known = value <= 100
        p = value / 100.0
        state[known & (p > options.occupied_thresh)] = OCCUPIED
        state[known & (p < options.free_thresh)] = FREE
    else:
        state[occ > options.occupied_thresh] = OCCUPIED
        state[occ < options.free_thresh] = FREE
        if options.mode == "scale":
            # In-between is a traversable cost in scale mode, not "unknown".
            mid = (occ >= options.free_thresh) & (occ <= options.occupied_thresh)
            state[mid] = FREE
    if opaque is not None:
        state[~opaque] = UNKNOWN
    return state


def _open_image(path: Path):
    from PIL import Image, UnidentifiedImageError

    try:
        size = path.stat().st_size
    except FileNotFoundError:
        raise MapError("map image not found", path=path) from None
    except OSError as exc:
        raise MapError(f"cannot read map image: {exc.strerror or exc}", path=path) from None
    if path.is_dir():
        raise MapError("map image is a directory, not a file", path=path)
    if size == 0:
        raise MapError("map image is empty (0 bytes)", path=path)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", Image.DecompressionBombWarning)
            img = Image.open(path)
            w, h = img.size
    except UnidentifiedImageError:
        raise MapError("not an image Pillow can read (corrupt or unknown format)",
                       path=path) from None
    except (Image.DecompressionBombError, Image.DecompressionBombWarning):
        raise MapError("image is too large to be a map", path=path) from None
    except OSError as exc:
        raise MapError(f"cannot read map image: {exc}", path=path) from None
    if w * h > MAX_CELLS:
        raise MapError(f"image is {w} x {h} = {w * h} cells, more than the {MAX_CELLS} "
                       "a map may have", path=path)
    if w < 1 or h < 1:
        raise MapError(f"image has no pixels ({w} x {h})", path=path)
    return img


def _image_shade(img, path: Path) -> tuple[np.ndarray, np.ndarray | None]:
    """Pixel shade in [0, 1] and opacity mask, for every Pillow mode."""
    mode = img.mode
    try:
        img.load()
        if mode in ("1", "L"):
            a = np.asarray(img.convert("L"), dtype=np.float64)
            return a / 255.0, None
        if mode in ("I;16", "I;16L", "I;16B", "I;16N"):
            a = np.asarray(img, dtype=np.float64)
            return a / 65535.0, None
        if mode == "I":
            a = np.asarray(img, dtype=np.float64)
            # Pillow opens 16-bit PNGs as "I"; 32-bit data beyond 16 bits is clipped.
            top = 65535.0 if a.size and a.max() > 255 else 255.0
            return np.clip(a, 0, top) / top, None
        if mode == "F":
            a = np.asarray(img, dtype=np.float64)
            if not np.all(np.isfinite(a)):
                raise MapError("floating-point image holds NaN or infinite pixels", path=path)
            top = 1.0 if a.size and a.max() <= 1.0 else 255.0
            return np.clip(a, 0, top) / top, None
        if mode == "LA":
            a = np.asarray(img, dtype=np.float64)
            return a[..., 0] / 255.0, a[..., 1] >= 255
        if mode == "La":
            img = img.convert("LA")
            a = np.asarray(img, dtype=np.float64)
            return a[..., 0] / 255.0, a[..., 1] >= 255
        has_alpha = mode in ("RGBA", "RGBa", "PA") or (
            mode == "P" and "transparency" in img.info)
        rgba = np.asarray(img.convert("RGBA" if has_alpha else "RGB"), dtype=np.float64)
        shade = rgba[..., :3].mean(axis=2) / 255.0
        return shade, (rgba[..., 3] >= 255) if has_alpha else None
    except MapError:
        raise
    except (OSError, ValueError, SyntaxError) as exc:
        raise MapError(f"corrupt or truncated image: {exc}", path=path) from None


def _load_image(path: Path, options: OccupancyOptions, resolution=None,
                origin=(0.0, 0.0, 0.0)) -> OccupancyGrid:
    img = _open_image(path)
    with img:
        shade, opaque = _image_shade(img, path)
    state = classify_shade(shade, opaque, options)
    return OccupancyGrid(state, unknown_is_free=options.unknown_is_free,
                         resolution=resolution, origin=origin, source=str(path))


# -- ROS map_server YAML -----------------------------------------------------------------

def _number(doc, key, value, *, positive=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise doc.error(MapError, "must be a number", (key,), value=value)
    value = float(value)
    if not math.isfinite(value):
        raise doc.error(MapError, "must be finite", (key,), value=value)
    if positive and value <= 0:
        raise doc.error(MapError, "must be positive", (key,), value=value)
    return value


def _load_ros(path: Path, overrides: dict[str, Any]) -> LoadedMap:
    doc = load_yaml(path, MapError, "ROS map YAML")
    data = doc.data
    if not isinstance(data, dict):
        raise doc.error(MapError, "a ROS map YAML must be a mapping of keys")
    for key in ("image", "resolution", "origin"):
        if key not in data:
            raise doc.error(MapError, f"missing required key {key!r}")
    image = data["image"]
    if not isinstance(image, str) or not image.strip():
        raise doc.error(MapError, "must be the image file name", ("image",), value=image)
    resolution = _number(doc, "resolution", data["resolution"], positive=True)
    origin = data["origin"]
    if not (isinstance(origin, list) and len(origin) == 3):
        raise doc.error(MapError, "must be a list of three numbers [x, y, yaw]", ("origin",),
                        value=origin)
    for i, v in enumerate(origin):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise doc.error(MapError, "must be a finite number", ("origin", i), value=v)
    negate = data.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise doc.error(MapError, "must be 0 or 1", ("negate",), value=negate)
    mode = data.get("mode", "trinary")
    if mode not in MAP_MODES:
        raise doc.error(MapError, f"must be one of {', '.join(MAP_MODES)}", ("mode",),
                        value=mode)
    opts = OccupancyOptions(
        negate=bool(negate),
        occupied_thresh=_number(doc, "occupied_thresh", data.get("occupied_thresh", 0.65)),
        free_thresh=_number(doc, "free_thresh", data.get("free_thresh", 0.196)),
        mode=mode,
    )
    opts = replace(opts, **overrides)

    def err(message, key, value):
        return doc.error(MapError, message, (key,), value=value)

    opts.validate(err)
    image_path = Path(image)
    if not image_path.is_absolute():
        image_path = path.parent / image_path
    if not image_path.exists():
        raise doc.error(MapError, f"image file {str(image_path)!r} does not exist", ("image",))
    grid = _load_image(image_path, opts, resolution=resolution,
                       origin=tuple(float(v) for v in origin))
    grid = replace(grid, source=str(path))
    return LoadedMap(grid=grid, path=path, kind="ros", image_path=image_path, options=opts)


# -- MovingAI --------------------------------------------------------------------------

def _load_movingai(path: Path, unknown_is_free: bool = False) -> OccupancyGrid:
    try:
        size = path.stat().st_size
        with open(path, "rb") as fh:
            head = fh.read(4096)
            header_lines = head.split(b"\n")
            fields: dict[bytes, bytes] = {}
            offset = 0
            for n, raw in enumerate(header_lines[:-1], start=1):
                offset += len(raw) + 1
                line = raw.strip()
                if not line:
                    continue
                if line.lower() == b"map":
                    break
                parts = line.split()
                if len(parts) != 2:
                    raise MapError(f"bad header line {line[:40]!r}", path=path, line=n)
                fields[parts[0].lower()] = parts[1]
            else:
                raise MapError("no 'map' line ends the header", path=path)
            header_end_line = n
            dims = {}
            for key in (b"height", b"width"):
                if key not in fields:
                    raise MapError(f"header has no {key.decode()!r} line", path=path)
                try:
                    dims[key] = int(fields[key])
                except ValueError:
                    raise MapError(f"header {key.decode()} is not an integer", path=path,
                                   value=fields[key].decode("latin-1")) from None
                if dims[key] < 1:
                    raise MapError(f"header {key.decode()} must be positive", path=path,
                                   value=dims[key])
            h, w = dims[b"height"], dims[b"width"]
            if h * w > MAX_CELLS:
                raise MapError(f"header says {h} x {w} = {h * w} cells, more than the "
                               f"{MAX_CELLS} a map may have", path=path)
            body_bytes = size - offset
            if body_bytes < h * w:
                raise MapError(f"header says {h} rows of {w} cells but the file holds only "
                               f"{max(body_bytes, 0)} bytes of map", path=path)
            if body_bytes > (h * (w + 2) + 4096) * 2:
                raise MapError(f"file is far larger than its {h} x {w} header says",
                               path=path)
            fh.seek(offset)
            body = fh.read()
    except FileNotFoundError:
        raise MapError("map file not found", path=path) from None
    except IsADirectoryError:
        raise MapError("map file is a directory", path=path) from None
    except OSError as exc:
        raise MapError(f"cannot read map file: {exc.strerror or exc}", path=path) from None
    rows = body.replace(b"\r\n", b"\n").replace(b"\r", b"\n").split(b"\n")
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != h:
        raise MapError(f"header says height {h} but the map has {len(rows)} rows", path=path)
    for i, row in enumerate(rows):
        if len(row) != w:
            raise MapError(f"row {i} has {len(row)} cells, header says width {w}", path=path,
                           line=header_end_line + 1 + i)
    chars = np.frombuffer(b"".join(rows), dtype=np.uint8).reshape(h, w)
    passable = np.isin(chars, np.frombuffer(PASSABLE, dtype=np.uint8))
    state = np.where(passable, FREE, OCCUPIED).astype(np.uint8)
    return OccupancyGrid(state, unknown_is_free=unknown_is_free, source=str(path))


# -- dispatch --------------------------------------------------------------------------

def map_kind(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        return "ros"
    if suffix == ".map":
        return "movingai"
    return "image"


def load_map(path: str | os.PathLike, options: OccupancyOptions | None = None, *,
             overrides: dict[str, Any] | None = None, resolution: float | None = None,
             origin=(0.0, 0.0, 0.0)) -> LoadedMap:
    """Read a map in any supported format.

    ``options`` is how pixels are classified for a plain image; for a ROS YAML
    the YAML's own values apply, with ``overrides`` (explicit scenario
    ``occupancy:`` keys) on top.  ``unknown_is_free`` comes from ``options``
    or ``overrides``.  A map without a single free cell is refused.
    """
    path = Path(path)
    options = options or OccupancyOptions()
    overrides = dict(overrides or {})
    kind = map_kind(path)
    if kind == "ros":
        loaded = _load_ros(path, {**overrides})
        if "unknown_is_free" not in overrides and options.unknown_is_free:
            grid = replace(loaded.grid, unknown_is_free=True)
            loaded = replace(loaded, grid=grid)
    elif kind == "movingai":
        grid = _load_movingai(path, options.unknown_is_free)
        loaded = LoadedMap(grid=grid, path=path, kind="movingai", options=options)
    else:
        opts = replace(options, **overrides)
        grid = _load_image(path, opts, resolution=resolution, origin=origin)
        loaded = LoadedMap(grid=grid, path=path, kind="image", image_path=path, options=opts)
    if not loaded.grid.free.any():
        raise MapError("map has no free cell: nothing to plan in (check negate, the "
                       "thresholds and occupancy.unknown)", path=path)
    return loaded
