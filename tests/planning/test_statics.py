"""Weighing with the arm: payload torques against Pinocchio's gravity with the mass added to the model."""

import numpy as np
import pinocchio as pin
import pytest

from planning.arm.statics import payload_torques, weigh
from planning_scenes import ARM

STOW = [-1.57, 1.85, 1.25, 0.0, 0.0, 0.0]
REACH = [0.3, 0.4, 1.0, 0.5, 0.8, -0.4]


def gravity_with_point_mass(urdf, q_arm, mass: float) -> np.ndarray:
    """Generalised gravity on the arm joints with ``mass`` kg added at gripper_tcp, less without it."""
    full = pin.buildModelFromUrdf(str(urdf))
    q = pin.neutral(full)
    for name, value in zip(ARM, q_arm):
        q[full.joints[full.getJointId(name)].idx_q] = value
    idx = [full.joints[full.getJointId(n)].idx_v for n in ARM]
    empty = pin.computeGeneralizedGravity(full, full.createData(), q)[idx]
    tcp = full.frames[full.getFrameId("gripper_tcp")]
    full.appendBodyToJoint(tcp.parentJoint, pin.Inertia.FromSphere(mass, 1e-3), tcp.placement)
    loaded = pin.computeGeneralizedGravity(full, full.createData(), q)[idx]
    return loaded - empty


@pytest.mark.parametrize("q", [STOW, REACH])
def test_payload_torques_are_what_gravity_adds_for_a_point_mass_at_the_frame(tablebot, tablebot_urdf, q):
    expected = gravity_with_point_mass(tablebot_urdf, q, 0.25)
    assert np.allclose(0.25 * payload_torques(tablebot, np.array(q), "gripper_tcp"), expected, atol=1e-9)
    assert np.abs(expected).max() > 0.1                      # the case loads the arm at all


def test_weigh_recovers_a_mass_from_noisy_torques_and_says_how_well_it_fits(tablebot, tablebot_urdf):
    rng = np.random.default_rng(3)
    torques = gravity_with_point_mass(tablebot_urdf, STOW, 0.06) + rng.normal(0.0, 0.002, len(ARM))
    w = weigh(tablebot, np.array(STOW), "gripper_tcp", torques)
    assert w.mass == pytest.approx(0.06, abs=0.006)
    assert w.residual < 0.005 and w.sensitivity > 4.0          # the stowed arm's shoulder feels ~4.5 N m/kg
    assert w.mass_sigma(np.full(len(ARM), 0.002)) == pytest.approx(0.002 / w.sensitivity)   # isotropic noise
    pushed = torques + np.array([0.0, 0.0, 0.0, 0.3, 0.0, 0.0])  # a joint the weight does not load, pushed
    assert weigh(tablebot, np.array(STOW), "gripper_tcp", pushed).residual > 0.1


def test_weigh_refuses_torques_for_other_joints(tablebot):
    with pytest.raises(ValueError, match="3 torques for the 6 joints"):
        weigh(tablebot, np.array(STOW), "gripper_tcp", [0.1, 0.2, 0.3])
