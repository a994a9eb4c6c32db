"""Map readers: images (Pillow), ROS map_server YAML, MovingAI ``.map``.

Each reader gives a map the meaning its own tools give it; where ROS 1
``map_server`` (``image_loader.cpp``) and Nav2 ``nav2_map_server``
(``map_io.cpp``, ``loadMapFromFile``) disagree, or where both do something we
deliberately do not copy, this docstring says which way we go.

Images (PNG, PGM, anything Pillow reads; every Pillow mode)
    Per pixel, ``avg`` is the mean of its colour channels (``R, G, B``; a grey
    pixel is its own mean) and ``top`` the channel maximum: 255, or 65535 for
    16-bit images (``I;16*``, and ``I``, which Pillow uses for 16-bit PNG/PGM).
    The occupancy is ``p = (top - avg) / top`` -- ``p = (255 - L) / 255`` for an
    8-bit grey image, exactly ROS 1's expression -- or ``p = avg / top`` with
    ``negate``.  Float images (``F``) hold the shade itself, ``0`` black to
    ``1`` white (ImageMagick's convention for floating-point samples); values
    outside ``[0, 1]`` are refused rather than guessed at.  Palettes (``P``,
    ``1``) are resolved to their colours first.  A PGM/PPM whose ``maxval``
    is not 255 is read as ``v / maxval`` (ImageMagick, hence Nav2), not as
    Pillow's 8-bit rescaling of it.

    ``mode: trinary`` (the default): ``p > occupied_thresh`` is occupied, else
    ``p < free_thresh`` is free, else unknown.  ``mode: scale``: the same, but
    an in-between value is a traversable cost, which we read as free -- what
    Nav2's costmap does with it by default (``trinary_costmap: true``: below
    lethal is free).  ``mode: raw``: ``value = round(avg * 255 / top)`` is the
    occupancy in percent, as in Nav2; ``value > 100`` is unknown and the
    thresholds apply to ``value / 100``; ``negate`` does not apply (Nav2).

    Transparency: a pixel that is not fully opaque (alpha < max, a
    ``tRNS``-keyed colour, a transparent palette entry) is *unknown*, in every
    mode -- Nav2's rule for ``scale``.  Alpha never enters the mean.  ROS 1
    and Nav2 average the alpha channel in with the colours in ``trinary``
    mode ("to preserve existing behavior"), so that there even a fully opaque
    dark-grey RGBA pixel ``(80, 80, 80, 255)`` reads unknown where the same
    RGB pixel reads occupied; we do not copy that.

    Unknown cells are obstacles unless ``unknown_is_free`` (scenario
    ``occupancy.unknown: free``).
ROS YAML
    ``image`` (relative to the YAML unless absolute), ``resolution`` (> 0),
    ``origin [x, y, yaw]`` (the world pose of the lower-left corner of the
    lower-left pixel), ``negate`` (0/1), ``occupied_thresh``, ``free_thresh``
    (in ``[0, 1]``, ``free_thresh <= occupied_thresh``) and ``mode``
    (``trinary`` if absent).  Row 0 of the image is the top of the map (the
    largest world y): a cell ``(col, row)`` has its centre at ``origin +
    R(yaw) ((col + 0.5) res, (H - 1 - row + 0.5) res)`` (see
    :class:`fluidplan.core.grid.Frame`).  Scalars are read as yaml-cpp reads
    them, so ``resolution: 5e-2`` (a string to YAML 1.1) is a number.
    ``negate`` and the thresholds default to map_server's command-line
    defaults (0, 0.65, 0.196) where ROS would refuse the file; other keys
    are ignored, as ROS ignores them.
MovingAI
    ``type``/``height``/``width``/``map`` header, then ``height`` rows of
    ``width`` characters; ``.``, ``G`` and ``S`` are passable, every other
    character is blocked.  LF, CRLF or CR line endings.  The header is
    checked against the file size before anything is allocated, and the body
    against the header (row count, every row's width, text only).

Every failure is a :class:`~fluidplan.errors.MapError` naming the file (and
the line or key where one applies).
"""

from __future__ import annotations

import math
import os
import re
import threading
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..core.grid import FREE, OCCUPIED, UNKNOWN, OccupancyGrid
from ..errors import MapError
from ..system import available_memory
from .files import GiB, MiB, open_input
from .numbers import parse_number
from .yaml_lines import load_yaml

__all__ = ["OccupancyOptions", "LoadedMap", "load_map", "classify_shade", "MAX_CELLS",
           "MAP_MODES", "map_kind"]

