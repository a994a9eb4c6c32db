"""Vectorised CSV formatting of numeric columns (no Python loop per row).

Writing a million rows through ``csv.writer`` or f-strings takes seconds; the
batch planner produces that many poses in well under one.  Columns here are
formatted as fixed-point decimals with numpy integer arithmetic into one byte
matrix, and the padding is squeezed out in a single pass.  Output is plain,
locale-free ASCII: ``-12.3400`` style, ``nan`` for missing values.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor

import numpy as np

__all__ = ["fixed_column", "fixed_columns", "text_column", "join_columns", "MAX_ABS",
           "workers"]

#: Values are formatted exactly up to this magnitude (int64 fixed point).
MAX_ABS = 1e15
_NAN = np.frombuffer(b"nan", dtype=np.uint8)
_TENS = (np.arange(100) // 10 + 48).astype(np.uint8)
_ONES = (np.arange(100) % 10 + 48).astype(np.uint8)


def fixed_column(values, decimals: int) -> np.ndarray:
    """Format floats with ``decimals`` digits after the point; returns an ``(n, w)`` byte matrix.

    Unused cells hold 0 and are dropped by :func:`join_columns`.  Trailing
    zeros are kept (fixed width per value), so the same value always prints the
    same way -- outputs are byte-identical across runs.  Rounding is of
    ``value * 10**decimals`` in float64, so in rare near-halfway cases the last
    digit may differ by one from Python's correctly rounded ``format``.
    """
    v = np.asarray(values, dtype=np.float64)
    n = v.size
    bad = ~np.isfinite(v) | (np.abs(v) >= MAX_ABS / 10.0 ** decimals)
    scale = 10 ** decimals
    a = np.rint(np.abs(np.where(bad, 0.0, v)) * scale)
    # int32 division is about twice as fast as int64; use it when the values fit
    small = scale < 2**31 - 1 and (a.size == 0 or a.max() < 2**31 - 1)
    a = a.astype(np.int32 if small else np.int64)
    neg = (v < 0) & (a > 0) & ~bad
    ip, fp = np.divmod(a, scale)
    nint = max(1, int(np.floor(np.log10(max(int(ip.max(initial=0)), 1)))) + 1)
    width = max(3, 1 + nint + (1 + decimals if decimals else 0))    # room for "nan"
    # built transposed, so every digit position is one contiguous write; digits come
    # two at a time from a 100-entry table, halving the divisions
    out = np.zeros((width, n), dtype=np.uint8)
    pos = width - 1
    k = decimals
    while k >= 2:
        fp, two = np.divmod(fp, 100)
        out[pos] = _ONES[two]
        out[pos - 1] = _TENS[two]
        pos -= 2
        k -= 2
    if k:
        fp, dig = np.divmod(fp, 10)
        out[pos] = dig + 48
        pos -= 1
    if decimals:
        out[pos] = ord(".")
        pos -= 1
    digits_used = np.ones(n, dtype=np.int64)
    ip, dig = np.divmod(ip, 10)
    out[pos] = dig + 48
    pos -= 1
    for _ in range(1, nint):
        present = ip > 0
        ip, dig = np.divmod(ip, 10)
        out[pos] = np.where(present, dig + 48, 0)
        digits_used += present
        pos -= 1
    # the sign goes just left of the first digit
    rows = np.flatnonzero(neg)
    sign_row = width - 1 - (1 + decimals if decimals else 0) - digits_used[rows]
    out[sign_row, rows] = ord("-")
    out = out.T
    if bad.any():
        out[bad] = 0
        out[np.ix_(np.flatnonzero(bad), np.arange(width - 3, width))] = _NAN
    return out


def workers() -> int:
    """Threads for formatting: the usable CPUs, at most 4 (numpy releases the GIL)."""
    try:
        n = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        n = os.cpu_count() or 1
    return max(1, min(4, n))


def fixed_columns(specs: list[tuple[np.ndarray, int]]) -> list[np.ndarray]:
    """:func:`fixed_column` of every ``(values, decimals)``, in parallel threads."""
    n = workers()
    if n == 1 or len(specs) == 1 or sum(np.size(v) for v, _ in specs) < 200_000:
        return [fixed_column(v, d) for v, d in specs]
    with ThreadPoolExecutor(n) as pool:
        return list(pool.map(lambda spec: fixed_column(*spec), specs))


def text_column(labels: list[str], counts) -> np.ndarray:
    """One text label per group, repeated ``counts[i]`` times; ``(sum(counts), w)`` bytes."""
    enc = [s.encode("utf-8") for s in labels]
    width = max((len(e) for e in enc), default=1) or 1
    table = np.zeros((len(enc), width), dtype=np.uint8)
    for i, e in enumerate(enc):
        table[i, :len(e)] = np.frombuffer(e, dtype=np.uint8)
    return np.repeat(table, np.asarray(counts, dtype=np.int64), axis=0)


def join_columns(columns: list[np.ndarray], chunk: int = 1 << 15) -> bytes:
    """Rows of the byte matrices joined by commas, one line per row.

    Works through the rows in cache-sized chunks (one big matrix would cost
    more in page faults than the formatting itself), the chunks spread over
    :func:`workers` threads.
    """
    n = columns[0].shape[0]
    widths = [c.shape[1] for c in columns]
    total = sum(widths) + len(columns)
    seps = np.cumsum([w + 1 for w in widths]) - 1

    def rows(lo: int) -> bytes:
        hi = min(lo + chunk, n)
        b = np.empty((hi - lo, total), dtype=np.uint8)
        b[:, seps[:-1]] = ord(",")
        b[:, seps[-1]] = ord("\n")
        off = 0
        for c, w in zip(columns, widths, strict=True):
            b[:, off:off + w] = c[lo:hi]
            off += w + 1
        flat = b.ravel()
        return flat[flat != 0].tobytes()

    starts = range(0, n, chunk)
    k = workers()
    if k == 1 or n < 4 * chunk:
        return b"".join(rows(lo) for lo in starts)
    with ThreadPoolExecutor(k) as pool:                 # chunks come back in order
        return b"".join(pool.map(rows, starts))
