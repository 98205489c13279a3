"""Base path planning in SE(2): OMPL RRT-Connect over the occupancy grid, then smoothing.

The base is holonomic, so any (x, y, yaw) path is drivable; what limits it
is the footprint (:mod:`planning.base.footprint`) among the map's obstacles.
:class:`BasePlanner` plans with RRT-Connect in OMPL's ``SE2StateSpace``
(bounded by the map), validating poses with the footprint test and whole
motions in one vectorised call, at steps of a quarter map cell (turns in
place included: a yaw step moves the footprint's corners no further).

The raw path zigzags; within ``smooth_budget`` it is shortened (vertex
reduction and partial shortcuts), then rounded with OMPL's B-spline
smoothing, which keeps only changes whose motions stay valid, so the
smoothed path is as safe as the raw one. The result is a dense list of
poses for the velocity profile (:mod:`planning.base.profile`).
With ``repeatable=True`` both budgets are counted in footprint poses
tested (:data:`POSE_RATE` a second, :mod:`planning.budget`) instead of
wall seconds, so a busy machine does not change the paths.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from planning.base.footprint import Footprint, FootprintChecker
from planning.base.grid import OccupancyGrid
from planning.budget import Budget
from planning.failure import PlanningError, Reason, Result
from planning.seeding import seed_ompl

POSE_RATE = 1_300_000      # footprint poses tested a second: room-crossing plans on this machine (2 cores)


@dataclass(kw_only=True)
class BasePath(Result):
    """A collision-free base path as poses (k, 3): x, y, yaw."""

    poses: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    plan_time: float = 0.0
    smooth_time: float = 0.0

    @property
    def length(self) -> float:
        """Translation along the path (m)."""
        return float(np.sum(np.linalg.norm(np.diff(self.poses[:, :2], axis=0), axis=1))) if len(self.poses) else 0.0

    @property
    def straight(self) -> float:
        """Straight-line distance from start to goal (m)."""
        return float(np.linalg.norm(self.poses[-1, :2] - self.poses[0, :2])) if len(self.poses) else 0.0


def _wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


class _SweepValidator(ob.MotionValidator):
    """Checks a whole motion in one vectorised footprint test, at steps of ``step`` metres.

    A yaw change counts as the distance the footprint's corners travel, so
    turns in place are sampled as finely as drives.
    """

    def __init__(self, si, checker: FootprintChecker, step: float):
        super().__init__(si)
        self._checker = checker
        self._step = step
        self._radius = checker.footprint.radius
        self.poses = 0                       # footprint poses tested, for a work-counted budget

    def checkMotion(self, a, b) -> bool:
        pa = np.array([a.getX(), a.getY(), a.getYaw()])
        pb = np.array([b.getX(), b.getY(), b.getYaw()])
        d = pb - pa
        d[2] = _wrap(d[2])  # OMPL's SO(2) interpolates the short way round
        n = max(1, int(np.ceil(max(np.hypot(d[0], d[1]), abs(d[2]) * self._radius) / self._step)))
        t = np.arange(1, n + 1)[:, None] / n
        self.poses += n
        return bool(np.all(self._checker.free_many(pa + t * d)))


class BasePlanner:
    """Plans the base over ``grid`` with ``footprint`` and ``margin``; see the module docstring."""

    def __init__(self, grid: OccupancyGrid, footprint: Footprint = Footprint(), *, margin: float = 0.05,
                 seed: int | None = None, repeatable: bool = False):
        if seed is not None:
            seed_ompl(seed)
        self.grid = grid
        self.checker = FootprintChecker(grid, footprint, margin)
        self.footprint = footprint
        space = ob.SE2StateSpace()
        bounds = ob.RealVectorBounds(2)
        xmin, ymin, xmax, ymax = grid.bounds
        bounds.setLow(0, xmin)
        bounds.setLow(1, ymin)
        bounds.setHigh(0, xmax)
        bounds.setHigh(1, ymax)
        space.setBounds(bounds)
        self.si = ob.SpaceInformation(space)
        self.si.setStateValidityChecker(self._free)
        self._validator = _SweepValidator(self.si, self.checker, grid.resolution / 4)
        self._budget = Budget(lambda: self._validator.poses, POSE_RATE) if repeatable else Budget()
        self.si.setMotionValidator(self._validator)
        self.si.setup()
        self._rrt = og.RRTConnect(self.si)
        self._simplifier = og.PathSimplifier(self.si)

    def _free(self, s) -> bool:
        self._validator.poses += 1
        return self.checker.free(s.getX(), s.getY(), s.getYaw())

    def _state(self, pose):
        s = self.si.allocState()
        s.setX(float(pose[0]))
        s.setY(float(pose[1]))
        s.setYaw(float(_wrap(pose[2])))
        return s

    def _check(self, pose, what: str) -> BasePath | None:
        pose = np.asarray(pose, float)
        if pose.shape != (3,):
            raise PlanningError(f"{what} must be (x, y, yaw), got shape {pose.shape}")
        xmin, ymin, xmax, ymax = self.grid.bounds
        if not (xmin <= pose[0] <= xmax and ymin <= pose[1] <= ymax):
            return BasePath(reason=Reason.OUT_OF_LIMITS,
                            message=f"{what} ({pose[0]:.2f}, {pose[1]:.2f}) is outside the map "
                                    f"[{xmin:.2f}, {xmax:.2f}] x [{ymin:.2f}, {ymax:.2f}]")
        if not self.checker.free(*pose):
            clear = float(np.min(self.grid.clearance_at(pose[None, :2])))
            reason = Reason.START_IN_COLLISION if what == "start" else Reason.GOAL_IN_COLLISION
            return BasePath(reason=reason,
                            message=f"{what} pose ({pose[0]:.2f}, {pose[1]:.2f}, {pose[2]:.2f}) puts the "
                                    f"footprint within {self.checker.margin} m of an obstacle (clearance at "
                                    f"its centre {clear:.2f} m); choose another pose or relocalise")
        return None

    def plan(self, start, goal, *, time_budget: float = 1.0, smooth_budget: float = 0.2,
             spacing: float = 0.05) -> BasePath:
        """A smoothed path from ``start`` to ``goal`` (x, y, yaw), as poses about ``spacing`` apart."""
        t0 = time.perf_counter()
        self._budget.start()
        for pose, what in ((start, "start"), (goal, "goal")):
            failure = self._check(pose, what)
            if failure is not None:
                return failure
        pdef = ob.ProblemDefinition(self.si)
        pdef.setStartAndGoalStates(self._state(start), self._state(goal))
        self._rrt.clear()
        self._rrt.setProblemDefinition(pdef)
        status = self._rrt.solve(self._budget.until(time_budget - self._budget.spent()))
        plan_time = time.perf_counter() - t0
        if status.getStatus() != ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION:
            return BasePath(reason=Reason.TIME_BUDGET, plan_time=plan_time,
                            message=f"no base path found within {time_budget:.3g} s: the goal may be walled "
                                    f"off or the passage narrower than the footprint ({self.footprint.width} m "
                                    f"wide plus {self.checker.margin} m margin each side)")
        path = pdef.getSolutionPath()
        t1 = time.perf_counter()
        self._simplifier.reduceVertices(path)
        ptc = self._budget.until(smooth_budget)
        while not ptc() and path.getStateCount() > 2:
            if not self._simplifier.partialShortcutPath(path):
                break
        self._simplifier.reduceVertices(path)
        if path.getStateCount() > 2:
            self._simplifier.smoothBSpline(path, 3)
        length = sum(self.si.distance(path.getState(i), path.getState(i + 1))
                     for i in range(path.getStateCount() - 1))
        path.interpolate(max(2, int(np.ceil(length / spacing)) + 1))
        poses = np.array([[s.getX(), s.getY(), s.getYaw()] for s in
                          (path.getState(i) for i in range(path.getStateCount()))])
        poses[:, 2] = np.unwrap(poses[:, 2])
        return BasePath(reason=Reason.OK, message="ok", poses=poses, plan_time=plan_time,
                        smooth_time=time.perf_counter() - t1)