#: The largest map we agree to read (cells), whatever its format.  Checked from
#: the header (image size, MovingAI ``height``/``width``) before any pixel is
#: decoded.  Whether a solve of it fits in memory is checked later, per job.
MAX_CELLS = 1 << 30
MAP_MODES = ("trinary", "scale", "raw")
ROS_KEYS = ("image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode")
PASSABLE = b".GS"
#: The bytes a MovingAI map row may hold: printable ASCII and tab (no binary data).
_TEXT_BYTES = frozenset(range(0x20, 0x7F)) | {0x09}
_PIL_LOCK = threading.Lock()
#: The largest map image file read (a compressed 2^30-pixel map is far smaller).
MAX_IMAGE_BYTES = 4 * GiB
#: The largest ROS map YAML read (it has seven keys).
MAX_ROS_YAML_BYTES = MiB
_EXIF_ORIENTATION = 0x0112
_EOL = re.compile(rb"\r\n|\r|\n")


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
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v)
                                           and 0.0 <= v <= 1.0):
                raise error("must be a number between 0 and 1", key, v)
        if self.free_thresh > self.occupied_thresh:
            raise error(f"free_thresh must not exceed occupied_thresh "
                        f"({self.occupied_thresh})", "free_thresh", self.free_thresh)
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


# -- classification -----------------------------------------------------------------

def _classify(occ: np.ndarray, raw: np.ndarray | None, options: OccupancyOptions) -> np.ndarray:
    """Occupancy ``p`` (or, in raw mode, the percent value) -> cell states."""
    if options.mode == "raw":
        assert raw is not None
        known = raw <= 100
        p = raw / 100.0
        occupied = known & (p > options.occupied_thresh)
        free = known & ~occupied & (p < options.free_thresh)
    else:
        occupied = occ > options.occupied_thresh
        if options.mode == "scale":
            free = ~occupied  # in-between is a traversable cost, not "unknown"
        else:
            free = ~occupied & (occ < options.free_thresh)
    state = np.full(occ.shape, UNKNOWN, dtype=np.uint8)
    state[occupied] = OCCUPIED
    state[free] = FREE
    return state


def _raw_percent(avg: np.ndarray, top: float) -> np.ndarray:
    # Nav2: std::round(shade * 255) with shade = avg / top; round half away from zero.
    return np.floor(avg * (255.0 / top) + 0.5)


def classify_shade(shade: np.ndarray, opaque: np.ndarray | None,
                   options: OccupancyOptions) -> np.ndarray:
    """Shade in [0, 1] (1 = white) -> cell states, with map_server's rules.

    For float data.  Integer images go through an exact per-level table
    (``p = (top - avg) / top``) instead, so that a pixel exactly on a
    threshold is decided as ROS 1 decides it.
    """
    shade = np.asarray(shade, dtype=np.float64)
    occ = shade if options.negate else 1.0 - shade
    raw = _raw_percent(shade, 1.0) if options.mode == "raw" else None
    state = _classify(occ, raw, options)
    if opaque is not None:
        state[~np.asarray(opaque, dtype=bool)] = UNKNOWN
    return state


def _classify_levels(sums: np.ndarray, n: int, top: int, opaque: np.ndarray | None,
                     options: OccupancyOptions) -> np.ndarray:
    """Integer channel sums of ``n`` channels of maximum ``top`` -> cell states.

    Builds one table entry per possible sum with ROS 1's expressions
    (``avg = sum / n``; ``occ = (top - avg) / top``), then looks every pixel up:
    exact, and one byte per pixel of working memory.
    """
    levels = np.arange(n * top + 1, dtype=np.float64)
    avg = levels / n
    occ = avg / top if options.negate else (top - avg) / top
    raw = _raw_percent(avg, top) if options.mode == "raw" else None
    table = _classify(occ, raw, options)
    state = table[sums]
    if opaque is not None:
        state[~opaque] = UNKNOWN
    return state


# -- images ---------------------------------------------------------------------------

def _open_image(path: Path):
    """``(image, file)``: the image's header read and checked, its pixels not decoded yet.

    The caller closes both.  Only a regular file of at most :data:`MAX_IMAGE_BYTES`
    is opened (:mod:`fluidplan.io.files`).
    """
    from PIL import Image, UnidentifiedImageError

    fh = open_input(path, MapError, "map image", limit=MAX_IMAGE_BYTES)
    try:
        return _image_header(path, fh, Image, UnidentifiedImageError), fh
    except BaseException:
        fh.close()
        raise


