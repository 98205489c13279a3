"""Forward kinematics of the shared URDF, with Pinocchio.

The simulation needs the poses of a handful of frames (the two optical
frames, the gripper's tool centre point and fingers, the vacuum nozzle, the
laser) and of the links' visual shapes (so the arm shows up in the camera),
all relative to ``base_link``; the world composes them with the base's SE(2)
pose. It also needs the torques a held object's weight costs the arm's
joints (``balancing_torques``), which the simulated servos feel as load.
The URDF's mimic joint (the right finger) is given the left finger's value
here, since Pinocchio is built without mimic support by default.

This is the one place the simulation touches the robot model; planning has
its own (``planning``), built from the same file.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pinocchio as pin

from hardware.robots import urdf_path

MIMIC = {"gripper_finger_mirror_joint": "gripper_finger_joint"}
FRAMES = ("tof_optical_frame", "color_optical_frame", "head_camera_link", "gripper_tcp", "gripper_base_link",
          "vacuum_nozzle", "laser_link", "wrist_roll_link")


@dataclass(frozen=True)
class VisualShape:
    link: str
    shape: str                 # "box" (dims = x, y, z) or "cylinder" (dims = radius, length along z)
    dims: tuple
    color: tuple[float, float, float]


class RobotModel:
    def __init__(self, urdf: str | None = None):
        path = str(urdf or urdf_path())
        self.model = pin.buildModelFromUrdf(path)
        self.data = self.model.createData()
        self.visual = pin.buildGeomFromUrdf(self.model, path, pin.GeometryType.VISUAL)
        self.visual_data = pin.GeometryData(self.visual)
        self.joint_names = [n for n in self.model.names[1:]]
        self.controlled = [n for n in self.joint_names if n not in MIMIC]
        self.lower = {n: float(self.model.lowerPositionLimit[self._qi(n)]) for n in self.joint_names}
        self.upper = {n: float(self.model.upperPositionLimit[self._qi(n)]) for n in self.joint_names}
        self._frame_ids = {f: self.model.getFrameId(f) for f in FRAMES}
        self.shapes = [self._shape(o) for o in self.visual.geometryObjects]

    def _qi(self, joint: str) -> int:
        return self.model.joints[self.model.getJointId(joint)].idx_q

    def _shape(self, obj) -> VisualShape:
        g = obj.geometry
        link = self.model.frames[obj.parentFrame].name
        color = tuple(float(c) for c in obj.meshColor[:3])
        if hasattr(g, "halfSide"):
            return VisualShape(link, "box", tuple(2 * float(h) for h in g.halfSide), color)
        return VisualShape(link, "cylinder", (float(g.radius), 2 * float(g.halfLength)), color)

    def configuration(self, joints: Mapping[str, float]) -> np.ndarray:
        """Pinocchio q from joint positions by name (missing joints at 0, mimic joints copied)."""
        q = pin.neutral(self.model)
        for name in self.joint_names:
            source = MIMIC.get(name, name)
            if source in joints:
                q[self._qi(name)] = float(joints[source])
        return q

    def frames(self, joints: Mapping[str, float]) -> dict[str, np.ndarray]:
        """Poses (4x4, in base_link) of the frames the simulation uses."""
        q = self.configuration(joints)
        pin.framesForwardKinematics(self.model, self.data, q)
        return {f: self.data.oMf[i].homogeneous.copy() for f, i in self._frame_ids.items()}

    def shape_poses(self, joints: Mapping[str, float]) -> list[np.ndarray]:
        """Pose (4x4, in base_link) of every visual shape, in the order of ``shapes``."""
        q = self.configuration(joints)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateGeometryPlacements(self.model, self.data, self.visual, self.visual_data)
        return [m.homogeneous.copy() for m in self.visual_data.oMg]

    def balancing_torques(self, joints: Mapping[str, float], frame: str, point, force,
                          names: tuple[str, ...] | None = None) -> np.ndarray:
        """Torques (N m, each joint's positive direction) that hold still a ``force`` (N) acting at ``point``.

        ``point`` moves rigidly with ``frame``; both vectors are in base_link. The torques are
        ``-J^T force``, with J the linear Jacobian of the point (world-aligned), for the joints
        ``names`` (default the arm's).
        """
        q = self.configuration(joints)
        fid = self.model.getFrameId(frame)
        pin.framesForwardKinematics(self.model, self.data, q)
        jac = pin.computeFrameJacobian(self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        lever = np.asarray(point, float) - self.data.oMf[fid].translation
        linear = jac[:3] - pin.skew(lever) @ jac[3:]
        idx = [self.model.joints[self.model.getJointId(n)].idx_v for n in (names or ARM)]
        return -linear[:, idx].T @ np.asarray(force, float)

    def solve(self, frame: str, target: np.ndarray, start: Mapping[str, float], joints=None,
              iterations: int = 300, tolerance: float = 1e-4) -> dict[str, float] | None:
        """Joint positions putting ``frame`` at ``target`` (4x4 in base_link), or None.

        Damped least squares on the arm joints (``joints``) from ``start``,
        then from a few fixed seeds, clamped to the limits. For tests,
        benchmarks and staging scenes; the robot's planner has its own IK.
        """
        names = list(joints or ARM)
        for seed in (start, *SEEDS):
            q = self._dls(frame, target, {**start, **seed}, names, iterations, tolerance)
            if q is not None:
                return q
        return None

    def _dls(self, frame, target, start, names, iterations, tolerance):
        idx = [self.model.joints[self.model.getJointId(n)].idx_v for n in names]
        qi = [self._qi(n) for n in names]
        q = self.configuration(start)
        fid = self.model.getFrameId(frame)
        goal = pin.SE3(target[:3, :3], target[:3, 3])
        lo = np.array([self.lower[n] for n in names])
        hi = np.array([self.upper[n] for n in names])
        for _ in range(iterations):
            pin.framesForwardKinematics(self.model, self.data, q)
            err = pin.log6(self.data.oMf[fid].actInv(goal)).vector
            if np.linalg.norm(err) < tolerance:
                out = dict(start)
                out.update({n: float(q[i]) for n, i in zip(names, qi)})
                return out
            jac = pin.computeFrameJacobian(self.model, self.data, q, fid, pin.ReferenceFrame.LOCAL)[:, idx]
            dq = jac.T @ np.linalg.solve(jac @ jac.T + 1e-3 * np.eye(6), err)
            step = np.linalg.norm(dq)
            if step > 0.3:
                dq *= 0.3 / step
            q[qi] = np.clip(q[qi] + dq, lo, hi)
        return None


ARM = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "forearm_roll_joint", "wrist_pitch_joint",
       "wrist_roll_joint")
SEEDS = tuple(dict(zip(ARM, q)) for q in (
    (0.0, 1.0, 1.2, 0.0, 0.9, 0.0), (0.0, 0.6, 1.6, 0.0, -0.6, 0.0), (0.5, 1.2, 0.8, 0.0, 1.0, 0.0),
    (-0.5, 1.2, 0.8, 0.0, 1.0, 0.0), (0.0, 1.4, 0.3, 1.5, 1.5, 0.0), (0.0, 0.9, 1.5, -1.5, 1.2, 1.5)))


@lru_cache(maxsize=4)
def robot_model(urdf: str | None = None) -> RobotModel:
    """The (cached) model of the robot description at ``urdf`` (default: tablebot)."""
    return RobotModel(urdf)
