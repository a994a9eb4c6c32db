"""What a planning job is made of: sources, sinks, robots, shapes, options.

These are plain frozen values.  The scenario reader (:mod:`fluidplan.io.scenario`)
builds them from YAML; the Python API builds them directly.  All positions
here are in the *grid frame* (``x`` = column, ``y`` = row, floats) and all
lengths in cells; the user's frame lives in :class:`~fluidplan.core.grid.Frame`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

from ..errors import InputError, ModelError
from .grid import Frame, OccupancyGrid, cell_of
from .shapes.shape import Shape

__all__ = [
    "Endpoint", "Robot", "SolverOptions", "PlannerOptions", "SpeedOptions",
    "Problem", "SOURCE_MODELS", "SOLVERS", "PLANNERS", "check_balance", "default_clearance",
    "DEFAULT_WORLD_CLEARANCE", "SPEED_RANGE",
]

SOURCE_MODELS = ("point", "distributed")
#: The clearance (metres) from the robot's centre to the walls that routes prefer in the
#: world frame when none is asked for: Nav2's stock inflation radius (``inflation_radius:
#: 0.55`` in nav2_bringup's params), which Nav2 measures from the centre as well.  A robot of
#: radius R is asked to keep 0.55 m - R beyond its body (0.445 m for a TurtleBot3, 0.55 m
#: for a point).  The grid frame has no scale: no preference there.
DEFAULT_WORLD_CLEARANCE = 0.55
SOLVERS = ("auto", "multigrid", "mam", "sor", "direct")
PLANNERS = ("shortest", "descent", "sfm", "fdc", "streamline")
#: Speeds (and the acceleration limit) a robot may be given, in frame units per time unit:
#: paths.csv writes speed with 6 decimals and time with 4, so a slower speed would write
#: 0.000000 and times of hundreds of digits, a faster one nothing but zeros.
SPEED_RANGE = (1e-6, 1e6)


@dataclass(frozen=True)
class Endpoint:
    """A source S+ or sink S- of the seed's Eq. (7): a cell and a volume flow rate.

    ``rate`` is signed as in Eq. (1): positive for a source, negative for a sink.
    """

    x: float
    y: float
    rate: float

    @property
    def cell(self) -> tuple[int, int]:
        """``(row, col)`` of the cell holding the point."""
        return cell_of(self.x, self.y)


def default_clearance(frame: Frame, radius: float = 0.0) -> float:
    """The preferred clearance beyond a body of ``radius`` (cells), in cells, when none is
    asked for: :data:`DEFAULT_WORLD_CLEARANCE` from the centre less the radius, never below
    0; 0 in the grid frame."""
    if frame.kind != "world":
        return 0.0
    return max(DEFAULT_WORLD_CLEARANCE / frame.cell_size - radius, 0.0)


def check_balance(sources, sinks, *, tol: float = 1e-9) -> None:
    """Eq. (1)-(2): the rates of all sources and sinks must sum to zero."""
    total_in = math.fsum(s.rate for s in sources)
    total_out = math.fsum(s.rate for s in sinks)
    scale = max(abs(total_in), abs(total_out), 1e-300)
    if abs(total_in + total_out) > tol * scale:
        raise ModelError(
            f"source and sink rates must sum to zero (Eq. 2): sources give {total_in:g}, "
            f"sinks take {-total_out:g}", key="sources")


# -- robots and options ----------------------------------------------------------------

@dataclass(frozen=True)
class Robot:
    """A start to plan from: a point robot, or a shaped one with a heading.

    ``x, y`` in the grid frame; ``theta`` in degrees in the grid frame
    (counter-clockwise on screen), or ``None`` when not given.  ``goal`` is the
    robot's own goal ``(x, y)`` in the grid frame (``None``: the problem's
    sinks), ``goal_theta`` the heading it should end in (grid degrees, or
    ``None``: whatever heading it arrives in).
    """

    name: str
    x: float
    y: float
    theta: float | None = None
    shape: Shape | None = None
    goal: tuple[float, float] | None = None
    goal_theta: float | None = None

    @property
    def cell(self) -> tuple[int, int]:
        return cell_of(self.x, self.y)


@dataclass(frozen=True)
class SolverOptions:
    """How to solve the Poisson problem (scenario ``solver:``)."""

    method: str = "auto"
    tol: float = 1e-10
    omega: float | None = None      # SOR relaxation factor; None = the optimal estimate
    max_iter: int | None = None
    levels: int | None = None       # multigrid levels; None = as many as the grid allows
    stop: str = "residual"          # "residual" (||b - A phi|| / ||b||) or "update" (Eq. 26-27)
    mu: float | None = None         # the seed's update threshold, for stop="update"

    def __post_init__(self) -> None:
        if self.method not in SOLVERS:
            raise InputError(f"must be one of {', '.join(SOLVERS)}", key="solver.method",
                             value=self.method)
        if not (math.isfinite(self.tol) and 0 < self.tol < 1):
            raise InputError("must be a number between 0 and 1", key="solver.tol",
                             value=self.tol)
        if self.omega is not None and not (0 < self.omega < 2):
            raise InputError("must lie strictly between 0 and 2", key="solver.omega",
                             value=self.omega)
        if self.max_iter is not None and self.max_iter < 1:
            raise InputError("must be a positive integer", key="solver.max_iter",
                             value=self.max_iter)
        if self.levels is not None and self.levels < 1:
            raise InputError("must be a positive integer", key="solver.levels",
                             value=self.levels)
        if self.stop not in ("residual", "update"):
            raise InputError("must be 'residual' or 'update'", key="solver.stop",
                             value=self.stop)
        if self.mu is not None and not (math.isfinite(self.mu) and self.mu > 0):
            raise InputError("must be a positive number", key="solver.mu", value=self.mu)


@dataclass(frozen=True)
class PlannerOptions:
    """How to trace paths (scenario ``planner:``)."""

    method: str = "shortest"
    rho: float = 3.0                # Eq. (22): epsilon = |phi(P)| / (rho M)
    tighten: bool = True            # pull the traced path taut inside its corridor
    max_steps: int | None = None
    #: Largest distance between two poses of a tightened path, in cells (None: no
    #: resampling).  Untightened paths keep the cell-to-cell steps they were traced with.
    spacing: float | None = 1.0
    #: The clearance (cells) routes keep from walls beyond the robot's body where the free
    #: space allows: a soft preference of the ``shortest`` method, never a reason to fail.
    #: None: the frame's default for the robot's radius (:func:`default_clearance`,
    #: resolved by :meth:`for_radius`).
    clearance: float | None = None

    def __post_init__(self) -> None:
        if self.method not in PLANNERS:
            raise InputError(f"must be one of {', '.join(PLANNERS)}", key="planner.method",
                             value=self.method)
        if not (math.isfinite(self.rho) and self.rho > 0):
            raise InputError("must be a positive number", key="planner.rho", value=self.rho)
        if self.max_steps is not None and self.max_steps < 1:
            raise InputError("must be a positive integer", key="planner.max_steps",
                             value=self.max_steps)
        if self.spacing is not None and not (math.isfinite(self.spacing) and self.spacing > 0):
            raise InputError("must be a positive number", key="planner.spacing",
                             value=self.spacing)
        if self.clearance is not None and not (math.isfinite(self.clearance)
                                               and self.clearance >= 0):
            raise InputError("must be a number of at least 0", key="planner.clearance",
                             value=self.clearance)

    def for_radius(self, frame: Frame, radius: float) -> PlannerOptions:
        """These options with the clearance resolved for a body of ``radius`` (cells): the
        one asked for, else the frame's default beyond that radius."""
        if self.clearance is not None:
            return self
        return replace(self, clearance=default_clearance(frame, radius))


