"""Driving the base: the navigation map, named places, SE(2) plans and closed-loop driving.

**The navigation map** is the room's laser map (walls, table legs, bins:
what the scanner sees 0.38 m up) plus what the laser cannot see but the
robot must not drive into: every memorised table top (the torso would hit
it) and the bins taught to the robot. It is rebuilt from the localisation
map and the knowledge store for every drive, so what was just learned
counts.

**Places.** A goal is a :class:`Goal`: where the base should end, and
optionally a *staging* pose from which the last stretch is a straight,
slow docking move. Planning margins cannot bring the base to a table edge
or beside a bin (a 5 cm margin plus the footprint check's slack is more
than the room there), so the planner plans to the staging pose and the
dock is checked exactly: the base box and the stowed arm (plan-view
boxes, :mod:`skills.services.body`) against the laser map's cells with a
small margin, and the torso, which stands over the base's back half and
cannot go under a table top, against the table tops. Named places:

- ``table``: facing the memorised table at working distance
  (``standoff``, base front to table edge), on the side that brings a
  point of interest within the arm's reach, else the side nearest the
  robot (:func:`planning.base.table_approaches` proposes the sides);
- ``burnable_bin`` / ``unburnable_bin``: facing the bin with its centre
  ``BIN_REACH`` in front of the base, where the arm drops into its
  opening (from the heading nearest the robot that fits);
- a :class:`~skills.types.Pose2D`: planned to directly.

**Driving** (:meth:`Navigation.go`): the path from
:class:`planning.base.BasePlanner` (with a footprint wide enough for the
stowed arm), timed by :func:`planning.base.velocity_profile`, followed by
a feedback loop on ``base.command_velocity`` paced by the robot's clock
(feed-forward velocity plus a proportional pull towards the timed
reference, on the localised pose), with a laser update every
``UPDATE_EVERY`` seconds. A drive whose tracking error grows past
``REPLAN_ERROR`` stops and plans again from where it is. It ends with a
settle loop until the pose is within tolerance. A docked base first backs
straight out (the planner cannot start that close to a table). Halting
(the token cancelled) ramps the velocity down and stops.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from executive.worker import Cancelled
from planning.base import (BaseLimits, BasePlanner, Footprint, FootprintChecker, OccupancyGrid, Rect,
                           table_approaches, velocity_profile)
from planning.seeding import seed_ompl
from skills.services.body import body
from skills.services.driving import PERIOD, stop_smoothly
from skills.types import Pose2D

BIN_REACH = 0.45           # m from the base centre (straight ahead) to a bin's centre when dropping into it
STAGING = 0.30             # m further back than a docked pose: where the planner plans to
SHIFTS = (0.0, 0.1, -0.1, 0.2, -0.2)   # m along a table side, tried in turn for a docked pose
UNSEEN_DEPTH = 0.35        # m behind a laser return that unseen cells count as solid (a bin is 0.32 m across)
REACH = 0.50               # m into a table the arm reaches from a docked pose (measured by IK: top grasps)
UPDATE_EVERY = 1.0         # s of driving between two laser updates
REPLAN_ERROR = 0.25        # m off the timed reference: stop and plan again
GAIN = 1.5                 # 1/s, pull towards the reference
TOLERANCE = (0.015, np.radians(1.5))   # m, rad: a goal is reached within these
SETTLE_TIME = 4.0          # s at most to settle onto the goal
UNDOCK_DIRECTIONS = (0.0, np.pi / 4, -np.pi / 4, np.pi / 2, -np.pi / 2)   # rad from straight back, tried in turn


class NavigationError(RuntimeError):
    """The base cannot get there; the message says why and what to do."""


@dataclass(frozen=True)
class Goal:
    """Where the base should end (map frame x, y, yaw), reached through ``staging`` if given."""

    name: str
    pose: np.ndarray
    staging: np.ndarray | None = None


@dataclass(frozen=True)
class Bin:
    """A bin the robot was taught: centre (map frame), size, and what it accepts."""

    name: str
    position: np.ndarray
    radius: float
    height: float


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def table_rect(pose: np.ndarray, size) -> Rect:
    """The plan view of a table top from its 4x4 frame and (length, width)."""
    return Rect(float(pose[0, 3]), float(pose[1, 3]), float(size[0]), float(size[1]),
                float(np.arctan2(pose[1, 0], pose[0, 0])))


def _inside(points: np.ndarray, pose, box, pad: float) -> np.ndarray:
    """Which of ``points`` (N, 2) lie in plan-view ``box`` (x0, x1, y0, y1 in the frame of ``pose``) grown by ``pad``."""
    c, s = np.cos(pose[2]), np.sin(pose[2])
    d = points - np.asarray(pose[:2])
    u, v = c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]
    x0, x1, y0, y1 = box
    return (u >= x0 - pad) & (u <= x1 + pad) & (v >= y0 - pad) & (v <= y1 + pad)


def _rect_box(r: Rect) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    return np.array([r.x, r.y, r.yaw]), (-r.length / 2, r.length / 2, -r.width / 2, r.width / 2)


class Navigation:
    """The base service; see the module docstring."""

    def __init__(self, base, clock, localisation, knowledge: Callable[[], object], *,
                 limits: BaseLimits = BaseLimits(v_max=0.4, w_max=0.8, a_max=0.4, j_max=2.0),
                 margin: float = 0.05, dock_margin: float = 0.02, seed: int | None = None,
                 repeatable: bool = False):
        self.base, self.clock, self.localisation = base, clock, localisation
        self.repeatable = repeatable         # plan budgets counted in work (planning.budget), not wall seconds
        self._knowledge = knowledge
        self.limits, self.margin, self.dock_margin = limits, margin, dock_margin
        b = body()
        self.body = b
        self._base_box = (-b.footprint[0] / 2, b.footprint[0] / 2, -b.footprint[1] / 2, b.footprint[1] / 2)
        # The planner's footprint is a rectangle centred on the pose it plans; the base with its
        # stowed arm is not centred on the base frame (the arm hangs at the right side), so plans are
        # made for the centre of the box around both, a fixed offset in the base frame away.
        x0, x1 = min(self._base_box[0], b.stowed_arm[0]), max(self._base_box[1], b.stowed_arm[1])
        y0, y1 = min(self._base_box[2], b.stowed_arm[2]), max(self._base_box[3], b.stowed_arm[3])
        self.footprint = Footprint(x1 - x0, y1 - y0)
        self._centre = np.array([(x0 + x1) / 2, (y0 + y1) / 2])
        if seed is not None:
            seed_ompl(seed)
        self._lock = threading.Lock()
        self.last_command = np.zeros(3)

    # ------------------------------------------------------------------ what is where
    def tables(self) -> dict[str, tuple[np.ndarray, tuple[float, float], float]]:
        """Memorised tables by name: (4x4 pose in the map, (length, width), height)."""
        k = self._knowledge()
        out = {}
        for name in k.names("table/"):
            if name.endswith("/pose"):
                arrays, meta = k.get(name)
                out[name[len("table/"):-len("/pose")]] = (arrays["pose"], tuple(meta["size"]), float(meta["height"]))
        return out

    def bins(self) -> dict[str, Bin]:
        """Taught bins by what they accept (``burnable``, ``unburnable``)."""
        k = self._knowledge()
        out = {}
        for name in k.names("bins/"):
            arrays, meta = k.get(name)
            kind = name[len("bins/"):]
            out[kind] = Bin(kind, np.asarray(arrays["position"], float)[:2], float(meta["radius"]),
                            float(meta["height"]))
        return out

    def maps(self) -> tuple[OccupancyGrid, OccupancyGrid, list[Rect]]:
        """(navigation map, laser map with the unseen filled in, table tops): see the module docstring."""
        laser = self.localisation.room_map
        if laser is None:
            raise NavigationError("no room map to navigate in: map the room first (map_room, part of learn_table)")
        tops = [table_rect(pose, size) for pose, size, _ in self.tables().values()]
        rects = tops + [Rect(float(b.position[0]), float(b.position[1]), 2 * b.radius, 2 * b.radius)
                        for b in self.bins().values()]
        extra = OccupancyGrid.from_boxes(laser.bounds, rects, laser.resolution, border=True)
        # The laser sees only the near side of things: the unseen cells just behind what it hit (a bin's
        # far half) are taken as solid. Not all the unseen: a bin's shadow reaches the walls, and the
        # whole of it would wall the table off from where the room was mapped.
        behind = laser.unknown() & (OccupancyGrid(laser.occupied, laser.resolution, laser.origin).clearance()
                                    <= UNSEEN_DEPTH)
        solid = laser.occupied | behind
        grid = OccupancyGrid(solid | extra.occupied[:laser.shape[0], :laser.shape[1]], laser.resolution, laser.origin)
        return grid, OccupancyGrid(solid, laser.resolution, laser.origin), tops

    # ------------------------------------------------------------------ checks
    def fits(self, pose, laser: OccupancyGrid, tops: list[Rect], margin: float | None = None,
             cells: np.ndarray | None = None) -> str | None:
        """Why the docked base (box, stowed arm, torso) does not fit at ``pose``; None if it does.

        ``cells``: the laser map's surface points to check against (default: all of them).
        """
        margin = self.dock_margin if margin is None else margin
        if cells is None:
            cells = laser.occupied_points() if laser.occupied.any() else np.zeros((0, 2))
        pad = margin + laser.resolution / 2
        for what, box in (("base", self._base_box), ("stowed arm", self.body.stowed_arm)):
            hit = _inside(cells, pose, box, pad)
            if hit.any():
                x, y = cells[np.flatnonzero(hit)[0]]
                return f"the {what} would touch what the laser map holds at ({x:.2f}, {y:.2f})"
        x0, x1, y0, y1 = self.body.torso
        corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
        c, s = np.cos(pose[2]), np.sin(pose[2])
        world = corners @ np.array([[c, s], [-s, c]]) + np.asarray(pose[:2])
        for top in tops:
            centre, box = _rect_box(top)
            if _inside(world, centre, box, margin).any() or _inside(np.array([[top.x, top.y]]), pose,
                                                                     self.body.torso, 0.0).any():
                return "the torso would go under a table top"
        return None

    def _line_fits(self, a, b, laser, tops, cells: np.ndarray | None = None) -> str | None:
        n = max(2, int(np.ceil(np.hypot(*(np.asarray(b[:2]) - a[:2])) / 0.02)) + 1)
        for t in np.linspace(0.0, 1.0, n):
            why = self.fits(np.asarray(a) + t * (np.asarray(b) - np.asarray(a)), laser, tops, cells=cells)
            if why is not None:
                return why
        return None

    # ------------------------------------------------------------------ places
    def table_goals(self, pose: np.ndarray, size, *, toward=None, standoff: float = 0.02,
                    name: str = "table", reach: float = REACH) -> list[Goal]:
        """Docked poses facing the table (4x4 ``pose``, ``size``), best first; ``toward`` a map (x, y).

        Per side (best first: the point of interest within ``reach`` of the
        edge, nearest), the pose centred on the point, then shifted along
        the side up to ``SHIFTS`` (a bin or a wall may crowd the ideal one),
        each with the staging pose ``STAGING`` or further back.
        """
        grid, laser, tops = self.maps()
        planner = FootprintChecker(grid, self.footprint, self.margin)
        rect = table_rect(pose, size)
        here = self.localisation.pose()
        sides = table_approaches(rect, standoff=standoff, dock=STAGING, target=toward, robot=(here.x, here.y))
        sides.sort(key=lambda a: a.reach > reach)           # stable: in reach first, order kept
        out, why = [], []
        for a in sides:
            heading = np.array([np.cos(a.pose[2]), np.sin(a.pose[2])])
            along = np.array([-heading[1], heading[0]])
            half_side = (rect.width if a.side in ("+x", "-x") else rect.length) / 2
            problem = None
            for shift in SHIFTS:
                docked = np.r_[a.pose[:2] + shift * along, a.pose[2]]
                if abs(np.dot(docked[:2] - [rect.x, rect.y], along)) > half_side:
                    continue                                   # the base would stick out past the corner
                problem = self.fits(docked, laser, tops)
                if problem is not None:
                    continue
                for back in (STAGING, STAGING + 0.15):
                    staging = np.r_[docked[:2] - back * heading, docked[2]]
                    if not planner.free(*self._shift(staging, 1)[0]):
                        problem = "no room to stage before docking"
                        continue
                    problem = self._line_fits(staging, docked, laser, tops)
                    if problem is None:
                        out.append(Goal(f"{name} side {a.side}", docked, staging))
                        break
                if problem is None:
                    break
            if problem is not None:
                why.append(f"side {a.side}: {problem}")
        if not out:
            raise NavigationError(f"no side of {name} can be approached: {'; '.join(why)}")
        return out

    def memorised_table(self, name: str) -> tuple[np.ndarray, tuple[float, float], float]:
        tables = self.tables()
        if name not in tables:
            known = ", ".join(sorted(tables)) or "none"
            raise NavigationError(f"no memorised table {name!r} (known: {known}); learn it first (learn_table)")
        return tables[name]

    def bin_goals(self, kind: str) -> list[Goal]:
        """Poses facing the ``kind`` bin (burnable, unburnable) with it ``BIN_REACH`` ahead, nearest first."""
        bins = self.bins()
        if kind not in bins:
            raise NavigationError(f"no {kind} bin was taught (taught: {', '.join(sorted(bins)) or 'none'}); "
                                  f"teach the bins first (teach_bins)")
        b = bins[kind]
        _, laser, tops = self.maps()
        # the bin itself is in the laser map; leave its own cells out of the docking check
        clear = laser.without(Rect(float(b.position[0]), float(b.position[1]), 2 * b.radius + 0.04,
                                   2 * b.radius + 0.04))
        planner = FootprintChecker(self.maps()[0], self.footprint, self.margin)
        here = self.localisation.pose()
        out = []
        for yaw in np.linspace(-np.pi, np.pi, 16, endpoint=False):
            heading = np.array([np.cos(yaw), np.sin(yaw)])
            pose = np.r_[b.position - BIN_REACH * heading, yaw]
            staging = np.r_[pose[:2] - STAGING * heading, yaw]
            if self.fits(pose, clear, tops) is None and planner.free(*self._shift(staging, 1)[0]) \
                    and self._line_fits(staging, pose, clear, tops) is None:
                out.append(Goal(f"{kind} bin", pose, staging))
        if not out:
            raise NavigationError(f"the {kind} bin at ({b.position[0]:.2f}, {b.position[1]:.2f}) cannot be "
                                  f"approached from any side: something stands around it")
        out.sort(key=lambda g: float(np.hypot(*(g.staging[:2] - [here.x, here.y]))))
        return out

    # ------------------------------------------------------------------ driving
    def go(self, goals: list[Goal], token, progress: Callable[[float, str], None] | None = None) -> Pose2D:
        """Drive to the first of ``goals`` that can be planned to; the localised pose at the end."""
        grid, laser, tops = self.maps()
        planner = BasePlanner(grid, self.footprint, margin=self.margin, repeatable=self.repeatable)
        start = self._undock(planner, laser, tops, token)
        failures = []
        for goal in goals:
            target = goal.staging if goal.staging is not None else goal.pose
            path = planner.plan(self._shift(start, 1)[0], self._shift(target, 1)[0], time_budget=2.0)
            if not path:
                failures.append(f"{goal.name}: {path.message}")
                continue
            self._follow(self._shift(path.poses, -1), planner, token, progress, goal.name)
            if goal.staging is not None:
                self._straight(goal.pose, token, slow=True)
            return self._settle(goal.pose, token)
        raise NavigationError("no way there: " + " | ".join(failures))

    def _undock(self, planner: BasePlanner, laser, tops, token) -> np.ndarray:
        """The current pose, after moving straight out if the planner cannot start there.

        Backing out comes first; the base is holonomic, so when something
        stands behind it (a bin behind a base docked at a table corner) it
        slides out sideways or diagonally instead.
        """
        here = self.here()
        if planner.checker.free(*self._shift(here, 1)[0]):
            return here
        # what the docked base stands close to (the table edge, the bin) is what it moves away from
        cells = laser.occupied_points()
        near = np.zeros(len(cells), bool)
        for box in (self._base_box, self.body.stowed_arm):
            near |= _inside(cells, here, box, 0.1)
        for turn in UNDOCK_DIRECTIONS:
            away = np.array([np.cos(here[2] + np.pi + turn), np.sin(here[2] + np.pi + turn)])
            for distance in np.arange(0.05, 0.61, 0.05):
                pose = np.r_[here[:2] + distance * away, here[2]]
                # free with 3 cm to spare each way: the base ends near, not exactly at, the pose
                spare = [pose + d for d in ((0.03, 0, 0), (-0.03, 0, 0), (0, 0.03, 0), (0, -0.03, 0), (0, 0, 0))]
                if np.all(planner.checker.free_many(self._shift(np.array(spare), 1))):
                    if self._line_fits(here, pose, laser, tops, cells=cells[~near]) is not None:
                        break
                    self._straight(pose, token, slow=True)
                    # at rest before planning: a tracked move ends holding its last (feedback) command, which
                    # would creep the base on while the path is planned, and after a plan that fails
                    self._stop()
                    return self.here()
        raise NavigationError(f"the base at ({here[0]:.2f}, {here[1]:.2f}) is boxed in: moving out 0.6 m backwards, "
                              f"sideways or diagonally does not free it; move it by hand or clear the way")

    def _shift(self, poses, sign: float) -> np.ndarray:
        """Base poses to planning poses (sign +1) or back (-1): the footprint centre's offset."""
        p = np.atleast_2d(np.asarray(poses, float)).copy()
        c, s = np.cos(p[:, 2]), np.sin(p[:, 2])
        dx, dy = sign * self._centre
        p[:, 0] += c * dx - s * dy
        p[:, 1] += s * dx + c * dy
        return p

    def here(self) -> np.ndarray:
        p = self.localisation.pose()
        return np.array([p.x, p.y, p.yaw])

    def _command(self, world_velocity, yaw) -> None:
        c, s = np.cos(yaw), np.sin(yaw)
        vx, vy, wz = world_velocity
        body_v = np.array([c * vx + s * vy, -s * vx + c * vy, wz])
        lin = np.hypot(*body_v[:2])
        if lin > self.limits.v_max:
            body_v[:2] *= self.limits.v_max / lin
        body_v[2] = np.clip(body_v[2], -self.limits.w_max, self.limits.w_max)
        self.base.command_velocity(*body_v)
        self.last_command = body_v

    def _stop(self) -> None:
        stop_smoothly(self.base, self.clock, self.last_command)
        self.last_command = np.zeros(3)

    def _track(self, traj, token, progress, label: str) -> float:
        """Follow a timed trajectory; returns the largest tracking error seen (stops early past REPLAN_ERROR)."""
        t0 = self.clock.now()
        last_update = t0
        worst = 0.0
        poses = traj.poses.copy()
        poses[:, 2] = np.unwrap(poses[:, 2])
        try:
            while True:
                if token.cancelled:
                    raise Cancelled()
                now = self.clock.now()
                t = now - t0
                if t >= traj.duration:
                    break
                ref = np.array([np.interp(t, traj.t, poses[:, i]) for i in range(3)])
                vel = np.array([np.interp(t, traj.t, traj.velocities[:, i]) for i in range(3)])
                here = self.here()
                err = ref - here
                err[2] = wrap(err[2])
                worst = max(worst, float(np.hypot(*err[:2])))
                if worst > REPLAN_ERROR:
                    break
                self._command(vel + GAIN * err, here[2])
                if progress is not None:
                    progress(t / max(traj.duration, 1e-9), label)
                if now - last_update >= UPDATE_EVERY:
                    self.localisation.update()
                    last_update = now
                self.clock.sleep(PERIOD)
        except BaseException:
            self._stop()
            raise
        return worst

    def _follow(self, poses, planner: BasePlanner, token, progress, label: str) -> None:
        for _ in range(3):
            traj = velocity_profile(poses, self.limits, dt=PERIOD)
            worst = self._track(traj, token, progress, f"driving to {label}")
            if worst <= REPLAN_ERROR:
                return
            self._stop()
            self.localisation.update()
            path = planner.plan(self._shift(self.here(), 1)[0], self._shift(poses[-1], 1)[0], time_budget=2.0)
            if not path:
                raise NavigationError(f"lost the path to {label} ({worst:.2f} m off) and cannot plan again: "
                                      f"{path.message}")
            poses = self._shift(path.poses, -1)
        raise NavigationError(f"could not follow the path to {label}: tracking error kept growing past "
                              f"{REPLAN_ERROR} m (is the base blocked?)")

    def _straight(self, pose, token, slow: bool = False) -> None:
        here = self.here()
        target = np.asarray(pose, float).copy()
        target[2] = here[2] + wrap(target[2] - here[2])
        limits = BaseLimits(v_max=0.15, w_max=0.4, a_max=0.3, j_max=2.0) if slow else self.limits
        traj = velocity_profile(np.array([here, target]), limits, dt=PERIOD)
        if self._track(traj, token, None, "docking") > REPLAN_ERROR:
            self._stop()
            raise NavigationError("the straight move was blocked (tracking error past "
                                  f"{REPLAN_ERROR} m): something is in the way")

    def _settle(self, goal, token) -> Pose2D:
        """Localise, then hold a proportional pull onto ``goal`` until within tolerance."""
        self.localisation.update()
        deadline = self.clock.now() + SETTLE_TIME
        try:
            while True:
                if token.cancelled:
                    raise Cancelled()
                here = self.here()
                err = np.asarray(goal, float) - here
                err[2] = wrap(err[2])
                if np.hypot(*err[:2]) <= TOLERANCE[0] and abs(err[2]) <= TOLERANCE[1]:
                    break
                if self.clock.now() > deadline:
                    break
                cmd = np.clip(GAIN * err, [-0.1, -0.1, -0.3], [0.1, 0.1, 0.3])
                self._command(cmd, here[2])
                self.clock.sleep(PERIOD)
        finally:
            self._stop()
        self.localisation.update()
        return self.localisation.pose()

    def halt(self) -> None:
        """Stop the base now, smoothly (for a halted skill whose worker is gone)."""
        self._stop()


def build(services, config) -> Navigation:
    return Navigation(services.base, services.clock, services.localisation, lambda: services.knowledge,
                      seed=config.get("seed"), repeatable=config.get("timing") == "repeatable")
