"""clean_table with mocked skills: what the robot does in each branch of a cleaning round.

The mocked perception reports a small scene and the mocked motions change it
(``tree_mocks.Scene``); the tests check which skills were started, how often,
and with which objects, debris and observations.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

from py_trees.common import Status

from executive.registry import SkillRegistry
from executive.testing import glob
from executive.skill import Skill
from skills.types import DebrisRegion, SceneObject
from tree_mocks import (DETECT_DEBRIS, DETECT_OBJECTS, DISCARD, DOCKED, LOCALISE, LOOK_CLOSER_DRIVE,
                        RECOGNIZE_MATERIAL, RECOGNIZE_OBJECTS, RELOCALISE, RELOCALISED, RESTORE, RESTORE_AGAIN,
                        SEARCH_WIDER, SIDE,
                        SIDE_DRIVE, SIDE_STOW, SWEEP_DEBRIS, SWEEP_DRIVE, SWEEP_VACUUM, TABLE, VACUUM, VERIFY,
                        VIEWPOINT, Scene, computed, detected, in_look, known, load, rubbish, unsure)

TREES = Path(__file__).resolve().parents[2] / "trees"
CLEAN_TABLE = TREES / "clean_table.yaml"
HEADS = [[0.0, 0.4], [0.35, 0.5], [-0.35, 0.5]]
MATERIAL = "**/material/recognize_material"            # from the view's observation
HEAD_LOOK = "**/look_at_it/recognize_material"         # with the head turned at the object
SIDE_LOOK = "**/from_nearest_side/recognize_material"  # from the table side nearest it
RECOGNIZE = "**/recognise/sequence/selector/recognize_objects"
CLOSER = "**/look_closer/recognize_objects"
VIEW_LOOK_AT = "**/tidy_view/sequence/aim/at_the_view/look_at"
VIEW_DETECT = "**/tidy_view/sequence/detect_objects"


def cup(at=(0.1, 0.2)):
    return known("obj1", "red_cup", at, (0.3, 0.2, 0.0))


def plate():
    return known("obj2", "blue_plate", (-0.3, 0.1), (-0.3, 0.1, 1.2))  # in place


def bowl():
    return known("obj6", "green_bowl", (0.4, -0.2), (0.0, 0.25, 0.0))


def box():
    return known("obj7", "white_box", (-0.1, 0.0), (-0.4, -0.2, 0.5))


def cut_off(obj: SceneObject) -> SceneObject:
    """``obj`` as a view shows it when its border cuts it."""
    return replace(obj, detail=SimpleNamespace(meta={"partial": True}))


def clean(run_tree, scene: Scene, mocks=None, skills=None, **params):
    """Run clean_table over ``scene``; ``mocks`` replace the scene's (None: leave the node to ``skills``)."""
    params = {"views": scene.heads, **params}
    mocks = {**scene.mocks(load(CLEAN_TABLE, params)), **(mocks or {})}
    run = run_tree(CLEAN_TABLE, mocks={p: m for p, m in mocks.items() if m is not None}, skills=skills,
                   params=params, max_ticks=500)
    assert run.outcome.result in ("success", "failure"), run.outcome
    return run


def ids(run, pattern: str, look: str = "each_view") -> list[str]:
    """The id of the object the mocked node (in ``look``: see :func:`in_look`) got at each start."""
    return [inputs["object"].id for inputs in run.mock(in_look(pattern, look)).inputs]


def first(run, pattern: str) -> int:
    """Where in the run's record the mocked node matching ``pattern`` first reported a status."""
    (path,) = [p for p in run.mocks if glob(pattern).match(p)]
    return next(k for k, e in enumerate(run.entries) if e["kind"] == "status" and e["node"] == path)


def logs(run, level: str) -> list[str]:
    return [e["message"] for e in run.events("log") if e["level"] == level]


