"""TOPP-RA timing: within the limits at every sample, through the waypoints, and safe at corners."""

import numpy as np
import pytest

from planning.failure import PlanningError, Reason
from planning.timing import JointLimits, Trajectory, time_path, violations


def _polyline(seed=0, n=5):
    return np.cumsum(np.random.default_rng(seed).uniform(-0.6, 0.6, (n, 6)), axis=0)


def _dense(traj, dt=0.0005):
    return traj.sample(np.arange(0.0, traj.duration, dt))


def test_timed_path_keeps_the_limits_everywhere(arm_limits):
    for seed in range(4):
        res = time_path(_polyline(seed), arm_limits)
        assert res.ok, res.message
        traj = res.trajectory
        assert violations(traj, arm_limits) == []
        _, qd, qdd = _dense(traj)  # between the samples too, not only at them
        assert np.all(np.abs(qd) <= arm_limits.velocity * 1.002)
        assert np.all(np.abs(qdd) <= arm_limits.acceleration * 1.001)
        assert np.allclose(traj.qd[[0, -1]], 0.0)


def test_timed_path_is_near_time_optimal(arm_limits):
    """Some joint is always near a limit: the timing wastes little."""
    traj = time_path(_polyline(1), arm_limits).trajectory
    _, qd, qdd = traj.sample(np.linspace(0.05, traj.duration - 0.05, 400))
    saturation = np.maximum(np.max(np.abs(qd) / arm_limits.velocity, axis=1),
                            np.max(np.abs(qdd) / arm_limits.acceleration, axis=1))
    assert np.median(saturation) > 0.85


def test_timed_path_passes_through_the_waypoints(arm_limits):
    w = _polyline(2)
    traj = time_path(w, arm_limits).trajectory
    q, _, _ = _dense(traj)
    assert np.allclose(traj.q[0], w[0]) and np.allclose(traj.q[-1], w[-1])
    for p in w[1:-1]:
        assert np.min(np.linalg.norm(q - p, axis=1)) < 2e-3


def test_collision_check_pulls_the_spline_onto_the_polyline(arm_limits):
    """A checker that refuses any departure from the polyline forces refinement or corner stops."""
    w = _polyline(3)

    def on_polyline(q, tol=0.02):
        seg_a, seg_b = w[:-1], w[1:]
        d = seg_b - seg_a
        t = np.clip(np.einsum("mkd,kd->mk", q[:, None] - seg_a[None], d) / np.sum(d * d, 1), 0, 1)
        closest = seg_a[None] + t[..., None] * d[None]
        return bool(np.all(np.min(np.linalg.norm(q[:, None] - closest, axis=2), axis=1) < tol))

    free = time_path(w, arm_limits)
    assert not on_polyline(free.trajectory.q)  # the plain spline leaves the polyline
    res = time_path(w, arm_limits, is_clear=on_polyline)
    assert res.ok and (res.refinements > 0 or res.stops_at_corners)
    assert on_polyline(_dense(res.trajectory)[0])
    assert violations(res.trajectory, arm_limits) == []
    assert res.trajectory.duration >= free.trajectory.duration


def test_position_bounds_hold_between_the_waypoints_at_a_turn(arm_limits):
    """A path that reverses at a joint's limit: the plain spline bulges past the limit; with the
    bounds given it must not (the hardware node refuses a trajectory that leaves them)."""
    w = np.zeros((5, 6))
    w[:, 0] = [0.0, 0.9, 1.2, 1.19, 0.2]          # joint 0 turns round at 1.2, its upper limit
    w[:, 1] = [0.0, 0.05, 0.1, 0.6, 1.2]
    bounds = (np.full(6, -1.2), np.full(6, 1.2))
    free = time_path(w, arm_limits)
    assert _dense(free.trajectory)[0][:, 0].max() > 1.2 + 0.02
    res = time_path(w, arm_limits, bounds=bounds)
    assert res.ok, res.message
    q = _dense(res.trajectory)[0]
    assert q[:, 0].max() <= 1.2 + 1e-9 and q.min() >= -1.2 - 1e-9
    assert violations(res.trajectory, arm_limits) == []
    outside = w.copy()
    outside[2, 0] = 1.25
    res = time_path(outside, arm_limits, joint_names=[f"j{i}" for i in range(6)], bounds=bounds)
    assert res.reason == Reason.LIMITS_VIOLATED and "waypoint 2: j0 at +1.2500 is outside its limits" in res.message


def test_violations_are_described():
    lim = JointLimits([1.0, 1.0], [2.0, 2.0])
    t = np.linspace(0, 1, 11)
    q = np.column_stack([t * 1.5, t * 0.1])
    qd = np.column_stack([np.full(11, 1.5), np.full(11, 0.1)])
    qd[[0, -1]] = 0.0
    bad = violations(Trajectory(["a", "b"], t, q, qd, np.zeros((11, 2))), lim)
    assert bad == ["a velocity reaches 1.500x its limit 1"]


def test_degenerate_inputs():
    lim = JointLimits([1.0, 1.0], [2.0, 2.0])
    still = time_path([[0.1, 0.2], [0.1, 0.2]], lim)
    assert still.ok and still.trajectory.duration == 0.0
    with pytest.raises(PlanningError, match="joints"):
        time_path(np.zeros((3, 3)), lim)
    with pytest.raises(PlanningError, match="positive"):
        JointLimits([1.0, -1.0], [2.0, 2.0])


def test_planned_arm_path_is_timed_collision_free(shared_tablebot, shared_planner, arm_limits):
    qa = np.array([-0.7, 1.0, 0.9, 0.0, 1.2, 0.0])
    qb = np.array([0.9, 0.6, 1.5, 0.5, 0.8, -0.5])
    path = shared_planner.plan(qa, qb)
    assert path.ok, path.message
    res = shared_planner.time(path, arm_limits)
    assert res.ok and res.reason is Reason.OK
    q, _, _ = _dense(res.trajectory, 0.002)
    assert not any(shared_tablebot.in_collision(x, margin=0.0) for x in q[::5])
