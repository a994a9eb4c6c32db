"""Colours of the overlay: the viridis colour map, the fixed colours, and phi's colour scale.

:func:`colormap` turns colour positions in [0, 1] into a perceptually uniform,
colour-blind-safe, viridis-like RGB (dark at the sink, bright far from it: the
seed's Fig. 2 shading).  :func:`color_scale` picks the monotone map from phi
to colour positions (linear, log or rank); a monotone scale keeps level sets,
so contours of the positions are equipotentials on any scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["LUT", "FREE_RGB", "OCCUPIED_RGB", "UNKNOWN_RGB", "UNSOLVED_RGB", "HALO_RGB",
           "PALETTE", "SCALES", "ColorScale", "colormap", "color_scale", "path_color"]

#: Colour scales of the potential layer.
SCALES = ("auto", "linear", "log", "rank")

#: Nine evenly spaced stops of matplotlib's viridis (perceptually uniform, colour-blind
#: safe, monotone in lightness); interpolated to 256 entries below.
_VIRIDIS_STOPS = np.array([
    (0x44, 0x01, 0x54), (0x47, 0x2D, 0x7B), (0x3B, 0x52, 0x8B), (0x2C, 0x72, 0x8E),
    (0x21, 0x91, 0x8C), (0x28, 0xAE, 0x80), (0x5E, 0xC9, 0x62), (0xAD, 0xDC, 0x30),
    (0xFD, 0xE7, 0x25)], dtype=np.float64)
_LUT = np.stack([np.interp(np.linspace(0, 1, 256), np.linspace(0, 1, len(_VIRIDIS_STOPS)),
                           _VIRIDIS_STOPS[:, k]) for k in range(3)], axis=1)
LUT = np.rint(_LUT).astype(np.uint8)
LUT.setflags(write=False)

FREE_RGB = (255, 255, 255)
OCCUPIED_RGB = (46, 46, 52)
UNKNOWN_RGB = (158, 158, 170)
#: Free cells of the map where a robot of the potential's radius does not fit.
INFLATED_RGB = (206, 206, 216)
#: The map-layer state of those cells (0 free, 1 occupied, 2 unknown as the grid's).
INFLATED = 3
#: Unsolved free cells: diagonal stripes of these two colours.
UNSOLVED_RGB = ((250, 228, 228), (222, 120, 120))
HALO_RGB = (25, 25, 25)
#: Path colours: saturated, none of them pale (a thin path at 1-2 pixels per cell is
#: drawn without its dark halo and must still show on white), none in viridis's
#: yellow-green; each is drawn over a dark halo from 3 pixels per cell up.
PALETTE = ((255, 40, 40), (255, 140, 0), (225, 0, 225), (0, 150, 255), (255, 90, 170),
           (150, 0, 0), (175, 95, 0), (140, 60, 255), (205, 0, 85), (0, 90, 200))


def colormap(t: np.ndarray) -> np.ndarray:
    """``t`` in [0, 1] (NaN drawn as 0) -> ``uint8`` RGB of shape ``t.shape + (3,)``."""
    t = np.asarray(t)
    t = np.nan_to_num(t.astype(np.float32, copy=False), nan=0.0)
    idx = (np.clip(t, 0.0, 1.0) * np.float32(255) + np.float32(0.5)).astype(np.uint8)
    return LUT[idx]


def path_color(trace, i: int) -> tuple[int, int, int]:
    """The colour of the ``i``-th path: its own ``color`` if it has one, else the palette's."""
    c = getattr(trace, "color", None)
    return tuple(int(v) for v in c) if c is not None else PALETTE[i % len(PALETTE)]


# -- the colour scale -------------------------------------------------------------------

