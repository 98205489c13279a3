"""The lockstep profile: the simulated robot in process, its devices in virtual time, as the node would move it."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from stack_helpers import between_the_fingers, cubic, smooth_trajectory
from hardware.clients import CommandRefused
from hardware.interfaces import Base, Camera, EmergencyStop, Gripper, JointGroup, Laser, Vacuum
from skills.robots.sim import ProfileError, check_config, lockstep
from skills.services import NAMES


def world_of(services):
    return services.sim.holder.world


def arm_goal(q0):
    return np.asarray(q0) + np.array([0.5, -0.4, 0.3, 0.2, 0.3, -0.4])


def test_the_profile_provides_every_service_and_hides_the_stage_hand(lock):
    assert lockstep.services == NAMES
    assert sorted(dir(lock)) == sorted(NAMES) and "sim" not in dir(lock)
    for name, protocol in (("arm", JointGroup), ("head", JointGroup), ("gripper", Gripper), ("base", Base),
                           ("camera", Camera), ("laser", Laser), ("vacuum", Vacuum), ("estop", EmergencyStop)):
        assert isinstance(getattr(lock, name), protocol), name
    assert lock.sim.truth()["scene"] == "tidy_1"


def test_a_3_s_trajectory_takes_well_under_a_second_and_the_world_follows_it_as_timed(lock):
    arm, ls = lock.arm, lock.sim.holder
    q0 = arm.state().position
    q1 = arm_goal(q0)
    wall = time.monotonic()
    with ls.lock:                                          # nothing steps while the lock is held: t0 is exact
        motion = arm.follow(smooth_trajectory(arm.joint_names, q0, q1, 3.0))
        t0 = ls.world.time
    lock.clock.sleep(1.2)
    with ls.lock:
        t, q = ls.world.time, ls.world.joint_positions()
    np.testing.assert_allclose([q[n] for n in arm.joint_names], cubic(q0, q1, 3.0, t - t0), atol=1e-9)
    assert motion.wait(5.0) == "succeeded"
    wall = time.monotonic() - wall
    assert lock.clock.now() - t0 >= 3.0
    assert wall < 1.0, f"3 s of arm motion took {wall:.2f} s of wall time"
    q = world_of(lock).joint_positions()
    np.testing.assert_allclose([q[n] for n in arm.joint_names], q1, atol=1e-12)
    assert not arm.state().moving.any()


def test_limits_from_the_servo_map_refuse_trajectories_and_clamp_streams(lock):
    arm = lock.arm
    q0 = arm.state().position
    beyond = q0.copy()
    beyond[2] = 2.7                                        # elbow_joint: [-2.5, 2.5] in servos.yaml
    with pytest.raises(CommandRefused, match=r"elbow_joint leaves its limits \[-2.500, \+2.500\]"):
        arm.follow(smooth_trajectory(arm.joint_names, q0, beyond, 2.0))
    fast = smooth_trajectory(arm.joint_names, q0, arm_goal(q0), 0.3)
    with pytest.raises(CommandRefused, match="velocity .* exceeds its limit"):
        arm.follow(fast)
    assert world_of(lock).joint_positions()["elbow_joint"] == pytest.approx(q0[2], abs=1e-12)   # nothing moved
    target = q0.copy()
    target[2] = 3.0
    for _ in range(100):                                   # 2 s of a stream paced by the robot's clock
        arm.stream(target)
        lock.clock.sleep(0.02)
    assert world_of(lock).joint_positions()["elbow_joint"] == pytest.approx(2.5, abs=1e-9)


def test_stop_brakes_smoothly_staying_on_the_planned_path(lock):
    arm, ls = lock.arm, lock.sim.holder
    q0 = arm.state().position
    q1 = arm_goal(q0)
    with ls.lock:
        motion = arm.follow(smooth_trajectory(arm.joint_names, q0, q1, 3.0))
        t0 = ls.world.time
    lock.clock.sleep(1.0)
    with ls.lock:
        arm.stop("halted by the test")
        t_stop = ls.world.time - t0
    assert motion.wait(2.0) == "stopped" and motion.reason == "halted by the test"
    q = np.array([world_of(lock).joint_positions()[n] for n in arm.joint_names])
    fraction = (q - q0) / (q1 - q0)                        # on the path: every joint at the same fraction of it
    assert np.ptp(fraction) < 1e-9
    stop_deceleration = np.array([j.stop_deceleration for j in arm.limits()])
    speed = np.abs((q1 - q0) * (6 * t_stop / 3.0 - 6 * (t_stop / 3.0) ** 2) / 3.0)
    braking = float(np.max(speed / stop_deceleration))     # the slowest joint's time to stop
    s_stop = cubic(0.0, 1.0, 3.0, t_stop)
    assert s_stop < fraction[0] <= cubic(0.0, 1.0, 3.0, t_stop + braking) + 1e-9


def test_a_drive_paced_by_the_clock_moves_the_base_and_the_watchdog_stops_a_silent_one(lock):
    world = world_of(lock)
    start = world.base.pose.copy()
    for _ in range(20):                                    # a 10 Hz control loop for 2 s of robot time
        lock.base.command_velocity(-0.2, 0.0, 0.0)
        lock.clock.sleep(0.1)
    lock.base.stop()
    moved = world.base.pose - start
    # The sleeps give exactly 2 s, and the loop's own wall time none (repeatable timing, the default).
    assert moved[0] == pytest.approx(-0.4, abs=1e-9) and abs(moved[1]) < 1e-9
    odometry = lock.base.odometry().pose[0]
    assert odometry != moved[0] and abs(odometry - moved[0]) < 0.05   # drifts (1 cm/sqrt(s) random walk, 1 % scale)
    start = world.base.pose.copy()
    lock.base.command_velocity(-0.2, 0.0, 0.0)             # one command, then silence
    lock.clock.sleep(2.0)
    assert world.base.pose[0] - start[0] == pytest.approx(-0.2 * 0.5, abs=0.002)   # 0.5 s watchdog


@pytest.mark.parametrize("timing", ["repeatable", "wall"])
def test_software_thinks_in_no_robot_time_only_in_repeatable_timing(timing):
    """A base holding a velocity while software thinks (a wall sleep): in wall timing it drives on as on
    the robot; in repeatable timing the clock and the base wait, the wall time counted as idle."""
    services = lockstep({"seed": 1, "state": "tidy", "timing": timing})
    try:
        world, clock = world_of(services), services.clock
        services.base.command_velocity(-0.2, 0.0, 0.0)
        t0, idle0, start = clock.now(), clock.idle_time(), world.base.pose.copy()
        time.sleep(0.2)
        thought = clock.now() - t0
        moved = world.base.pose[0] - start[0]
        if timing == "repeatable":
            assert thought == 0.0 and moved == 0.0 and clock.idle_time() - idle0 >= 0.2
        else:
            assert thought >= 0.2 and moved == pytest.approx(-0.2 * thought, abs=0.002)
        services.base.stop()
    finally:
        services.close()


def test_closing_the_gripper_on_an_object_holds_it_and_opening_lets_go(lock):
    truth = lock.sim.truth()
    lock.sim.move("grape_can", pose=between_the_fingers(truth["base_pose"], truth["joints"]))
    motion = lock.gripper.close(force=12.0)
    assert motion.wait(2.0) == "succeeded" and motion.reason == "holding"
    assert lock.gripper.holding()
    assert lock.gripper.width() == pytest.approx(0.066, abs=0.002)           # the can's diameter
    assert lock.sim.truth()["held"] == "grape_can"
    assert lock.gripper.open().wait(2.0) == "succeeded"
    assert not lock.gripper.holding() and lock.sim.truth()["held"] is None


def test_closing_on_nothing_is_not_holding():
    services = lockstep({"seed": 1, "state": "tidy", "slip_probability": 1.0})
    try:
        truth = services.sim.truth()
        services.sim.move("grape_can", pose=between_the_fingers(truth["base_pose"], truth["joints"]))
        motion = services.gripper.close()
        assert motion.wait(2.0) == "succeeded" and motion.reason == "closed on nothing"   # it slipped
        assert not services.gripper.holding() and services.gripper.width() == pytest.approx(0.0, abs=1e-9)
    finally:
        services.close()


def test_the_estop_stops_motion_reaches_the_runner_and_refuses_motion_until_released(lock):
    halted = []
    lock.bind_estop(halted.append)
    arm = lock.arm
    q0 = arm.state().position
    motion = arm.follow(smooth_trajectory(arm.joint_names, q0, arm_goal(q0), 3.0))
    lock.clock.sleep(1.0)
    lock.estop.engage("hand in the way")
    assert motion.wait(1.0) == "stopped" and "e-stop" in motion.reason
    assert halted == ["e-stop engaged by lockstep: hand in the way"] and lock.estop.engaged()
    held = world_of(lock).joint_positions()
    with pytest.raises(CommandRefused, match="e-stop engaged by lockstep"):
        arm.follow(smooth_trajectory(arm.joint_names, arm.state().position, q0, 3.0))
    with pytest.raises(CommandRefused, match="e-stop engaged"):
        lock.gripper.close()
    with pytest.raises(CommandRefused, match="e-stop engaged"):
        lock.vacuum.set_suction(True)
    base = world_of(lock).base.pose.copy()
    lock.base.command_velocity(-0.2, 0.0, 0.0)             # dropped, as the device server drops it
    arm.stream(q0)
    lock.clock.sleep(0.5)
    assert world_of(lock).joint_positions() == held
    np.testing.assert_array_equal(world_of(lock).base.pose, base)
    lock.estop.release("clear")
    assert not lock.estop.engaged()
    assert arm.follow(smooth_trajectory(arm.joint_names, arm.state().position, q0, 2.0)).wait(3.0) == "succeeded"


def test_robot_time_is_motion_time_plus_the_idle_wall_time(lock):
    clock, arm = lock.clock, lock.arm
    motion0, idle0 = clock.motion_time(), clock.idle_time()
    time.sleep(0.3)                                        # the robot stands while software thinks
    assert clock.idle_time() - idle0 >= 0.3 and clock.motion_time() == motion0
    q0 = arm.state().position
    arm.follow(smooth_trajectory(arm.joint_names, q0, arm_goal(q0), 2.0)).wait(3.0)
    motion = clock.motion_time() - motion0
    assert 2.0 <= motion <= 2.0 + 2 * lock.sim.holder.step
    robot, motion, idle = clock.accounting()
    assert robot == pytest.approx(motion + idle, abs=1e-9)
    runner_clock = clock.runner_clock()
    before = runner_clock.now()
    arm.follow(smooth_trajectory(arm.joint_names, arm_goal(q0), q0, 2.0))
    runner_clock.sleep(0.5, threading.Event())             # a wall sleep in which the motion races
    assert runner_clock.now() - before >= 2.0


def test_mess_keeps_the_robot_where_it_is_and_load_starts_afresh(lock):
    for _ in range(10):
        lock.base.command_velocity(-0.1, 0.0, 0.2)
        lock.clock.sleep(0.1)
    lock.base.stop()
    before = lock.sim.truth()
    after = lock.sim.mess(4)
    assert after["base_pose"] == before["base_pose"] and after["odometry"] == before["odometry"]
    assert after["stamp"] >= before["stamp"]
    old = {o["name"]: o for o in before["objects"]}
    kept = [o for o in after["objects"] if o["name"] in old and o["table_pose"] == old[o["name"]]["table_pose"]]
    assert kept and len(kept) < len(old) + 1
    assert any(o["kind"] == "rubbish" for o in after["objects"]) and after["debris"]
    fresh = lock.sim.load("tidy")
    assert fresh["scene"] == "tidy" and fresh["odometry"] == [0.0, 0.0, 0.0]
    assert fresh["joints"]["shoulder_pan_joint"] == before["joints"]["shoulder_pan_joint"]   # the arm stays put


def test_configuration_errors_name_the_key():
    with pytest.raises(ProfileError, match=r"unknown configuration key\(s\) colour"):
        lockstep({"colour": "red"})
    with pytest.raises(ProfileError, match="'connect' applies only to the sim profile"):
        lockstep({"connect": "tcp/127.0.0.1:7447"})
    with pytest.raises(ProfileError, match="timing must be 'repeatable' or 'wall', got 'fast'"):
        lockstep({"timing": "fast"})
    with pytest.raises(ProfileError, match="'timing' applies only to the sim_lockstep profile"):
        check_config({"timing": "wall"}, "sim")
    with pytest.raises(ProfileError, match="location must be an integer 1-5, got 9"):
        lockstep({"location": 9})
    with pytest.raises(ProfileError, match="give scene or seed, not both"):
        lockstep({"scene": "tidy", "seed": 2})
    with pytest.raises(ProfileError, match="nowhere.yaml: cannot read the scene file"):
        lockstep({"scene": "nowhere.yaml"})
