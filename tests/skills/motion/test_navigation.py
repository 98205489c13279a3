"""The base skills on the lockstep robot: mapping, localising, driving, teaching the bins.

Answers come from the simulated world (``motion_stage``): the true base pose
in the map frame, the bins where they stand, the moves the simulator refused.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hardware.sim.base import BASE_HALF
from hardware.sim.poses import inverse, se2
from motion_stage import (base_at_rest, bins_in_table_frame, bumps, failures, halt_took, memorise_table, pose_gap, run,
                          stand_at, true_map_T_world, true_pose, world)
from skills.navigate_to import NavigateTo
from skills.robots.sim import lockstep
from skills.types import Pose2D

SEED = 0


@pytest.fixture(scope="module")
def mapped(tmp_path_factory):
    """Seed 0's messy room mapped from the start pose (the robot, map_room's pose); the table memorised."""
    services = lockstep({"seed": SEED, "state": "mess", "knowledge": str(tmp_path_factory.mktemp("k") / "site.db")})
    outcome, bb, entries = run(services, "  sequence: [plan_and_move, map_room]\n")
    assert outcome.result == "success", failures(entries)
    memorise_table(services)
    yield services, bb["robot_pose"]
    services.close()


@pytest.fixture
def robot(mapped):
    return mapped[0]


def test_map_room_keeps_a_map_of_the_room_and_localise_finds_the_true_pose(mapped):
    """The map spans the room's walls and is stored; map_room's pose and a fresh fix are the true pose."""
    robot, mapped_pose = mapped
    arrays, meta = robot.knowledge.get("map/room")
    room_x, room_y, _ = world(robot).scene.room
    corners = true_map_T_world(robot) @ np.array([[room_x / 2, room_y / 2, 0, 1], [-room_x / 2, -room_y / 2, 0, 1]]).T
    x0, y0 = meta["origin"][:2]
    rows, cols = arrays["occupied"].shape
    x1, y1 = x0 + cols * meta["resolution"], y0 + rows * meta["resolution"]
    assert x0 < corners[0].min() and x1 > corners[0].max() and y0 < corners[1].min() and y1 > corners[1].max()
    gap, turn = pose_gap((mapped_pose.x, mapped_pose.y, mapped_pose.yaw), true_pose(robot))
    assert gap < 0.02 and turn < 1.0, (gap, turn)

    outcome, bb, entries = run(robot, "  localise\n")
    assert outcome.result == "success", failures(entries)
    gap, turn = pose_gap((bb["robot_pose"].x, bb["robot_pose"].y, bb["robot_pose"].yaw), true_pose(robot))
    assert gap < 0.02 and turn < 1.0, (gap, turn)


@pytest.mark.parametrize("how, offset, params", [
    ("odometry drifted", (0.06, -0.04, math.radians(3)), "{}"),
    ("robot carried away", (-0.20, 0.15, math.radians(10)), "{search: 0.25, yaw_search: 15.0}"),
])
def test_localise_recovers_the_true_pose_after_the_robot_is_displaced(robot, how, offset, params):
    """Odometry that disagrees with where the base is (drift, or a robot carried off) is corrected by the laser."""
    w = world(robot)
    with robot.sim.holder.lock:
        if how == "odometry drifted":
            w.base.odom = w.base.odom + np.array(offset)
        else:
            w.base.pose = w.base.pose + np.array(offset)
            assert not w.base.collides(w.base.pose)
    before = robot.localisation.pose()
    assert pose_gap((before.x, before.y, before.yaw), true_pose(robot))[0] > 0.05   # the estimate is off now
    outcome, bb, entries = run(robot, f"  localise: {params}\n")
    assert outcome.result == "success", failures(entries)
    gap, turn = pose_gap((bb["robot_pose"].x, bb["robot_pose"].y, bb["robot_pose"].yaw), true_pose(robot))
    assert gap < 0.03 and turn < 1.5, (how, gap, turn)


def test_teach_bins_stores_the_bins_where_they_stand(robot):
    """The operator's numbers (one bin's 8 cm off) end where the bins truly are, each under what it accepts."""
    given = bins_in_table_frame(robot)
    bx, by = given["burnable"]
    outcome, _, entries = run(robot, f"""
    teach_bins: {{burnable: [{bx + 0.06}, {by - 0.05}], unburnable: {list(given['unburnable'])}}}
