"""The batch planner: a path from every start down a solution, point and shaped robots alike.

Point robots descend the point potential (:mod:`fluidplan.core.tracing`), in
batches; shaped robots descend their shape's configuration-space potential and
follow it with 3-DOF poses (:mod:`fluidplan.core.shapes`).  Every start ends
with a :class:`~fluidplan.core.path.Status`; a bad start never stops the
others.  The planner never solves: a shape the solution lacks is an error.
"""

from __future__ import annotations

import time
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from ..errors import InputError
from .clearance import ClearanceMap
from .collision import EPS
from .grid import cell_of, cells_of, wrap_degrees
from .path import POSE_DECIMALS, PlannedPath, Status, failed_path
from .potential import Potential
from .problem import PlannerOptions, Robot, SpeedOptions
from .shapes.certificate import DiscCertificate
from .shapes.cspace import ConfigurationSpace
from .shapes.footprint import footprint_clearance, inscribed_radius
from .shapes.motion import NOT_CONNECTED, ShapeMotionPlanner, motion_is_clear
from .shapes.search import goal_distance, inflation_cost
from .solution import NOT_SOLVED, Solution
from .speed import speed_profile, speed_profiles
from .tracing import (
    DescentField,
    DiscRoute,
    Keep,
    centre,
    disc_moves,
    quantise_paths,
    resample,
    resample_poses,
    route_costs,
    route_successor,
    successor_rule,
    tight_segments,
    tighten,
    walk_cells,
    walk_streamlines,
)

__all__ = ["Planner", "plan", "BATCH", "MissingShapeError", "MissingGoalError"]

#: Starts are traced in batches of this many (bounds the history arrays).
BATCH = 4096


class MissingShapeError(InputError):
    """A robot's shape has no configuration space in the solution (it was not solved for)."""

    def __init__(self, robot: Robot) -> None:
        self.robot = robot
        super().__init__(f"the potential was not solved for the shape of robot {robot.name!r} "
                         f"({robot.shape.describe()})")


class MissingGoalError(InputError):
    """A robot's own goal was not solved for (the solution holds no potential of it)."""

    def __init__(self, robot: Robot, frame=None) -> None:
        self.robot = robot
        x, y = robot.goal
        if frame is not None:
            x, y = (float(v) for v in frame.from_grid(x, y))
        self.goal_text = f"{x:g},{y:g}"
        super().__init__(f"the potential was not solved for the goal [{x:g}, {y:g}] of robot "
                         f"{robot.name!r}")


