"""Reference oracles for judging paths on occupancy maps, independent of the planner.

Nothing here imports :mod:`fluidplan.core`; only numpy, scipy and the standard
library (and scikit-fmm, optionally, in :mod:`.nav2`).  Every module uses the
geometry stated in :mod:`.clearance`: ``free[row, col]``, x = column, y = row,
cell ``(r, c)`` the closed square ``[c - 1/2, c + 1/2] x [r - 1/2, r + 1/2]``,
the outside of the map blocked, lengths in cells.

``clearance``   exact clearance of points, segments and polylines
``visibility``  Euclidean shortest path keeping clearance c (exact at c = 0,
                bracketed by polygonal inner/outer approximations at c > 0)
``lattice``     brute-force fine-lattice Dijkstra, a check of ``visibility``
``nav2``        a Nav2-style peer: inflation costmap + NavFn-like navigation function
``footprint``   exact pose clearance and provably collision-free motions for polygons
"""
