"""The configuration space of a shape: where it fits in some heading."""

from __future__ import annotations

import numpy as np

from fluidplan.core.shapes import Shape
from fluidplan.core.shapes.cspace import ConfigurationSpace
from tests.builders import three_rooms

RECT = Shape("rectangle", length=10, width=3)
BIG = Shape("rectangle", length=9, width=8)


def test_configuration_space_grows_obstacles_by_what_cannot_pass():
    free = three_rooms()
    cfree = ConfigurationSpace(free, RECT).cfree
    assert cfree[20, 36]                      # the 10 x 3 robot fits in the door, turned
    assert not cfree[4, 4]                    # but not with its centre in a corner
    big = ConfigurationSpace(free, BIG).cfree
    assert big[19, 19] and big[55, 55]        # rooms A and C hold it ...
    assert not big[20, 36] and not big[36, 52]  # ... the doors do not


def test_a_disc_fits_where_some_lattice_position_keeps_its_radius():
    # a 5-cell-radius disc grown by the margin (0.2) in an open room whose wall squares end
    # at 0.5 and 38.5.  Cell r fits when one of its lattice positions r + {0, 1/4, 1/2, 3/4}
    # keeps 5.2 from both: r + 3/4 - 0.5 >= 5.2 gives r >= 5, and r <= 38.5 - 5.2 gives r <= 33
    free = np.zeros((40, 40), bool)
    free[1:39, 1:39] = True
    cs = ConfigurationSpace(free, Shape("circle", radius=5.0))
    rows, cols = np.nonzero(cs.cfree)
    assert (rows.min(), rows.max(), cols.min(), cols.max()) == (5, 33, 5, 33)
    assert cs.cfree[5:34, 5:34].all()


def test_a_given_configuration_space_is_used_as_it_is():
    free = three_rooms()
    mine = np.zeros_like(free)
    mine[10, 10] = True
    cs = ConfigurationSpace(free, RECT, cfree=mine)
    assert cs.cfree is not None and cs.cfree.sum() == 1 and cs.cfree[10, 10]


def test_every_lattice_pose_is_free_exactly_where_its_grown_footprint_meets_no_wall():
    # the tables (distance bounds, box counts, the half-turn symmetry of a rectangle at
    # sub-cell phases) against the footprint rasterised at each pose on its own
    rng = np.random.default_rng(7)
    free = rng.random((20, 20)) > 0.06
    free[[0, -1], :] = free[:, [0, -1]] = False
    for shape in (Shape("rectangle", length=5, width=2.5),
                  Shape("polygon", points=[[-2, -1], [2, -1], [2, 1], [-0.5, 1], [-0.5, 0],
                                           [-2, 0]])):
        cs = ConfigurationSpace(free, shape)
        sub, kk = cs.fp.sub, cs.fp.K
        assert sub > 1
        for iy in range(0, cs.h * sub, 4):
            for ix in range(1, cs.w * sub, 3):
                for k in range(kk):
                    assert cs.lattice_free(ix, iy, k) == cs.pose_free(ix / sub, iy / sub,
                                                                      cs.fp.theta(k))


def test_the_tables_agree_with_the_raster_shifted_over_a_map_wider_than_a_word():
    # the packed rows (64 cells a word, 141 columns: two whole words and part of a third)
    # against the raster of each phase and heading OR-ed over the blocked mask cell by cell
    rng = np.random.default_rng(11)
    free = rng.random((24, 141)) > 0.04
    free[[0, -1], :] = free[:, [0, -1]] = False
    free[8:16, 60:70] = True           # some room across the first word's end
    for shape in (Shape("rectangle", length=5, width=2.5),
                  Shape("polygon", points=[[-2, -1], [2, -1], [2, 1], [-0.5, 1], [-0.5, 0],
                                           [-2, 0]])):
        cs = ConfigurationSpace(free, shape)
        t, fp = cs.tables, cs.fp
        h, w = free.shape
        pad = int(np.ceil(fp.radius + fp.margin)) + 8
        blocked = np.pad(~free, pad, constant_values=True)
        bits = np.unpackbits(t.bits, axis=1, bitorder="little", count=fp.K).astype(bool)
        checked = 0
        for py in range(fp.sub):
            for px in range(fp.sub):
                p = py * fp.sub + px
                got = np.zeros((fp.K, h * w), dtype=bool)
                got[:, t.open[p].ravel()] = True
                mine = (t.band >= p * h * w) & (t.band < (p + 1) * h * w)
                got[:, t.band[mine] - p * h * w] = bits[mine].T
                for k in range(fp.K):
                    hit = np.zeros((h, w), dtype=bool)
                    for dr, dc in fp.cells_hit(px, py, k):
                        hit |= blocked[pad + dr:pad + dr + h, pad + dc:pad + dc + w]
                    assert np.array_equal(got[k], ~hit.ravel())
                    checked += int((~hit).sum())
        assert checked > 0