def test_a_known_object_out_of_place_is_put_back(run_tree):
    """restore_object gets the recognised object (label, memorised target) and the table as seen."""
    run = clean(run_tree, Scene([[cup()]], HEADS[:1]))
    assert run.status is Status.SUCCESS
    (given,) = run.mock(in_look(RESTORE)).inputs
    obj = given["object"]
    assert (obj.id, obj.label, obj.target, obj.in_place) == ("obj1", "red_cup", (0.3, 0.2, 0.0), False)
    assert given["table"] is TABLE
    assert [o.id for o in given["objects"]] == ["obj1"]
    assert run.mock(in_look(MATERIAL)).starts == 0 and run.mock(in_look(DISCARD)).starts == 0


def test_a_known_object_in_place_is_left_alone(run_tree):
    """Only the object out of place is restored; the one recognised in place is not touched."""
    run = clean(run_tree, Scene([[plate(), cup()]], HEADS[:1]))
    assert run.status is Status.SUCCESS
    assert ids(run, RESTORE) == ["obj1"]


def test_rubbish_has_its_material_recognised_then_is_discarded_with_it(run_tree):
    """Each unknown object's material is read from the view's observation; discard (which picks the bin from
    it) gets the object labelled with that material; rubbish goes before known objects are put back."""
    scene = Scene([[rubbish("obj3", (0.2, -0.1)), cup(), rubbish("obj4", (-0.25, 0.15))]], HEADS[:1],
                  materials={"obj3": "paper", "obj4": "can"})
    run = clean(run_tree, scene)
    assert run.status is Status.SUCCESS
    looks = run.mock(in_look(MATERIAL)).inputs
    assert [(i["object"].id, i["object"].material) for i in looks] == [("obj3", None), ("obj4", None)]
    assert all(i["observation"].base == VIEWPOINT and i["observation"].head == tuple(HEADS[0]) for i in looks)
    discard = run.mock(in_look(DISCARD))
    thrown = [i["object"] for i in discard.inputs]
    assert [(o.id, o.material, o.burnable) for o in thrown] == [("obj3", "paper", True), ("obj4", "can", False)]
    assert all(i["table"] is TABLE for i in discard.inputs)
    assert ids(run, RESTORE) == ["obj1"]
    assert max(discard.start_ticks) < run.mock(in_look(RESTORE)).start_ticks[0]
    assert [m for m in logs(run, "info") if "bin" in m] == ["obj3 thrown into the burnable bin",
                                                            "obj4 thrown into the unburnable bin"]


def test_debris_is_vacuumed(run_tree):
    """vacuum_regions gets the debris regions the view found, with the table as seen."""
    debris = [DebrisRegion("debris1", (0.05, -0.2, 0.15, -0.1), 0.006),
              DebrisRegion("debris2", (-0.4, 0.2, -0.3, 0.3), 0.002)]
    run = clean(run_tree, Scene([[]], HEADS[:1], debris={0: list(debris)}))
    assert run.status is Status.SUCCESS
    (given,) = run.mock(in_look(VACUUM)).inputs
    assert given["debris"] == debris and given["table"] is TABLE


def test_debris_is_vacuumed_before_known_objects_go_back_around_what_is_on_the_table_then(run_tree):
    """A spill on a tidy place is vacuumed before the object goes back onto it: after the rubbish,
    before the restore; vacuum_regions avoids the objects detected when the debris was looked for
    (the rubbish gone), and restore_object still gets the recognised object."""
    spill = DebrisRegion("debris1", (0.25, 0.15, 0.35, 0.25), 0.004)      # under the cup's tidy place
    scene = Scene([[rubbish("obj3", (0.2, -0.1)), cup()]], HEADS[:1], materials={"obj3": "paper"},
                  debris={0: [spill]})
    run = clean(run_tree, scene)
    assert run.status is Status.SUCCESS
    discard, vacuum, restore = run.mock(in_look(DISCARD)), run.mock(in_look(VACUUM)), run.mock(in_look(RESTORE))
    assert discard.start_ticks[0] < vacuum.start_ticks[0] < restore.start_ticks[0]
    (swept,) = vacuum.inputs
    assert swept["debris"] == [spill]
    assert [(o.id, o.label) for o in swept["objects"]] == [("obj1", None)]
    assert [(o.id, o.label) for o in (i["object"] for i in restore.inputs)] == [("obj1", "red_cup")]


