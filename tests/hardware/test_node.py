"""The hardware node and its clients in separate processes over Zenoh, on an emulated bus."""

import os
import signal
import threading
import time

import numpy as np
import pytest

from hardware.clients import CommandRefused, MotionHandle, NodeAbsent, connect
from hardware.dynamixel import servomap
from hardware.interfaces import Gripper, JointGroup, Trajectory
from hardware.zenoh import messages as m

MAP = servomap.for_robot()
ARM = MAP.groups["arm"]


class Watch:
    """Every joint state and event the node publishes, with their stamps."""

    def __init__(self, robot) -> None:
        self.states: list[m.JointState] = []
        self.events: list[m.Event] = []
        self.lock = threading.Lock()
        session = robot.link.require_session()
        self._subs = [session.declare_subscriber(robot.link.keys.joint_states, self._state),
                      session.declare_subscriber(robot.link.keys.events, self._event)]

    def _state(self, sample):
        with self.lock:
            self.encoding = str(sample.encoding)
            self.states.append(m.JointState.decode(sample.payload))

    def _event(self, sample):
        with self.lock:
            self.events.append(m.Event.decode(sample.payload))

    def since(self, stamp: float) -> list[m.JointState]:
        with self.lock:
            return [s for s in self.states if s.stamp >= stamp]

    def codes(self) -> list[str]:
        with self.lock:
            return [e.code for e in self.events]

    def wait(self, predicate, timeout: float = 3.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                if self.states and predicate(self.states[-1]):
                    return self.states[-1]
            time.sleep(0.005)
        raise AssertionError(f"condition not reached within {timeout} s; last state {self.states[-1:]}")


def smooth(start, goal, duration, names, knots=21) -> Trajectory:
    t = np.linspace(0.0, duration, knots)
    s = t / duration
    shape, dshape = 3 * s ** 2 - 2 * s ** 3, (6 * s - 6 * s ** 2) / duration
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    return Trajectory(tuple(names), t, start + np.outer(shape, goal - start), np.outer(dshape, goal - start))


def still(watch: Watch, names, seconds: float = 0.3) -> bool:
    """Whether the joints ``names`` stood still (within 2 mrad, slower than 0.01 rad/s) over the last
    ``seconds``. How soon they came to rest is measured by benchmarks/safety_stops.py, not here."""
    states = watch.since(time.time() - seconds)
    if len(states) < 10:
        return False
    index = [states[0].names.index(n) for n in names]
    q = np.array([[s.position[i] for i in index] for s in states])
    v = np.array([[s.velocity[i] for i in index] for s in states])
    return bool(np.ptp(q, axis=0).max() < 0.002 and np.abs(v).max() < 0.01)


@pytest.fixture(scope="module")
def shared(module_procs):
    """One emulated robot and node that the tests of this module share and leave as they found it."""
    emu = module_procs.emulator("--robot", "tablebot")
    node = module_procs.node(emu.path)
    robot = connect(connect=[node.endpoint])
    yield emu, node, robot, Watch(robot)
    robot.close()


def test_node_publishes_every_joint_and_its_status(shared):
    emu, node, robot, watch = shared
    state = watch.wait(lambda s: True)
    assert state.names == list(MAP.joints) and all(state.torque)
    assert watch.encoding == "application/json;tablebot.JointState/v1"
    reply = next(iter(robot.link.session.get(robot.link.keys.limits, timeout=2.0)))
    assert str(reply.ok.encoding) == "application/json;tablebot.Limits/v1"
    status = robot.link.request(robot.link.keys.status, None, m.NodeStatus)
    assert status.state == "ok" and status.groups == {"arm": "hold", "head": "hold"}
    assert isinstance(robot.arm, JointGroup) and isinstance(robot.gripper, Gripper)
    assert robot.arm.joint_names == ARM
    servos = robot.link.request(robot.link.keys.servos, None, m.ServoList).servos
    assert [(s.id, s.present, s.operating_mode) for s in servos][6] == (7, True, "current_based_position")


def test_trajectory_is_followed_to_its_end(shared):
    emu, node, robot, watch = shared
    start = robot.arm.state().position
    goal = start + np.array([0.4, -0.3, 0.5, 0.2, -0.4, 0.6])
    motion = robot.arm.follow(smooth(start, goal, 1.0, ARM))
    assert not motion.done()
    assert motion.wait(5.0) == "succeeded", motion.reason
    assert motion.progress == 1.0
    time.sleep(0.1)
    assert np.allclose(robot.arm.state().position, goal, atol=2e-3)
    for name, q in zip(ARM, goal):                       # the servos themselves, in ticks
        servo = MAP.by_joint(name)
        assert abs(emu.state(servo.id)["position"] - servo.to_ticks(q)) <= 2
    back = robot.arm.follow(smooth(goal, start, 0.8, ARM))
    assert back.wait(5.0) == "succeeded"


def test_bad_trajectories_are_refused_and_nothing_moves(shared):
    emu, node, robot, watch = shared
    watch.wait(lambda s: not any(s.moving) and max(map(abs, s.velocity)) < 1e-3)
    start = robot.arm.state().position
    goal = start.copy()
    goal[2] = 2.7                                        # elbow limit is 2.5
    with pytest.raises(CommandRefused, match=r"elbow_joint leaves its limits \[-2.500, \+2.500\]"):
        robot.arm.follow(smooth(start, goal, 2.0, ARM))
    with pytest.raises(CommandRefused, match=r"starts 0.50\d from the present position of shoulder_pan_joint"):
        robot.arm.follow(smooth(start + np.array([0.5, 0, 0, 0, 0, 0]), start, 1.0, ARM))
    with pytest.raises(CommandRefused, match="exceeds its limit"):
        robot.arm.follow(smooth(start, start + 1.0, 0.3, ARM))
    time.sleep(0.1)
    assert np.allclose(robot.arm.state().position, start, atol=1.6e-3)      # within one tick


def test_streamed_setpoints_are_clamped_and_the_watchdog_stops_a_silent_stream(shared):
    emu, node, robot, watch = shared
    tilt = MAP.by_joint("head_tilt_joint")
    pan_now = robot.head.state().position[0]
    for _ in range(120):                                 # 1.2 s toward 2.0 rad, past the 1.3 rad limit
        robot.head.stream([pan_now, 2.0])
        time.sleep(0.01)
    assert emu.state(9)["goal"] <= tilt.to_ticks(1.3)    # the servo was never asked to go past the limit
    assert "setpoint_clamped" in watch.codes()
    motion = MotionHandle(robot.head.tracker, f"stream:{robot.link.zid}")
    assert motion.wait(1.0) == "stopped" and "watchdog: no setpoint" in motion.reason
    state = watch.wait(lambda s: abs(s.velocity[8]) < 1e-3, 1.0)
    assert state.position[8] <= 1.3 + 1e-3
    time.sleep(0.3)
    assert still(watch, ["head_tilt_joint"])               # and stays stopped
    robot.head.look(0.0, 0.0, 1.5).wait(5.0)


def test_gripper_closes_on_an_object_and_knows_it(shared):
    emu, node, robot, watch = shared
    g = MAP.by_id(7)
    assert robot.gripper.open().wait(3.0) == "succeeded"
    assert robot.gripper.width() == pytest.approx(0.09, abs=1e-3)
    width = 0.05                                          # an object 5 cm wide
    emu.send(f"obstacle 7 {g.to_ticks(width / 2)} -")
    motion = robot.gripper.close(force=12.0)
    assert motion.wait(3.0) == "succeeded" and motion.reason == "holding"
    deadline = time.monotonic() + 1.0                     # state is published at 10 Hz (later on a busy machine)
    state = robot.gripper.state()                         # and may still be one from before the motion ended
    while (not state.holding or abs(state.force - 12.0) > 1.2) and time.monotonic() < deadline:
        time.sleep(0.05)
        state = robot.gripper.state()
    assert state.holding and state.width == pytest.approx(width, abs=1e-3)
    assert state.force == pytest.approx(12.0, rel=0.1)
    emu.send("obstacle 7 - -")
    assert robot.gripper.open().wait(3.0) == "succeeded"
    motion = robot.gripper.close(force=12.0)              # nothing between the fingers
    assert motion.wait(3.0) == "succeeded" and motion.reason == "closed on nothing"
    time.sleep(0.15)
    assert not robot.gripper.holding()
    assert "above the gripper's current limit" in robot.gripper.close(force=500.0).warnings[0]


def test_gripper_verdicts_wait_for_the_squeeze_and_for_the_fingers_to_open(shared):
    """A close that stops on an object is judged once the squeeze current has built up, and an open
    from a squeeze succeeds only when the fingers have opened (the object is still between them)."""
    emu, node, robot, watch = shared
    g = MAP.by_id(7)
    assert robot.gripper.open().wait(3.0) == "succeeded"
    emu.send(f"obstacle 7 {g.to_ticks(0.06 / 2)} -")      # a 6 cm can between the fingers
    try:
        for _ in range(4):
            close = robot.gripper.close(force=12.0)
            assert close.wait(3.0) == "succeeded" and close.reason == "holding"
            opening = robot.gripper.open()
            assert opening.wait(3.0) == "succeeded" and opening.reason == "reached"
            width = 2.0 * g.to_joint(emu.state(7)["position"])   # where the fingers are as it reports
            assert width == pytest.approx(0.09, abs=0.003)
    finally:
        emu.send("obstacle 7 - -")


def test_sigusr1_engages_the_estop_until_released(shared):
    emu, node, robot, watch = shared
    node.signal(signal.SIGUSR1)
    time.sleep(0.1)
    assert robot.estop.engaged()
    with pytest.raises(CommandRefused, match="e-stop engaged by signal"):
        robot.arm.follow(smooth(robot.arm.state().position, robot.arm.state().position, 0.5, ARM))
    time.sleep(0.3)
    assert robot.estop.engaged()                         # latching: nothing releases it by itself
    robot.estop.release("test done")
    assert not robot.estop.engaged()


def streamer(endpoint: str) -> str:
    """A separate client process that streams a shoulder_pan swing at 100 Hz until it is killed."""
    return f"""
import math, time
from hardware.clients import connect
robot = connect(connect=["{endpoint}"])
q0 = robot.arm.state().position
print("streaming", flush=True)
t0 = time.monotonic()
while True:
    t = time.monotonic() - t0
    q = q0.copy(); v = q0 * 0
    q[0] = q0[0] + 0.8 * math.sin(1.5 * t); v[0] = 1.2 * math.cos(1.5 * t)
    robot.arm.stream(q, v)
    time.sleep(0.01)
"""


def test_killing_a_streaming_client_stops_the_arm_and_says_why(procs, clients):
    emu = procs.emulator("--robot", "tablebot")
    node = procs.node(emu.path)
    robot = clients(node.endpoint)
    watch = Watch(robot)
    client = procs.python(streamer(node.endpoint))
    assert client.line(15.0) == "streaming"
    watch.wait(lambda s: abs(s.velocity[0]) > 0.8, 5.0)       # swinging fast
    os.kill(client.proc.pid, signal.SIGKILL)
    time.sleep(0.8)
    assert still(watch, ARM, 0.5), "the arm did not come to rest after its client was killed"
    assert "vanished" in robot.arm.tracker.get(next(
        k for k in robot.arm.tracker._latest if k.startswith("stream:"))).reason


def test_estop_holds_the_arm_against_a_streaming_client_until_an_explicit_release(procs, clients):
    emu = procs.emulator("--robot", "tablebot")
    node = procs.node(emu.path, None, "--vacuum", "latch")
    robot = clients(node.endpoint)
    watch = Watch(robot)
    robot.vacuum.set_suction(True)
    assert robot.vacuum.suction()
    client = procs.python(streamer(node.endpoint))
    assert client.line(15.0) == "streaming"
    watch.wait(lambda s: abs(s.velocity[0]) > 0.8, 5.0)
    engaged = time.time()
    robot.estop.engage("test")
    time.sleep(1.0)                                        # the client keeps streaming all along
    status = robot.link.request(robot.link.keys.status, None, m.NodeStatus)
    assert status.state == "estop" and status.estop_since >= engaged
    assert still(watch, ARM, 0.7), "the arm moved while the e-stop was engaged"
    states = watch.since(status.estop_since)
    travel = np.abs(np.subtract(states[-1].position, states[0].position))[[states[0].names.index(j) for j in ARM]]
    assert travel.max() < 0.05, f"the arm went {travel.max():.3f} rad after the e-stop: braked, not held"
    assert robot.estop.engaged() and not robot.vacuum.suction()
    assert "setpoint_refused" in watch.codes()
    result = procs.python(f"""
import sys
from hardware.cli import main
sys.exit(main(["hw", "release", "--connect", "{node.endpoint}"]))
""")
    assert result.proc.wait(20) == 0
    assert not robot.estop.engaged()
    watch.wait(lambda s: abs(s.velocity[0]) > 0.3, 3.0)     # the stream moves it again once released


def test_servo_fault_stops_the_arm_and_reboot_recovers(procs, clients):
    emu = procs.emulator("--robot", "tablebot")
    node = procs.node(emu.path)
    robot = clients(node.endpoint)
    watch = Watch(robot)
    start = robot.arm.state().position
    motion = robot.arm.follow(smooth(start, start + np.array([1.2, 0, 0, 0, 0, 0]), 2.0, ARM))
    time.sleep(0.5)
    emu.send("fault overload@3")
    assert motion.wait(2.0) == "stopped" and "servo 3 (elbow_joint): overload" in motion.reason
    status = robot.link.request(robot.link.keys.status, None, m.NodeStatus)
    assert status.state == "fault" and status.faults[0].servo == 3 and status.faults[0].joint == "elbow_joint"
    stopped = watch.wait(lambda s: abs(s.velocity[0]) < 1e-3, 1.0).position[0]
    assert start[0] + 0.05 < stopped < start[0] + 1.2      # stopped part-way, smoothly
    with pytest.raises(CommandRefused, match="node in fault: servo 3"):
        robot.arm.follow(smooth(robot.arm.state().position, start, 1.0, ARM))
    robot.link.command(robot.link.keys.reboot, m.RebootCommand(id=3), timeout=5.0)
    status = robot.link.request(robot.link.keys.status, None, m.NodeStatus)
    assert status.state == "ok" and not status.faults
    here = robot.arm.state().position
    assert robot.arm.follow(smooth(here, start, 1.0, ARM)).wait(5.0) == "succeeded"


def test_clients_report_an_absent_node_and_see_it_restart(procs, clients, endpoint):
    emu = procs.emulator("--robot", "tablebot")
    robot = clients(endpoint, timeout=0.5)
    t0 = time.monotonic()
    with pytest.raises(NodeAbsent, match="tablebot hw serve"):
        robot.arm.state()
    assert time.monotonic() - t0 < 1.5
    node = procs.node(emu.path, endpoint)
    first = robot.arm.state(timeout=3.0)
    node.proc.kill()
    node.proc.wait()
    deadline = time.monotonic() + 3.0
    while robot.link.alive("hw"):
        assert time.monotonic() < deadline, "the client never saw the node vanish"
        time.sleep(0.01)
    with pytest.raises(NodeAbsent, match=r"no 'hw' node for robot 'tablebot'.*alive/hw"):
        robot.arm.stream(first.position)
    restarted = time.time()
    procs.node(emu.path, endpoint)
    robot.link.wait_alive("hw", 5.0)
    deadline = time.monotonic() + 3.0
    while robot.arm.state().stamp < restarted:
        assert time.monotonic() < deadline, "no fresh joint states from the restarted node"
        time.sleep(0.02)
    assert np.allclose(robot.arm.state().position, first.position, atol=1e-3)


def test_a_host_program_embeds_the_emulator_and_sees_the_joints(clients, endpoint):
    """As the simulation does: the emulator in this process, the node (and the SDK) in another."""
    from hardware.emulator import Emulator
    from hardware.node.process import NodeProcess

    emu = Emulator(servo_map=MAP)
    node = NodeProcess(emu.start(), endpoint)
    try:
        node.start()
        robot = clients(node.endpoint)
        start = robot.arm.state().position
        goal = start + np.array([0.5, 0.2, -0.3, 0.0, 0.4, 0.0])
        assert robot.arm.follow(smooth(start, goal, 1.0, ARM)).wait(5.0) == "succeeded"
        time.sleep(0.1)
        joints = emu.joint_positions()
        assert np.allclose([joints[n] for n in ARM], goal, atol=2e-3)
        g = MAP.by_id(7)
        assert robot.gripper.open().wait(3.0) == "succeeded"
        emu.set_joint_obstacle("gripper_finger_joint", lower=0.03 / 2)   # a 3 cm object between the fingers
        assert robot.gripper.close(force=9.0).wait(3.0) == "succeeded"
        assert 2 * emu.joint_positions()["gripper_finger_joint"] == pytest.approx(0.03, abs=1e-3)
        time.sleep(0.15)
        assert abs(emu.state(7).current) == pytest.approx(9.0 / g.newtons_per_amp, rel=0.05)
        assert robot.gripper.holding()
        emu.set_load(3, 0.4)                                     # the arm holds a weight
        time.sleep(0.1)
        assert robot.arm.state().effort[2] == pytest.approx(0.4, abs=0.05)
        emu.inject("voltage@5")
        time.sleep(0.2)
        status = robot.link.request(robot.link.keys.status, None, m.NodeStatus)
        assert status.state == "fault" and "input_voltage" in status.faults[0].message
        assert node.stop() == 0
    finally:
        node.stop()
        emu.stop()


def test_a_lost_bus_is_reported_and_the_states_marked_stale(procs, clients):
    emu = procs.emulator("--robot", "tablebot")
    node = procs.node(emu.path)
    robot = clients(node.endpoint)
    watch = Watch(robot)
    watch.wait(lambda s: all(s.fresh))
    emu.stop()                                               # the adapter is unplugged
    deadline = time.monotonic() + 3.0
    while True:
        status = robot.link.request(robot.link.keys.status, None, m.NodeStatus)
        if status.state == "fault":
            break
        assert time.monotonic() < deadline, "the lost bus was never reported"
        time.sleep(0.05)
    assert status.faults[0].code == "bus" and emu.path in status.faults[0].message
    watch.wait(lambda s: not any(s.fresh), 1.0)
    deadline = time.monotonic() + 1.0           # events are published after the cycle, apart from states
    while "bus" not in watch.codes():
        assert time.monotonic() < deadline, f"no 'bus' event, only {watch.codes()}"
        time.sleep(0.02)


def test_estop_in_torque_off_mode_releases_into_holding(procs, clients):
    emu = procs.emulator("--robot", "tablebot")
    node = procs.node(emu.path, None, "--estop-mode", "torque_off")
    robot = clients(node.endpoint)
    watch = Watch(robot)
    robot.estop.engage("test")
    watch.wait(lambda s: not any(s.torque), 1.0)
    assert all(not emu.state(i)["torque"] for i in MAP.ids)
    robot.estop.release("test")
    state = watch.wait(lambda s: all(s.torque), 2.0)
    time.sleep(0.2)
    assert np.allclose(watch.states[-1].position, state.position, atol=2e-3)   # holding, not moving