""")
    assert outcome.result == "success", failures(entries)
    # the bins are measured from the base, so they land in the map as the robot believes it stands
    # (an earlier test leaves that belief up to 3 cm off): compare them there, not in the true map
    est = robot.localisation.pose()
    truth = se2(est.x, est.y, est.yaw) @ inverse(se2(*true_pose(robot))) @ true_map_T_world(robot)
    for b in robot.sim.truth()["bins"]:
        stored = robot.knowledge.get(f"bins/{b['accepts']}")[0]["position"]
        where = (truth @ [*b["position"], 0.0, 1.0])[:2]
        assert math.dist(stored, where) < 0.02, (b["accepts"], stored, where)


def test_navigate_to_a_table_side_docks_facing_it_without_touching_anything(robot):
    """Docked at the -y side: facing the table, its front `standoff` from the edge, within the side; no bump."""
    with bumps(robot) as refused:
        outcome, bb, entries = run(robot, "  navigate_to: {goal: table, toward: [0.0, -0.3], standoff: 0.03}\n")
    assert outcome.result == "success", failures(entries)
    assert not refused
    table = robot.sim.truth()["tables"][0]
    (cx, cy, _), (length, width) = table["pose"], table["size"]
    x, y, yaw = world(robot).base.pose
    assert abs(yaw - math.pi / 2) < math.radians(2)
    assert abs((cy - width / 2) - (y + BASE_HALF[0]) - 0.03) < 0.02      # the base's front to the edge
    assert abs(x - cx) < length / 2
    gap, turn = pose_gap((bb["robot_pose"].x, bb["robot_pose"].y, bb["robot_pose"].yaw), true_pose(robot))
    assert gap < 0.03 and turn < 1.5                  # it says where it is
    assert base_at_rest(robot)


def _in_the_east_wall(robot) -> Pose2D:
    room_x = world(robot).scene.room[0]
    p = true_map_T_world(robot) @ [room_x / 2 + 0.025, 1.0, 0.0, 1.0]
    return Pose2D(round(float(p[0]), 2), round(float(p[1]), 2), 0.0)


@pytest.mark.parametrize("where", ["outside the room", "inside a wall"])
def test_an_unreachable_pose_fails_naming_it_and_leaves_the_base_at_rest(robot, where):
    """A goal outside the room or in a wall, asked for at the table's edge (the base backs out before it plans):
    the failure names the goal as given, and the base ends stopped."""
    table = world(robot).scene.tables[0]
    stand_at(robot, (table.pose[0] - table.spec.size[0] / 2 - 0.28, 0.0, 0.0))
    goal = Pose2D(8.0, 0.0, 0.0) if where == "outside the room" else _in_the_east_wall(robot)
    outcome, _, entries = run(robot, "  navigate_to: {goal: $goal}\n", blackboard={"goal": goal})
    assert outcome.result == "failure"
    reason = failures(entries)[0]
    assert f"({goal.x:.2f}, {goal.y:.2f}" in reason, reason
    assert base_at_rest(robot)
    before = true_pose(robot)
    robot.clock.sleep(1.0)
    assert pose_gap(before, true_pose(robot)) < (1e-4, 0.01)


def test_navigate_to_a_pose_ends_there_without_touching_anything(robot):
    """From the table side to an open spot of the room (map frame): the true pose ends on the goal."""
    goal = Pose2D(-0.5, -1.0, -math.pi / 2)
    with bumps(robot) as refused:
        outcome, _, entries = run(robot, "  navigate_to: {goal: $goal}\n", blackboard={"goal": goal})
    assert outcome.result == "success", failures(entries)
    assert not refused
    gap, turn = pose_gap((goal.x, goal.y, goal.yaw), true_pose(robot))
    assert gap < 0.03 and turn < 2.0, (gap, turn)
    assert base_at_rest(robot)


def test_a_halted_drive_stops_the_base(robot):
    """navigate_to halted by a timeout mid-drive: stopped within its halt, and nothing moves a moment later."""
    start = true_pose(robot)
    outcome, _, entries = run(robot, """
    timeout:
      seconds: 4.0
      child: {navigate_to: {goal: $goal}}
""", blackboard={"goal": Pose2D(-1.8, 1.5, math.pi)})
    assert outcome.result == "failure"
    assert halt_took(entries, "navigate_to") <= NavigateTo.halt_timeout
    assert not [e for e in entries if e["kind"] == "error"]
    assert pose_gap(start, true_pose(robot))[0] > 0.1          # it was driving when halted
    assert base_at_rest(robot)
    before = true_pose(robot)
    robot.clock.sleep(1.0)
    assert pose_gap(before, true_pose(robot)) < (1e-4, 0.01)