def test_known_objects_go_back_when_the_view_for_debris_fails(run_tree):
    """Debris that cannot be looked for (or vacuumed) does not keep the known objects off their places."""
    run = clean(run_tree, Scene([[cup()]], HEADS[:1]), mocks={DETECT_DEBRIS: "failure"}, max_rounds=1)
    assert ids(run, RESTORE) == ["obj1"]
    assert run.mock(in_look(DETECT_DEBRIS)).starts == 1


def test_no_debris_no_vacuuming(run_tree):
    """A view without debris does not start vacuum_regions."""
    run = clean(run_tree, Scene([[cup()]], HEADS[:1]))
    assert run.status is Status.SUCCESS
    assert run.mock(in_look(DETECT_DEBRIS)).starts == 1
    assert run.mock(in_look(VACUUM)).starts == 0


def test_debris_the_views_miss_is_found_from_a_long_side_and_vacuumed_before_the_verdict(run_tree):
    """After the views' tidying (the known objects back), the robot looks from both long sides, each
    look searching the near part of the top only, and vacuums what a side shows, then verifies."""
    behind = DebrisRegion("debris9", (0.1, 0.25, 0.16, 0.31), 0.003)   # behind the cup, from the views
    scene = Scene([[cup()]], HEADS[:1], hidden={"+y": [behind]})
    run = clean(run_tree, scene)
    assert run.status is Status.SUCCESS and run.mock(VERIFY).starts == 1
    looks = [run.mock(SWEEP_DEBRIS[side]) for side in ("+y", "-y")]
    assert [look.starts for look in looks] == [3, 3]                     # three head poses from each side
    assert all(params["near_part"] == "${near_part}" and params["near_edge"] == "${near_edge}"
               for look in looks for params in look.params)
    (swept,) = run.mock(SWEEP_VACUUM["+y"]).inputs
    assert swept["debris"] == [behind] and swept["table"] is TABLE
    assert run.mock(SWEEP_VACUUM["-y"]).starts == 0
    assert first(run, in_look(RESTORE)) < first(run, SWEEP_VACUUM["+y"]) < first(run, VERIFY)


def test_the_sweep_sets_objects_aside_only_in_a_round_that_another_may_follow(run_tree):
    """A grasp from a side look may knock an object out of place, which only a later round's views
    put back: the sweep may set objects aside (sweep_move_aside) in every round but the last."""
    spill = DebrisRegion("debris9", (0.1, 0.25, 0.16, 0.31), 0.003)
    for max_rounds, sweep_move_aside, expected in ((2, None, [2, 0]), (3, 1, [1, 1, 0])):
        scene = Scene([[cup()]], HEADS[:1], hidden={"+y": [spill]})
        given = []

        def vacuum(call):                         # the spill stays: every round ends not tidy
            given.append(call.blackboard["move_aside"])
            return "failure"

        params = {"max_rounds": max_rounds}
        if sweep_move_aside is not None:
            params["sweep_move_aside"] = sweep_move_aside
        run = clean(run_tree, scene, mocks={SWEEP_VACUUM["+y"]: vacuum}, **params)
        assert run.status is Status.FAILURE and run.mock(VERIFY).starts == max_rounds
        assert given == [n for n in expected for _ in range(3 * 2)]   # 3 looks a round, 2 tries a look
        assert run.mock(SWEEP_VACUUM["+y"]).params[0]["move_aside"] == "$move_aside"


def test_a_side_the_robot_cannot_reach_leaves_the_sweep_to_the_other_side(run_tree):
    """No way to the +y side (a wall): the -y side's looks still run and their debris is vacuumed."""
    spill = DebrisRegion("debris9", (0.1, -0.3, 0.16, -0.25), 0.003)
    run = clean(run_tree, Scene([[]], HEADS[:1], hidden={"-y": [spill]}), mocks={SWEEP_DRIVE["+y"]: "failure"})
    assert run.status is Status.SUCCESS
    assert run.mock(SWEEP_DRIVE["+y"]).starts == 3 and run.mock(SWEEP_DEBRIS["+y"]).starts == 0
    assert run.mock(SWEEP_DEBRIS["-y"]).starts == 3
    (swept,) = run.mock(SWEEP_VACUUM["-y"]).inputs
    assert swept["debris"] == [spill]


