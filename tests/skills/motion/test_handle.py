"""restore_object and a mug whose handle no view has shown: it looks from other sides before turning it."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from motion_stage import dock, failures, pose_error, run, scene_objects, table_estimate
from hardware.sim import generate
from skills.robots.sim import lockstep
from skills.types import TURN

TARGET = (-0.22, -0.12, math.pi / 2)        # its memorised pose: the handle towards the table's left


@pytest.fixture
def robot(tmp_path):
    """A tidy table with one mug on it, its handle straight away from the robot (hidden from the front)."""
    scene = generate.tidy(3, n_objects=0)
    scene.place("red_mug", (-0.05, 0.12), yaw=0.0)
    path = tmp_path / "mug.yaml"
    path.write_text(scene.to_yaml())
    services = lockstep({"scene": str(path), "knowledge": str(tmp_path / "site.db")})
    dock(services)
    yield services
    services.close()


def test_a_mug_whose_handle_no_view_showed_is_looked_at_from_another_side_then_turned_right(robot):
    """Perception saw a round top (no heading) and the mug's memorised yaw came from its handle: from the
    front its handle points away and does not show, so the robot looks from another side, finds it, and
    the mug ends within 3 cm and 15 deg of its memorised pose (its round top's yaw would be a guess)."""
    (mug,) = scene_objects(robot)
    mug = replace(mug, yaw=2.0, yaw_period=None, size=(0.08, 0.08, 0.09), target=TARGET, target_period=TURN,
                  in_place=False)
    assert mug.symmetry == 0.0
    outcome, _, entries = run(robot, "  restore_object\n",
                              blackboard={"object": mug, "objects": [mug], "table": table_estimate(robot)})
    assert outcome.result == "success", failures(entries)
    events = [e["message"] for e in entries if e["kind"] == "event"]
    assert any(m.startswith("red_mug's handle seen from table side") for m in events), events
    gap, turn = pose_error(robot, "red_mug", TARGET)
    assert gap < 0.03 and turn < 15.0, (gap, turn)
