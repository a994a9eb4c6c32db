"""fluidplan: batch path planning for mobile robots with the fluid model.

Li & Bui, "Robot Path Planning Using Fluid Model", J. Intelligent and Robotic
Systems 21:29-50, 1998.

The Python API (:mod:`fluidplan.api`, every name of ``__all__`` below) works in
the map's frame, as the CLI does: metres and radians on a ROS map, cells and
degrees on a plain image::

    import fluidplan
    sol = fluidplan.solve_map("tb3_sandbox.yaml", goal=(1.5, 0.5))
    paths = sol.plan([(-2.0, -0.5)])        # MapPath: x, y, theta in metres/radians
    sol.plot(paths)                         # pip install 'fluidplan[plot]'
    fluidplan.paths_frame(paths)            # pip install 'fluidplan[pandas]'

``__all__``:

- loading and solving: ``load_map``, ``load_scenario``, ``problem_from_map``,
  ``solve``, ``solve_map``, ``load_solution``, ``save_solution``,
  ``check_scenario``;
- planning: ``plan`` (paths in the map's frame, or ``frame="grid"``),
  ``robot_at`` (a ``Robot`` from a pose and ``Shape`` in the map's frame),
  ``robots_from``, ``paths_frame`` (a pandas DataFrame with the columns of
  ``paths.csv``);
- the objects: ``Solution`` (``.plan``, ``.plot``, ``.save``), ``MapPath``,
  ``Robot``, ``Shape``, ``Frame``, ``Scenario``, ``LoadedMap``, ``Potential``,
  ``PlannedPath``, ``Status``, ``Planner``, ``MissingShapeError``,
  ``PlannerOptions``, ``SpeedOptions``, ``SolverOptions``.
"""

__version__ = "0.1.0"

__all__ = [
    "load_map", "load_scenario", "problem_from_map", "solve", "solve_map", "load_solution",
    "save_solution", "check_scenario",
    "plan", "robot_at", "robots_from", "paths_frame",
    "Solution", "MapPath", "Robot", "Shape", "Frame", "Scenario", "LoadedMap", "Potential",
    "PlannedPath", "Status", "Planner", "MissingShapeError", "PlannerOptions",
    "SpeedOptions", "SolverOptions",
]


def __getattr__(name):
    # the Python API lives at the I/O edge; import it only when asked, so that the
    # numeric core (fluidplan.core) imports without Pillow, PyYAML or click
    if name in __all__:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'fluidplan' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(__all__))