def test_an_unsure_recognition_looks_again_from_closer_before_deciding(run_tree):
    """When a verdict is unsure the robot drives up to the table, observes and recognises again, and
    only then handles the objects: the unsure one, a known plate, is not taken for rubbish."""
    run = clean(run_tree, Scene([[cup(), plate()]], HEADS[:1], unsure=Counter(obj2=1)))
    assert run.status is Status.SUCCESS
    assert run.mock(in_look(RECOGNIZE)).starts == 1
    assert run.mock(in_look(LOOK_CLOSER_DRIVE)).starts == 1
    closer = run.mock(in_look(CLOSER))
    assert closer.starts == 1 and closer.inputs[0]["observation"].base == DOCKED
    assert run.mock(in_look("**/look_closer/detect_objects")).inputs[0]["observation"].base == DOCKED
    assert run.mock(in_look(MATERIAL)).starts == 0
    assert ids(run, RESTORE) == ["obj1"]
    assert run.mock(in_look(RESTORE)).start_ticks[0] > closer.start_ticks[0]


def test_an_unsure_material_looks_again_with_the_head_then_from_the_nearest_side(run_tree):
    """An unsure bin decision turns the head at the object and observes again; if still unsure, the robot
    stows the arm, drives to the side facing the object and looks once more; only a sure material is
    discarded."""
    scene = Scene([[rubbish("obj3", (0.2, -0.1)), rubbish("obj4", (-0.25, 0.15))]], HEADS[:1],
                  materials={"obj3": "paper", "obj4": "can"}, unsure_material=Counter(obj3=1, obj4=2))
    run = clean(run_tree, scene)
    assert run.status is Status.SUCCESS
    focus = [e["value"] for e in run.events("write") if e["key"].endswith("/discard_rubbish/focus")]
    assert focus == [(0.2, -0.1), (-0.25, 0.15)]
    closer = [e["value"] for e in run.events("write") if e["node"].endswith("/look_at_it/observe")
              and e["key"].endswith("/discard_rubbish/closer")]
    head_looks = run.mock(in_look(HEAD_LOOK)).inputs
    assert [i["object"].id for i in head_looks] == ["obj3", "obj4"]
    assert len(closer) == 2 and all(i["observation"] is c for i, c in zip(head_looks, closer))
    assert run.mock(in_look(SIDE_STOW)).starts == 1
    assert [p["toward"] for p in run.mock(in_look(SIDE_DRIVE)).params] == ["$object"]  # the side facing it
    (side_look,) = run.mock(in_look(SIDE_LOOK)).inputs
    assert side_look["object"].id == "obj4" and side_look["observation"].base == SIDE
    thrown = [(i["object"].id, i["object"].material) for i in run.mock(in_look(DISCARD)).inputs]
    assert thrown == [("obj3", "paper"), ("obj4", "can")]  # the materials of the sure looks


def test_rubbish_whose_material_cannot_be_read_is_not_thrown_into_a_guessed_bin(run_tree):
    """No material from any of the three looks: the object stays on the table; the other rubbish is discarded."""
    scene = Scene([[rubbish("obj3", (0.2, -0.1)), rubbish("obj4", (-0.25, 0.15))]], HEADS[:1],
                  materials={"obj3": "paper", "obj4": "can"}, unsure_material=Counter(obj3=3))
    run = clean(run_tree, scene, max_rounds=1)
    assert [run.mock(in_look(p)).starts for p in (MATERIAL, HEAD_LOOK, SIDE_LOOK)] == [2, 1, 1]
    assert ids(run, DISCARD) == ["obj4"]
    assert run.status is Status.FAILURE