def _image_header(path: Path, fh, Image, UnidentifiedImageError):
    if os.fstat(fh.fileno()).st_size == 0:
        raise MapError("map image is empty (0 bytes)", path=path)
    try:
        # MAX_CELLS is the size limit, not Pillow's 89 Mpx bomb guard (which raises
        # above 2 * MAX_IMAGE_PIXELS).  Pillow's warnings (bomb, corrupt EXIF or TIFF
        # tags) would be stray stderr lines: a file is read, or refused with a MapError.
        with _PIL_LOCK, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            saved = Image.MAX_IMAGE_PIXELS
            Image.MAX_IMAGE_PIXELS = MAX_CELLS
            try:
                img = Image.open(fh)
            finally:
                Image.MAX_IMAGE_PIXELS = saved
        w, h = img.size
    except UnidentifiedImageError:
        raise MapError("not an image Pillow can read (corrupt, or not an image format)",
                       path=path) from None
    except Image.DecompressionBombError:
        raise MapError(f"image header claims more than {MAX_CELLS} pixels, more than a "
                       "map may have", path=path) from None
    except OSError as exc:
        raise MapError(f"cannot read map image: {exc.strerror or exc}", path=path) from None
    except Exception as exc:  # a decoder's own exception on a corrupt header
        raise MapError(f"corrupt image header: {exc}", path=path) from None
    _one_upright_frame(img, path)
    if w < 1 or h < 1:
        img.close()
        raise MapError(f"image has no pixels ({w} x {h})", path=path)
    if w * h > MAX_CELLS:
        img.close()
        raise MapError(f"image is {w} x {h} = {w * h} cells, more than the {MAX_CELLS} "
                       "a map may have", path=path)
    # decoding needs the pixels plus our per-cell arrays (~8 B/cell at worst): refuse
    # from the header alone rather than decode into the kernel's OOM killer
    need = 8 * w * h
    avail = available_memory()
    if avail is not None and need > avail:
        img.close()
        raise MapError(f"image is {w} x {h}: reading it needs about {need / 2**30:.1f} GiB "
                       f"but only {avail / 2**30:.1f} GiB is available", path=path)
    return img


def _key_mask(a: np.ndarray, key) -> np.ndarray | None:
    """Opacity from a ``tRNS``-style colour key (``info['transparency']``)."""
    if key is None or isinstance(key, bytes):
        return None
    if a.ndim == 3:
        try:
            key = tuple(int(k) for k in key)
        except TypeError:
            return None
        return ~np.all(a[..., :len(key)] == np.asarray(key, dtype=a.dtype), axis=-1)
    return a != int(key)


def _pnm_maxval(img) -> int | None:
    """A PGM/PPM's ``maxval`` if it is not 255/65535 (read before decoding)."""
    if img.format != "PPM" or img.mode not in ("L", "I", "RGB"):
        return None
    try:
        args = img.tile[0][3]  # (codec, extents, offset, args); args = (rawmode, maxval)
        maxval = args[-1] if isinstance(args, tuple) else None
    except (IndexError, AttributeError, TypeError):
        return None
    if not isinstance(maxval, int) or maxval in (255, 65535) or not 0 < maxval < 65536:
        return None
    return maxval


def _unscale(a: np.ndarray, top: int, maxval: int | None) -> tuple[np.ndarray, int]:
    """Undo Pillow's ``round(v / maxval * top)`` for a PNM ``maxval`` below ``top``.

    Nav2 (ImageMagick) reads a PGM sample as ``v / maxval``; Pillow has already
    rescaled it to ``0..top``, which for ``maxval < top`` is exactly invertible.
    """
    if maxval is None or maxval > top:
        return a, top
    v = np.rint(a.astype(np.float64) * (maxval / top)).astype(np.uint16)
    return v, maxval


