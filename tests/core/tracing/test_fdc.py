"""The Flow Direction Correction, Eq. (22)-(24), on fields built by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fluidplan.core.tracing import DescentField
from fluidplan.core.tracing.fdc import fdc_successor


def test_fdc_stretches_ambiguous_candidates():
    # from P = (5, 1) the E and SE candidates tie in one step (same xi-weighted drop), but
    # stretched along their own directions the diagonal line falls much faster.  M = 48
    # allows floor(M / 16) = 3 stretches.
    h, w = 11, 48
    phi = np.zeros((h, w))
    rr, cc = np.mgrid[0:h, 0:w]
    phi += 100.0 - 2.0 * cc                     # a gentle slope to the east everywhere
    phi[(rr - 5) == (cc - 1)] -= 1.0 * (cc[(rr - 5) == (cc - 1)] - 1) ** 2  # the diagonal dives
    p = (5, 1)
    e = phi[5, 2]
    phi[6, 2] = phi[5, 1] - (phi[5, 1] - e) * math.sqrt(2)   # tie: xi * drop equal
    sink = (10, 6)
    phi[sink] = phi.min() - 1
    f = DescentField(phi, [sink])
    g = f.neighbour_drops(np.array([5]), np.array([1]))[0]
    assert abs(g[0] - g[7]) < 1e-9                         # E and SE tie
    sfm_next = int(f.sfm_successor[p[0] * w + p[1]])
    fdc_next = int(fdc_successor(f, np.array([p[0] * w + p[1]]), rho=3.0)[0])
    assert divmod(sfm_next, w) == (5, 2)                   # SFM: the first of the tie (E)
    assert divmod(fdc_next, w) == (6, 2)                   # FDC: the line that falls faster


def _eq22_field():
    """P = (10, 10) with phi(P) = 50 on a 48 x 48 grid (M = 48, so floor(M/16) = 3).

    One step east drops 10, one step south 9: SFM goes east.  Two steps along
    each line, east drops 11 and south 30: stretched, south wins.  Every other
    neighbour is higher.  FDC stretches exactly when the one-step difference (1)
    is within epsilon = |phi(P)| / (rho M) = 50 / (48 rho) of Eq. (22), that is
    when rho <= 50 / 48.
    """
    phi = np.full((48, 48), 100.0)
    phi[10, 10] = 50.0
    phi[10, 11], phi[10, 12] = 40.0, 39.0        # east, and two east
    phi[11, 10], phi[12, 10] = 41.0, 20.0        # south, and two south
    phi[40, 40] = 0.0
    return DescentField(phi, [(40, 40)]), np.array([10 * 48 + 10])


@pytest.mark.parametrize("rho,expected", [
    (0.5, (11, 10)), (1.0, (11, 10)), (50 / 48 * (1 - 1e-9), (11, 10)),   # stretched: south
    (50 / 48 * (1 + 1e-9), (10, 11)), (1.5, (10, 11)), (5.0, (10, 11)),   # plain SFM: east
])
def test_the_eq_22_threshold_flips_the_successor(rho, expected):
    f, p = _eq22_field()
    assert divmod(int(f.sfm_successor[p[0]]), 48) == (10, 11)
    assert divmod(int(fdc_successor(f, p, rho)[0]), 48) == expected


def test_fdc_agrees_with_sfm_where_nothing_is_ambiguous():
    rng = np.random.default_rng(7)
    phi = rng.random((40, 40)) * 100.0
    phi[20, 20] = -1.0
    f = DescentField(phi, [(20, 20)])
    cells = np.arange(40 * 40)
    fdc = fdc_successor(f, cells, rho=1e9)           # epsilon ~ 0: never ambiguous
    sfm = f.sfm_successor.copy()
    sfm[20 * 40 + 20] = fdc[20 * 40 + 20]            # the sink: SFM has none by definition
    np.testing.assert_array_equal(fdc, sfm)
