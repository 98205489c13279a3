"""Grasp, place, throw and vacuum rules: outcomes decided by geometry."""

from __future__ import annotations

import numpy as np
import pytest

from sim_helpers import TOP_GRASP, bare_scene, move_tool, set_fingers
from hardware.sim.world import World


def carry_over_to_bins(world, can):
    """Lift the held can and bring it round to the robot's left, keeping the wrist reachable."""
    move_tool(world, can + [0, 0, 0.12], steps=3)
    move_tool(world, [1.5, 0.15, 1.0], steps=5)


def grasp_can(world, offset=(0.0, 0.0, 0.0)):
    can = world.object_pose("cola_can")[:3, 3] + [0, 0, 0.06] + np.asarray(offset)
    move_tool(world, can - [0.12, 0, 0])
    move_tool(world, can, steps=3)
    set_fingers(world, 0.0)
    return can


def test_closing_around_an_object_holds_it_and_the_fingers_stop_at_its_width(can_world):
    grasp_can(can_world)
    assert can_world.hand.held == "cola_can"
    # a skill sees the grasp in the finger position: stopped at the can's radius (0.033 m), not closed
    assert can_world.joint_positions()["gripper_finger_joint"] == pytest.approx(0.033, abs=0.002)
    before = can_world.object_pose("cola_can")
    move_tool(can_world, before[:3, 3] + [0, 0, 0.18], steps=3)
    after = can_world.object_pose("cola_can")
    assert after[2, 3] - before[2, 3] == pytest.approx(0.12, abs=0.005)   # lifted with the tool
    assert can_world.ground_truth().object("cola_can").held


def test_closing_beside_an_object_misses_it(can_world):
    grasp_can(can_world, offset=(0.0, 0.08, 0.0))   # the can is outside the fingers' span (0.04 + 0.033 m)
    assert can_world.hand.held is None
    assert can_world.joint_positions()["gripper_finger_joint"] == 0.0
    assert can_world.ground_truth().object("cola_can").table == "table"


def test_an_object_wider_than_the_opening_cannot_be_grasped():
    scene = bare_scene()
    scene.place("tissue_box", (-0.42, -0.1), yaw=np.pi / 2)   # 0.12 m wide across the fingers
    world = World(scene)
    box = world.object_pose("tissue_box")[:3, 3] + [0, 0, 0.05]
    move_tool(world, box - [0.15, 0, 0])
    move_tool(world, box - [0.02, 0, 0], steps=3)
    set_fingers(world, 0.0)
    assert world.hand.held is None


def test_slip_probability_one_never_holds():
    scene = bare_scene()
    scene.place("cola_can", (-0.45, -0.15))
    world = World(scene, slip_probability=1.0)
    grasp_can(world)
    assert world.hand.held is None


def test_placing_sets_the_pose_where_the_gripper_releases(can_world):
    can = grasp_can(can_world)
    move_tool(can_world, can + [0, 0, 0.1], steps=3)
    target = can + [0.05, 0.25, 0.1]
    move_tool(can_world, target, steps=5)
    set_fingers(can_world, 0.045)                     # the tool is still: a place
    truth = can_world.ground_truth().object("cola_can")
    assert not truth.held and truth.table == "table"
    assert truth.pose[0, 3] == pytest.approx(target[0], abs=0.003)
    assert truth.pose[1, 3] == pytest.approx(target[1], abs=0.003)
    assert truth.pose[2, 3] == pytest.approx(0.72, abs=1e-6)   # standing on the top
    assert truth.pose[2, 2] == pytest.approx(1.0)              # upright


# the opening is 0.157 m in radius, the can 0.033: its centre must pass within 0.124 m of the bin's axis
@pytest.mark.parametrize("offset, expected_bin", [((0.0, 0.0), "burnable_bin"), ((0.10, 0.0), "burnable_bin"),
                                                  ((0.14, 0.0), None), ((-0.22, 0.0), None)])
def test_dropping_counts_only_inside_the_bin_opening(offset, expected_bin):
    scene = bare_scene()
    scene.place("cola_can", (-0.45, -0.15))
    scene.add_bin("burnable_bin", (1.2, 0.5))
    world = World(scene)
    carry_over_to_bins(world, grasp_can(world))
    over = np.array([1.2 + offset[0], 0.5 + offset[1], 1.0])
    move_tool(world, over + [0.1, -0.2, 0.05], steps=6)
    move_tool(world, over, steps=4)
    world.step(0.02)
    set_fingers(world, 0.045)
    truth = world.ground_truth().object("cola_can")
    assert truth.bin == expected_bin
    if expected_bin is None:                           # the rim or the floor beside it
        assert truth.pose[2, 3] == pytest.approx(0.0)
        assert np.hypot(truth.pose[0, 3] - 1.2, truth.pose[1, 3] - 0.5) > 0.16


