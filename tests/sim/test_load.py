"""The held object's weight on the arm: the world's joint torques, and the servo currents both back ends report."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from sim_helpers import in_hand_scene, set_fingers
from hardware.dynamixel import controltable as ct
from hardware.sim.host import FINGER, LOAD_PERIOD, SimHost
from hardware.sim.kinematics import ARM, robot_model
from hardware.sim.load import CURRENT_NOISE_A
from hardware.sim.lockstep import Lockstep
from hardware.sim.mass import mass
from hardware.sim.poses import inverse
from hardware.sim.world import World

READINGS = 400


def point_mass_gravity(q: dict, point_in_base, m: float) -> np.ndarray:
    """Pinocchio's generalized gravity of the arm joints, with a point mass ``m`` added at ``point_in_base``
    to the body that carries the tool, less that of the model without it."""
    robot = robot_model()
    model = pin.Model(robot.model)
    data = model.createData()
    joint = model.frames[model.getFrameId("gripper_tcp")].parentJoint
    qv = robot.configuration(q)
    pin.forwardKinematics(model, data, qv)
    local = data.oMi[joint].actInv(np.asarray(point_in_base, float))
    bare = pin.computeGeneralizedGravity(model, data, qv).copy()
    model.inertias[joint] = model.inertias[joint] + pin.Inertia(m, local, np.zeros((3, 3)))
    loaded = pin.computeGeneralizedGravity(model, model.createData(), qv)
    idx = [model.joints[model.getJointId(n)].idx_v for n in ARM]
    return (loaded - bare)[idx]


def held_centre_in_base(world: World, name: str) -> np.ndarray:
    """The centre of the held object's bounding box (it stands on z = 0 of its frame), in base_link."""
    pose = inverse(world.base_pose_matrix()) @ world.object_pose(name)
    return (pose @ [0.0, 0.0, world.objects[name].item.size[2] / 2, 1.0])[:3]


def test_the_arm_feels_the_held_objects_weight_as_a_point_mass_at_its_centre():
    world = World(in_hand_scene("cup_white"))
    assert world.holding_torques() == dict.fromkeys(ARM, 0.0)           # nothing held yet
    set_fingers(world, 0.0)
    assert world.hand.held == "cup_white"
    tau = world.holding_torques()
    assert list(tau) == list(ARM)
    expected = point_mass_gravity(world.joint_positions(), held_centre_in_base(world, "cup_white"),
                                  mass(world.objects["cup_white"].item))
    np.testing.assert_allclose([tau[n] for n in ARM], expected, atol=1e-9)
    assert tau["shoulder_pan_joint"] == pytest.approx(0.0, abs=1e-12)    # a vertical axis carries no weight
    assert abs(tau["shoulder_lift_joint"]) > 0.5                         # ~0.18 kg about 0.5 m out


def test_lockstep_arm_effort_weighs_the_held_object_within_5_percent():
    ls = Lockstep(in_hand_scene("cup_white"))
    try:
        arm, gripper = ls.devices["arm"], ls.devices["gripper"]

        def mean_effort():
            return np.mean([arm.state().effort for _ in range(READINGS)], axis=0)

        empty = mean_effort()
        assert np.abs(empty).max() < 4 * CURRENT_NOISE_A / math.sqrt(READINGS)
        assert gripper.close().wait(5.0) == "succeeded" and gripper.holding()
        with ls.lock:
            q, centre = ls.world.joint_positions(), held_centre_in_base(ls.world, "cup_white")
        per_kg = point_mass_gravity(q, centre, 1.0)
        tau = mean_effort() * ct.TORQUE_PER_AMP
        weighed = float(per_kg @ tau / (per_kg @ per_kg))
        assert weighed == pytest.approx(mass(ls.world.objects["cup_white"].item), rel=0.05)
        assert np.all(ls.devices["head"].state().effort == 0.0)
    finally:
        ls.close()


class RecordingEmulator:
    def __init__(self):
        self.obstacles, self.loads = [], []

    def set_joint_obstacle(self, joint, lower=None, upper=None):
        self.obstacles.append((joint, lower))

    def set_load(self, dxl_id, amps):
        self.loads.append((dxl_id, amps))

    def stop(self):
        pass


def test_the_host_sets_arm_loads_the_node_reports_as_the_torque_over_torque_per_amp():
    scene = in_hand_scene("cup_white")
    host = SimHost(scene)                      # not started: only its coupling runs, on a recording emulator
    host.world, host.emulator = World(scene), RecordingEmulator()
    try:
        set_fingers(host.world, 0.0)
        host._couple()
        assert host.emulator.obstacles == [(FINGER, host.world.gripper_obstruction())]
        host._couple()                                                    # same world time: nothing re-sent
        assert len(host.emulator.loads) == len(ARM) and len(host.emulator.obstacles) == 1
        for _ in range(READINGS - 1):
            host.world.time += 1.5 * LOAD_PERIOD
            host._couple()
        loads = {}
        for dxl_id, amps in host.emulator.loads:
            loads.setdefault(dxl_id, []).append(amps)
        tau = host.world.holding_torques()
        for joint in ARM:
            servo = host.map.by_joint(joint)
            readings = loads[servo.id]
            assert len(readings) == READINGS
            assert np.std(readings) == pytest.approx(CURRENT_NOISE_A, rel=0.2)
            # the node's effort: the register the load becomes, in the joint's direction
            effort = servo.current_to_amps(np.mean(readings) / ct.CURRENT_UNIT_A)
            assert effort == pytest.approx(tau[joint] / ct.TORQUE_PER_AMP, abs=4 * CURRENT_NOISE_A / math.sqrt(READINGS))
    finally:
        host.close()
