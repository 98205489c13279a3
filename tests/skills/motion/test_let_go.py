"""Letting go: fingers that do not open past the grip stop the arm where it is, object and all."""

from __future__ import annotations

import numpy as np
import pytest

from motion_stage import arm_at_rest, docked_on_table_with, failures, run, work_on, world


class JammedGripper:
    """A gripper whose fingers close but no longer open (a finger caught, a servo fault): an open
    command holds them where they stand."""

    def __init__(self, gripper):
        self._gripper = gripper

    def open(self, width=None):
        return self._gripper.move(self._gripper.width())

    def __getattr__(self, name):
        return getattr(self._gripper, name)


@pytest.fixture
def robot(tmp_path):
    services = docked_on_table_with(tmp_path, ("cola_can", (-0.2, 0.1)))
    yield services
    services.close()


def test_fingers_that_do_not_open_at_the_place_leave_the_object_in_the_hand_and_the_arm_still(robot):
    """The place sets the can down, opens, and the fingers stay shut on it: place fails for good saying
    so, and nothing moves after (backing off would carry the can off or fling it)."""
    bb = work_on(robot, "cola_can")
    outcome, bb, entries = run(robot, "  grasp: {look_again: false}\n", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    robot._devices["gripper"] = JammedGripper(robot.gripper)
    target = (-0.35, -0.15)
    outcome, bb, entries = run(robot, f"  place: {{at: [{target[0]}, {target[1]}, 0.0]}}\n", blackboard=bb)
    assert outcome.result == "failure"
    assert any("the gripper did not open past its grip" in f for f in failures(entries)), failures(entries)
    w = world(robot)
    assert w.hand.held == "cola_can"
    # still where it was set down, on the top at the place: the arm did not back off with it
    can = np.linalg.inv(w.table_frame("table")) @ w.object_pose("cola_can")
    assert np.hypot(*np.subtract(can[:2, 3], target)) < 0.02
    assert abs(can[2, 3]) < 0.005
    assert arm_at_rest(robot)