def test_rubbish_still_unsure_after_three_looks_goes_into_the_likelier_bin(run_tree):
    """Each look writes its unsure material and fails; after the third, discard gets the likelier material."""
    def likelier(skill):
        return {"object": replace(skill.read("object"), material="paper", burnable=True, material_confidence=0.6)}

    run = clean(run_tree, Scene([[rubbish("obj3", (0.2, -0.1))]], HEADS[:1]), mocks={RECOGNIZE_MATERIAL: None},
                skills={"recognize_material": unsure("recognize_material", likelier)})
    assert run.status is Status.SUCCESS
    looks = [e["node"].split("/")[-2] for e in run.events("write") if e["node"].endswith("/recognize_material")]
    assert looks == ["material", "look_at_it", "from_nearest_side"]
    (given,) = run.mock(in_look(DISCARD)).inputs
    assert (given["object"].id, given["object"].material, given["object"].burnable) == ("obj3", "paper", True)
    assert logs(run, "warning") == ["obj3: going on with the likelier bin (paper)"]


def test_rubbish_a_close_look_knows_is_put_back_with_the_known_objects_not_thrown_away(run_tree):
    """The view took the box for rubbish; discard's close look knows it (the skill writes it, known, into
    ``objects`` and fails for good): it is not tried again, and the known pass restores it to its place."""
    box_as_rubbish = replace(box(), label=None, confidence=0.0, target=None, in_place=None)
    scene = Scene([[box_as_rubbish, cup()]], HEADS[:1], materials={"obj7": "paper"})
    real = SkillRegistry.installed().skills["discard"]

    class KnowsTheBox(Skill):
        Params, inputs, outputs = real.Params, real.inputs, real.outputs

        def update(self) -> Status:
            objects = self.read("objects")
            self.write("objects", [box() if o.id == "obj7" else o for o in objects])
            return self.fail("obj7 looks like the known white_box from close up", final=True)

    run = clean(run_tree, scene, mocks={DISCARD: None}, skills={"discard": KnowsTheBox}, max_rounds=1)
    tries = [e for e in run.events("failure") if e["node"].endswith("/discard")]
    assert len(tries) == 1                                    # for good: not retried
    restored = [i["object"] for i in run.mock(in_look(RESTORE)).inputs]
    assert [(o.id, o.label, o.target) for o in restored] == [("obj7", "white_box", (-0.4, -0.2, 0.5)),
                                                             ("obj1", "red_cup", (0.3, 0.2, 0.0))]
    assert scene.get("obj7").position == (-0.4, -0.2) and scene.get("obj7").in_place


def test_a_slipping_pick_is_retried_up_to_grasp_attempts_then_given_up_and_the_others_handled(run_tree):
    """A pick that slips once is tried again; one that slips every time is tried grasp_attempts times and
    left, and the objects after it are still discarded or restored."""
    scene = Scene([[rubbish("obj4", (0.2, -0.1)), rubbish("obj5", (0.0, -0.3)), cup(), bowl(), box()]], HEADS[:1],
                  materials={"obj4": "paper", "obj5": "wood"}, slips=Counter(obj1=1, obj6=2, obj4=2))
    run = clean(run_tree, scene, grasp_attempts=2, max_rounds=1)
    assert ids(run, DISCARD) == ["obj4", "obj4", "obj5"]
    assert ids(run, RESTORE) == ["obj1", "obj1", "obj6", "obj6", "obj7"]
    assert run.status is Status.FAILURE  # the bowl and the paper are still there


def test_an_object_whose_place_is_taken_is_tried_again_after_the_others_have_moved(run_tree):
    """The cup's place is taken by the box, out of place too: the cup is left, the box goes to its own
    place, then the cup, tried again, goes to its place; the table is tidy after one round."""
    box_on_cup_place = known("obj7", "white_box", (0.3, 0.21), (-0.4, -0.2, 0.5))
    scene = Scene([[cup(), box_on_cup_place]], HEADS[:1])
    run = clean(run_tree, scene, max_rounds=1)
    assert ids(run, RESTORE) == ["obj1", "obj7"] and ids(run, RESTORE_AGAIN) == ["obj1"]
    assert run.status is Status.SUCCESS
    assert scene.get("obj1").position == (0.3, 0.2) and scene.get("obj7").position == (-0.4, -0.2)