@dataclass(frozen=True, eq=False)
class ColorScale:
    """A monotone map from phi to [0, 1]: ``linear``, ``log`` or ``rank``.

    ``log`` is ``log1p((phi - lo) / eps) / log1p((hi - lo) / eps)``: it spreads
    the low values (near the sink, where the distributed model's phi changes
    by orders of magnitude) and keeps the order.  ``rank`` is the empirical
    distribution of phi over the solved cells (histogram equalisation): every
    colour covers the same area.
    """

    kind: str
    lo: float
    hi: float
    eps: float = 1.0
    values: np.ndarray | None = None  # sorted phi (rank scale only)

    def __call__(self, phi) -> np.ndarray:
        phi = np.asarray(phi, dtype=np.float64)
        span = self.hi - self.lo
        if span <= 0:
            return np.where(np.isfinite(phi), 0.5, np.nan)
        if self.kind == "linear":
            t = (phi - self.lo) / span
        elif self.kind == "log":
            d = np.maximum(phi - self.lo, 0.0)
            t = np.log1p(d / self.eps) / math.log1p(span / self.eps)
        else:
            v = self.values
            flat = np.nan_to_num(phi.ravel(), nan=self.lo)
            # mid-rank of each value (ties share one colour); sorted queries search fast
            order = np.argsort(flat, kind="stable")
            q = flat[order]
            mid = (np.searchsorted(v, q, side="left")
                   + np.searchsorted(v, q, side="right")) / (2.0 * v.size)
            t = np.empty(flat.size)
            t[order] = mid
            t = t.reshape(phi.shape)
            t0 = (np.searchsorted(v, v[0], "right")) / (2.0 * v.size)
            t1 = (v.size + np.searchsorted(v, v[-1], "left")) / (2.0 * v.size)
            t = (t - t0) / max(t1 - t0, 1e-300)
            t = np.where(np.isfinite(phi), t, np.nan)
        return np.clip(t, 0.0, 1.0)

    def inverse(self, t) -> np.ndarray:
        """The phi of colour position ``t`` (for colour-bar labels)."""
        t = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0)
        span = self.hi - self.lo
        if self.kind == "linear" or span <= 0:
            return self.lo + t * span
        if self.kind == "log":
            return self.lo + self.eps * np.expm1(t * math.log1p(span / self.eps))
        return np.quantile(self.values, t)

    @property
    def label(self) -> str:
        return "phi" if self.kind == "linear" else f"phi ({self.kind} scale)"


def _spread(t: np.ndarray) -> float:
    """How much of the colour range the middle 80% of the cells use."""
    q10, q90 = np.quantile(t, [0.1, 0.9])
    return float(q90 - q10)


def _entropy_bits(t: np.ndarray) -> float:
    """Entropy of the 256-colour histogram of ``t`` (8 bits: every colour equally used)."""
    hist = np.bincount(np.clip(np.rint(t * 255), 0, 255).astype(np.intp), minlength=256)
    p = hist[hist > 0] / t.size
    return float(-(p * np.log2(p)).sum())


def _readable(t: np.ndarray) -> bool:
    return _spread(t) >= 0.45 and _entropy_bits(t) >= 5.0


def color_scale(values: np.ndarray, kind: str = "auto") -> ColorScale:
    """The colour scale for the solved values ``values`` of phi.

    ``auto`` takes the first of linear, log and rank under which the middle
    80% of the cells span at least 45% of the colours and the cells use at
    least 32 colours' worth (5 bits of histogram entropy): a linear scale
    where it shows the whole map, log when a few cells (next to the sink or
    a point source) hold most of phi's range, rank when neither does.
    """
    if kind not in SCALES:
        raise InputError(f"must be one of {', '.join(SCALES)}", key="color_scale", value=kind)
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size == 0:
        return ColorScale("linear", 0.0, 1.0)
    lo, hi = float(v.min()), float(v.max())
    span = hi - lo
    if span <= 0 or not math.isfinite(span):
        return ColorScale("linear", lo, hi)
    d = v - lo
    pos = d[d > 0]
    eps = max(float(np.quantile(pos, 0.01)) if pos.size else span, span * 1e-9)
    lin = ColorScale("linear", lo, hi)
    log = ColorScale("log", lo, hi, eps=eps)
    if kind == "linear":
        return lin
    if kind == "log":
        return log
    rank = ColorScale("rank", lo, hi, values=np.sort(v))
    if kind == "rank":
        return rank
    # subsample (deterministically) to keep the choice cheap on huge maps
    sample = v[:: max(1, v.size // 200_000)]
    if _readable(lin(sample)):
        return lin
    if _readable(log(sample)):
        return log
    return rank

