"""Joint-space arm planning: OMPL RRT-Connect, budgeted shortcutting, exact re-check.

The pipeline for one request:

1. **Validate** the start and goals against the limits and the exact coal
   model; a start or goal in collision fails at once with the contact
   named (no search can fix it).
2. **Escape** when a start or goal is free in coal but inside the fatter
   sphere model (say the gripper 2 cm from the object it is about to
   take): a short straight move to a nearby state the sphere model accepts,
   validated in coal, is prepended (or appended for a goal).
3. **Search** with RRT-Connect; the validity test and the motion validator
   are the compiled sphere checker (:mod:`planning.arm.spherecheck`), which
   certifies each edge in one call. ``time_budget`` bounds the search
   through a termination condition (``solve(seconds)`` would add a thread
   per call). With ``repeatable=True`` the budgets are counted in sphere
   checks (:data:`CHECK_RATE` a second, :mod:`planning.budget`), so a
   busy machine does not change the paths.
4. **Shortcut** within ``shortcut_budget`` (default: 2 ms, or half the
   search time when that is more): OMPL's vertex reduction and partial
   shortcuts, which only ever replace pieces by checked edges.
5. **Re-check** the final path densely against the exact, unpadded coal
   model (:mod:`planning.arm.verify`). This is the ground truth.

Several goal configurations (the IK solutions of one pose, say) go in as
one OMPL ``GoalStates``: RRT-Connect grows towards all of them and the first
reached wins.

OMPL's random generator is process-wide: seed it once, before the first
planner exists (``ArmPlanner(..., seed=N)`` does, see :mod:`planning.seeding`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from ompl import base as ob
from ompl import geometric as og

from planning.arm.model import RobotModel
from planning.arm.spherecheck import SphereChecker
from planning.arm.verify import first_contact
from planning.budget import Budget
from planning.failure import PlanningError, Reason, Result
from planning.seeding import seed_ompl
from planning.timing.topp import TimedPath, time_path
from planning.timing.trajectory import JointLimits

CHECK_RATE = 250_000     # sphere-checked states a second: tabletop searches on this machine (2 cores, loaded)


@dataclass(kw_only=True)
class ArmPath(Result):
    """A collision-free joint path (waypoints, straight lines between them) and how it was found."""

    joint_names: list[str] = field(default_factory=list)
    waypoints: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    goal_index: int = -1                 # which of the goals was reached
    plan_time: float = 0.0               # s, search (and escapes)
    shortcut_time: float = 0.0           # s
    check_time: float = 0.0              # s, dense exact re-check
    collision_time: float = 0.0          # s inside the sphere checker during search + shortcut
    checks: int = 0                      # configurations tested by the sphere checker
    cpu_time: float = 0.0                # s of this thread's CPU for search + shortcut (steadier under load)

    @property
    def length(self) -> float:
        return float(np.sum(np.linalg.norm(np.diff(self.waypoints, axis=0), axis=1))) if len(self.waypoints) else 0.0


class _EdgeValidator(ob.MotionValidator):
    """OMPL motion validator that hands a whole edge to the compiled checker."""

    def __init__(self, si, planner: "ArmPlanner"):
        super().__init__(si)
        self._p = planner

    def checkMotion(self, a, b) -> bool:
        p = self._p
        t0 = time.perf_counter()
        n = p.nq
        p._qa[:] = a[0:n]
        p._qb[:] = b[0:n]
        ok = p.checker.edge_free(p._qa, p._qb)
        p._collision_time += time.perf_counter() - t0
        return ok


class ArmPlanner:
    """Plans the arm of ``model`` among its obstacles; see the module docstring.

    ``step`` is the sphere checker's edge resolution in metres (default:
    twice the model margin); ``recheck_step`` the dense re-check's;
    ``extend_range`` RRT-Connect's longest extension in radians (1 rad:
    measured faster than OMPL's default, a fifth of the space's extent,
    about 2.3 rad for tablebot; ``None`` restores OMPL's); ``repeatable``
    counts the budgets in sphere checks instead of wall seconds.
    """

    def __init__(self, model: RobotModel, *, step: float | None = None, recheck_step: float = 0.01,
                 seed: int | None = None, extend_range: float | None = 1.0, repeatable: bool = False):
        if seed is not None:
            seed_ompl(seed)
        self.model = model
        self.checker = SphereChecker(model, step=step)
        self.recheck_step = recheck_step
        self.nq = model.nq
        self._qa = np.zeros(self.nq)
        self._qb = np.zeros(self.nq)
        self._qs = np.zeros(self.nq)
        self._collision_time = 0.0
        self._budget = Budget(lambda: self.checker.checks, CHECK_RATE) if repeatable else Budget()
        space = ob.RealVectorStateSpace(self.nq)
        bounds = ob.RealVectorBounds(self.nq)
        for i in range(self.nq):
            bounds.setLow(i, float(model.lower[i]))
            bounds.setHigh(i, float(model.upper[i]))
        space.setBounds(bounds)
        self._space = space
        self.si = ob.SpaceInformation(space)
        self.si.setStateValidityChecker(self._state_valid)
        self._validator = _EdgeValidator(self.si, self)
        self.si.setMotionValidator(self._validator)
        self.si.setup()
        self._rrt = og.RRTConnect(self.si)
        if extend_range is not None:
            self._rrt.setRange(extend_range)
        self._simplifier = og.PathSimplifier(self.si)

    def prepare(self) -> None:
        """Bring the collision models up to date with the world (also done by :meth:`plan`).

        After obstacles change, the first query rebuilds coal's data and the
        sphere arrays (~1-2 ms): a skill can pay that while it waits for
        something else.
        """
        self.model.prepare()
        self.checker.sync()

    def _state_valid(self, s) -> bool:
        t0 = time.perf_counter()
        self._qs[:] = s[0:self.nq]
        ok = self.checker.state_free(self._qs)
        self._collision_time += time.perf_counter() - t0
        return ok

    def _state(self, q):
        s = self.si.allocState()
        s[0:self.nq] = [float(v) for v in q]
        return s

    def _to_array(self, path) -> np.ndarray:
        return np.array([path.getState(i)[0:self.nq] for i in range(path.getStateCount())])

    # ------------------------------------------------------------ validation
    def _check_endpoint(self, q, what: str) -> ArmPath | None:
        q = np.asarray(q, float)
        if q.shape != (self.nq,):
            raise PlanningError(f"{what} has shape {q.shape}, expected ({self.nq},) for {self.model.joint_names}")
        bad = self.model.limit_violations(q)
        if bad:
            return self._fail(Reason.OUT_OF_LIMITS, f"{what} is outside the joint limits: {'; '.join(bad)}")
        if self.model.in_collision(q, margin=0.0):
            reason = Reason.START_IN_COLLISION if what == "start" else Reason.GOAL_IN_COLLISION
            return self._fail(reason, f"{what} is in collision: {self.model.describe_contacts(q, margin=0.0)}; "
                                      f"move out with a Cartesian retreat or remove the obstacle")
        return None

    def _fail(self, reason: Reason, message: str, **kw) -> ArmPath:
        return ArmPath(reason=reason, message=message, joint_names=list(self.model.joint_names), **kw)

    def _escape(self, q, rng: np.random.Generator, tries: int = 200) -> np.ndarray | None:
        """A nearby state the sphere model accepts, reachable from ``q`` along an exact-checked line."""
        for k in range(tries):
            radius = 0.05 + 0.5 * k / tries
            cand = np.clip(q + rng.uniform(-radius, radius, self.nq), self.model.lower, self.model.upper)
            if not self.checker.state_free(cand):
                continue
            if first_contact(self.model, self.checker, [q, cand], step=self.recheck_step, margin=0.0) is None:
                return cand
        return None

    # --------------------------------------------------------------- planning
    def plan(self, start, goals, *, time_budget: float = 1.0, shortcut_budget: float | None = None,
             seed: int = 0) -> ArmPath:
        """A path from ``start`` to any of ``goals`` (one configuration or a list).

        ``shortcut_budget`` (s) defaults to 2 ms or half the search time,
        whichever is more: a hard search leaves a long path worth more
        shortening.
        """
        t_start, cpu_start = time.perf_counter(), time.thread_time()
        self.prepare()
        self.checker.count[0] = 0
        self._collision_time = 0.0
        self._budget.start()
        start = np.asarray(start, float)
        goals = np.atleast_2d(np.asarray(goals, float))
        if goals.size == 0:
            raise PlanningError("plan() needs at least one goal configuration")
        ends = self._endpoints(start, goals, np.random.default_rng(seed))
        if isinstance(ends, ArmPath):
            return ends
        head, start_search, goal_states, tails = ends
        found = None
        for i, g in goal_states:  # the straight line, when free (OMPL would find it too, slower)
            if self._timed(self.checker.edge_free, start_search, g):
                found = (np.array([start_search, g]), i)
                break
        if found is not None:
            plan_time, shortcut_time = time.perf_counter() - t_start, 0.0
        else:
            path = self._search(start_search, goal_states, time_budget - self._budget.spent())
            t_plan, searched = time.perf_counter(), self._budget.spent()
            plan_time = t_plan - t_start
            if path is None:
                return self._fail(Reason.TIME_BUDGET,
                                  f"no path found within the {time_budget:.3g} s budget "
                                  f"({self.checker.checks} states checked); the goal may be unreachable "
                                  f"from here: try another grasp or base pose, or a larger budget",
                                  plan_time=plan_time, checks=self.checker.checks,
                                  collision_time=self._collision_time)
            self._shortcut(path, max(0.002, 0.5 * searched) if shortcut_budget is None else shortcut_budget)
            waypoints = self._to_array(path)
            reached = min(goal_states, key=lambda ig: float(np.linalg.norm(ig[1] - waypoints[-1])))[0]
            found = (waypoints, reached)
            shortcut_time = time.perf_counter() - t_plan
        waypoints, reached = found
        if head:
            waypoints = np.vstack([head, waypoints])
        if reached in tails:
            waypoints = np.vstack([waypoints, tails[reached]])
        cpu_time = time.thread_time() - cpu_start
        t_check = time.perf_counter()
        contact = first_contact(self.model, self.checker, waypoints, step=self.recheck_step, margin=0.0)
        stats = dict(plan_time=plan_time, shortcut_time=shortcut_time, check_time=time.perf_counter() - t_check,
                     cpu_time=cpu_time, collision_time=self._collision_time, checks=self.checker.checks,
                     joint_names=list(self.model.joint_names), waypoints=waypoints, goal_index=reached)
        if contact is not None:
            return ArmPath(reason=Reason.PATH_IN_COLLISION,
                           message=f"the planned path failed the exact re-check on segment {contact.segment}: "
                                   f"{contact.description} (the sphere model missed it; please report)", **stats)
        return ArmPath(reason=Reason.OK, message="ok", **stats)

    def _timed(self, fn, *args):
        """Run a collision query, adding its time to the collision-checking total."""
        t0 = time.perf_counter()
        out = fn(*args)
        self._collision_time += time.perf_counter() - t0
        return out

    def _endpoints(self, start, goals, rng):
        """Validate start and goals; escape those inside the sphere model's margin.

        Returns a failure, or (head, search start, [(goal index, search goal)], tails).
        """
        failure = self._timed(self._check_endpoint, start, "start")
        if failure is not None:
            return failure
        valid, reasons = [], []
        for i, g in enumerate(goals):
            f = self._timed(self._check_endpoint, g, "goal" if len(goals) == 1 else f"goal {i}")
            if f is None:
                valid.append(i)
            else:
                reasons.append(f)
        if not valid:
            return reasons[0] if len(reasons) == 1 else self._fail(
                reasons[0].reason, "no goal is usable: " + " | ".join(r.message for r in reasons))
        head, start_search = [], start
        if not self._timed(self.checker.state_free, start):
            esc = self._timed(self._escape, start, rng)
            if esc is None:
                return self._fail(Reason.START_IN_COLLISION,
                                  f"start is within the safety margin ({self.model.margin} m) of "
                                  f"{self.model.describe_contacts(start) or 'the robot itself'} and no nearby "
                                  f"free state was found; retreat with a Cartesian segment first")
            head, start_search = [start], esc
        tails, goal_states = {}, []
        for i in valid:
            if self._timed(self.checker.state_free, goals[i]):
                goal_states.append((i, goals[i]))
                continue
            esc = self._timed(self._escape, goals[i], rng)
            if esc is not None:
                tails[i] = goals[i]
                goal_states.append((i, esc))
        if not goal_states:
            return self._fail(Reason.GOAL_IN_COLLISION,
                              f"every goal is within the safety margin ({self.model.margin} m) of an obstacle "
                              f"({self.model.describe_contacts(goals[valid[0]])}) with no free state nearby")
        return head, start_search, goal_states, tails

    def _search(self, start, goal_states, remaining: float):
        """RRT-Connect from ``start`` to any goal state within ``remaining`` seconds (None: not found)."""
        if remaining <= 0:
            return None
        pdef = ob.ProblemDefinition(self.si)
        pdef.addStartState(self._state(start))
        goal = ob.GoalStates(self.si)
        for _, g in goal_states:
            goal.addState(self._state(g))
        pdef.setGoal(goal)
        self._rrt.clear()
        self._rrt.setProblemDefinition(pdef)
        status = self._rrt.solve(self._budget.until(remaining))
        if status.getStatus() != ob.PlannerStatus.PlannerStatusType.EXACT_SOLUTION:
            return None
        return pdef.getSolutionPath()

    def _shortcut(self, path, budget: float) -> None:
        """Vertex reduction, then partial shortcuts in small batches until ``budget`` (s) is spent."""
        if budget <= 0:
            return
        ptc = self._budget.until(budget)
        self._simplifier.reduceVertices(path)
        while not ptc() and path.getStateCount() > 2:
            if not self._simplifier.partialShortcutPath(path, 3, 2):
                break
        self._simplifier.reduceVertices(path)

    # ----------------------------------------------------------------- timing
    def clear(self, path) -> bool:
        """Whether the densely sampled motion ``path`` (M, nq) is collision-free.

        The sphere model answers first; wherever it objects, the exact model
        (unpadded) has the last word, so near-contact motions that coal
        accepts (the end of an approach, a vacuum pass) are not refused.
        """
        path = np.asarray(path, float)
        i, n = 0, len(path)
        while True:
            bad = self.checker.first_collision(path[i:])
            if bad < 0:
                return True
            j = i + bad  # the sphere model objects to state j or to the edge into it
            k = j
            while k < n and not self.checker.state_free(path[k]):
                k += 1  # the stretch the sphere model refuses
            piece = path[max(j - 1, 0):min(k, n - 1) + 1]
            if first_contact(self.model, self.checker, piece, step=self.recheck_step, margin=0.0) is not None:
                return False
            if k >= n - 1:
                return True
            i = k

    def time(self, path, limits: JointLimits, **kw) -> TimedPath:
        """TOPP-RA timing of a planned (or Cartesian) path, verified against limits and collisions."""
        waypoints = path.waypoints if hasattr(path, "waypoints") else np.asarray(path, float)
        return time_path(waypoints, limits, joint_names=self.model.joint_names, is_clear=self.clear, **kw)
