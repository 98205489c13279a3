"""The sim profile: the whole stack in separate processes, in real time.

Zenoh clients -> hardware node (a child of ``tablebot sim serve``) -> dynamixel-sdk -> emulated servo bus
-> simulated world, and the world's devices served back over Zenoh.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from stack_helpers import between_the_fingers, processes_mentioning, smooth_trajectory
from hardware.clients import CommandRefused
from hardware.dynamixel import controltable as ct
from hardware.robots import urdf_path
from hardware.sim import catalogue
from hardware.sim.mass import mass
from hardware.sim.kinematics import robot_model
from hardware.sim.poses import inverse, se2
from hardware.sim.stage import StageError
from planning.arm import RobotModel
from planning.arm.statics import weigh
from skills.robots.sim import ProfileError, ServeProcess, free_endpoint, full_stack
from skills.services import NAMES

TICK = 2 * np.pi / 4096                  # one servo tick, rad


def drive(services, vx: float, wz: float, seconds: float) -> None:
    """Stream velocity commands at 10 Hz (the base server stops a silent stream after 0.5 s)."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        services.base.command_velocity(vx, 0.0, wz)
        time.sleep(0.1)
    services.base.stop()


def eventually(condition, within: float = 3.0) -> bool:
    """Poll ``condition`` until true or ``within`` seconds passed (a bound, not a timing requirement)."""
    deadline = time.monotonic() + within
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def test_the_whole_stack_moves_grasps_sees_and_is_staged_then_closes_without_a_trace():
    services = full_stack({"seed": 1, "state": "tidy"})
    port = services.endpoint.rsplit(":", 1)[1]
    try:
        assert full_stack.services == NAMES and sorted(dir(services)) == sorted(NAMES)
        assert len(processes_mentioning(f"127.0.0.1:{port}")) == 2          # sim serve and its hardware node

        # an arm trajectory: Zenoh -> node -> servo goals on the bus -> emulator -> world
        arm, stage = services.arm, services.sim
        q0 = arm.state().position
        q1 = q0 + np.array([0.3, -0.25, 0.2, 0.15, 0.2, -0.3])
        since = stage.truth()["stamp"]
        assert arm.follow(smooth_trajectory(arm.joint_names, q0, q1, 2.0)).wait(6.0) == "succeeded"
        time.sleep(0.3)                                                    # the servos settle on their goals
        truth = stage.truth(goals_since=since)
        np.testing.assert_allclose([truth["joints"][n] for n in arm.joint_names], q1, atol=3 * TICK)
        for j, name in enumerate(arm.joint_names):
            goals = np.array([g[1] for g in truth["servo_goals"][name]])
            assert len(goals) >= 20, f"{name}: {len(goals)} goal writes: a jump, not a followed trajectory"
            steps = np.diff(goals) * np.sign(q1[j] - q0[j])
            assert (steps >= -1e-9).all(), f"{name}: goals went back and forth"
            assert goals[-1] == pytest.approx(q1[j], abs=TICK)
        assert truth["servo_goals"]["head_pan_joint"] == [] or \
            np.ptp([g[1] for g in truth["servo_goals"]["head_pan_joint"]]) < TICK   # the head was not moved

        # a grasp: the node's gripper stalls on the object the world puts between the fingers
        assert services.gripper.open().wait(3.0) == "succeeded"
        truth = stage.truth()
        stage.move("grape_can", pose=between_the_fingers(truth["base_pose"], truth["joints"]))
        assert services.gripper.close(force=12.0).wait(3.0) == "succeeded"
        # The node judges its motion 3 cycles after the servo stops, sometimes before the servo's filtered
        # current has swung round to the squeeze ("closed on nothing"); holding() follows a cycle later.
        assert eventually(services.gripper.holding), "the gripper never reported holding"
        assert services.gripper.width() == pytest.approx(0.066, abs=0.003)          # the can's diameter
        assert stage.truth()["held"] == "grape_can"
        # its weight, in the arm servos' currents: the node's effort, over Zenoh, weighs the can
        efforts = []
        for _ in range(40):
            efforts.append(arm.state().effort)
            time.sleep(0.01)
        model = RobotModel(urdf_path(), arm.joint_names)
        w = weigh(model, arm.state().position, "gripper_tcp", np.mean(efforts, axis=0) * ct.TORQUE_PER_AMP)
        assert w.mass == pytest.approx(mass(catalogue.item("grape_can")), rel=0.15)
        services.gripper.open().wait(3.0)
        assert eventually(lambda: stage.truth()["held"] is None), "opening the gripper never let go"

        # a camera frame over Zenoh, its poses in the odometry frame after a drive that drifted
        drive(services, -0.15, 0.4, 1.5)
        time.sleep(0.2)
        odometry = services.base.odometry()
        frame = services.camera.capture()
        truth = stage.truth()
        base_tof = robot_model().frames(truth["joints"])["tof_optical_frame"]
        np.testing.assert_allclose(frame.tof_pose, se2(*odometry.pose) @ base_tof, atol=1e-6)
        assert np.linalg.norm(frame.tof_pose[:3, 3] - (se2(*truth["base_pose"]) @ base_tof)[:3, 3]) > 1e-4
        np.testing.assert_allclose(inverse(services.laser.scan().pose) @ frame.tof_pose,
                                   inverse(robot_model().frames(truth["joints"])["laser_link"]) @ base_tof,
                                   atol=1e-6)
        assert frame.color.shape == (480, 640, 3) and np.isfinite(frame.depth).any()

        # the stage hand: a mess where the robot stands, an object moved, errors with reasons
        before = stage.truth()
        messed = stage.mess(5)
        assert messed["base_pose"] == before["base_pose"] and messed["odometry"] == before["odometry"]
        assert any(o["kind"] == "rubbish" for o in messed["objects"]) and messed["debris"]
        moved = stage.move("pink_mug", at=(0.1, -0.2), yaw=0.5)
        mug = next(o for o in moved["objects"] if o["name"] == "pink_mug")
        assert mug["table"] == "table" and mug["table_pose"] == pytest.approx([0.1, -0.2, 0.5], abs=1e-6)
        with pytest.raises(StageError, match="no object 'unicorn'"):
            stage.move("unicorn", at=(0.0, 0.0))
        assert services.sim.truth()["debris_remaining"] == 1.0
    finally:
        services.close()
    assert processes_mentioning(f"127.0.0.1:{port}") == [], "the sim or its hardware node outlived close()"