class Planner:
    """Traces paths on one :class:`~fluidplan.core.solution.Solution`.

    The tracing state (successor tables, escapes, footprint tables) is kept
    between calls, so planning more starts later reuses it.
    """

    def __init__(self, solution: Solution, options: PlannerOptions | None = None,
                 speed: SpeedOptions | None = None) -> None:
        self.solution = solution
        asked = options or PlannerOptions()
        #: the options as given: a clearance of None is resolved per body (below, and for
        #: the circumscribed disc of a shape in :meth:`_disc_certificate`)
        self._asked = asked
        self.options = asked.for_radius(solution.frame, solution.radius)
        self.speed = speed or SpeedOptions()
        self._fields: dict[int, DescentField] = {}
        self._routes: dict[int, np.ndarray] = {}
        self._disc_routes: dict[tuple[int, float], DiscRoute] = {}
        self._centre_fields: dict[tuple[int, float], DescentField] = {}
        self._shaped: dict[tuple, tuple] = {}
        self._cmap: ClearanceMap | None = None
        self._certificates: dict[tuple, DiscCertificate] = {}
        self._goal_planners: dict[int, Planner] = {}

    @property
    def clearance_map(self) -> ClearanceMap:
        """Exact clearance on the map (built once: about half a second on a 1.7M-cell map)."""
        if self._cmap is None:
            self._cmap = ClearanceMap(self.solution.grid.free)
        return self._cmap

    def field(self, potential: Potential) -> DescentField:
        """The tracing state of one of the solution's potentials."""
        got = self._fields.get(id(potential))
        if got is None:
            got = self._fields[id(potential)] = DescentField(potential.phi, potential.goal_cells)
        return got

    def route(self, potential: Potential, clearance: np.ndarray, radius: float = 0.0,
              move_ok=None) -> np.ndarray:
        """The successor table of the shortest routes to ``potential``'s sinks over its solved
        cells, preferring the planner's clearance beyond ``radius`` (``clearance``: each
        cell centre's, in cells)."""
        got = self._routes.get(id(potential))
        if got is None:
            field = self.field(potential)
            cost = route_costs(clearance, radius, self.options.clearance)
            got, _ = route_successor(field.solved, potential.goal_cells, cost, move_ok)
            self._routes[id(potential)] = got
        return got

    def centre_field(self, potential: Potential, radius: float) -> DescentField:
        """The tracing state of a disc's potential on the cells whose centre keeps more than
        ``radius``: the descents that walk from centre to centre (``sfm``, ``fdc``,
        ``descent``, ``streamline``) keep to them, as before the disc's space held gate
        cells (:func:`~.solution.disc_space`); only the route uses the gates."""
        key = (id(potential), float(radius))
        got = self._centre_fields.get(key)
        if got is None:
            inside = (self.clearance_map.field > radius) & np.isfinite(potential.phi)
            # the centres joined to a goal: φ elsewhere was solved through gate cells
            labels, _ = ndimage.label(inside, structure=np.ones((3, 3), bool))
            goals = {int(labels[rc]) for rc in potential.goal_cells} - {0}
            phi = np.where(np.isin(labels, list(goals)), potential.phi, np.nan)
            got = self._centre_fields[key] = DescentField(phi, potential.goal_cells)
        return got

    def disc_route(self, potential: Potential, radius: float) -> DiscRoute:
        """The routes of a disc of ``radius`` (cells) to ``potential``'s sinks, over the cell
        centres and the gate points of the half-cell lattice (:class:`~.tracing.DiscRoute`),
        preferring the planner's clearance beyond the radius."""
        key = (id(potential), float(radius))
        got = self._disc_routes.get(key)
        if got is None:
            got = self._disc_routes[key] = DiscRoute(
                self.clearance_map, self.field(potential).solved, potential.goal_cells, radius,
                self.options.clearance)
        return got

    def for_goal(self, robot: Robot) -> Planner:
        """The planner of the robot's own goal (this one for the solution's goal), sharing
        this one's options; a goal the solution lacks is :class:`MissingGoalError`."""
        sol = self.solution.for_goal(robot.goal)
        if sol is None:
            raise MissingGoalError(robot, self.solution.frame)
        if sol is self.solution:
            return self
        got = self._goal_planners.get(id(sol))
        if got is None:
            got = self._goal_planners[id(sol)] = Planner(sol, self._asked, self.speed)
            got._cmap = self._cmap if self._cmap is not None else self.clearance_map
        return got

    def check(self, robots: Sequence[Robot]) -> None:
        """Refuse robots this solution cannot plan before any is planned: a goal or a shape
        it was not solved for."""
        for rb in robots:
            sol = self.solution.for_goal(rb.goal)
            if sol is None:
                raise MissingGoalError(rb, self.solution.frame)
            if rb.shape is not None and (sol.space(rb.shape) is None
                                         or sol.space(rb.shape).reason == NOT_SOLVED):
                raise MissingShapeError(rb)

    def plan(self, robots: Sequence[Robot]) -> list[PlannedPath]:
        """A :class:`PlannedPath` for every robot (grid frame), in order: each robot on the
        solution of its own goal."""
        self.check(robots)
        groups: dict[int, tuple[Planner, list[int]]] = {}
        for i, rb in enumerate(robots):
            pl = self.for_goal(rb)
            groups.setdefault(id(pl), (pl, []))[1].append(i)
        if len(groups) == 1 and id(self) in groups:
            return self._plan_own(robots)
        out: list[PlannedPath | None] = [None] * len(robots)
        for pl, idx in groups.values():
            for i, p in zip(idx, pl._plan_own([robots[i] for i in idx]), strict=True):
                out[i] = p
        return out  # type: ignore[return-value]

    def _plan_own(self, robots: Sequence[Robot]) -> list[PlannedPath]:
        t0 = time.perf_counter()
        point = self.solution.point
        field = self.field(point)
        method = self.options.method
        h, w = field.shape
        results: list[PlannedPath | None] = [None] * len(robots)
        todo = []
        shaped: dict[tuple, list[int]] = {}
        for i, rb in enumerate(robots):
            r, c = rb.cell
            if not (0 <= r < h and 0 <= c < w):
                results[i] = failed_path(rb, Status.OFF_MAP, method,
                                         f"the start is off the map ({w} x {h} cells)")
            elif not self.solution.grid.free[r, c]:       # the map's, not the disc space's
                results[i] = failed_path(rb, Status.START_BLOCKED, method,
                                         f"the start lies on an obstacle (cell col={c}, "
                                         f"row={r})")
            elif rb.shape is not None:
                shaped.setdefault(rb.shape.key, []).append(i)
            else:
                todo.append(i)
        for group in shaped.values():
            first = robots[group[0]]
            if first.shape.kind == "circle":
                space = self.solution.space(first.shape)
                paths = self._plan_discs(space.potential, [robots[j] for j in group],
                                         first.shape.radius, space.reason)
            else:
                paths = self._plan_shaped([robots[j] for j in group])
            for i, p in zip(group, paths, strict=True):
                results[i] = p
        for i, p in zip(todo, self._plan_discs(point, [robots[i] for i in todo],
                                                self.solution.radius), strict=True):
            results[i] = p
        for rb, p in zip(robots, results, strict=True):
            p.info.setdefault("planner_seconds", time.perf_counter() - t0)
            self._mark_goal(rb, p)
        return results  # type: ignore[return-value]

    def _goal_sink(self, rb: Robot):
        """The sink a robot descends to: its shape's (a goal tolerance may place it apart
        from the point robots'), else the point potential's strongest."""
        if rb.shape is not None:
            space = self.solution.space(rb.shape)
            if space is not None and space.sink is not None:
                return space.sink
        return min(self.solution.point.sinks, key=lambda e: e.rate)

    def _mark_goal(self, rb: Robot, p: PlannedPath) -> None:
        """Every path names the goal it went to: the goal as asked, or where a goal
        tolerance moved it (the sink), with the goal as asked in ``info``."""
        if len(self.solution.point.sinks) != 1:
            return
        asked = rb.goal if rb.goal is not None else self.solution.goal
        sink = self._goal_sink(rb)
        if cell_of(*asked) == sink.cell:
            p.goal = (float(asked[0]), float(asked[1]))
        else:
            p.goal = (sink.x, sink.y)
            p.info["goal_requested"] = (float(asked[0]), float(asked[1]))

    # -- point robots and discs ----------------------------------------------------------
    def _plan_discs(self, potential: Potential | None, robots: list[Robot], radius: float,
                    no_potential: str = "") -> list[PlannedPath]:
        """Point robots of ``radius`` (cells) down ``potential``, solved on their space."""
        method = self.options.method
        out: list[PlannedPath | None] = [None] * len(robots)
        todo = []
        clear = self.clearance_map.points(np.array([rb.x for rb in robots]),
                                          np.array([rb.y for rb in robots])) if robots else []
        for j, rb in enumerate(robots):
            r, c = rb.cell
            if radius > 0 and clear[j] <= radius:
                out[j] = failed_path(rb, Status.START_BLOCKED, method,
                                     f"the robot's disc at its start reaches into an obstacle "
                                     f"(clearance {clear[j]:.3g} cells, radius {radius:g})")
            elif potential is None:
                out[j] = failed_path(rb, Status.UNREACHABLE, method, no_potential)
            elif not np.isfinite(potential.phi[r, c]):
                out[j] = failed_path(rb, Status.UNREACHABLE, method,
                                     "the start's free region holds no goal" if radius <= 0
                                     else "the start's free region holds no goal for a disc "
                                     f"of radius {radius:g} cells")
            elif (radius > 0 and method != "shortest"
                  and not np.isfinite(self.centre_field(potential, radius).phi[r, c])):
                out[j] = failed_path(rb, Status.UNREACHABLE, method,
                                     f"no chain of cell centres keeping the disc's radius "
                                     f"{radius:g} cells joins the start to the goal (the "
                                     f"shortest method also passes narrower gaps)")
            else:
                todo.append(j)
        field = self.field(potential) if potential is not None else None
        for b0 in range(0, len(todo), BATCH):
            batch = todo[b0:b0 + BATCH]
            for j, p in zip(batch, self._plan_points(field, [robots[j] for j in batch], radius,
                                                     potential), strict=True):
                out[j] = p
        return out  # type: ignore[return-value]

    def _plan_points(self, field: DescentField, robots: list[Robot], radius: float,
                     potential: Potential) -> list[PlannedPath]:
        opts = self.options
        method = opts.method
        w = field.w
        tb = time.perf_counter()
        steps_cap = opts.max_steps or 4 * int(field.solved.sum()) + 16
        unrouted = False          # a disc's route: a start without one has no way that fits
        walk = field if radius <= 0 or method == "shortest" else self.centre_field(potential,
                                                                                  radius)
        if method == "streamline":
            sxy = np.array([[rb.x, rb.y] for rb in robots], dtype=np.float64)
            traced = walk_streamlines(walk, sxy, 2 * steps_cap)
            xs = [t[0] for t in traced]
            ys = [t[1] for t in traced]
            fb = [t[2] for t in traced]
            ok = [t[3] for t in traced]
        elif method == "shortest" and radius > 0:
            xs, ys, ok = self.disc_route(potential, radius).walk([rb.x for rb in robots],
                                                                 [rb.y for rb in robots])
            fb = [0] * len(robots)
            unrouted = True
        else:
            cells = np.array([rb.cell[0] * w + rb.cell[1] for rb in robots], dtype=np.int64)
            route = (self.route(potential, self.clearance_map.field, radius,
                                disc_moves(self.clearance_map, radius))
                     if method == "shortest" else None)
            seqs, fb, ok = walk_cells(walk, cells, successor_rule(walk, method, opts.rho, route),
                                      steps_cap)
            xs = [(s % w).astype(np.float64) for s in seqs]
            ys = [(s // w).astype(np.float64) for s in seqs]
            # a path starts at the start itself, which may lie off its cell centre
            for j, rb in enumerate(robots):
                if xs[j][0] != rb.x or ys[j][0] != rb.y:
                    xs[j] = np.concatenate([[rb.x], xs[j]])
                    ys[j] = np.concatenate([[rb.y], ys[j]])
        if opts.tighten:
            sel = [j for j in range(len(robots)) if ok[j]]
            # a disc's route is on the half-cell lattice, written as it is: it may keep the
            # radius closed through a passage exactly twice as wide (see Keep)
            keep = Keep(self.clearance_map, radius, radius + opts.clearance,
                        exact=method == "shortest" and radius > 0)
            px, py = [xs[j] for j in sel], [ys[j] for j in sel]
            if method == "shortest":          # the route was costed for centred vertices
                px, py = centre(keep, px, py)
            tx, ty = tighten(self.clearance_map.obstacles, px, py, keep,
                             relax=method == "shortest")
            for j, a, b in zip(sel, tx, ty, strict=True):
                xs[j], ys[j] = a, b
        low: dict[int, np.ndarray] = {}
        if opts.tighten and opts.spacing and keep.exact:
            # the segments spacing must not bend by rounding (one query for every path)
            sel = [j for j in range(len(robots)) if ok[j]]
            low = dict(zip(sel, tight_segments(keep, [xs[j] for j in sel], [ys[j] for j in sel]),
                           strict=True))
        per_start = (time.perf_counter() - tb) / max(len(robots), 1)
        out: list[PlannedPath | None] = [None] * len(robots)
        done = []
        for j, rb in enumerate(robots):
            if not ok[j] and unrouted:
                # a disc route holds every way that keeps the radius: none from this start
                out[j] = failed_path(rb, Status.UNREACHABLE, method,
                                     f"no way from the start to the goal keeps the disc's "
                                     f"radius {radius:g} cells from the walls")
                continue
            if not ok[j]:
                out[j] = failed_path(rb, Status.STUCK, method,
                                     f"the descent stopped short of the goal after "
                                     f"{xs[j].size} poses", xs[j], ys[j])
                continue
            if opts.tighten and opts.spacing:
                xs[j], ys[j] = resample(xs[j], ys[j], opts.spacing, keep, low.get(j))
            done.append(j)
        done = self._as_written(robots, xs, ys, done, out)
        finished = self._profile_paths(field, [robots[j] for j in done], [xs[j] for j in done],
                                       [ys[j] for j in done], [fb[j] for j in done], per_start,
                                       radius)
        for j, p in zip(done, finished, strict=True):
            out[j] = p
        return out  # type: ignore[return-value]

    def _as_written(self, robots, xs, ys, done, out) -> list[int]:
        """Round the reached paths ``done`` to paths.csv's precision, valid on the map as
        rounded (:func:`quantise_paths`); one no repair saves is ``stuck`` in ``out``, not
        written.  The map's own walls, not the potential's: a disc's potential lives on its
        configuration space, whose cells a path keeping the radius exactly may cross (the
        radius itself is kept through rounding by the tightening margin, and on a tight
        segment, see :class:`~.tracing.Keep`, by its ends being written as they are)."""
        qx, qy, good = quantise_paths(self.clearance_map.obstacles, [xs[j] for j in done],
                                      [ys[j] for j in done])
        kept = []
        for j, a, b, ok in zip(done, qx, qy, good, strict=True):
            xs[j], ys[j] = a, b
            if ok:
                kept.append(j)
            else:
                out[j] = failed_path(robots[j], Status.STUCK, self.options.method,
                                     f"the path touches a wall once rounded to the "
                                     f"{POSE_DECIMALS} decimals paths.csv writes", a, b)
        return kept

    def _profile_paths(self, field: DescentField, rbs: list[Robot], xs, ys, fallbacks,
                       seconds: float, radius: float = 0.0) -> list[PlannedPath]:
        """Potential, speed (Eq. 25), headings and clearance of many reached paths at once.

        The clearance is the exact distance from the polyline, as written, to the nearest
        blocked square, less the robot's radius: what its disc keeps.
        """
        if not rbs:
            return []
        h, w = field.shape
        lengths = np.array([x.size for x in xs])
        bounds = np.concatenate([[0], np.cumsum(lengths)])
        x = np.concatenate(xs)
        y = np.concatenate(ys)
        rr, cc = cells_of(x, y)
        rr, cc = np.clip(rr, 0, h - 1), np.clip(cc, 0, w - 1)
        # the potential at a pose: bilinear where it can be, the cell's value otherwise
        phi = _phi_at_cells(field, rr, cc)
        pb = field.interpolate(field.phi_or_inf, x, y)
        phi = np.where(np.isfinite(pb), pb, phi)
        spd, tm = speed_profiles(x, y, phi, bounds, self.speed, field.reference_gradient,
                                 self.solution.frame.cell_size)
        # heading of the step arriving at each pose; the first pose: the start's theta or the
        # heading of the first step
        seg = np.degrees(np.arctan2(-np.diff(y), np.diff(x))) if x.size > 1 else np.zeros(0)
        th = np.zeros(x.size)
        th[1:] = seg
        clearance = self.clearance_map.polyline_clearance(x, y, bounds) - radius
        if radius > 0:
            # a disc through a passage exactly twice its radius wide touches both walls: it
            # keeps the radius to the float tolerance EPS, reported as 0, not -1e-16
            clearance[(clearance < 0) & (clearance >= -EPS)] = 0.0
        out = []
        method = self.options.method
        for j, rb in enumerate(rbs):
            a, b = bounds[j], bounds[j + 1]
            t = th[a:b].copy()
            if b - a >= 2:
                t[0] = seg[a] if rb.theta is None else rb.theta
            else:
                t[:] = rb.theta if rb.theta is not None else 0.0
            if rb.goal_theta is not None:     # a point turns freely: it ends at the heading
                t[-1] = rb.goal_theta
            out.append(PlannedPath(name=rb.name, status=Status.REACHED, x=x[a:b], y=y[a:b],
                                   theta=t, phi=phi[a:b], speed=spd[a:b], time=tm[a:b],
                                   start=(rb.x, rb.y), goal=(float(cc[b - 1]), float(rr[b - 1])),
                                   seconds=seconds, min_clearance=float(clearance[j]),
                                   fallbacks=int(fallbacks[j]), method=method, shape=rb.shape))
        return out

    # -- shaped robots ----------------------------------------------------------------
    def _shaped_planner(self, robot: Robot):
        key = robot.shape.key
        got = self._shaped.get(key)
        if got is None:
            space = self.solution.space(robot.shape)
            cs = ConfigurationSpace(self.solution.grid.free, robot.shape, tables=space.tables,
                                    cfree=space.cfree)
            distance = goal_distance(cs, self._goal_sink(robot).cell)
            # the complete search keeps the clearance the robot's circumscribed disc would
            # (Nav2's inflation of the centre's distance), where the space allows
            rc = float(cs.fp.radius)
            clearance = self._asked.for_radius(self.solution.frame, rc).clearance
            cost = None if clearance <= 0 else inflation_cost(
                self.solution.grid.free, inscribed_radius(cs.fp.outline), rc + clearance,
                self.solution.frame.cell_size)
            got = self._shaped[key] = (space, cs, ShapeMotionPlanner(cs, cost), distance)
        return got

    def _plan_shaped(self, robots: list[Robot]) -> list[PlannedPath]:
        """Rigid robots of one shape: their potential's global path, then the 3-DOF motion."""
        t0 = time.perf_counter()
        space, cs, motions, distance = self._shaped_planner(robots[0])
        cpot = space.potential
        out = []
        for rb in robots:
            r, c = rb.cell
            tr = time.perf_counter()
            if not space.cfree[r, c]:
                # the lattice's cell is too tight; the exact disc may still fit and connect
                cert = self._disc_certificate(rb, cs.fp, time.perf_counter() - tr)
                out.append(cert if cert is not None else
                           failed_path(rb, Status.NO_FEASIBLE_POSE, "shaped",
                                       "no collision-free heading at the start"))
                continue
            if cpot is None or not np.isfinite(cpot.phi[r, c]):
                # the potential's cells are 4-connected; the lattice's diagonal moves may
                # still cross a corner between two regions of it, so the search decides
                # wherever the corner-crossing distance joins start and goal
                cert = self._disc_certificate(rb, cs.fp, time.perf_counter() - tr)
                if cert is None and np.isfinite(distance[r, c]) and cpot is not None:
                    sink = cpot.sinks[0]
                    res = motions.plan((rb.x, rb.y, rb.theta), [sink.cell], (sink.x, sink.y),
                                       follow=False)
                    out.append(self._shaped_motion(rb, cs, res, {
                        "searches": res.searches, "bitmap_limited": 0,
                        "expansions": res.expansions, "headings": cs.fp.K, "how": res.how},
                        tr))
                    continue
                out.append(cert if cert is not None else
                           failed_path(rb, Status.UNREACHABLE, "shaped",
                                       space.reason or NOT_CONNECTED))
                continue
            field = self.field(cpot)
            route = self.route(cpot, ndimage.distance_transform_edt(space.cfree) - 0.5)
            cells, _, ok = walk_cells(field, np.array([r * field.w + c]),
                                      successor_rule(field, "shortest", route=route),
                                      4 * int(field.solved.sum()) + 16)
            seq = [(int(v // field.w), int(v % field.w)) for v in cells[0]]
            sink = cpot.sinks[0]
            pose = (rb.x, rb.y, rb.theta)
            res = motions.plan(pose, seq, (sink.x, sink.y), complete=False)
            info = {"searches": res.searches, "bitmap_limited": res.bitmap_limited,
                    "expansions": res.expansions, "headings": cs.fp.K, "how": res.how}
            if res.status != Status.REACHED:
                # where the robot's circumscribed disc connects start and goal, it reaches
                # the goal by the disc's path (one route per radius, and a path that keeps
                # its clearance); the lattice search decides only where the disc cannot go
                cert = self._disc_certificate(rb, cs.fp, time.perf_counter() - tr)
                if cert is not None:
                    cert.info = {**info, **cert.info}
                    out.append(cert)
                    continue
                res = motions.plan(pose, seq, (sink.x, sink.y), follow=False)
                info.update(searches=info["searches"] + res.searches,
                            expansions=info["expansions"] + res.expansions, how=res.how)
            out.append(self._shaped_motion(rb, cs, res, info, tr))
        for p in out:
            p.info.setdefault("shape_seconds", time.perf_counter() - t0)
        return out


    def _shaped_motion(self, rb: Robot, cs, res, info: dict, t0: float) -> PlannedPath:
        """The path of a shaped robot's motion, reached or not, with how it was planned."""
        if res.status != Status.REACHED:
            p = failed_path(rb, res.status, "shaped", res.reason, res.x, res.y)
            p.theta = res.theta
            p.fallbacks = res.searches
            p.info.update(info)
            return p
        x, y, th = res.x, res.y, res.theta
        if self.options.spacing:
            x, y, th = resample_poses(x, y, th, self.options.spacing, cs.fp.radius)
        p = self._shaped_path(rb, cs.fp, x, y, th, time.perf_counter() - t0, res.searches)
        p.info.update(info)
        return p

    def _goal_heading(self, rb: Robot, x, y, th):
        """The poses ``x, y, th`` of a reached shaped path made to end in the robot's goal
        heading: a turn on the spot at the goal where the footprint clears it (either way
        round), else a lattice search from the end to a pose on the goal cell at that
        heading and a turn on the spot there.  A string says why the heading cannot be
        reached at the goal."""
        x, y, th = (list(np.asarray(v, dtype=np.float64)) for v in (x, y, th))
        want = float(rb.goal_theta)
        space, cs, motions, _ = self._shaped_planner(rb)
        fp, free = cs.fp, self.solution.grid.free
        end = (x[-1], y[-1], th[-1])
        turned = self._turn_at(fp, free, end, want)
        if turned is not None:
            return x + [p[0] for p in turned], y + [p[1] for p in turned], \
                th + [p[2] for p in turned]
        sink = self._goal_sink(rb)
        why = (f"the robot reached the goal but cannot turn to its goal heading there "
               f"(grid {want:.1f} degrees)")
        if cs.too_big:
            return why
        joined = motions._join(end[0], end[1], end[2])
        if joined is None:
            return why + "; the end pose does not join the pose lattice"
        from .shapes.search import _back, _whole_graph

        whole = _whole_graph(cs, motions.cost)
        node = whole.arc_at(*joined)
        k_goal = fp.heading_index(want)
        targets = [n for n in whole.nodes_on_cell(sink.cell) if whole.holds(int(n), k_goal)]
        if node < 0 or not targets:
            return why + f" nor at any lattice position of the goal cell ({fp.K} headings)"
        from scipy.sparse.csgraph import dijkstra

        dist, pred = dijkstra(whole.graph, directed=False, indices=node,
                              return_predecessors=True)
        best = min(targets, key=lambda n: dist[n])
        if not np.isfinite(dist[best]):
            return why + "; no lattice path leads to a pose on the goal cell at that heading"
        poses = whole.poses(_back(pred, int(best))[::-1], joined)
        ix, iy, k = poses[-1]
        step = 1 if wrap_degrees(fp.theta(k_goal) - fp.theta(k)) > 0 else -1
        while k % fp.K != k_goal:          # within the last arc, which holds k_goal
            k = (k + step) % fp.K
            poses.append((ix, iy, k))
        sub = fp.sub
        route = [(a / sub, b / sub, fp.theta(c)) for a, b, c in poses]
        last = route[-1]
        tail = self._turn_at(fp, free, last, want)
        if tail is None:
            return why + f" (the lattice pose there turns to {fp.theta(k_goal):.1f} degrees)"
        route += tail
        goal = (float(sink.x), float(sink.y), want)
        if motion_is_clear(free, fp.outline, fp.radius, route[-1], goal):
            route.append(goal)          # from the lattice's position to the goal itself
        return x + [p[0] for p in route], y + [p[1] for p in route], th + [p[2] for p in route]

    @staticmethod
    def _turn_at(fp, free, pose, want):
        """The poses of a turn on the spot from ``pose`` to heading ``want`` that the
        footprint clears, or ``None``."""
        for way in _turns(pose[2], want):
            steps, prev, ok = [], pose, True
            for t in way:
                nxt = (pose[0], pose[1], t)
                if not motion_is_clear(free, fp.outline, fp.radius, prev, nxt):
                    ok = False
                    break
                steps.append(nxt)
                prev = nxt
            if ok:
                return steps
        return None

    def _disc_certificate(self, rb: Robot, fp, seconds: float) -> PlannedPath | None:
        """The robot on its circumscribed disc's path (:mod:`.shapes.certificate`), or None
        where that disc does not connect its start to the goal."""
        rc = float(fp.radius)
        sink = self._goal_sink(rb)
        cert = self._certificates.get((rc, sink))
        if cert is None:
            clearance = self._asked.for_radius(self.solution.frame, rc).clearance
            cert = self._certificates[(rc, sink)] = DiscCertificate(
                self.clearance_map, sink, rc, clearance)
        got = cert.poses(rb.x, rb.y, rb.theta, self.options.spacing)
        if got is None:
            return None
        x, y, th = got
        p = self._shaped_path(rb, fp, x, y, th, seconds, 1)
        p.info["how"] = "circumscribed disc"
        return p

    def _shaped_path(self, rb: Robot, fp, x, y, th, seconds: float, searches: int
                     ) -> PlannedPath:
        """A reached shaped path from its poses: φ, speed (Eq. 25; a turn on the spot takes
        as long as its farthest point's arc) and the footprint's own clearance."""
        if rb.goal_theta is not None:
            got = self._goal_heading(rb, x, y, th)
            if isinstance(got, str):
                p = failed_path(rb, Status.NO_FEASIBLE_POSE, "shaped", got, x, y)
                p.theta = np.asarray(th, dtype=np.float64)
                return p
            x, y, th = got
        x, y, th = distinct_poses(x, y, th)
        field = self.field(self.solution.point)
        rr, cc = cells_of(x, y)
        phi = _phi_at_cells(field, np.clip(rr, 0, field.h - 1), np.clip(cc, 0, field.w - 1))
        dth = np.radians(np.abs(wrap_degrees(np.diff(th))))
        eff = np.maximum(np.hypot(np.diff(x), np.diff(y)), dth * float(fp.radius))
        cum = np.concatenate([[0.0], np.cumsum(eff)])
        spd, tm = speed_profile(cum, np.zeros_like(cum), phi, self.speed,
                                field.reference_gradient, self.solution.frame.cell_size)
        clear = footprint_clearance(self.solution.grid.free, fp.outline, x, y, th)
        sink = self._goal_sink(rb)
        return PlannedPath(name=rb.name, status=Status.REACHED, x=x, y=y, theta=th, phi=phi,
                           speed=spd, time=tm, start=(rb.x, rb.y), goal=(sink.x, sink.y),
                           seconds=seconds, min_clearance=clear, fallbacks=searches,
                           method="shaped", shape=rb.shape)


def _turns(a: float, b: float) -> list[list[float]]:
    """Ways to turn on the spot from heading ``a`` to ``b`` (degrees): the short way, then
    the long way round in steps under 180 degrees (a motion turns the short way)."""
    d = wrap_degrees(b - a)
    if abs(d) < 1e-9:
        return [[]]
    other = d - 360.0 if d > 0 else d + 360.0
    return [[a + d], [a + other / 3.0, a + 2.0 * other / 3.0, a + other]]


#: Poses closer than this to the one before (cells, and degrees) are the same pose.
_SAME_POSE = (1e-6, 1e-3)


def distinct_poses(x, y, th) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The poses without those that repeat the pose before them (within :data:`_SAME_POSE`):
    a path never starts with its start twice, nor stands still between two poses.  The
    last pose is kept (it is the goal) in place of the one it repeats."""
    x, y, th = (np.asarray(v, dtype=np.float64) for v in (x, y, th))
    if x.size < 2:
        return x, y, th
    keep = np.ones(x.size, bool)
    last = 0
    for i in range(1, x.size):
        if (np.hypot(x[i] - x[last], y[i] - y[last]) <= _SAME_POSE[0]
                and abs(wrap_degrees(th[i] - th[last])) <= _SAME_POSE[1]):
            if i == x.size - 1:
                keep[last] = last == 0     # the goal stands for the pose it repeats
                keep[i] = True
            else:
                keep[i] = False
            continue
        last = i
    return x[keep], y[keep], th[keep]

def _phi_at_cells(field: DescentField, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
    """φ of the cells (NaN where not solved)."""
    phi = field.phi_or_inf[rows, cols]
    return np.where(np.isfinite(phi), phi, np.nan)


def plan(solution: Solution, robots: Sequence[Robot], options: PlannerOptions | None = None,
         speed: SpeedOptions | None = None) -> list[PlannedPath]:
    """Plan every robot on ``solution`` once (see :class:`Planner` to plan again later)."""
    return Planner(solution, options, speed).plan(robots)
