"""Solvers for ``L φ = f`` on one connected free region (seed §6).

``multigrid``  the hierarchy of :mod:`.multigrid` as a preconditioner for
               flexible CG, K-cycle; the default (``auto``).
``mam``        the seed's MAM: plain multigrid cycles, four grids, three
               sweeps each, for Table I (:mod:`.mam`).
``sor``        the seed's GSO, red-black SOR (:mod:`.sor`).
``direct``     scipy's sparse LU with one node pinned: the reference (:mod:`.direct`).

Every solver has one signature (:mod:`.interface`) and is judged by the
relative residual ``||f - L φ|| / ||f||`` it really reached, recomputed from
the result (:mod:`.residual`).  One that misses its tolerance falls back to a
more robust method (:mod:`.dispatch`); if none reaches it,
:class:`~fluidplan.errors.ConvergenceError` is raised.
"""

from __future__ import annotations

from .dispatch import METHODS, SolveInfo, solve_system
from .interface import SolveResult
from .residual import relative_residual

__all__ = ["solve_system", "SolveInfo", "SolveResult", "METHODS", "relative_residual"]
