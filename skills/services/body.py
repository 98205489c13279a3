"""Facts about the robot's body that several services need, read once from its description.

The localisation needs where the laser sits on the base, the navigation
the base's footprint and where the torso stands over it (the base fits
under a table top, the torso does not), the motion service the arm's
joints and their limits. All of it comes from the URDF and the servo map
in ``hardware/robots/<robot>/``, so a changed description changes the
services with it instead of disagreeing with them.
"""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from hardware.dynamixel import controltable, servomap
from hardware.robots import urdf_path


# The arm hanging at the robot's right side, clear of the head camera's view and of the base's
# front: the pose the robot drives and observes in (the simulation starts in it too,
# ``hardware.sim.world.STOW``; at the URDF's zero the arm points up in front of the camera).
STOW = {"shoulder_pan_joint": -1.57, "shoulder_lift_joint": 1.85, "elbow_joint": 1.25,
        "forearm_roll_joint": 0.0, "wrist_pitch_joint": 0.0, "wrist_roll_joint": 0.0}
_ARM_REACH = 0.05       # m around the stowed arm's link frames that its parts may occupy


@dataclass(frozen=True)
class Body:
    """The parts of the robot's description the services use (lengths in metres, base frame)."""

    urdf: Path
    laser: tuple[float, float, float]        # laser_link in base_link: x, y, yaw
    footprint: tuple[float, float]           # base box: length (x), width (y)
    torso: tuple[float, float, float, float]  # torso box in plan view: x0, x1, y0, y1
    arm: tuple[str, ...]                     # arm joints, in the servo map's group order
    velocity: np.ndarray                     # arm joint velocity limits (rad/s), servo map
    acceleration: np.ndarray                 # arm joint acceleration limits (rad/s^2), servo map
    torque_per_amp: np.ndarray               # N m of output torque per A of the arm servos' current
    gripper_max_width: float                 # m between the fingers, fully open
    stowed_arm: tuple[float, float, float, float]  # plan-view box x0, x1, y0, y1 the stowed arm occupies

    def stow(self) -> np.ndarray:
        """The stowed arm configuration, in ``arm`` order."""
        return np.array([STOW[j] for j in self.arm])


def _collision_box(root: ET.Element, link: str) -> tuple[np.ndarray, np.ndarray]:
    """(size, origin xyz) of a link's collision box."""
    node = root.find(f"./link[@name='{link}']/collision")
    if node is None or node.find("geometry/box") is None:
        raise ValueError(f"link {link!r} has no collision box in the URDF")
    size = np.array([float(v) for v in node.find("geometry/box").get("size").split()])
    origin = node.find("origin")
    xyz = np.zeros(3) if origin is None else np.array([float(v) for v in origin.get("xyz", "0 0 0").split()])
    return size, xyz


@functools.cache
def body(robot: str = "tablebot") -> Body:
    """The body of ``robot`` (cached: the description does not change while a process runs)."""
    path = urdf_path(robot)
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    pin.framesForwardKinematics(model, data, pin.neutral(model))

    def placement(frame: str) -> np.ndarray:
        return data.oMf[model.getFrameId(frame)].homogeneous

    base_T_laser = np.linalg.inv(placement("base_link")) @ placement("laser_link")
    root = ET.parse(path).getroot()
    base_size, _ = _collision_box(root, "base_link")
    torso_size, torso_xyz = _collision_box(root, "torso_link")
    torso_centre = (np.linalg.inv(placement("base_link")) @ placement("torso_link") @ np.r_[torso_xyz, 1.0])[:3]
    servos = servomap.for_robot(robot)
    arm = servos.group("arm")
    finger = next(s for s in servos.servos if s.is_gripper)
    q = pin.neutral(model)
    for name, value in STOW.items():
        q[model.joints[model.getJointId(name)].idx_q] = value
    pin.framesForwardKinematics(model, data, q)
    first = model.getJointId(arm[0].joint)
    moving = [f for f in model.frames if first in model.supports[f.parentJoint].tolist()]
    xy = np.array([(np.linalg.inv(placement("base_link")) @ data.oMf[model.getFrameId(f.name)].homogeneous)[:2, 3]
                   for f in moving])
    lo, hi = xy.min(0) - _ARM_REACH, xy.max(0) + _ARM_REACH
    return Body(
        urdf=path,
        laser=(float(base_T_laser[0, 3]), float(base_T_laser[1, 3]),
               float(np.arctan2(base_T_laser[1, 0], base_T_laser[0, 0]))),
        footprint=(float(base_size[0]), float(base_size[1])),
        torso=(float(torso_centre[0] - torso_size[0] / 2), float(torso_centre[0] + torso_size[0] / 2),
               float(torso_centre[1] - torso_size[1] / 2), float(torso_centre[1] + torso_size[1] / 2)),
        arm=tuple(s.joint for s in arm),
        velocity=np.array([s.velocity_limit for s in arm]),
        acceleration=np.array([s.acceleration_limit for s in arm]),
        torque_per_amp=np.full(len(arm), controltable.TORQUE_PER_AMP),   # every servo is an XM430-W350
        gripper_max_width=2.0 * finger.position_limits[1],
        stowed_arm=(float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])),
    )