def test_a_taken_port_is_a_clear_error():
    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen()
        port = held.getsockname()[1]
        done = subprocess.run([sys.executable, "-m", "hardware.sim.cli", "serve", "--listen", f"tcp/127.0.0.1:{port}"],
                              capture_output=True, text=True, timeout=120)
    assert done.returncode == 1
    assert f"error: cannot listen on tcp/127.0.0.1:{port}: address already in use" in done.stderr
    assert "choose another --listen" in done.stderr


def test_configuration_errors_name_the_key():
    with pytest.raises(ProfileError, match="cannot apply to the running sim serve"):
        full_stack({"connect": "tcp/127.0.0.1:9", "seed": 3})
    with pytest.raises(ProfileError, match="slip_probability must be a number within"):
        full_stack({"slip_probability": 2})
    start = time.monotonic()
    with pytest.raises(ProfileError, match=r"no simulated robot at tcp/127.0.0.1:\d+: .*start `tablebot sim serve"):
        full_stack({"connect": free_endpoint()})
    assert time.monotonic() - start < 60


@pytest.mark.slow
def test_an_estop_from_anywhere_halts_the_runner_and_refuses_motion_until_released():
    services = full_stack({"seed": 2, "state": "tidy"})
    try:
        halted = []
        services.bind_estop(halted.append)
        other = subprocess.run([sys.executable, "-m", "hardware.cli", "hw", "estop", "--reason", "hand in the way",
                                "--connect", services.endpoint], capture_output=True, text=True, timeout=60)
        assert other.returncode == 0, other.stderr
        deadline = time.monotonic() + 5.0
        while not halted and time.monotonic() < deadline:
            time.sleep(0.05)
        assert halted and "hand in the way" in halted[0]
        arm = services.arm
        q0 = arm.state().position
        q1 = q0 + np.array([0.2, 0.0, 0.0, 0.0, 0.0, 0.0])
        with pytest.raises(CommandRefused, match="e-stop engaged"):
            arm.follow(smooth_trajectory(arm.joint_names, q0, q1, 1.0))
        services.estop.release("clear")
        assert arm.follow(smooth_trajectory(arm.joint_names, q0, q1, 1.0)).wait(4.0) == "succeeded"
    finally:
        services.close()


@pytest.mark.slow
def test_a_second_profile_connects_to_a_running_sim_and_leaves_it_running():
    endpoint = free_endpoint()
    serve = ServeProcess(endpoint, {"seed": 4, "state": "mess"})
    try:
        first = full_stack({"connect": endpoint})
        assert first.sim.truth()["scene"] == "mess_4"
        first.close()
        assert serve.proc.poll() is None
        second = full_stack({"connect": endpoint})
        assert second.head.look(0.3, 0.6, duration=0.5).wait(3.0) == "succeeded"
        second.close()
    finally:
        assert serve.stop() == 0                   # SIGTERM: it stopped its node and exited by itself
    assert processes_mentioning(endpoint.rsplit("/", 1)[1]) == []


@pytest.mark.slow
def test_a_sim_whose_parent_dies_stops_itself():
    parent = subprocess.Popen([sys.executable, "-c", (
        "import os\n"
        "from skills.robots.sim import full_stack\n"
        "services = full_stack({'seed': 0})\n"
        "print(services.endpoint, flush=True)\n"
        "os._exit(1)\n")], stdout=subprocess.PIPE, text=True)
    endpoint = parent.stdout.readline().strip()
    parent.wait(30)
    assert endpoint.startswith("tcp/"), "the parent did not start a sim"
    address = endpoint.split("/", 1)[1]
    deadline = time.monotonic() + 30.0
    while processes_mentioning(address) and time.monotonic() < deadline:
        time.sleep(0.2)
    left = processes_mentioning(address)
    for pid in left:                      # started by this test: do not leave them to the next one
        os.kill(pid, signal.SIGKILL)
    assert left == [], "the sim outlived the process that spawned it"