def test_a_pick_that_fails_for_good_is_not_retried_and_the_others_are_handled(run_tree):
    """A pick no pose reaches (the skill fails for good) is tried once, not grasp_attempts times; a slip
    is still retried; the objects after them are discarded or restored."""
    scene = Scene([[rubbish("obj4", (0.2, -0.1)), rubbish("obj5", (0.0, -0.3)), cup(), bowl()]], HEADS[:1],
                  materials={"obj4": "paper", "obj5": "wood"}, slips=Counter(obj5=1), out_of_reach={"obj4", "obj1"})
    run = clean(run_tree, scene, grasp_attempts=3, max_rounds=1)
    assert ids(run, DISCARD) == ["obj4", "obj5", "obj5"]
    assert ids(run, RESTORE) == ["obj1", "obj6"]
    assert run.status is Status.FAILURE      # obj4 and the cup are still out of place


def test_verdicts_still_unsure_from_closer_are_acted_on(run_tree):
    """Both recognitions write unsure verdicts and fail: the robot warns and goes on with them."""
    scene = Scene([[cup(), plate()]], HEADS[:1])

    def unsure_verdicts(skill):
        return {"objects": [replace(scene.get(o.id), confidence=0.05) for o in skill.read("objects")]}

    run = clean(run_tree, scene, mocks={RECOGNIZE_OBJECTS: None},
                skills={"recognize_objects": unsure("recognize_objects", unsure_verdicts)})
    assert run.status is Status.SUCCESS
    assert run.mock(in_look(LOOK_CLOSER_DRIVE)).starts == 1
    (warning,) = logs(run, "warning")
    assert warning.startswith("going on with unsure verdicts: ") and "red_cup" in warning
    assert ids(run, RESTORE) == ["obj1"]
    assert run.mock(in_look(MATERIAL)).starts == 0


def test_verdicts_unsure_from_closer_too_are_the_first_looks_with_every_object_it_saw(run_tree):
    """The closer view misses the cup (at a near corner, out of it) and is unsure: the robot goes on with
    the first look's objects and observation, so the cup is still put back."""
    scene = Scene([[cup(), plate()]], HEADS[:1])

    def unsure_verdicts(skill):
        return {"objects": [replace(scene.get(o.id), confidence=0.05) for o in skill.read("objects")]}

    def closer_sees_the_plate_only(call):
        closer = call.inputs["observation"].base == DOCKED
        return "success", {"objects": [detected(o) for o in scene.views[0] if o.id == "obj2" or not closer]}

    run = clean(run_tree, scene, mocks={RECOGNIZE_OBJECTS: None, DETECT_OBJECTS: computed(closer_sees_the_plate_only)},
                skills={"recognize_objects": unsure("recognize_objects", unsure_verdicts)})
    assert run.mock(in_look(LOOK_CLOSER_DRIVE)).starts == 1
    (warning,) = logs(run, "warning")
    assert "red_cup" in warning and "blue_plate" in warning
    assert ids(run, RESTORE) == ["obj1"]


def test_verdicts_unsure_from_closer_too_take_the_closer_looks_where_surer(run_tree):
    """The first look takes the cup for rubbish, unsure; the closer look knows the cup but is unsure of
    the plate: the robot goes on with the cup known (put back, not thrown away) and the plate as the
    first look saw it."""
    scene = Scene([[cup(), plate()]], HEADS[:1])

    def verdicts(skill):
        closer = skill.read("observation").base == DOCKED
        out = []
        for o in skill.read("objects"):
            if o.id == "obj1":
                out.append(scene.get(o.id) if closer else replace(rubbish(o.id, o.position), confidence=0.05))
            else:
                out.append(replace(scene.get(o.id), confidence=0.05 if closer else 0.5))
        return {"objects": out}

    run = clean(run_tree, scene, mocks={RECOGNIZE_OBJECTS: None},
                skills={"recognize_objects": unsure("recognize_objects", verdicts)})
    assert run.mock(in_look(LOOK_CLOSER_DRIVE)).starts == 1
    assert ids(run, RESTORE) == ["obj1"]
    assert run.mock(in_look(RESTORE)).inputs[0]["object"].label == "red_cup"
    assert run.mock(in_look(DISCARD)).starts == 0 and run.mock(in_look(MATERIAL)).starts == 0