def _image_levels(img, path: Path, maxval: int | None = None):
    """``(sums, n, top, opaque)`` for integer images, or ``(shade, None, None, None)``.

    ``sums`` is the per-pixel sum of the ``n`` colour channels (each 0..top);
    ``opaque`` is ``None`` when every pixel is opaque.
    """
    mode = img.mode
    key = img.info.get("transparency")
    if mode in ("I;16", "I;16L", "I;16B", "I;16N", "I"):
        a = np.asarray(img)
        if mode == "I":
            # Pillow's mode for 16-bit PGM (and for 16-bit PNG in older Pillow), both
            # 0..65535.  Wider data is not a map image we can read without guessing.
            lo, hi = (int(a.min()), int(a.max())) if a.size else (0, 0)
            if lo < 0 or hi > 65535:
                raise MapError(f"32-bit integer image with values {lo}..{hi}; a map image "
                               "must be 8- or 16-bit (0..65535)", path=path)
        levels, top = _unscale(a, 65535, maxval)
        return levels.astype(np.uint16), 1, top, _key_mask(a, key)
    if mode == "F":
        a = np.asarray(img, dtype=np.float64)
        if not np.all(np.isfinite(a)):
            raise MapError("floating-point image holds NaN or infinite pixels", path=path)
        lo, hi = (float(a.min()), float(a.max())) if a.size else (0.0, 0.0)
        if lo < 0.0 or hi > 1.0:
            raise MapError(f"floating-point image values span {lo:g}..{hi:g}; a float map "
                           "must hold shades in [0, 1] (0 black, 1 white)", path=path)
        return a, None, None, None
    if mode == "L":
        a = np.asarray(img)
        levels, top = _unscale(a, 255, maxval)
        return levels, 1, top, _key_mask(a, key)
    if mode == "LA":
        a = np.asarray(img)
        return a[..., 0], 1, 255, a[..., 1] == 255
    # Everything else (1, P, PA, RGB, RGBA, RGBX, CMYK, YCbCr, La, RGBa, ...): let
    # Pillow resolve palettes and colour spaces to RGB(A), colour keys to alpha.
    has_alpha = "A" in mode or "a" in mode or key is not None
    try:
        rgba = np.asarray(img.convert("RGBA" if has_alpha else "RGB"))
    except ValueError as exc:
        raise MapError(f"image mode {mode!r} cannot be read as a map ({exc})",
                       path=path) from None
    channels, top = _unscale(rgba[..., :3], 255, maxval)
    sums = channels.sum(axis=2, dtype=np.uint16)
    opaque = rgba[..., 3] == 255 if has_alpha else None
    return sums, 3, top, opaque


def _one_upright_frame(img, path: Path) -> None:
    """Refuse what a viewer and map_server would read differently: several frames (an
    animation, a multi-page TIFF), or an EXIF orientation that turns or flips the pixels
    (viewers apply it, map_server and Nav2 do not)."""
    frames = getattr(img, "n_frames", 1)
    if isinstance(frames, int) and frames > 1:
        img.close()
        raise MapError(f"image holds {frames} frames (an animation or a multi-page file); "
                       "a map is a single image", path=path)
    try:
        orientation = img.getexif().get(_EXIF_ORIENTATION)
    except Exception:      # an unreadable EXIF block: nothing that turns the image
        orientation = None
    if orientation not in (None, 1):
        img.close()
        raise MapError(f"image has EXIF orientation {orientation!r} (turned or flipped): "
                       "viewers show it turned, map_server reads the pixels as stored; save "
                       "the pixels upright without the tag", path=path)


def _load_image(path: Path, options: OccupancyOptions, resolution=None,
                origin=(0.0, 0.0, 0.0)) -> OccupancyGrid:
    img, fh = _open_image(path)
    try:
        with fh, img, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            maxval = _pnm_maxval(img)
            img.load()
            sums, n, top, opaque = _image_levels(img, path, maxval)
    except MapError:
        raise
    except MemoryError:
        raise MapError(f"not enough memory to decode this {img.size[0]} x {img.size[1]} "
                       "image", path=path) from None
    except Exception as exc:  # truncated data, bad CRC, decoder errors of every kind
        raise MapError(f"corrupt or truncated image: {exc}", path=path) from None
    if n is None:
        state = classify_shade(sums, None, options)
    else:
        if opaque is not None and opaque.all():
            opaque = None
        state = _classify_levels(sums, n, top, opaque, options)
    return OccupancyGrid(state, unknown_is_free=options.unknown_is_free,
                         resolution=resolution, origin=origin, source=str(path))


# -- ROS map_server YAML -----------------------------------------------------------------

def _number(doc, key, value, *, positive=False):
    """A number as yaml-cpp's ``as<double>()`` reads it: ``5e-2`` and ``"0.05"`` count.

    ``key`` is the key path in the YAML (a name or a tuple like ``("origin", 1)``).
    """
    keypath = key if isinstance(key, tuple) else (key,)
    v = value
    if isinstance(v, str):
        try:
            v = parse_number(v)
        except ValueError:
            raise doc.error(MapError, "must be a number", keypath, value=value) from None
    elif isinstance(v, bool) or not isinstance(v, (int, float)):
        raise doc.error(MapError, "must be a number", keypath, value=value)
    try:
        v = float(v)
    except OverflowError:
        v = math.inf
    if not math.isfinite(v):
        raise doc.error(MapError, "must be a finite number", keypath, value=value)
    if positive and v <= 0:
        raise doc.error(MapError, "must be positive", keypath, value=value)
    return v