@dataclass(frozen=True)
class SpeedOptions:
    """Speed control of Eq. (25) (scenario ``speed:``), in frame units per time unit."""

    alpha: float = 1.0
    min: float = 0.05
    max: float = 1.0
    accel: float | None = None      # optional acceleration limit (frame units / time^2)

    def __post_init__(self) -> None:
        for key in ("alpha", "min", "max"):
            v = getattr(self, key)
            if not (math.isfinite(v) and SPEED_RANGE[0] <= v <= SPEED_RANGE[1]):
                raise InputError(f"must be a number between {SPEED_RANGE[0]:g} and "
                                 f"{SPEED_RANGE[1]:g} (what paths.csv's speed and time "
                                 "columns can write)", key=f"speed.{key}", value=v)
        if self.min > self.max:
            raise InputError("speed.min must not exceed speed.max", key="speed.min",
                             value=self.min)
        if self.accel is not None and not (math.isfinite(self.accel)
                                           and SPEED_RANGE[0] <= self.accel <= SPEED_RANGE[1]):
            raise InputError(f"must be a number between {SPEED_RANGE[0]:g} and "
                             f"{SPEED_RANGE[1]:g}", key="speed.accel", value=self.accel)


@dataclass(frozen=True)
class Problem:
    """A complete job: the map, the fluid model, and the robots to plan for."""

    grid: OccupancyGrid
    frame: Frame
    sinks: tuple[Endpoint, ...]
    sources: tuple[Endpoint, ...] = ()
    source_model: str = "distributed"
    solver: SolverOptions = field(default_factory=SolverOptions)
    planner: PlannerOptions = field(default_factory=PlannerOptions)
    speed: SpeedOptions = field(default_factory=SpeedOptions)
    robots: tuple[Robot, ...] = ()
    #: The radius (cells) of the point robots: they plan as discs that keep it from walls.
    robot_radius: float = 0.0
    #: How far (cells) a goal may move to the nearest cell where the robot fits (0: not).
    goal_tolerance: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.robot_radius) and self.robot_radius >= 0):
            raise InputError("must be a number of at least 0", key="robot.radius",
                             value=self.robot_radius)
        if not (math.isfinite(self.goal_tolerance) and self.goal_tolerance >= 0):
            raise InputError("must be a number of at least 0", key="goal_tolerance",
                             value=self.goal_tolerance)
        if self.source_model not in SOURCE_MODELS:
            raise InputError(f"must be one of {', '.join(SOURCE_MODELS)}",
                             key="source_model", value=self.source_model)
        if not self.sinks:
            raise ModelError("at least one sink (goal) is needed", key="goal")