def test_objects_seen_only_in_part_are_left_to_another_view(run_tree):
    """The first view cuts the cup and a wrapper at its border; the second shows them whole: each is
    handled once, from the view that shows it whole (the looks at where they were cut find them gone)."""
    first = [cut_off(cup()), cut_off(rubbish("obj3", (0.4, 0.1))), plate()]
    whole = [replace(cup(), id="obj4"), rubbish("obj5", (0.4, 0.1))]   # ids are the observation's own
    looks = [list(rubbish("obj3", (0.4, 0.1)).position), list(cup().position)]
    scene = Scene([first, whole, [], []], HEADS[:2] + looks, materials={"obj5": "paper"})
    run = clean(run_tree, scene, max_rounds=1, views=HEADS[:2])
    assert ids(run, RESTORE) == ["obj4"] and ids(run, DISCARD) == ["obj5"]
    assert run.mock(in_look(VIEW_DETECT, "each_cut")).starts == 2
    assert ids(run, RESTORE, "each_cut") == [] and ids(run, DISCARD, "each_cut") == []
    assert all(i["object"].detail is None for i in run.mock(in_look(RESTORE)).inputs + run.mock(in_look(DISCARD)).inputs)
    assert [i["observation"].head for i in run.mock(in_look(MATERIAL)).inputs] == [tuple(HEADS[1])]


def test_an_object_every_view_cuts_is_looked_at_and_handled_from_that_look(run_tree):
    """The box straddles the two views' borders (both cut it) and the wrapper is cut by the first
    view's: after the views the head turns at each, and that look, which shows it whole, puts the
    box back and throws the wrapper away. A look at what was cut does not look for debris; what it
    finds in place is left, so the second look at the box does nothing."""
    wrapper = rubbish("obj3", (-0.35, 0.05))
    views = [[cut_off(box()), cut_off(wrapper), plate()], [cut_off(replace(box(), id="obj4"))]]
    at_wrapper, at_box = list(wrapper.position), list(box().position)     # the looks at the cut objects
    looks = [[replace(wrapper, id="obj5")], [replace(box(), id="obj6")]]
    scene = Scene(views + looks, HEADS[:2] + [at_wrapper, at_box], materials={"obj5": "paper"})
    run = clean(run_tree, scene, max_rounds=1, views=HEADS[:2])
    assert ids(run, RESTORE) == [] and ids(run, DISCARD) == []
    assert ids(run, RESTORE, "each_cut") == ["obj6"] and ids(run, DISCARD, "each_cut") == ["obj5"]
    assert [i["observation"].head for i in run.mock(in_look(MATERIAL, "each_cut")).inputs] == [tuple(at_wrapper)]
    assert [i["observation"].head for i in run.mock(in_look(VIEW_DETECT, "each_cut")).inputs] == \
        [tuple(at_wrapper), tuple(at_box), tuple(at_box)]          # the box was cut by both views
    assert scene.get("obj6").in_place and "obj5" not in {o.id for view in scene.views for o in view}
    assert run.mock(in_look(DETECT_DEBRIS, "each_cut")).starts == 0
    assert run.mock(in_look("**/aim/at_the_view/look_at", "each_cut")).starts == 0