def _negate(doc, value) -> bool:
    if isinstance(value, str) and value.strip().lower() in ("0", "1", "true", "false"):
        return value.strip().lower() in ("1", "true")
    if isinstance(value, bool) or (isinstance(value, (int, float)) and value in (0, 1)):
        return bool(value)
    raise doc.error(MapError, "must be 0 or 1", ("negate",), value=value)


def _load_ros(path: Path, overrides: dict[str, Any]) -> LoadedMap:
    doc = load_yaml(path, MapError, "ROS map YAML", limit=MAX_ROS_YAML_BYTES)
    data = doc.data
    if not isinstance(data, dict):
        raise doc.error(MapError, "a ROS map YAML must be a mapping of keys (image, "
                        "resolution, origin, ...)")
    for key in ("image", "resolution", "origin"):
        if key not in data:
            raise doc.error(MapError, f"missing required key {key!r}")
    image = data["image"]
    if not isinstance(image, str) or not image.strip() or "\0" in image:
        raise doc.error(MapError, "must be the image file name", ("image",), value=image)
    resolution = _number(doc, "resolution", data["resolution"], positive=True)
    if not 1e-9 <= resolution <= 1e9:
        raise doc.error(MapError, "must lie between 1e-9 and 1e9 metres per cell",
                        ("resolution",), value=resolution)
    origin = data["origin"]
    if not (isinstance(origin, list) and len(origin) == 3):
        raise doc.error(MapError, "must be a list of three numbers [x, y, yaw]", ("origin",),
                        value=origin)
    origin = tuple(_number(doc, ("origin", i), v) for i, v in enumerate(origin))
    mode = data.get("mode", "trinary")
    if mode not in MAP_MODES:
        raise doc.error(MapError, f"must be one of {', '.join(MAP_MODES)}", ("mode",),
                        value=mode)
    opts = OccupancyOptions(
        negate=_negate(doc, data.get("negate", 0)),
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
    if not os.path.exists(image_path):     # never raises (a name too long is "missing")
        raise doc.error(MapError, f"image file {str(image_path)!r} does not exist", ("image",))
    try:
        grid = _load_image(image_path, opts, resolution=resolution, origin=origin)
    except MapError as exc:
        line = doc.line(("image",))
        raise MapError(f"{exc.message} (the image of {path}:{line})",
                       path=image_path) from None
    grid = replace(grid, source=str(path))
    return LoadedMap(grid=grid, path=path, kind="ros", image_path=image_path, options=opts)


# -- MovingAI --------------------------------------------------------------------------

def _movingai_header(path: Path, fh, size: int) -> tuple[int, int, int, int]:
    """``(height, width, body offset, line of 'map')``; nothing but 4 KiB read yet."""
    head = fh.read(4096)
    if b"\0" in head:
        raise MapError("not a MovingAI map: the file holds binary data", path=path)
    # Lines end in LF, CRLF or CR; keep each line's end offset in the file.
    lines: list[tuple[bytes, int]] = []
    start = 0
    for m in _EOL.finditer(head):
        if m.end() == len(head) < size and m.group() == b"\r":
            break  # may be the first half of a CRLF cut by the read
        lines.append((head[start:m.start()], m.end()))
        start = m.end()
    if start < len(head) and len(head) == size:
        lines.append((head[start:], len(head)))  # a last line without its newline
    fields: dict[bytes, bytes] = {}
    for n, (raw, end) in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            continue
        if line.lower() == b"map":
            offset = end
            break
        parts = line.split()
        if len(parts) != 2 or not all(b < 0x80 for b in line):
            shown = line[:40].decode("latin-1")
            raise MapError(f"not a MovingAI map header line (expected 'type octile', "
                           f"'height H', 'width W' or 'map'): {shown!r}", path=path, line=n)
        fields[parts[0].lower()] = parts[1]
    else:
        raise MapError("no 'map' line ends the MovingAI header", path=path)
    dims = {}
    for key in (b"height", b"width"):
        name = key.decode()
        if key not in fields:
            raise MapError(f"MovingAI header has no {name!r} line", path=path)
        try:
            dims[key] = int(fields[key])
        except ValueError:
            raise MapError(f"header {name} is not an integer", path=path,
                           value=fields[key].decode("latin-1")) from None
        if dims[key] < 1:
            raise MapError(f"header {name} must be positive", path=path, value=dims[key])
    return dims[b"height"], dims[b"width"], offset, n


def _load_movingai(path: Path, unknown_is_free: bool = False) -> OccupancyGrid:
    try:
        with open_input(path, MapError, "map file") as fh:
            size = os.fstat(fh.fileno()).st_size
            if size == 0:
                raise MapError("map file is empty (0 bytes)", path=path)
            h, w, offset, map_line = _movingai_header(path, fh, size)
            body_bytes = size - offset
            # Every row needs w characters: refuse before reading or allocating anything.
            if body_bytes < h * w:
                raise MapError(f"header says {h} rows of {w} cells ({h * w} bytes) but the "
                               f"file holds only {body_bytes} bytes of map after its header",
                               path=path)
            if h * w > MAX_CELLS:
                raise MapError(f"header says {h} x {w} = {h * w} cells, more than the "
                               f"{MAX_CELLS} a map may have", path=path)
            if body_bytes > h * (w + 2) + 4096:
                raise MapError(f"file holds {body_bytes} bytes of map, far more than its "
                               f"{h} x {w} header says", path=path)
            fh.seek(offset)
            body = fh.read(body_bytes)       # no more than fstat said, if the file grows
    except FileNotFoundError:
        raise MapError("map file not found", path=path) from None
    except IsADirectoryError:
        raise MapError("map file is a directory, not a file", path=path) from None
    except OSError as exc:
        raise MapError(f"cannot read map file: {exc.strerror or exc}", path=path) from None
    rows = body.replace(b"\r\n", b"\n").replace(b"\r", b"\n").split(b"\n")
    while rows and not rows[-1].strip():
        rows.pop()
    for i, row in enumerate(rows[:h]):
        line = map_line + 1 + i
        if len(row) != w:
            raise MapError(f"map row {i} has {len(row)} cells, the header says width {w}",
                           path=path, line=line)
        bad = set(row) - _TEXT_BYTES
        if bad:
            col = min(row.index(b) for b in bad)
            raise MapError(f"map row {i} holds the non-text byte 0x{row[col]:02x} at column "
                           f"{col}", path=path, line=line)
    if len(rows) != h:
        raise MapError(f"header says height {h} but the map has {len(rows)} rows", path=path,
                       line=map_line + 1 + min(len(rows), h))
    chars = np.frombuffer(b"".join(rows), dtype=np.uint8).reshape(h, w)
    passable = np.isin(chars, np.frombuffer(PASSABLE, dtype=np.uint8))
    state = np.where(passable, FREE, OCCUPIED).astype(np.uint8)
    return OccupancyGrid(state, unknown_is_free=unknown_is_free, source=str(path))


# -- dispatch --------------------------------------------------------------------------

def map_kind(path: Path) -> str:
    """``"ros"`` (``.yaml``/``.yml``), ``"movingai"`` (``.map``) or ``"image"``."""
    suffix = Path(path).suffix.lower()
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
    or ``overrides``.  A map without a single free cell is refused.  Every
    failure is a :class:`MapError`.
    """
    path = Path(path)
    options = options or OccupancyOptions()
    overrides = dict(overrides or {})
    kind = map_kind(path)
    try:
        if kind == "ros":
            loaded = _load_ros(path, {**overrides})
            if "unknown_is_free" not in overrides and options.unknown_is_free:
                grid = replace(loaded.grid, unknown_is_free=True)
                loaded = replace(loaded, grid=grid)
        elif kind == "movingai":
            unknown_is_free = overrides.get("unknown_is_free", options.unknown_is_free)
            grid = _load_movingai(path, unknown_is_free)
            loaded = LoadedMap(grid=grid, path=path, kind="movingai", options=options)
        else:
            opts = replace(options, **overrides)
            opts.validate(lambda message, key, value: MapError(
                message, key=f"occupancy.{key}", value=value))
            grid = _load_image(path, opts, resolution=resolution, origin=origin)
            loaded = LoadedMap(grid=grid, path=path, kind="image", image_path=path,
                               options=opts)
    except MemoryError:
        raise MapError("not enough memory to load this map", path=path) from None
    if not loaded.grid.free.any():
        raise MapError("map has no free cell: nothing to plan in (check negate, the "
                       "thresholds and occupancy.unknown)", path=path)
    return loaded
