"""Helpers of the simulation tests: small scenes, moving the tool by IK, stepping the gripper."""

from __future__ import annotations

import numpy as np
from hardware.sim import catalogue
from hardware.sim.kinematics import ARM, robot_model
from hardware.sim.poses import inverse, se2
from hardware.sim.scene import Scene
from hardware.sim.world import STOW, World

TABLE_X = 2.0     # oak_table centre; its near edge is at x = 1.4
BASE_X = 0.75


def bare_scene(**kw) -> Scene:
    scene = Scene(name="test", base=(BASE_X, 0.0, 0.0), **kw)
    scene.add_table("oak_table", (TABLE_X, 0.0, 0.0))
    return scene


# tool z (approach) along world +x, fingers closing along world y
SIDE_GRASP = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
# tool z pointing down, fingers closing along world y
TOP_GRASP = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])


def move_tool(world: World, position, rotation=SIDE_GRASP, frame: str = "gripper_tcp", dt: float = 0.02,
              steps: int = 1) -> None:
    """Put ``frame`` at a world pose by IK (in ``steps`` straight-line steps), stepping the world each time."""
    model = robot_model()
    wb = world.base_pose_matrix()
    q = world.joint_positions()
    start = (wb @ model.frames(q)[frame])[:3, 3]
    for k in range(1, steps + 1):
        target = np.eye(4)
        target[:3, :3] = rotation
        target[:3, 3] = start + (np.asarray(position, float) - start) * k / steps
        sol = model.solve(frame, inverse(wb) @ target, q)
        assert sol is not None, f"IK failed for {frame} at {target[:3, 3]}"
        q = sol
        world.joints.set_positions({n: v for n, v in sol.items() if n != "gripper_finger_joint"})
        world.step(dt)


def set_fingers(world: World, finger: float, dt: float = 0.02) -> None:
    world.joints.set_positions({"gripper_finger_joint": finger})
    world.step(dt)


# the tool reaching out to the robot's right front (base_link), so that every lever of the arm is long
REACH = (0.55, -0.25, 0.95)


def in_hand_scene(item: str) -> Scene:
    """The arm reaching out (side grasp at ``REACH``), ``item`` standing free centred between its open
    fingers: closing them holds it there."""
    model = robot_model()
    target = np.eye(4)
    target[:3, :3], target[:3, 3] = SIDE_GRASP, REACH
    q = model.solve("gripper_tcp", target, STOW)
    scene = bare_scene()
    scene.joints.update({n: q[n] for n in ARM})
    tcp = se2(BASE_X, 0.0, 0.0) @ model.frames(q)["gripper_tcp"]
    scene.place_free(item, tcp[:3, 3] - [0.0, 0.0, catalogue.item(item).size[2] / 2])
    return scene
