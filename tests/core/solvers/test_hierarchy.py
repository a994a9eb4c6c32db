"""The multigrid hierarchy: fused cycles against their textbook forms, the black Schur
complement, the other schedules, and ``Hierarchy.solve``.

The fused path folds smoothing, restriction and prolongation into a few
precomputed sparse products and takes ``A x`` from the last half-sweep; these
tests check every shortcut against the plain formula it replaces, on small
generated maps, through the hierarchy's own cycle methods.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from fluidplan import gallery
from fluidplan.core.laplacian import grid_graph, laplacian_matrix
from fluidplan.core.solvers import relative_residual
from fluidplan.core.solvers.krylov import fcg, fused_fcg
from fluidplan.core.solvers.multigrid import SEED_SCHEDULE, Schedule, build_hierarchy
from fluidplan.core.solvers.multigrid.build import GAMMA
from fluidplan.core.solvers.multigrid.hierarchy import KCYCLE_T
from fluidplan.core.solvers.multigrid.levels import SmoothingLevel
from tests.core.solvers.common import FAMILIES, graph, rhs


def _textbook_cycle(h, k, b):
    """One cycle at level k written out: forward GS, restrict, coarse, prolong, backward GS."""
    lv = h.levels[k]
    x = np.zeros(lv.n)
    lv.sweep(b, x)
    r = b - lv.matvec(x)
    rc = np.bincount(lv.agg, weights=r, minlength=h.levels[k + 1].n)
    xc = np.empty(rc.size)
    h.fused_visit(k + 1, rc, xc)
    x += GAMMA * xc[lv.agg]
    lv.sweep(b, x, reverse=True)
    return x


@pytest.mark.parametrize("family", FAMILIES)
def test_fused_cycle_is_the_textbook_cycle(family):
    g = graph(family)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    rng = np.random.default_rng(2)
    checked = 0
    for k, lv in enumerate(h.levels):
        if not isinstance(lv, SmoothingLevel) or lv.agg is None:
            continue
        b = rng.random(lv.n)
        b -= b.mean()
        x = np.empty(lv.n)
        nv = lv.n - lv.nr if lv.rb else lv.n
        ax = np.empty(nv)
        h.fused_cycle(k, b, x, ax)
        ref = _textbook_cycle(h, k, b)
        scale = np.abs(ref).max()
        np.testing.assert_allclose(x, ref, atol=1e-10 * scale)
        full = lv.matvec(x)
        if lv.rb:      # (A x)_r = b_r exactly; only the black part is formed
            np.testing.assert_allclose(full[:lv.nr], b[:lv.nr], atol=1e-10 * np.abs(b).max())
            np.testing.assert_allclose(ax, full[lv.nr:], atol=1e-10 * np.abs(full).max())
        else:
            np.testing.assert_allclose(ax, full, atol=1e-10 * np.abs(full).max())
        checked += 1
    assert checked or family == "maze1"   # 1-wide corridors: elimination all the way down


@pytest.mark.parametrize("family", ["rooms", "caves", "maze3", "serpentine"])
def test_kcycle_shortcuts_match_notays_formulas(family):
    g = graph(family, 128)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    rng = np.random.default_rng(3)
    checked = 0
    for k, lv in enumerate(h.levels):
        if not (isinstance(lv, SmoothingLevel) and lv.kcycle):
            continue
        r = rng.random(lv.n)
        r -= r.mean()
        out = np.empty(lv.n)
        h.fused_kcycle(k, r, out)

        def cyc(v, k=k, n=lv.n):
            o = np.empty(n)
            h.fused_cycle(k, v, o, None)
            return o

        c1 = cyc(r)
        v1 = lv.matvec(c1)
        rho1, a1 = c1 @ v1, c1 @ r
        r2 = r - (a1 / rho1) * v1
        if r2 @ r2 <= KCYCLE_T ** 2 * (r @ r):
            ref = (a1 / rho1) * c1
        else:
            c2 = cyc(r2)
            v2 = lv.matvec(c2)
            gg = c2 @ v1
            rho2 = c2 @ v2 - gg * gg / rho1
            a2 = c2 @ r2
            ref = (a1 / rho1 - gg * a2 / (rho1 * rho2)) * c1 + (a2 / rho2) * c2
        np.testing.assert_allclose(out, ref, atol=1e-9 * np.abs(ref).max())
        checked += 1
    assert checked


@pytest.mark.parametrize("family", ["rooms", "caves", "maze3"])
def test_the_general_path_runs_the_same_cycle_without_fusion(family):
    """``general_cycle`` is the textbook V-cycle on the same levels: with the fused
    prolongation's over-correction taken out (a property of the fused path only), the
    fused and the general code give the same cycle."""
    g = graph(family)
    h = build_hierarchy(g.rows, g.cols, g.edges, Schedule(cycle="V", coarse_size=20))
    assert h.fused
    b = h.to_internal_order(rhs(g.n))
    x_general = h.general_cycle(0, b)
    for lv in h.levels:
        if isinstance(lv, SmoothingLevel) and lv.m2 is not None:
            lv.m2.scale(1.0 / GAMMA)
    x_fused = h.apply(b)
    np.testing.assert_allclose(x_fused, x_general, atol=1e-10 * np.abs(x_general).max())


# -- the black Schur complement -------------------------------------------------------------

@pytest.mark.parametrize("family", ["forest", "rooms", "maze3", "serpentine"])
def test_black_schur_complement_is_the_schur_complement(family):
    g = graph(family)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    red = h.black_schur_complement()
    assert red is not None
    lv = h.levels[0]
    nr = lv.nr
    rng = np.random.default_rng(5)
    b = h.to_internal_order(rhs(g.n))
    xb = rng.random(lv.n - nr)
    # expand() solves the red rows exactly, so the full residual is the reduced one
    x = red.expand(xb, b)
    r = b - h.matvec(x)
    np.testing.assert_allclose(r[:nr], 0.0, atol=1e-13)
    np.testing.assert_allclose(r[nr:], red.rhs(b) - red.matvec(xb), atol=1e-12)
    # the preconditioner's by-product is S z
    z, w = np.empty(lv.n - nr), np.empty(lv.n - nr)
    red.apply_with_product(r[nr:], z, w)
    np.testing.assert_allclose(w, red.matvec(z), atol=1e-10 * np.abs(w).max())
    # it is the fine cycle with b_r = 0, restricted to the black nodes
    full = np.empty(lv.n)
    h.fused_cycle(0, np.concatenate([np.zeros(nr), r[nr:]]), full, None)
    np.testing.assert_allclose(z, full[nr:], atol=1e-10 * np.abs(z).max())


@pytest.mark.parametrize("family", FAMILIES)
def test_reduced_and_full_iterations_agree(family):
    g = graph(family, 128)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    red = h.black_schur_complement()
    if red is None:
        pytest.skip("the fine level is not a red-black smoothing level")
    f = rhs(g.n)
    b = h.to_internal_order(f)
    nb = np.linalg.norm(b)
    x1, it1, _ = fused_fcg(h.matvec, b, h.apply_with_product, tol=1e-10, maxiter=100)
    y, it2, _ = fused_fcg(red.matvec, red.rhs(b), red.apply_with_product, tol=1e-10,
                          maxiter=100, norm=nb)
    assert abs(it1 - it2) <= 2
    x2 = h.to_caller_order(red.expand(y, b))
    assert relative_residual(g.edges, f, x2) < 1e-9
    ref = h.to_caller_order(x1)
    scale = np.abs(ref - ref.mean()).max()
    np.testing.assert_allclose(x2 - x2.mean(), ref - ref.mean(), atol=1e-7 * scale)


# -- the other schedules ------------------------------------------------------------------

def test_seed_schedule_still_runs():
    g = graph("forest", 64)
    f = rhs(g.n)
    h = build_hierarchy(g.rows, g.cols, g.edges, SEED_SCHEDULE)
    assert h.info["grids"] == 4 and not h.fused
    b = h.to_internal_order(f)
    x = np.zeros(g.n)
    for _ in range(60):     # the seed's schedule relaxes its coarsest grid: slow but steady
        r = b - h.matvec(x)
        r -= r.mean()
        x += h.apply(r)
    assert np.linalg.norm(b - h.matvec(x)) / np.linalg.norm(b) < 1e-3


def test_schedules_are_checked_and_only_the_default_kind_is_fused():
    assert Schedule().fused and Schedule(cycle="V").fused
    assert not Schedule(cycle="W").fused and not Schedule(sweeps=2).fused
    assert not SEED_SCHEDULE.fused
    for bad in ({"cycle": "F"}, {"sweeps": 0}, {"coarse_sweeps": 0}, {"max_levels": 0}):
        with pytest.raises(ValueError):
            Schedule(**bad)


@pytest.mark.parametrize("cycle", ["V", "W"])
def test_w_cycles_and_v_cycles_converge(cycle):
    g = graph("caves")
    f = rhs(g.n)
    h = build_hierarchy(g.rows, g.cols, g.edges, Schedule(cycle=cycle))
    x, it = h.solve(f, tol=1e-10, maxiter=200)
    assert relative_residual(g.edges, f, x) < 1e-10


# -- Hierarchy.solve (pyamg's style: rates and an independent reference) -------------------

@pytest.mark.parametrize("family", FAMILIES)
def test_one_cycle_preconditions_textbook_fcg_at_a_fixed_rate(family):
    g = graph(family, 256, seed=7)
    f = rhs(g.n)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    x, it, hist = fcg(h.matvec, h.to_internal_order(f), h.apply, tol=1e-10, maxiter=100)
    rate = (hist[-1] / hist[0]) ** (1.0 / max(it, 1))
    assert rate < 0.5, f"{family}: rate {rate:.3f} over {it} iterations"
    assert relative_residual(g.edges, f, h.to_caller_order(x)) < 1e-9


@pytest.mark.parametrize("family", FAMILIES)
def test_solve_convergence_rate(family):
    g = graph(family, 256, seed=7)
    f = rhs(g.n)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    residuals = []
    x, it = h.solve(f, tol=1e-10, maxiter=100, residuals=residuals)
    assert len(residuals) == it + 1
    rate = (residuals[-1] / residuals[0]) ** (1.0 / len(residuals))
    assert rate < 0.4, f"{family}: rate {rate:.3f} over {it} iterations"
    assert relative_residual(g.edges, f, x) < 1e-10


@pytest.mark.parametrize("family", FAMILIES)
@pytest.mark.parametrize("size", [40, 64])
def test_solve_agrees_with_a_direct_solve(family, size):
    g = graph(family, size, seed=2)
    f = rhs(g.n)
    h = build_hierarchy(g.rows, g.cols, g.edges, Schedule(coarse_size=20))
    x, it = h.solve(f, tol=1e-12, maxiter=100)
    ref = np.zeros(g.n)
    ref[1:] = spla.spsolve(laplacian_matrix(g).tocsc()[1:, 1:], f[1:])
    np.testing.assert_allclose(x - x[0], ref, rtol=0, atol=1e-9 * np.abs(ref).max())


def test_solve_reports_every_step_and_restarts_below_the_recurrence():
    """The callback sees each FCG step; with a tolerance under the float64 floor the solve
    restarts from the true residual and ends on the floor, within its iteration budget."""
    g = grid_graph(gallery.maze(96, 96, corridor=3, wall=1, seed=1))
    f = rhs(g.n)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    seen = []
    x, it = h.solve(f, tol=1e-30, maxiter=60, callback=lambda k, res: seen.append(res))
    assert len(seen) == it <= 60
    from fluidplan.core.solvers.residual import residual_and_floor

    res, floor = residual_and_floor(g.edges, f, x)
    assert res <= 4.0 * floor


def test_a_small_region_is_one_direct_level():
    g = grid_graph(np.ones((5, 7), bool))
    f = rhs(g.n)
    h = build_hierarchy(g.rows, g.cols, g.edges)
    assert h.info["kinds"] == ["direct"] and h.A0 is not None
    x, it = h.solve(f, tol=1e-10, maxiter=10)
    assert it == 1 and relative_residual(g.edges, f, x) < 1e-12


def test_repr_lists_the_levels():
    g = graph("caves", 64)
    h = build_hierarchy(g.rows, g.cols, g.edges, Schedule(coarse_size=20))
    text = repr(h)
    assert text.startswith("Hierarchy: K-cycle")
    rows = text.splitlines()[2:]
    assert [r.split()[1] for r in rows] == h.info["kinds"]
    assert [int(r.split()[2]) for r in rows] == h.info["sizes"]
    assert "red-black" in rows[0] and "colours" in text
