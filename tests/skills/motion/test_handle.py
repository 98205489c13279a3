"""A mug's handle: looked for from other sides before the mug is turned; never caught between the fingers."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from motion_stage import docked_on_table_with, failures, pose_error, run, scene_objects, table_estimate, world
from skills.types import TURN

TARGET = (-0.22, -0.12, math.pi / 2)        # its memorised pose: the handle towards the table's left


@pytest.fixture
def robot(tmp_path):
    """A tidy table with a mug on it, its handle straight away from the robot (hidden from the front),
    and a tuna can as wide as the fingers open less 4 mm."""
    services = docked_on_table_with(tmp_path, ("red_mug", (-0.05, 0.12)), ("tuna_can", (-0.3, 0.3)))
    yield services
    services.close()


def test_a_mug_whose_handle_no_view_showed_is_looked_at_from_another_side_then_turned_right(robot):
    """Perception saw a round top (no heading) and the mug's memorised yaw came from its handle: from the
    front its handle points away and does not show, so the robot looks from another side, finds it, and
    the mug ends within 3 cm and 15 deg of its memorised pose (its round top's yaw would be a guess)."""
    mug = next(o for o in scene_objects(robot) if o.label == "red_mug")
    mug = replace(mug, yaw=2.0, yaw_period=None, size=(0.08, 0.08, 0.09), target=TARGET, target_period=TURN,
                  in_place=False)
    assert mug.symmetry == 0.0
    outcome, _, entries = run(robot, "  restore_object\n",
                              blackboard={"object": mug, "objects": scene_objects(robot),
                                                          "table": table_estimate(robot)})
    assert outcome.result == "success", failures(entries)
    events = [e["message"] for e in entries if e["kind"] == "event"]
    assert any(m.startswith("red_mug's handle seen from table side") for m in events), events
    gap, turn = pose_error(robot, "red_mug", TARGET)
    assert gap < 0.03 and turn < 15.0, (gap, turn)


def test_a_grip_too_near_the_full_opening_is_let_go_at_once_where_the_object_stood(robot):
    """Fingers that close within 4 mm of their full opening (a handle or a neighbour caught, or too wide a
    thing) might not open past it again at the place or over the bin: the grasp lets go at once, the
    object still stands where it stood, and the failure says why. (The robot is told its fingers open
    8.8 cm, not 9: the 8.6 cm tuna can is then such a grip.)"""
    motion = robot.motion
    motion.body = replace(motion.body, gripper_max_width=0.088)
    can = next(o for o in scene_objects(robot) if o.label is None)
    before = next(o for o in world(robot).ground_truth().objects if o.name == "tuna_can").table_pose
    outcome, _, entries = run(robot, "  grasp: {look_again: false}\n",
                              blackboard={"object": can, "objects": scene_objects(robot), "table": table_estimate(robot)})
    assert outcome.result == "failure", [(e["message"], e.get("data")) for e in entries if e["kind"] == "event"]
    assert any("within 4 mm of its full 8.8 cm" in f for f in failures(entries)), failures(entries)
    after = next(o for o in world(robot).ground_truth().objects if o.name == "tuna_can")
    assert not after.held and world(robot).hand.held is None
    assert after.table == "table" and np.hypot(*np.subtract(after.table_pose[:2], before[:2])) < 0.01