def test_a_throw_flies_ballistically_and_can_miss_or_hit():
    """Releasing while the tool moves: the landing point is where gravity takes the object."""
    outcomes = {}
    for speed in (0.0, 0.6):
        scene = bare_scene()
        scene.place("cola_can", (-0.45, -0.15))
        scene.add_bin("burnable_bin", (1.2, 0.5))
        world = World(scene)
        carry_over_to_bins(world, grasp_can(world))
        start = np.array([1.2, 0.3, 1.0])
        move_tool(world, start, steps=8)
        world.step(0.02)
        # one fast step towards +y, opening during it: released moving at `speed`
        end = start + [0, speed * 0.02, 0]
        move_tool(world, end, steps=1, dt=0.02)
        set_fingers(world, 0.045, dt=0.0)
        outcomes[speed] = world.ground_truth().object("cola_can")
    assert outcomes[0.0].bin is None                  # dropped 0.2 m short of the bin's centre, over the rim
    assert outcomes[0.6].bin == "burnable_bin"        # 0.6 m/s for the 0.33 s fall carries it 0.2 m, into the opening


def test_vacuum_removes_debris_it_passes_over_at_working_height():
    scene = bare_scene()
    scene.spill("sugar", (-0.45, 0.0), radius=0.03, seed=1)
    world = World(scene)
    nozzle_down = np.diag([-1.0, 1.0, -1.0])   # nozzle z (out of the mouth) down, so the gripper points forward
    spill = np.array([1.55, 0.0, 0.72])
    total = world.ground_truth().debris[0].particles
    # too high: 5 cm above the table, suction on, nothing goes
    move_tool(world, spill + [0, -0.08, 0.05], rotation=nozzle_down, frame="vacuum_nozzle")
    world.vacuum.set_suction(True)
    move_tool(world, spill + [0, 0.08, 0.05], rotation=nozzle_down, frame="vacuum_nozzle", steps=8)
    assert world.ground_truth().debris[0].particles == total
    # at working height (1 cm): a pass along y clears a 4 cm wide lane through the spill
    move_tool(world, spill + [0, 0.08, 0.01], rotation=nozzle_down, frame="vacuum_nozzle", steps=3)
    move_tool(world, spill + [0, -0.08, 0.01], rotation=nozzle_down, frame="vacuum_nozzle", steps=8)
    left = world.ground_truth().debris[0].particles
    assert 0 < left < total * 0.6
    # suction off: nothing more goes
    world.vacuum.set_suction(False)
    move_tool(world, spill + [0.02, 0.08, 0.01], rotation=nozzle_down, frame="vacuum_nozzle", steps=8)
    assert world.ground_truth().debris[0].particles == left
    # and it shows: the lane is gone from the rendered geometry too
    world.vacuum.set_suction(True)
    for dx in (-0.03, -0.01, 0.01, 0.03):
        move_tool(world, spill + [dx, 0.08, 0.01], rotation=nozzle_down, frame="vacuum_nozzle", steps=2)
        move_tool(world, spill + [dx, -0.08, 0.01], rotation=nozzle_down, frame="vacuum_nozzle", steps=8)
    truth = world.ground_truth().debris[0]
    assert truth.particles == 0 and truth.box_table is None
    ids = world.geometry().part_instance
    assert truth.instance not in ids


def test_debris_left_is_the_share_of_the_spilt_area_not_of_the_grains():
    """Flakes and salt spilt over equal areas: vacuuming the flakes leaves about half the area, though
    salt has fifty times their grains (the benchmark's criterion is debris area removed)."""
    from hardware.sim.stage import truth_dict

    scene = bare_scene()
    scene.spill("paper_scraps", (-0.45, 0.0), radius=0.03, seed=1)
    scene.spill("salt", (-0.45, 0.25), radius=0.03, seed=2)
    world = World(scene)
    flakes, salt = world.ground_truth().debris
    assert salt.initial > 20 * flakes.initial
    nozzle_down = np.diag([-1.0, 1.0, -1.0])
    spill = np.array([1.55, 0.0, 0.72])
    move_tool(world, spill + [-0.05, 0.08, 0.01], rotation=nozzle_down, frame="vacuum_nozzle")
    world.vacuum.set_suction(True)
    for dx in np.arange(-0.05, 0.051, 0.02):
        move_tool(world, spill + [dx, 0.08, 0.01], rotation=nozzle_down, frame="vacuum_nozzle", steps=2)
        move_tool(world, spill + [dx, -0.08, 0.01], rotation=nozzle_down, frame="vacuum_nozzle", steps=8)
    truth = truth_dict(world)
    gone, kept = truth["debris"]
    assert gone["particles"] == 0 and gone["area"] == 0.0 and kept["area"] == kept["initial_area"]
    share = kept["initial_area"] / (gone["initial_area"] + kept["initial_area"])
    assert 0.3 < share < 0.7
    assert truth["debris_remaining"] == pytest.approx(share)
    assert truth["debris_particles_remaining"] > 0.9


