"""Staging and answer keys for the perception skills' tests (tests only: they read ground truth).

- :func:`around` gives base poses on each side of a table, facing it, as a
  robot walking round the table to learn it would stand;
- :func:`capture` makes an :class:`~skills.types.Observation` from a bare
  ``World`` (camera poses in the world frame, so the world is the map);
- :func:`truth_name` says which simulated thing a detected object is;
- :func:`learned_truth` maps learned object names to the simulator's objects.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

from skill_runs import failures, run_skills  # noqa: F401  (failures: re-exported for the tests)
from skills.services.perception import HeadModel
from skills.types import Observation, Pose2D

HEAD = HeadModel()
_stamps = itertools.count(1)


def around(world, standoff: float = 0.5, sides=("front", "left", "back", "right")) -> list[tuple[float, float, float]]:
    """Base poses ``standoff`` from the middle of each named side of the first table, facing its centre."""
    table = world.scene.tables[0]
    (cx, cy, yaw), (length, width) = table.pose, table.spec.size
    out = []
    for side in sides:
        angle, half = {"front": (math.pi, length / 2), "back": (0.0, length / 2),
                       "left": (math.pi / 2, width / 2), "right": (-math.pi / 2, width / 2)}[side]
        a = yaw + angle
        r = half + standoff
        out.append((cx + r * math.cos(a), cy + r * math.sin(a), a + math.pi))
    return out


def aim(world, base: tuple[float, float, float], target) -> tuple[float, float]:
    """Head angles looking at a world point from base pose ``base``."""
    x, y, yaw = base
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = target[0] - x, target[1] - y
    pan, tilt, _ = HEAD.aim((c * dx + s * dy, -s * dx + c * dy, target[2]))
    return pan, tilt


def capture(world, base=None, head=None) -> Observation:
    """Stand the robot at ``base`` (world x, y, yaw), turn the head to ``head`` = (pan, tilt), capture."""
    if base is not None:
        world.base.pose = np.array(base, float)
    if head is not None:
        world.joints.set_positions({"head_pan_joint": head[0], "head_tilt_joint": head[1]})
    q = world.joint_positions()
    frame = world.camera.capture()
    return Observation(frame, Pose2D(*map(float, world.base.pose)), (q["head_pan_joint"], q["head_tilt_joint"]),
                       float(next(_stamps)))


def truth_name(world, observation: Observation, obj) -> str:
    """The simulated entity most of the object's TOF pixels see."""
    labels = world.ground_truth().labels(observation.frame)
    ids, counts = np.unique(labels.tof[obj.detail.tof_mask], return_counts=True)
    return labels.entities[int(ids[np.argmax(counts)])].name


def learned_truth(world, learned, within: float = 0.05, world_T_map=np.eye(4)) -> dict[str, str]:
    """Learned object name -> the simulator's object standing there at learning.

    Positions are compared in the world: the learned table frame's origin
    is the centre of the top the robot saw, not necessarily the table's.
    """
    truth = [o for o in world.ground_truth().objects if o.table]
    out = {}
    for obj in learned.objects:
        xy = world_point(learned.pose, obj.position, world_T_map)
        near = min(truth, key=lambda t: math.dist(t.pose[:2, 3], xy))
        if math.dist(near.pose[:2, 3], xy) <= within:
            out[obj.name] = near.name
    return out


def world_point(table_pose, xy, world_T_map=np.eye(4)) -> np.ndarray:
    """A table-frame point (x, y) in world x, y."""
    return (world_T_map @ table_pose @ np.array([xy[0], xy[1], 0.0, 1.0]))[:2]


# ----------------------------------------------------------------------------- trees on the lockstep robot

def skills():
    """The perception skills, by their YAML names (the coordinator registers them as entry points)."""
    from skills.detect_debris import DetectDebris
    from skills.detect_objects import DetectObjects
    from skills.detect_table import DetectTable
    from skills.learn_object import LearnObject
    from skills.learn_table import LearnTable
    from skills.look_at import LookAt
    from skills.observe import Observe
    from skills.recognize_material import RecognizeMaterial
    from skills.recognize_objects import RecognizeObjects
    from skills.verify_tidy import VerifyTidy

    return {"look_at": LookAt, "observe": Observe, "detect_table": DetectTable, "detect_objects": DetectObjects,
            "recognize_objects": RecognizeObjects, "recognize_material": RecognizeMaterial,
            "detect_debris": DetectDebris, "verify_tidy": VerifyTidy, "learn_table": LearnTable,
            "learn_object": LearnObject}


BLACKBOARD = """
blackboard:
  observation: Observation
  observations: {type: "list[Observation]", default: []}
  extent: {type: "list[Observation]", default: []}
  across: {type: "list[Observation]", default: []}
  table: TableEstimate
  objects: "list[SceneObject]"
  object: SceneObject
  debris: "list[DebrisRegion]"
  verdict: TidyVerdict
"""


def run(services, root: str, record=None, blackboard=None):
    """Run a tree of ``root`` (YAML, indented under ``root:``) on ``services``; (outcome, blackboard, entries)."""
    return run_skills(services, BLACKBOARD + "root:\n" + root, skills(), record=record, blackboard=blackboard)


def world_T_map(services) -> np.ndarray:
    """The simulator's world frame from the robot's map frame (identity map_T_odom: map = odom)."""
    from hardware.sim.poses import se2

    truth = services.sim.truth()
    return se2(*truth["base_pose"]) @ np.linalg.inv(se2(*truth["odometry"]))


def drive_to(services, pose) -> None:
    """Stand the lockstep robot at world ``pose`` as if it had driven there without odometry drift."""
    from hardware.sim.poses import se2

    world = services.sim.holder.world
    with services.sim.holder.lock:
        odom_T_world = np.linalg.inv(world_T_map(services))
        m = odom_T_world @ se2(*pose)
        world.base.pose = np.array(pose, float)
        world.base.odom = np.array([m[0, 3], m[1, 3], math.atan2(m[1, 0], m[0, 0])])
