"""Statics of a payload in the hand: the joint torques a weight causes, and the weight from torques.

Weighing with the arm: what the servos exert holding an object, less what
they exert empty at the same configuration (a tare), is the torque the
object's weight causes, ``tau = J(q)^T [0, 0, m g]`` with ``J`` the linear
Jacobian of the point it hangs from. The mass is then a one-parameter least
squares over the group's joints; joints whose axes are vertical carry none
of the weight and weigh nothing in it, so a pose where the weight has a long
horizontal lever about a horizontal axis (a stowed arm's shoulder) weighs
best.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from planning.arm.model import RobotModel

GRAVITY = 9.81


@dataclass(frozen=True)
class Weighing:
    mass: float             # kg (may come out slightly negative for nothing held: noise)
    residual: float         # N m, RMS of what a point mass at the frame does not explain
    column: np.ndarray      # N m per kg on each joint: ``payload_torques`` at the pose

    @property
    def sensitivity(self) -> float:
        """N m per kg: how strongly this pose feels a weight (the norm of ``column``)."""
        return float(np.linalg.norm(self.column))

    def mass_sigma(self, torque_sigma) -> float:
        """The mass's standard deviation (kg) for independent torque errors of ``torque_sigma`` (N m each)."""
        return float(np.linalg.norm(self.column * np.asarray(torque_sigma, float))) / self.sensitivity ** 2


def payload_torques(model: RobotModel, q, frame: str) -> np.ndarray:
    """Joint torques (N m, the group's order) that hold 1 kg at ``frame`` still against gravity."""
    m, d = model.model, model.data
    jac = pin.computeFrameJacobian(m, d, model._pin_q(q), model.frame_id(frame), pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
    return jac[:3, model.perm].T @ np.array([0.0, 0.0, GRAVITY])


def weigh(model: RobotModel, q, frame: str, torques) -> Weighing:
    """The point mass at ``frame`` that best explains the payload ``torques`` (N m, the group's order)."""
    column = payload_torques(model, q, frame)
    torques = np.asarray(torques, float)
    if torques.shape != column.shape:
        raise ValueError(f"{torques.shape[0] if torques.ndim else 0} torques for the {column.size} joints "
                         f"{model.joint_names}")
    norm2 = float(column @ column)
    if norm2 < 1e-6:
        raise ValueError(f"a weight at {frame} loads no joint in this configuration: weigh in another pose")
    mass = float(column @ torques) / norm2
    residual = float(np.sqrt(np.mean((torques - mass * column) ** 2)))
    return Weighing(mass, residual, column)
