"""The vectorised CSV formatter against Python's own ``format``."""

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidplan.io._csvfmt import MAX_ABS, fixed_column, join_columns, text_column


def _rows(matrix):
    return join_columns([matrix]).decode("ascii").splitlines()


def _check(values, decimals):
    got = _rows(fixed_column(values, decimals))
    assert len(got) == len(values)
    scale = 10.0 ** decimals
    for v, g in zip(values, got, strict=True):
        if not math.isfinite(v) or abs(v) >= MAX_ABS / scale:
            assert g == "nan"
            continue
        want = f"{v:.{decimals}f}"
        if want.startswith("-") and float(want) == 0.0:
            want = want[1:]                       # no "-0.000"
        if g != want:                             # near-halfway: last digit may differ by one
            assert abs(float(g) - float(want)) <= 1.0001 / scale, (v, g, want)
            assert len(g.split(".")[-1]) == len(want.split(".")[-1])


finite = st.floats(allow_nan=False, allow_infinity=False, min_value=-1e16, max_value=1e16)


@settings(max_examples=300, deadline=None)
@given(st.lists(st.one_of(finite, st.sampled_from([0.0, -0.0, math.nan, math.inf, -math.inf,
                                                   0.5, -0.5, 9.9999, 1e-300])),
                min_size=1, max_size=30),
       st.integers(0, 15))
def test_fixed_column_matches_format(values, decimals):
    _check(values, decimals)


def test_every_precision_the_paths_csv_uses():
    # phi is printed with up to 15 decimals: the fixed-point scale 10**15 needs int64
    for decimals in range(16):
        _check([0.0, 1.0, -1.0, 0.123456789012345, 3.0e-7, -42.5], decimals)


def test_large_values_and_wide_integers():
    _check([2.0**31, -(2.0**31) - 7, 123456789012.0, 1e14 - 1], 0)
    _check([2.0**31 / 1000, 99999.9999], 4)


def test_empty_and_text_columns():
    assert join_columns([fixed_column([], 3)]) == b""
    m = text_column(["a", "bcd", ""], [2, 0, 1])
    assert m.shape == (3, 3)
    lines = join_columns([m, fixed_column([1.0, 2.0, 3.0], 1)]).decode().splitlines()
    assert lines == ["a,1.0", "a,2.0", ",3.0"]
    assert _rows(fixed_column([math.nan], 0)) == ["nan"]


def test_threaded_formatting_is_byte_identical(monkeypatch):
    from fluidplan.io import _csvfmt as fastcsv

    rng = np.random.default_rng(7)
    n = 300_000                                   # above the threading thresholds
    specs = [(rng.normal(0, 1e3, n), 3), (rng.uniform(-1, 1, n), 9), (np.arange(n), 0)]
    specs[0][0][::997] = np.nan

    def render():
        return fastcsv.join_columns(fastcsv.fixed_columns(specs), chunk=1 << 12)

    threaded = render()
    monkeypatch.setattr(fastcsv, "workers", lambda: 1)
    assert render() == threaded
    assert threaded.count(b"\n") == n
