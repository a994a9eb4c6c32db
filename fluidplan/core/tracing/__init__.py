"""Tracing paths down a solved potential (seed §3-§5).

``field``       φ, its masks, SFM (Eq. 19-21) and shortest-descent (Theorem 2) successors,
                the flat-region escape (Property 2)
``fdc``         the Flow Direction Correction, Eq. (22)-(24)
``route``       the shortest route over all moves, preferring clearance (the default)
``walk``        cell-to-cell walks of many starts at once
``streamline``  the continuous flow ``-∇φ``, with SFM fallback
``tighten``     pulling paths taut inside their corridor, pose spacing
``quantise``    point paths rounded to paths.csv's precision, and valid as rounded
"""

from .field import DescentField
from .quantise import quantise_paths
from .route import DiscRoute, disc_moves, route_costs, route_successor
from .streamline import walk_streamlines
from .tighten import MARGIN, Keep, centre, resample, resample_poses, tight_segments, tighten
from .walk import CELL_METHODS, successor_rule, walk_cells

__all__ = ["DescentField", "CELL_METHODS", "successor_rule", "walk_cells", "walk_streamlines",
           "tighten", "resample", "resample_poses", "route_costs", "route_successor", "Keep",
           "centre", "MARGIN", "disc_moves", "quantise_paths", "DiscRoute", "tight_segments"]
