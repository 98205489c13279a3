"""Time-optimal timing of a joint path with TOPP-RA, verified afterwards.

TOPP-RA finds the fastest progression along a *smooth* geometric path
under joint velocity and acceleration limits. Two surprises shape this
module (both measured, see ``docs/planning.md``):

- **Corners.** A planner's polyline has corners, where any finite
  acceleration needs a stop. We fit a cubic spline through the waypoints
  instead (parametrised by chord length, clamped at rest at both ends).
  The spline leaves the polyline between waypoints, so the caller's
  ``is_clear`` test checks the sampled trajectory; if it touches anything,
  points are added along the polyline near the corners (the spline then
  hugs it more tightly) and the timing repeats. As a last resort every
  segment is timed as its own straight line, stopping at each corner,
  which is exactly the checked polyline.
- **Grid points.** TOPP-RA enforces the limits at its grid points only
  (a fixed grid of ~100 points: cheaper than its automatic grid, for a
  slightly slower result); between them the sampled acceleration can exceed
  the limit by a few per cent. The trajectory is sampled finely and
  uniformly stretched in time until it keeps every limit
  (velocity / k, acceleration / k^2); then the delivered samples, as a
  receiver interpolates them, are checked at 1 ms and stretched again if
  needed, so what leaves here is verified as it will be used.
  Through sharp corners the spline bends hard between grid points and the
  stretch can reach 2x; past 1.25x the corner-stopping polyline is timed
  too and the faster of the two is kept.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
import toppra
import toppra.algorithm as algo
import toppra.constraint as constraint

from planning.failure import PlanningError, Reason, Result
from planning.timing.trajectory import JointLimits, Trajectory, violations

logging.getLogger("toppra").setLevel(logging.WARNING)


@dataclass(kw_only=True)
class TimedPath(Result):
    trajectory: Trajectory | None = None
    toppra_time: float = 0.0      # s spent in TOPP-RA itself (all attempts)
    verify_time: float = 0.0      # s spent sampling and verifying limits and collisions
    scale: float = 1.0            # time stretch applied after verification (1 = none needed)
    refinements: int = 0          # times points were added because the spline touched something
    stops_at_corners: bool = False


def _dedupe(waypoints: np.ndarray) -> np.ndarray:
    keep = [0] + [i for i in range(1, len(waypoints)) if np.linalg.norm(waypoints[i] - waypoints[i - 1]) > 1e-9]
    return waypoints[keep]


def _refine(waypoints: np.ndarray) -> np.ndarray:
    """Add points a quarter of the way in from each end of every segment (they lie on the polyline)."""
    out = [waypoints[0]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        out += [a + 0.25 * (b - a), a + 0.75 * (b - a), b]
    return np.array(out)


class _Timer:
    def __init__(self, limits: JointLimits, grid: int):
        v, a = limits.velocity, limits.acceleration
        self.constraints = [
            constraint.JointVelocityConstraint(np.column_stack([-v, v])),
            constraint.JointAccelerationConstraint(np.column_stack([-a, a]),
                                                   discretization_scheme=constraint.DiscretizationType.Interpolation),
        ]
        self.grid = grid
        self.seconds = 0.0

    def __call__(self, waypoints: np.ndarray):
        t0 = time.perf_counter()
        ss = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))]
        path = toppra.SplineInterpolator(ss, waypoints, bc_type="clamped")
        grid = np.linspace(0.0, ss[-1], max(self.grid, 2 * len(waypoints)))
        inst = algo.TOPPRA(self.constraints, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        traj = inst.compute_trajectory(0.0, 0.0)
        self.seconds += time.perf_counter() - t0
        return traj


def _sample(pieces, dt: float, names) -> Trajectory:
    """Sample a sequence of toppra trajectories (run one after another) every ``dt``."""
    ts, qs, qds, qdds, offset = [], [], [], [], 0.0
    for k, (traj, stretch) in enumerate(pieces):
        dur = traj.duration * stretch
        local = np.arange(0.0, dur, dt)
        local = np.r_[local, dur] if dur - (local[-1] if len(local) else -1) > 1e-9 else local
        if k > 0:
            local = local[1:]
        src = local / stretch
        ts.append(local + offset)
        qs.append(traj(src))
        qds.append(traj(src, 1) / stretch)
        qdds.append(traj(src, 2) / stretch**2)
        offset += dur
    q, qd, qdd = np.vstack(qs), np.vstack(qds), np.vstack(qdds)
    qd[0] = 0.0
    qd[-1] = 0.0
    return Trajectory(list(names), np.concatenate(ts), q, qd, qdd)


def time_path(waypoints, limits: JointLimits, *, joint_names=None, sample_dt: float = 0.01,
              check_dt: float = 0.002, grid: int = 100,
              is_clear: Callable[[np.ndarray], bool] | None = None, refinements: int = 3,
              bounds: tuple[np.ndarray, np.ndarray] | None = None) -> TimedPath:
    """A verified, time-optimal trajectory through ``waypoints`` (k, dof), from rest to rest.

    ``is_clear(Q)`` receives positions along the trajectory (M, dof), 10 ms
    apart, and says whether the motion through them (straight joint-space
    segments between consecutive rows) is collision-free. ``bounds``
    (lower, upper) are position limits the trajectory must keep between its
    waypoints too: a spline through a sharp turn bulges past the turn, and
    is refined like a colliding one until it does not.
    """
    w = np.atleast_2d(np.asarray(waypoints, float))
    if w.shape[1] != limits.dof:
        raise PlanningError(f"waypoints have {w.shape[1]} joints but limits have {limits.dof}")
    names = list(joint_names) if joint_names is not None else [f"joint_{i}" for i in range(limits.dof)]
    w = _dedupe(w)
    if bounds is not None:
        out = np.argwhere((w < bounds[0]) | (w > bounds[1]))
        if len(out):
            k, j = out[0]
            return TimedPath(reason=Reason.LIMITS_VIOLATED,
                             message=f"waypoint {k}: {names[j]} at {w[k, j]:+.4f} is outside its limits "
                                     f"[{bounds[0][j]:+.3f}, {bounds[1][j]:+.3f}]")
    if len(w) == 1:
        z = np.zeros((1, limits.dof))
        return TimedPath(reason=Reason.OK, message="already there",
                         trajectory=Trajectory(names, np.zeros(1), w.copy(), z, z.copy()))
    timer = _Timer(limits, grid)
    verify = [0.0]

    def attempt(points, corners):
        """Time ``points`` (as one spline, or segment by segment stopping at corners) and check it."""
        segments = [points[i:i + 2] for i in range(len(points) - 1)] if corners else [points]
        pieces = [timer(seg) for seg in segments]
        if any(p is None for p in pieces):
            return None
        t0 = time.perf_counter()
        fine = _sample([(p, 1.0) for p in pieces], check_dt, names)
        vmax = np.max(np.abs(fine.qd), axis=0) / limits.velocity
        amax = np.max(np.abs(fine.qdd), axis=0) / limits.acceleration
        stretch = max(1.0, float(np.max(vmax)), float(np.sqrt(np.max(amax))))
        # Collisions along 10 ms chords: a checker certifies the straight joint-space segment
        # between points, and the trajectory strays from those chords by ~0.1 mm.
        stride = max(1, int(round(0.01 / check_dt)))
        inside = bounds is None or bool(np.all((fine.q >= bounds[0]) & (fine.q <= bounds[1])))
        clear = inside and (is_clear is None or is_clear(np.vstack([fine.q[::stride], fine.q[-1:]])))
        verify[0] += time.perf_counter() - t0
        return pieces, fine, stretch, clear

    candidate, tries = w, 0
    while True:
        corners = tries > refinements  # last resort: stop at every corner
        result = attempt(candidate, corners)
        if result is None:
            return TimedPath(reason=Reason.LIMITS_VIOLATED, toppra_time=timer.seconds,
                             message="TOPP-RA found no feasible timing (are the limits positive?)")
        pieces, fine, stretch, clear = result
        if clear:
            break
        if corners:
            return TimedPath(reason=Reason.PATH_IN_COLLISION, toppra_time=timer.seconds, verify_time=verify[0],
                             message="the timed trajectory collides even when stopping at every corner: "
                                     "the waypoints themselves are not a collision-free path")
        candidate, tries = _refine(candidate), tries + 1
    if stretch > 1.25 and not corners and len(w) > 2:
        # A spline squeezed through sharp corners can need a big stretch (2x seen);
        # stopping at the corners may then be the faster of the two.
        other = attempt(w, True)
        if other is not None and other[3] and \
                other[1].duration * other[2] < fine.duration * stretch:
            pieces, fine, stretch, _ = other
            corners = True
    verify = verify[0]
    t0 = time.perf_counter()
    stretch *= 1.0 + 1e-6
    for _ in range(6):
        # What leaves is the sampled trajectory as a receiver interpolates it
        # (Trajectory.sample), so that is what gets verified, at 1 ms: the
        # TOPP-RA curve itself exceeds a limit by up to ~2 % between the
        # 2 ms check points, and the interpolation's velocity by ~0.2 %.
        traj = _sample([(p, stretch) for p in pieces], sample_dt, names)
        ts = np.r_[np.arange(0.0, traj.duration, 0.001), traj.duration]
        _, qd, qdd = traj.sample(ts)
        over = max(float(np.max(np.abs(qd) / limits.velocity)),
                   float(np.sqrt(np.max(np.abs(qdd) / limits.acceleration))))
        if over <= 1.0:
            break
        stretch *= over * (1.0 + 1e-3)  # resampling moves the sample points: overshoot a little
    dense = Trajectory(names, ts, *traj.sample(ts))
    bad = violations(dense, limits, tolerance=1e-6)
    verify += time.perf_counter() - t0
    if bad:
        return TimedPath(reason=Reason.LIMITS_VIOLATED, trajectory=traj, toppra_time=timer.seconds,
                         verify_time=verify, scale=stretch, message="; ".join(bad))
    return TimedPath(reason=Reason.OK, message="ok", trajectory=traj, toppra_time=timer.seconds,
                     verify_time=verify, scale=stretch, refinements=min(tries, refinements),
                     stops_at_corners=corners)