def test_a_table_seen_off_its_place_makes_the_robot_relocalise_and_look_again(run_tree):
    """find_table: localise, look at the table, observe, detect it again; the objects come from the new look."""
    run = clean(run_tree, Scene([[cup()]], HEADS[:1], table_moved=1))
    assert run.status is Status.SUCCESS
    assert logs(run, "warning") == ["the table is not where it should be: re-localising"]
    assert run.mock(in_look(RELOCALISE)).starts == 1
    assert run.mock(in_look("**/sequence/find_table/selector/relocalise/look_at")).starts == 1
    assert run.mock(in_look("**/sequence/find_table/selector/relocalise/detect_table")).starts == 1
    (detection,) = run.mock(in_look(VIEW_DETECT)).inputs
    assert detection["observation"].base == RELOCALISED and detection["table"] is TABLE
    assert ids(run, RESTORE) == ["obj1"]


def test_a_table_not_tidy_after_a_round_is_tidied_again(run_tree):
    """verify_tidy fails (the cup slipped every time, in the known pass and when tried again): a second
    round looks again and restores what is left."""
    run = clean(run_tree, Scene([[cup(), plate()]], HEADS[:1], slips=Counter(obj1=6)))
    assert run.status is Status.SUCCESS
    assert run.blackboard["round"] == 2 and logs(run, "info")[1:] == ["round 1", "round 2"]
    assert run.mock(VERIFY).starts == 2
    assert run.mock(in_look(VIEW_DETECT)).starts == 2
    assert ids(run, RESTORE) == ["obj1"] * 4 and ids(run, RESTORE_AGAIN) == ["obj1"] * 3


def test_still_not_tidy_after_max_rounds_fails_naming_the_bound(run_tree):
    """After max_rounds rounds that each end untidy, the run fails with an error naming the bound."""
    run = clean(run_tree, Scene([[cup()]], HEADS[:1], slips=Counter(obj1=99)), max_rounds=2, grasp_attempts=2)
    assert run.status is Status.FAILURE
    assert run.mock(VERIFY).starts == 2 and run.blackboard["round"] == 2
    assert ids(run, RESTORE) == ["obj1"] * 4
    assert logs(run, "error") == ["table table is still not tidy after 2 rounds (see the last verify_tidy)"]


def test_a_view_that_fails_does_not_stop_the_other_views(run_tree):
    """The head cannot reach the second view: the first and third are still tidied and the table verified."""
    scene = Scene([[cup()], [bowl()], [box()]], HEADS, unreachable=[HEADS[1]])
    run = clean(run_tree, scene, max_rounds=1)
    assert run.mock(in_look(VIEW_LOOK_AT)).starts == 3
    assert [i["observation"].head for i in run.mock(in_look(VIEW_DETECT)).inputs] == [tuple(HEADS[0]), tuple(HEADS[2])]
    assert ids(run, RESTORE) == ["obj1", "obj7"]
    assert run.mock(VERIFY).starts == 1
    assert run.status is Status.FAILURE  # the bowl was never seen


def test_a_tidy_table_succeeds_after_one_round_without_manipulation(run_tree):
    """Every view is looked at, the table verified from all of them at once, and nothing is moved."""
    run = clean(run_tree, Scene([[cup(at=(0.3, 0.2))], [], [plate()]], HEADS))
    assert run.status is Status.SUCCESS
    assert run.blackboard["round"] == 1
    assert run.mock(in_look("**/tidy_view/sequence/observe")).starts == 3
    (verified,) = run.mock(VERIFY).inputs
    assert [o.head for o in verified["observations"]] == [tuple(h) for h in HEADS]
    assert all(o.base == VIEWPOINT for o in verified["observations"])
    for pattern in (RESTORE, DISCARD, VACUUM, MATERIAL, SIDE_STOW, LOOK_CLOSER_DRIVE):
        assert run.mock(in_look(pattern)).starts == 0, pattern


def test_when_localisation_fails_the_robot_searches_wider(run_tree):
    """When plain localisation fails, the second localise searches 1 m and 30 degrees round the estimate."""
    run = clean(run_tree, Scene([[]], HEADS[:1]), mocks={LOCALISE: "failure"})
    assert run.status is Status.SUCCESS
    assert run.mock(SEARCH_WIDER).params == [{"search": 1.0, "yaw_search": 30.0}]
    assert run.mock(VERIFY).starts == 1
