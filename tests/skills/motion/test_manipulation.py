"""The arm skills on the lockstep robot: moving the arm, grasping, placing, restoring known objects.

Objects are handed to the skills as perception would see them (``motion_stage.scene_objects``);
what counts is where the simulated world has them afterwards.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hardware.sim import catalogue
from motion_stage import (arm_at_rest, dock, failures, halt_took, pose_error, run, scene_objects, stowed,
                          table_estimate, truth_object, work_on, world)
from skills.plan_and_move import PlanAndMove
from skills.services.manipulation import NUDGES
from skills.robots.sim import lockstep

SEED = 0


@pytest.fixture(scope="module")
def robot(tmp_path_factory):
    """Seed 0's messy table, the room mapped, the table memorised, the base docked at the table's near side."""
    services = lockstep({"seed": SEED, "state": "mess", "knowledge": str(tmp_path_factory.mktemp("k") / "site.db")})
    dock(services)
    yield services
    services.close()


def folded(degrees: float, period: float) -> float:
    """A yaw error folded by the footprint's symmetry: a cube looks the same a quarter turn round (90)."""
    d = degrees % period
    return min(d, period - d)


def test_plan_and_move_puts_the_tool_where_asked(robot):
    """The true gripper point ends at the base-frame position, pointing down; then stow is where stow is."""
    target = np.array([0.45, -0.10, 0.95])
    outcome, _, entries = run(robot, f"  plan_and_move: {{position: {target.tolist()}, pointing: down}}\n")
    assert outcome.result == "success", failures(entries)
    tool = world(robot).robot_frames()["gripper_tcp"]               # base frame
    assert np.linalg.norm(tool[:3, 3] - target) < 0.01
    assert math.degrees(math.acos(-tool[2, 2])) < 3.0              # the tool's z axis points down
    outcome, _, entries = run(robot, "  plan_and_move: {pose: stow}\n")
    assert outcome.result == "success", failures(entries)
    assert stowed(robot) and arm_at_rest(robot)


def test_an_arm_left_touching_an_object_backs_off_it_and_stows(robot):
    """A finger against an object (as an empty grasp beside a can can leave it): no plan starts from
    there, but retreat backs away from the contact and stows the arm."""
    from skills.services.manipulation import retreat
    from skills.types import SceneObject

    target = np.array([0.45, 0.05, 0.90])
    outcome, _, entries = run(robot, f"  plan_and_move: {{position: {target.tolist()}, pointing: down}}\n")
    assert outcome.result == "success", failures(entries)
    m = robot.motion
    table = table_estimate(robot)
    with m.lock:
        m.set_scene(table, [])
        finger = m.model.pose(m.q(), "gripper_right_finger_link").position          # base frame
        at = np.linalg.inv(m.base_T_table()) @ [*finger, 1.0]
        can = SceneObject("obj99", (float(at[0]), float(at[1])), 0.0, (0.05, 0.05, float(at[2]) + 0.01),
                          "cylinder")
        m.set_scene(table, [can])
        assert any("obj:obj99" in pair for pair in m.model.contacts(m.q()))
        with pytest.raises(Exception, match="start is in collision"):
            m.move_named("stow", None)
        retreat(m, None)
    assert stowed(robot) and arm_at_rest(robot)
    m.set_scene(table, [])


def test_an_arm_whose_fingers_touch_the_table_and_an_object_backs_off_and_stows(robot):
    """Fingertips set down on the top beside an object (a put-back of a low cup left them so, and a
    run's every later skill failed): retreat backs off both contacts and stows the arm."""
    from skills.services.manipulation import retreat
    from skills.types import SceneObject

    target = np.array([0.45, -0.05, 0.90])
    outcome, _, entries = run(robot, f"  plan_and_move: {{position: {target.tolist()}, pointing: down}}\n")
    assert outcome.result == "success", failures(entries)
    m = robot.motion
    table = table_estimate(robot)
    with m.lock:
        finger = m.model.pose(m.q(), "gripper_right_finger_link").position          # base frame
        in_map = np.linalg.inv(m.base_T_map()) @ [*finger, 1.0]
        pose = table.pose.copy()
        pose[2, 3] = in_map[2]                                   # the top raised to the fingertip
        raised = dataclasses.replace(table, pose=pose, height=float(in_map[2]))
        m.set_scene(raised, [])
        at = np.linalg.inv(m.base_T_table()) @ [*finger, 1.0]
        cup = SceneObject("obj98", (float(at[0]), float(at[1])), 0.0, (0.04, 0.04, 0.02), "cylinder")   # a low one
        m.set_scene(raised, [cup])
        contacts = m.model.contacts(m.q())
        assert any("table" in pair for pair in contacts) and any("obj:obj98" in pair for pair in contacts)
        with pytest.raises(Exception, match="start is in collision"):
            m.move_named("stow", None)
        retreat(m, None)
    assert stowed(robot) and arm_at_rest(robot)
    m.set_scene(table, [])


