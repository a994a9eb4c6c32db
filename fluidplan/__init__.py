"""fluidplan: batch path planning for mobile robots with the fluid model.

Li & Bui, "Robot Path Planning Using Fluid Model", J. Intelligent and Robotic
Systems 21:29-50, 1998.
"""

__version__ = "0.1.0"

_API = {"check_scenario", "load_scenario", "load_map", "problem_from_map", "solve", "solve_map",
        "plan", "robots_from", "load_solution", "save_solution", "Scenario", "LoadedMap",
        "Solution", "Potential", "PlannedPath", "Status", "Robot", "Shape", "Planner",
        "MissingShapeError", "PlannerOptions", "SpeedOptions", "SolverOptions"}


def __getattr__(name):
    # the Python API lives at the I/O edge; import it only when asked, so that the
    # numeric core (fluidplan.core) imports without Pillow, PyYAML or click
    if name in _API:
        from . import api

        return getattr(api, name)
    raise AttributeError(f"module 'fluidplan' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_API))