def test_top_grasp_of_a_box_lifts_it():
    scene = bare_scene()
    scene.place("tea_box", (-0.45, 0.1))              # 0.07 x 0.12 x 0.07: grasp across its 0.07 side
    world = World(scene)
    top = world.object_pose("tea_box")[:3, 3] + [0, 0, 0.07 - 0.025]   # fingertips 3.5 cm down its sides
    rot = TOP_GRASP.copy()
    rot[:, [0, 1]] = rot[:, [1, 0]] * [1, -1]         # fingers closing along world x (the 0.07 m side)
    move_tool(world, top + [0, 0, 0.1], rotation=rot)   # straight there from the stowed pose
    move_tool(world, top, rotation=rot, steps=3)
    set_fingers(world, 0.0)
    assert world.hand.held == "tea_box"
    assert world.joint_positions()["gripper_finger_joint"] == pytest.approx(0.035, abs=0.002)


def test_stage_hand_moves_are_checked(can_world):
    from hardware.sim.scene import SceneError
    can_world.move_object("cola_can", at=(0.2, 0.1), yaw=1.0)
    truth = can_world.ground_truth().object("cola_can")
    assert truth.table_pose == pytest.approx((0.2, 0.1, 1.0))
    with pytest.raises(SceneError, match="off the top"):
        can_world.move_object("cola_can", at=(0.9, 0.0))
    with pytest.raises(KeyError, match="no object 'mug'"):
        can_world.move_object("mug", at=(0.0, 0.0))


def test_an_object_let_go_over_another_stands_on_it():
    scene = bare_scene()
    scene.place("cola_can", (-0.45, -0.15))
    scene.place("plate_large", (-0.40, 0.15))
    world = World(scene)
    can = grasp_can(world)
    move_tool(world, can + [0, 0, 0.12], steps=3)
    plate = world.object_pose("plate_large")[:3, 3]
    move_tool(world, [plate[0], plate[1], can[2] + 0.12], steps=5)
    set_fingers(world, 0.045)
    truth = world.ground_truth().object("cola_can")
    # on the plate's flat centre (its bottom is 1.5 * 3 mm thick), not on the table top
    assert truth.pose[2, 3] == pytest.approx(0.72 + 0.0045, abs=1e-3)
    assert truth.table == "table" and not truth.held


def test_an_object_let_go_a_rounding_error_below_the_top_stands_on_it(can_world):
    """Let go without being lifted (a grasp given up), an object's base can sit a rounding error below the
    top: it stays where it stood (it used to fall through the table to the floor)."""
    pose = can_world.object_pose("cola_can").copy()
    assert pose[2, 3] == pytest.approx(0.72)
    pose[2, 3] -= 1e-9
    can_world.set_pose("cola_can", pose, held=True)
    can_world.release("cola_can", np.zeros(3))
    truth = can_world.ground_truth().object("cola_can")
    assert truth.table == "table" and truth.pose[2, 3] == pytest.approx(0.72)
    assert np.allclose(truth.pose[:2, 3], pose[:2, 3])


def test_an_object_pressed_into_the_top_stands_on_it_and_one_under_the_top_falls(can_world):
    """A held object follows the tool into the top (a set-down a few millimetres too low, seed 9's block):
    let go there it stands on the top, as a real one would have slid up between the fingers; one wholly
    below the top's level (beside the table, say) is not on it."""
    pose = can_world.object_pose("cola_can").copy()
    pose[2, 3] = 0.72 - 0.0027
    can_world.set_pose("cola_can", pose, held=True)
    can_world.release("cola_can", np.zeros(3))
    truth = can_world.ground_truth().object("cola_can")
    assert truth.table == "table" and truth.pose[2, 3] == pytest.approx(0.72)
    assert np.allclose(truth.pose[:2, 3], pose[:2, 3])
    pose[2, 3] = 0.72 - 0.13                                # the can is 12 cm tall: all of it under the top
    can_world.set_pose("cola_can", pose, held=True)
    can_world.release("cola_can", np.zeros(3))
    assert can_world.ground_truth().object("cola_can").table is None


def test_a_grip_near_the_full_opening_is_let_go_when_the_fingers_open_fully(can_world):
    """A grip within the release margin of the full opening (a mug across its handle, a box across a
    corner) has no margin left to open into: fingers at their stop let go of it all the same."""
    can = grasp_can(can_world)
    hand = can_world.hand
    hand.width = hand.full_opening - 0.001            # as if the can were 8.9 cm wide between the fingers
    set_fingers(can_world, hand.full_opening / 2 - 0.0004)   # not at the stop yet: still held
    assert hand.held == "cola_can"
    set_fingers(can_world, hand.full_opening / 2)
    truth = can_world.ground_truth().object("cola_can")
    assert hand.held is None and not truth.held and truth.table == "table"
    assert np.allclose(truth.pose[:2, 3], can[:2], atol=0.003)