def test_plan_and_move_out_of_reach_fails_saying_so_and_leaves_the_arm(robot):
    """A tool position 1.5 m ahead: the failure names it, and the arm has not moved."""
    before = robot.arm.state().position.copy()
    outcome, _, entries = run(robot, "  plan_and_move: {position: [1.5, 0.0, 0.9]}\n")
    assert outcome.result == "failure"
    assert "the gripper cannot get to (1.5, 0.0, 0.9)" in failures(entries)[0]
    assert np.allclose(robot.arm.state().position, before) and arm_at_rest(robot)


def test_a_halted_arm_motion_stops_the_arm(robot):
    """plan_and_move halted by a timeout on its way home: stopped within its halt, short of home, still after."""
    start = robot.arm.state().position.copy()
    outcome, _, entries = run(robot, """
    timeout:
      seconds: 1.0
      child: {plan_and_move: {pose: home}}
""")
    assert outcome.result == "failure"
    assert halt_took(entries, "plan_and_move") <= PlanAndMove.halt_timeout
    assert not [e for e in entries if e["kind"] == "error"]
    assert arm_at_rest(robot)
    q = robot.arm.state().position.copy()
    assert np.max(np.abs(q - start)) > 0.05                     # it had set off...
    assert np.max(np.abs(q - robot.motion.named["home"])) > 0.05  # ...and stopped short of home
    robot.clock.sleep(1.0)
    assert np.allclose(robot.arm.state().position, q, atol=1e-6)
    outcome, _, entries = run(robot, "  plan_and_move: {pose: stow}\n")
    assert outcome.result == "success", failures(entries)


