"""Rubbish and debris on the lockstep robot: discard into the bin of the material, vacuum the spills.

The world's truth says which bin each item ended in and how much of a spill is left.
"""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from motion_stage import (bins_in_table_frame, debris_left, debris_regions, failures, memorise_table, run,
                          scene_objects, stowed, table_estimate, truth_object, work_on, world)
from hardware.sim import catalogue
from hardware.sim.grade import yaw_error
from hardware.sim.mass import mass
from skills.robots.sim import lockstep

SEED = 5


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    """Seed 5's messy table: the room mapped, table and bins taught where they stand, the base docked."""
    services = lockstep({"seed": SEED, "state": "mess", "knowledge": str(tmp_path_factory.mktemp("k") / "site.db")})
    outcome, _, entries = run(services, "  sequence: [plan_and_move, map_room]\n")
    assert outcome.result == "success", failures(entries)
    memorise_table(services)
    bins = bins_in_table_frame(services)
    outcome, _, entries = run(services, f"""
  sequence:
    - teach_bins: {{burnable: {list(bins['burnable'])}, unburnable: {list(bins['unburnable'])}}}
    - navigate_to: {{goal: table}}
""")
    assert outcome.result == "success", failures(entries)
    yield services
    services.close()


def test_vacuum_regions_takes_up_the_debris(robot):
    """A spill passed over with suction on: less than 5 % of its debris is left, and suction ends off; the
    15 cm tall cracker box beside it stays where it is (the nozzle's heading keeps the wrist off it)."""
    regions = [r for r in debris_regions(robot) if r.id == "pencil_shavings"]
    outcome, _, entries = run(robot, "  vacuum_regions\n",
                              blackboard={"table": table_estimate(robot), "objects": scene_objects(robot),
                                          "debris": regions})
    assert outcome.result == "success", failures(entries)
    assert debris_left(robot, "pencil_shavings") < 0.05
    assert not robot.vacuum.suction()


PAPER = {"wood": 0.05, "fabric": 0.1, "paper": 0.75, "plastic": 0.05, "can": 0.0, "ceramic": 0.05}
MISREAD = {"wood": 0.02, "fabric": 0.1, "paper": 0.55, "plastic": 0.02, "can": 0.01, "ceramic": 0.3}   # burnable 0.67


@pytest.mark.parametrize("name, kind, nir", [
    ("flyer_ball", "burnable", PAPER),                              # paper, read as paper
    ("brown_cup", "unburnable", MISREAD),                           # ceramic, which NIR took for paper
])
def test_discard_drops_rubbish_into_the_bin_of_its_material(robot, name, kind, nir):
    """The item ends in the bin that accepts its material, also when NIR misread it: in the hand it weighs
    what its material of its size does (the event gives the weight); the robot comes back, arm stowed;
    ``objects`` no longer holds it."""
    bb = work_on(robot, name)
    bb["object"] = replace(bb["object"], material="paper", burnable=True, material_posteriors=nir)
    objects = bb["objects"]
    before = world(robot).base.pose.copy()
    outcome, bb, entries = run(robot, "  discard\n", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    assert bb["bin"] == kind
    assert bb["object"].id not in [o.id for o in bb["objects"]] and len(bb["objects"]) == len(objects) - 1
    item = truth_object(robot, name)
    accepts = {b["name"]: b["accepts"] for b in robot.sim.truth()["bins"]}
    assert item.bin is not None and accepts[item.bin] == kind, item
    (weighed,) = [e for e in entries if e["kind"] == "event" and " weighs " in e["message"]]
    truth = mass(catalogue.item(item.item))
    assert abs(weighed["data"]["mass"] - truth) < max(0.1 * truth, 0.004), (weighed, truth)
    assert ("(NIR said burnable)" in weighed["message"]) is (kind == "unburnable")
    assert robot.sim.truth()["held"] is None
    # back at the table, facing it: the side it left from, or (when that side's plan fails and navigation
    # takes the next goal, as it may) another side
    x, y, yaw = world(robot).base.pose
    table = robot.sim.truth()["tables"][0]
    tx, ty, tyaw = table["pose"]
    u = math.cos(tyaw) * (x - tx) + math.sin(tyaw) * (y - ty)
    v = -math.sin(tyaw) * (x - tx) + math.cos(tyaw) * (y - ty)
    off_x, off_y = abs(u) - table["size"][0] / 2, abs(v) - table["size"][1] / 2
    inward = tyaw + (math.atan2(0.0, -u) if off_x > off_y else math.atan2(-v, 0.0))   # into the nearest side
    facing = abs((inward - yaw + math.pi) % (2 * math.pi) - math.pi)
    assert max(off_x, off_y) < 0.5 and facing < math.radians(5), (off_x, off_y, math.degrees(facing), before)
    assert stowed(robot)


@pytest.mark.slow
def test_vacuum_regions_names_a_region_it_cannot_pass(robot):
    """Flour spilt between a tall bottle and a box can be passed from no side (and nothing may be moved):
    the failure names it, the flour is still there, suction is off and the arm stowed."""
    regions = [r for r in debris_regions(robot) if r.id == "flour"]
    outcome, _, entries = run(robot, "  vacuum_regions: {move_aside: 0}\n",
                              blackboard={"table": table_estimate(robot), "objects": scene_objects(robot),
                                          "debris": regions})
    assert outcome.result == "failure"
    assert "1 of 1 debris regions could not be vacuumed: flour: " in failures(entries)[0]
    assert debris_left(robot, "flour") > 0.95
    assert not robot.vacuum.suction() and stowed(robot)


@pytest.mark.slow
def test_vacuum_regions_sets_what_is_in_the_way_aside_and_puts_it_back(robot):
    """The same flour: the objects in the wrist's way are set down elsewhere, the flour is passed, and they
    go back within 2 cm and 10 degrees of where they stood; the robot holds nothing at the end."""
    regions = [r for r in debris_regions(robot) if r.id == "flour"]
    objects = scene_objects(robot)
    truth = [o for o in world(robot).ground_truth().objects if o.table]
    before = {o.name: o.table_pose for o in truth}
    items = {o.name: catalogue.item(o.item) for o in truth}
    outcome, _, entries = run(robot, "  vacuum_regions\n",
                              blackboard={"table": table_estimate(robot), "objects": objects, "debris": regions})
    assert outcome.result == "success", failures(entries)
    assert debris_left(robot, "flour") < 0.05
    aside = [e["message"] for e in entries if e["kind"] == "event" and "setting" in e["message"]]
    assert len(aside) == 1 and "in the way" in aside[0], aside
    after = {o.name: o.table_pose for o in world(robot).ground_truth().objects if o.table}
    moved = [e["message"] for e in entries if e["kind"] == "event" and "put back after vacuuming" in e["message"]]
    assert moved
    for name, (x, y, yaw) in before.items():
        ax, ay, ayaw = after[name]
        turn = yaw_error(items[name], ayaw, yaw)             # as the grade counts it: a bottle's yaw does not
        assert math.hypot(ax - x, ay - y) < 0.02 and math.degrees(turn) < 10.0, (name, before[name], after[name])
    assert robot.sim.truth()["held"] is None and not robot.vacuum.suction() and stowed(robot)
