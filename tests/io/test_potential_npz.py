"""potential.npz: a solution with its shapes saved and loaded back, and tampering refused."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from fluidplan.core.problem import Robot
from fluidplan.core.shapes import Shape
from fluidplan.errors import PotentialFileError
from fluidplan.io.potential_npz import load_solution, save_solution
from tests.builders import solved_on, three_rooms

RECT = Shape("rectangle", length=10, width=3)
BIG = Shape("rectangle", length=9, width=8)


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    sol = solved_on(three_rooms(), (60, 60), robots=[Robot("r", 12.0, 20.0, 90.0, RECT)],
                    shapes=[BIG, Shape("rectangle", length=200, width=150)])
    path = tmp_path_factory.mktemp("npz") / "p.npz"
    save_solution(path, sol)
    return sol, path


def test_a_solution_comes_back_whole(saved):
    sol, path = saved
    back, meta = load_solution(path)
    np.testing.assert_array_equal(back.point.phi, sol.point.phi)
    assert list(back.shapes) == list(sol.shapes)
    for key, space in sol.shapes.items():
        got = back.shapes[key]
        np.testing.assert_array_equal(got.cfree, space.cfree)
        assert got.reason == space.reason
        if space.potential is None:
            assert got.potential is None
        else:
            np.testing.assert_array_equal(got.potential.phi, space.potential.phi)
        if space.tables is None:
            assert got.tables is None
        else:
            for k in ("open", "band", "bits"):
                np.testing.assert_array_equal(getattr(got.tables, k), getattr(space.tables, k))
    kinds = [(e["shape_cells"]["type"], e["solved"], "lattice" in e) for e in meta["shapes"]]
    # the robot's rectangle, the big one (fits, but not at the goal? it fits in room C),
    # and one wider than the map: no lattice, no potential
    assert kinds[0] == ("rectangle", True, True) and kinds[2] == ("rectangle", False, False)
    assert meta["shapes"][2]["reason"] == "the robot fits in no heading at the goal"


def _rewrite(src, dst, change):
    with zipfile.ZipFile(src) as z:
        members = {n: z.read(n) for n in z.namelist()}
    arrays = {n[:-4]: np.load(__import__("io").BytesIO(b), allow_pickle=False)
              for n, b in members.items()}
    meta = json.loads(str(arrays.pop("meta")))
    change(arrays, meta)
    np.savez(dst, **arrays, meta=np.array(json.dumps(meta)))


@pytest.mark.parametrize("name,change,text", [
    ("bits-flipped",
     lambda a, m: a["shape0_bits"].__setitem__((0, 0), a["shape0_bits"][0, 0] ^ 1),
     "tables_sha256"),
    ("band-shape", lambda a, m: a.__setitem__("shape0_band", a["shape0_band"][:-1]),
     "must have shape"),
    ("lattice-other", lambda a, m: m["shapes"][0]["lattice"].__setitem__("headings", 8),
     "another pose lattice"),
    ("cfree-edited", lambda a, m: a["shape0_cfree"].__setitem__((55, 55), False),
     "cfree_sha256"),
    ("phi-missing", lambda a, m: a.pop("shape0_phi"), "is missing"),
    ("no-lattice", lambda a, m: m["shapes"][0].pop("lattice"), "no 'lattice' entry"),
])
def test_tampered_shape_members_are_refused(saved, tmp_path, name, change, text):
    _, path = saved
    bad = tmp_path / f"{name}.npz"
    _rewrite(path, bad, change)
    with pytest.raises(PotentialFileError, match=text):
        load_solution(bad)


def test_a_shape_member_declaring_a_huge_array_is_refused_before_reading(saved, tmp_path):
    _, path = saved
    bad = tmp_path / "huge.npz"
    import io

    from numpy.lib import format as npf

    buf = io.BytesIO()
    npf.write_array_header_1_0(buf, {"descr": "|u1", "fortran_order": False,
                                     "shape": (50_000, 50_000)})
    with zipfile.ZipFile(path) as z, zipfile.ZipFile(bad, "w") as out:
        for n in z.namelist():
            out.writestr(n, buf.getvalue() if n == "shape0_bits.npy" else z.read(n))
    with pytest.raises(PotentialFileError, match="claims shape"):
        load_solution(bad)