def test_grasp_and_place_put_the_object_at_the_target(robot):
    """A jar seen 5 mm from where it stands is held all the same, and set down elsewhere it stands within
    3 cm and 15 degrees of the target (the grasp goes by the pose given: no second look)."""
    bb = work_on(robot, "black_jar", SEED)
    seen = bb["object"]
    bb["object"] = dataclasses.replace(seen, position=(seen.position[0] + 0.003, seen.position[1] - 0.004))
    at = (-0.40, 0.30, -2.6)
    outcome, bb, entries = run(robot, f"""
  sequence:
    - grasp: {{look_again: false}}
    - place: {{at: {list(at)}}}
    - retreat
""", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    assert bb["held"].object.label == "black_jar"
    jar = next(o for o in world(robot).ground_truth().objects if o.name == "black_jar")
    assert not jar.held and jar.table == "table"
    gap, turn = pose_error(robot, "black_jar", at)
    assert gap < 0.03 and turn < 15.0, (gap, turn)
    assert stowed(robot) and robot.sim.truth()["held"] is None


def test_restore_object_puts_a_moved_box_back(robot):
    """A known cube moved on the table goes back within 3 cm and 15 degrees of its memorised pose; ``object``
    and its entry in ``objects`` say it stands there now."""
    robot.sim.move("blue_block", at=(-0.30, -0.28), yaw=-0.5, table="table")
    bb = work_on(robot, "blue_block", SEED)
    target = bb["object"].target
    outcome, after, entries = run(robot, "  restore_object\n", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    gap, turn = pose_error(robot, "blue_block", target)
    assert gap < 0.03 and folded(turn, 90.0) < 15.0, (gap, turn)
    assert stowed(robot)
    assert (*after["object"].position, after["object"].yaw) == target and after["object"].in_place is True
    # the skills after it plan round the cube where it stands now
    assert [o for o in after["objects"] if o.id == bb["object"].id] == [after["object"]]
    assert [o.id for o in after["objects"]] == [o.id for o in bb["objects"]]


def test_restore_object_turns_a_thing_with_a_handle_over_a_whole_turn(robot):
    """A cup seen as perception sees a mug whose handle shows (a cylinder whose yaw matters over a
    whole turn), moved and turned 140 degrees: it goes back within 3 cm and 15 degrees of its memorised
    yaw itself, not of the yaw half a turn round (a box's)."""
    bb = work_on(robot, "yellow_cup", SEED)
    x, y, yaw = bb["object"].target
    robot.sim.move("yellow_cup", at=(-0.32, -0.26), yaw=yaw + math.radians(140), table="table")
    bb = work_on(robot, "yellow_cup", SEED)
    bb["object"] = dataclasses.replace(bb["object"], shape="cylinder", yaw_period=2 * math.pi)
    assert bb["object"].symmetry == pytest.approx(2 * math.pi)
    outcome, _, entries = run(robot, "  restore_object\n", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    gap, turn = pose_error(robot, "yellow_cup", (x, y, yaw))
    assert gap < 0.03 and turn < 15.0, (gap, turn)


def test_restore_object_leaves_an_object_in_its_place(robot):
    """An object already at its memorised pose: the skill says so and the arm does not move."""
    arm = robot.arm.state().position.copy()
    outcome, _, entries = run(robot, "  restore_object\n", blackboard=work_on(robot, "red_canister", SEED))
    assert outcome.result == "success", failures(entries)
    assert any(e["kind"] == "event" and "red_canister is in its place already" in e["message"] for e in entries)
    assert np.allclose(robot.arm.state().position, arm)


def test_restore_object_looks_again_before_turning_an_object_at_its_place(robot):
    """A cube standing at its memorised pose that one view saw 40 degrees turned (as a distant view
    can): a close look sees it in place, and the arm does not move."""
    outcome, _, entries = run(robot, "  navigate_to: {goal: table}\n")     # earlier tests drive round the table
    assert outcome.result == "success", failures(entries)
    bb = work_on(robot, "blue_block", SEED)
    x, y, yaw = bb["object"].target
    robot.sim.move("blue_block", at=(x, y), yaw=yaw, table="table")
    bb = work_on(robot, "blue_block", SEED)
    bb["object"] = dataclasses.replace(bb["object"], yaw=yaw + math.radians(40), in_place=False)
    arm = robot.arm.state().position.copy()
    outcome, _, entries = run(robot, "  restore_object\n", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    assert any(e["kind"] == "event" and "a close look sees it turned by less than" in e["message"]
               for e in entries), [e["message"] for e in entries if e["kind"] in ("event", "failure")]
    assert np.allclose(robot.arm.state().position, arm)
    gap, turn = pose_error(robot, "blue_block", (x, y, yaw))
    assert gap < 0.005 and turn < 1.0


def test_restore_object_puts_a_cube_beside_a_neighbour_that_reaches_into_its_place(robot):
    """A jar standing 3 mm into the cube's place: the cube goes down a little off its place (and a
    quarter turn round: the fingers on the faces the jar is not against), away from the jar, still
    within 3 cm and 15 degrees of it; ``object`` says where it went."""
    target = work_on(robot, "blue_block", SEED)["object"].target
    cube_size = catalogue.item(truth_object(robot, "blue_block").item).size
    jar_size = catalogue.item(truth_object(robot, "black_jar").item).size
    face = np.array([math.cos(target[2]), math.sin(target[2])])
    face *= -np.sign(face @ np.asarray(target[:2]))                    # the face toward the table's middle
    jar_at = np.asarray(target[:2]) + face * (cube_size[0] / 2 + jar_size[0] / 2 - 0.003)
    robot.sim.move("blue_block", at=(-0.30, -0.28), yaw=-0.5, table="table")
    robot.sim.move("black_jar", at=tuple(jar_at), yaw=0.0, table="table")
    bb = work_on(robot, "blue_block", SEED)
    outcome, after, entries = run(robot, "  restore_object\n", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    gap, turn = pose_error(robot, "blue_block", target)
    assert 0.005 < gap < 0.03 and folded(turn, 90.0) < 15.0, (gap, turn)
    cube = truth_object(robot, "blue_block").table_pose
    assert math.dist(cube[:2], jar_at) > math.dist(target[:2], jar_at) + 0.005      # away from the jar
    # ``object`` is where the put went: off the place by a nudge, and in place
    assert 0.005 < math.dist(after["object"].position, target[:2]) <= max(NUDGES) + 1e-9
    assert after["object"].in_place is True
    assert any("cm off the place asked for: a neighbour reaches into it" in e.get("message", "")
               for e in entries if e["kind"] == "event")


def test_restore_object_whose_place_cannot_be_reached_puts_it_back_and_says_why(robot):
    """A memorised place 0.5 m beyond the table's edge: the cube goes back where it was taken from,
    the skill fails for good naming the place, and the robot holds nothing; ``object`` says where it is."""
    robot.sim.move("blue_block", at=(-0.30, -0.20), yaw=0.2, table="table")
    bb = work_on(robot, "blue_block", SEED)
    bb["object"] = dataclasses.replace(bb["object"], target=(0.0, 0.9, 0.0), in_place=False)
    outcome, after, entries = run(robot, "  restore_object\n", blackboard=bb)
    assert outcome.result == "failure"
    reason = failures(entries)[-1]
    assert "could not be put at its place and was put back where it was" in reason, reason
    gap, _ = pose_error(robot, "blue_block", (-0.30, -0.20, 0.2))
    assert gap < 0.03 and robot.sim.truth()["held"] is None and stowed(robot)
    left = after["object"]
    assert left.id == bb["object"].id and left.target == (0.0, 0.9, 0.0) and left.in_place is False
    assert np.hypot(left.position[0] + 0.30, left.position[1] + 0.20) < 0.03
    assert [o for o in after["objects"] if o.id == left.id] == [left]


def test_free_spots_keep_clear_of_objects_and_edges_nearest_first():
    from skills.services.manipulation import free_spots
    from skills.types import SceneObject, TableEstimate

    table = TableEstimate("table", np.eye(4), (1.2, 0.8), 0.72, 0.0)
    cube = SceneObject("obj1", (0.0, 0.0), 0.3, (0.06, 0.06, 0.06), "box")
    others = [SceneObject(f"obj{k}", xy, 0.0, (0.08, 0.08, 0.1), "cylinder")
              for k, xy in enumerate([(0.1, 0.0), (-0.1, 0.0), (0.0, 0.1), (0.0, -0.1)], start=2)]
    spots = free_spots(table, [cube, *others], cube, (0.0, 0.0), count=5)
    assert len(spots) == 5 and all(s[2] == 0.3 for s in spots)
    r = math.hypot(0.06, 0.06) / 2
    for x, y, _ in spots:
        assert abs(x) <= 0.6 - 0.04 - r and abs(y) <= 0.4 - 0.04 - r
        assert all(math.hypot(x - o.position[0], y - o.position[1]) >= r + math.hypot(0.08, 0.08) / 2 + 0.02
                   for o in others)
    near = [math.hypot(x, y) for x, y, _ in spots]
    assert near == sorted(near) and near[0] < 0.2      # just past the ring of neighbours, not anywhere
    crowded = [SceneObject(f"o{i}_{j}", (x, y), 0.0, (0.1, 0.1, 0.1), "box")
               for i, x in enumerate(np.arange(-0.6, 0.61, 0.1)) for j, y in enumerate(np.arange(-0.4, 0.41, 0.1))]
    assert free_spots(table, crowded, cube, (0.0, 0.0)) == []


@pytest.mark.slow
def test_restore_object_drives_round_the_table_for_a_box_out_of_reach(robot):
    """A cube at the table's far end: fetched from another side, carried back and put within tolerance."""
    robot.sim.move("blue_block", at=(0.35, 0.25), yaw=-2.461, table="table")
    bb = work_on(robot, "blue_block", SEED)
    target = bb["object"].target
    outcome, _, entries = run(robot, "  restore_object\n", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    assert any(e["kind"] == "event" and e["message"].startswith("moved to table side") for e in entries)
    gap, turn = pose_error(robot, "blue_block", target)
    assert gap < 0.03 and folded(turn, 90.0) < 15.0, (gap, turn)


@pytest.mark.slow
def test_restore_object_stands_back_for_a_box_at_the_edge_it_docks_at(robot):
    """A cube 7 cm from the near edge lies under the arm's shoulder when docked: the base stands further back."""
    half_length = robot.sim.truth()["tables"][0]["size"][0] / 2
    robot.sim.move("blue_block", at=(-half_length + 0.07, 0.05), yaw=0.3, table="table")
    bb = work_on(robot, "blue_block", SEED)
    target = bb["object"].target
    outcome, _, entries = run(robot, "  restore_object\n", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    gap, turn = pose_error(robot, "blue_block", target)
    assert gap < 0.03 and folded(turn, 90.0) < 15.0, (gap, turn)


def lift_and_put_elsewhere(robot, bb: dict, name: str) -> None:
    """Grasp ``bb``'s object ``name``, put it at (-0.40, 0.30), back off: it must stand there, nothing held."""
    outcome, _, entries = run(robot, """
  sequence:
    - grasp: {look_again: false}
    - place: {at: [-0.40, 0.30, 0.0]}
    - retreat
""", blackboard=bb)
    assert outcome.result == "success", failures(entries)
    gap, _ = pose_error(robot, name, (-0.40, 0.30, 0.0))
    assert gap < 0.03 and robot.sim.truth()["held"] is None


def test_an_object_touching_a_neighbour_is_lifted_past_it(robot):
    """A jar standing against a cube, both seen 1.2 cm wide as perception sees them (their footprints then
    overlap): the grasp lifts the jar all the same, and it is set down elsewhere."""
    outcome, _, entries = run(robot, "  navigate_to: {goal: table}\n")
    assert outcome.result == "success", failures(entries)
    robot.sim.move("black_jar", at=(-0.32, 0.0), yaw=0.0, table="table")
    robot.sim.move("blue_block", at=(-0.32, 0.067), yaw=0.0, table="table")    # 2 mm from the jar
    bb = work_on(robot, "black_jar", SEED)
    wide = lambda o: dataclasses.replace(o, size=(o.size[0] + 0.012, o.size[1] + 0.012, o.size[2]))  # noqa: E731
    bb["objects"] = [wide(o) for o in bb["objects"]]
    bb["object"] = wide(bb["object"])
    lift_and_put_elsewhere(robot, bb, "black_jar")


def test_an_object_whose_seen_corner_nearly_meets_a_neighbours_is_lifted_past_it(robot):
    """A jar seen as a box turned 45 deg, a cube turned so too, their seen corners 4 mm apart: round
    footprints (half the longest side) miss them, but the planner's boxes touch within its margin. The
    grasp lifts the jar all the same (seed 17 of the cleaning benchmark failed so three times)."""
    outcome, _, entries = run(robot, "  navigate_to: {goal: table}\n")
    assert outcome.result == "success", failures(entries)
    corner = math.sqrt(2) / 2
    apart = corner * 0.07 + corner * 0.06 + 0.004                         # seen corners 4 mm apart
    robot.sim.move("black_jar", at=(-0.32, 0.0), yaw=0.0, table="table")
    robot.sim.move("blue_block", at=(-0.32, apart), yaw=math.pi / 4, table="table")
    bb = work_on(robot, "black_jar", SEED)
    turned = {bb["object"].id: dataclasses.replace(bb["object"], shape="box", size=(0.07, 0.07, 0.11),
                                                    yaw=math.pi / 4)}
    bb["objects"] = [turned.get(o.id, o) for o in bb["objects"]]
    bb["object"] = turned[bb["object"].id]
    lift_and_put_elsewhere(robot, bb, "black_jar")
    assert pose_error(robot, "blue_block", (-0.32, apart, 0.0))[0] < 0.005          # the cube was not pushed


@pytest.mark.slow
def test_a_grasp_out_of_reach_from_every_side_fails_saying_where_it_tried(robot):
    """An object seen 0.5 m beyond the table's edge: the grasp fails naming every place it tried; arm stowed."""
    bb = work_on(robot, "wool_ball", SEED)
    bb["object"] = dataclasses.replace(bb["object"], position=(0.0, 0.9))
    outcome, _, entries = run(robot, "  grasp\n", blackboard=bb)
    assert outcome.result == "failure"
    reason = failures(entries)[0]
    assert f"cannot grasp object {bb['object'].id} from anywhere tried: from here:" in reason, reason
    assert "out of reach" in reason
    assert stowed(robot) and robot.sim.truth()["held"] is None


def test_the_planning_world_still_knows_what_was_thrown_away_after_another_list(robot):
    """set_scene with one observation's objects, one of them thrown away, then another observation's list (the
    debris look), then the first again: the thrown object stays out of the world (it stood there as a phantom,
    taking places of the known objects put back after the vacuuming), the others are back."""
    from skills.services.motion import Placed, object_name

    m, table = robot.motion, table_estimate(robot)
    first = [dataclasses.replace(o, position=(o.position[0] + 1e-3, o.position[1])) for o in scene_objects(robot)]
    other = [dataclasses.replace(o, id=f"again{k}") for k, o in enumerate(first)]
    gone, kept = object_name(first[0]), object_name(first[1])
    with m.lock:
        m.set_scene(table, first)
        m.placed[first[0].id] = Placed(None)
        m.set_scene(table, other)
        assert gone not in m.model.obstacles and object_name(other[0]) in m.model.obstacles
        m.set_scene(table, first)
        assert gone not in m.model.obstacles and kept in m.model.obstacles
        m.set_scene(table, scene_objects(robot))
