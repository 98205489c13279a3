"""Each perception skill's contract on the lockstep robot: what it does, writes, and why it fails."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from scenes import BLACKBOARD, drive_to, failures, run, run_skills, skills, world_T_map
from skills.robots.sim import lockstep

LEARN = """
  sequence:
    - observe: {heads: [[0.0, 0.35], [0.0, 0.6], [0.35, 0.5], [-0.35, 0.5]], append: true}
    - learn_table: {table: table}
"""


# One look from the start pose, its objects detected and recognised (unsure verdicts kept).
RECOGNISE = """
  sequence:
    - observe: {heads: [[0.0, 0.45]]}
    - detect_table: {learned: table}
    - detect_objects
    - selector: [recognize_objects: {table: table}, succeed]
"""


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    """A robot that has learned the tidy table of seed 0 (closed at the end of the module)."""
    services = lockstep({"seed": 0, "state": "tidy", "knowledge": str(tmp_path_factory.mktemp("k") / "site.db")})
    outcome, _, entries = run(services, LEARN)
    assert outcome.result == "success", failures(entries)
    yield services
    services.close()


@pytest.fixture
def robot(tmp_path):
    services = lockstep({"seed": 2, "state": "tidy", "knowledge": str(tmp_path / "site.db")})
    yield services
    services.close()


def _pixel_of(frame, point_world):
    """Where a world point lands in the TOF image of a frame whose poses are in the world."""
    local = np.linalg.solve(frame.tof_pose, [*point_world, 1.0])[:3]
    k = frame.tof_intrinsics
    return k.fx * local[0] / local[2] + k.cx, k.fy * local[1] / local[2] + k.cy


def test_look_at_a_point_puts_it_in_the_middle_of_the_view(robot):
    w = world_T_map(robot)
    target_world = np.array([2.1, 0.25, 0.72])
    target_map = np.linalg.solve(w, [*target_world, 1.0])[:3]
    outcome, bb, entries = run(robot, f"""
  sequence:
    - look_at: {{point: [{target_map[0]:.4f}, {target_map[1]:.4f}, {target_map[2]:.4f}], duration: 0.8}}
    - observe
""")
    assert outcome.result == "success", failures(entries)
    frame = bb["observation"].frame
    world_frame = type("F", (), {"tof_pose": w @ frame.tof_pose, "tof_intrinsics": frame.tof_intrinsics})
    u, v = _pixel_of(world_frame, target_world)
    assert abs(u - frame.tof_intrinsics.cx) < 1.0 and abs(v - frame.tof_intrinsics.cy) < 1.0
    pan, tilt = bb["observation"].head
    assert pan > 0.1 and tilt > 0.3                    # left of straight ahead, looking down


@pytest.mark.parametrize("params, reason", [
    ("{}", "look_at needs one target (pan/tilt, point or table), got none"),
    ("{pan: 0.2, table: table}", "got pan/tilt and table"),
    ("{table: kitchen}", "table 'kitchen' was never learned: run learn_table on it first"),
    ("{point: [-3.0, 0.0, 0.7]}", "out of the head's reach"),
    ("{pan: 2.0}", "head_pan_joint 2.00 rad is outside its range"),
])
def test_look_at_says_what_is_wrong_with_its_target(robot, params, reason):
    outcome, _, entries = run(robot, f"    look_at: {params}\n")
    assert outcome.result == "failure" and reason in failures(entries)[0]


def test_look_at_a_learned_table_and_a_halted_head_stops_early(learned):
    outcome, _, entries = run(learned, "    look_at: {table: table, at: [0.3, -0.2]}\n")
    assert outcome.result == "success", failures(entries)
    start = learned.head.state().position.copy()
    outcome, _, _ = run(learned, """
    timeout:
      seconds: 0.3
      child: {look_at: {pan: 1.2, tilt: 0.0, duration: 3.0}}
""")
    assert outcome.result == "failure"
    state = learned.head.state()
    assert not state.moving.any()                      # stopped...
    assert 0.0 < abs(state.position[0] - start[0]) < 0.6   # ...well short of 1.2 rad from where it was


def test_observe_from_several_head_poses_appends_and_attaches_each_image(robot, tmp_path):
    outcome, bb, entries = run(robot, """
  sequence:
    - observe: {heads: [[0.2, 0.5]], append: true}
    - observe: {heads: [[0.0, 0.4], [-0.2, 0.5]], append: true}
""", record=tmp_path / "run")
    assert outcome.result == "success", failures(entries)
    observations = bb["observations"]
    assert [tuple(round(a, 3) for a in o.head) for o in observations] == [(0.2, 0.5), (0.0, 0.4), (-0.2, 0.5)]
    assert bb["observation"] is observations[-1]
    assert [o.image for o in observations] == ["attachments/0001-observe-observation-1.png",
                                               "attachments/0002-observe_2-observation-2.png",
                                               "attachments/0003-observe_2-observation-3.png"]
    assert all((tmp_path / "run" / o.image).read_bytes()[:4] == b"\x89PNG" for o in observations)
    assert observations[0].stamp < observations[1].stamp < observations[2].stamp


def test_a_table_seen_off_its_memorised_place_fails_detect_table_with_its_offset(learned):
    world = learned.sim.holder.world
    with learned.sim.holder.lock:
        good = world.base.odom.copy()
        world.base.odom = good + [0.12, 0.0, 0.0]        # odometry 12 cm wrong, as after a long drive
    try:
        outcome, bb, entries = run(learned, """
  sequence:
    - observe: {heads: [[0.0, 0.45]]}
    - detect_table: {learned: table}
""")
    finally:
        with learned.sim.holder.lock:
            world.base.odom = good
    assert outcome.result == "failure"
    assert "re-localise" in failures(entries)[0]
    # only what sticks out shows: the near edge moved 12 cm inwards, the far one out of view in part
    assert 0.05 < bb["table"].offset <= 0.13
    outcome, bb, _ = run(learned, "  sequence: [observe, detect_table: {learned: table}]\n")
    assert outcome.result == "success" and bb["table"].offset < 0.02


def test_the_table_just_learned_is_tidy(learned, tmp_path):
    outcome, bb, entries = run(learned, """
  sequence:
    - observe: {heads: [[0.0, 0.35], [0.0, 0.6], [0.35, 0.5], [-0.35, 0.5]]}
    - verify_tidy: {table: table}
""", record=tmp_path / "run")
    assert outcome.result == "success", failures(entries)
    assert bb["verdict"].tidy and bb["verdict"].score == 1.0


def test_perception_without_learning_says_what_to_learn(robot):
    outcome, _, entries = run(robot, """
  sequence:
    - observe
    - detect_table: {learned: table}
    - detect_objects
    - selector:
        - recognize_objects: {table: table}
        - detect_debris
        - verify_tidy: {table: table}
""")
    assert outcome.result == "failure"
    reasons = failures(entries)
    assert "no object is learned" in reasons[0] and "run learn_table" in reasons[0]
    assert "table 'table' has no learned appearance" in reasons[1]
    assert "table 'table' has no memorised layout" in reasons[2]


def test_material_of_rubbish_and_of_an_object_seen_again_from_elsewhere(learned):
    learned.sim.mess(0)
    outcome, bb, entries = run(learned, RECOGNISE)
    assert outcome.result == "success", failures(entries)
    rubbish = [o for o in bb["objects"] if not o.known]
    assert rubbish
    target = rubbish[0]
    # Look again from another head pose, then ask for the material of the object seen before.
    outcome, after, entries = run(learned, """
  sequence:
    - observe: {heads: [[0.15, 0.55]]}
    - recognize_material: {table: table, min_confidence: 0.5}
""", blackboard={"object": target})
    assert outcome.result == "success", failures(entries)
    obj = after["object"]
    assert obj.id == target.id and math.dist(obj.position, target.position) < 0.05   # found again where it stood
    assert obj.detail.meta["stamp"] == after["observation"].stamp                   # with this view's masks
    world = learned.sim.holder.world
    labels = world.ground_truth().labels(after["observation"].frame)
    ids, counts = np.unique(labels.tof[obj.detail.tof_mask], return_counts=True)
    truth = world.ground_truth().object(labels.entities[int(ids[np.argmax(counts)])].name)
    assert truth.kind == "rubbish" and obj.material == truth.material
    assert obj.burnable == truth.burnable and obj.material_confidence >= 0.5


def test_learning_with_the_operators_names(robot):
    outcome, _, entries = run(robot, """
  sequence:
    - observe: {heads: [[0.0, 0.45]], append: true}
    - learn_table: {table: table, names: [a, b]}
""")
    assert outcome.result == "failure"
    reason = failures(entries)[0]
    count = len(robot.sim.truth()["objects"])
    assert f"2 names given for {count} objects on the table" in reason and "left to right" in reason
    names = [f"thing{k}" for k in range(count)]
    outcome, bb, entries = run(robot, f"""
  sequence:
    - observe: {{heads: [[0.0, 0.45]], append: true}}
    - learn_table: {{table: table, names: [{', '.join(names)}]}}
""")
    assert outcome.result == "success", failures(entries)
    layout = robot.knowledge.db.layout("table")
    assert sorted(p.name for p in layout.placements) == names
    # left to right as the first observation shows them: increasing u in its colour image
    frame = bb["observations"][0].frame
    pose = np.asarray(layout.table_pose)
    us = []
    for n in names:
        p = next(p for p in layout.placements if p.name == n)
        local = np.linalg.solve(frame.color_pose, pose @ [p.x, p.y, 0.0, 1.0])
        us.append(frame.color_intrinsics.fx * local[0] / local[2])
    assert us == sorted(us)


def test_the_ends_seen_from_beside_a_long_dark_table_give_its_length(tmp_path):
    """Seed 9's walnut top, 1.4 m long: from its near end the TOF camera does not reach its far end."""
    services = lockstep({"seed": 9, "state": "tidy", "knowledge": str(tmp_path / "site.db")})
    try:
        outcome, bb, entries = run(services, LEARN)
        assert outcome.result == "success", failures(entries)
        short = services.knowledge.table("table")
        before = {p.name: short.pose @ [p.x, p.y, 0.0, 1.0] for p in services.knowledge.db.layout("table").placements}
        drive_to(services, (2.0, 0.95, -math.pi / 2))                    # beside the table's middle, facing it
        outcome, _, entries = run(services, """
  sequence:
    - observe: {heads: [[0.7, 0.45], [-0.7, 0.45]], observations: $extent}
    - learn_table: {table: table}
""", blackboard={"observations": bb["observations"]})
        assert outcome.result == "success", failures(entries)
        table = services.knowledge.table("table")
        truth = services.sim.truth()["tables"][0]["size"]
        assert short.size[0] < truth[0] - 0.03 and abs(table.size[0] - truth[0]) < 0.04
        assert abs(table.size[1] - truth[1]) < 0.03                     # the grazing far side does not widen it
        # the frame moved with the extent, the memorised places stay where the objects stand
        after = {p.name: table.pose @ [p.x, p.y, 0.0, 1.0] for p in services.knowledge.db.layout("table").placements}
        assert sorted(after) == sorted(before)
        assert max(np.linalg.norm((after[n] - before[n])[:2]) for n in after) < 0.01
        assert np.linalg.norm(table.pose[:2, 3] - short.pose[:2, 3]) > 0.02
    finally:
        services.close()


def test_objects_hidden_from_the_tables_end_are_learned_from_beside_it_and_verify_where_none_is_seen(tmp_path):
    """Seed 47: a red mug and a short red bottle stand behind a box in every view from the table's end.
    Seen across the table from beside it, they are learned at their places; from the end views they
    are not missing (their places are hidden too) until one of them is moved into view."""
    from hardware.sim import generate

    scene = tmp_path / "tidy.yaml"
    scene.write_text(generate.tidy(47, graspable=True).to_yaml())     # the cleaning benchmark's seed 47
    services = lockstep({"scene": str(scene), "knowledge": str(tmp_path / "site.db")})
    try:
        outcome, bb, entries = run(services, LEARN)
        assert outcome.result == "success", failures(entries)
        truth = {o["item"]: np.array(o["position"][:2])
                 for o in services.sim.truth()["objects"] if o["kind"] == "known"}

        def learned() -> dict[str, str]:
            """The truth item each memorised place is within 3 cm of (learned name -> item)."""
            table, w = services.knowledge.table("table"), world_T_map(services)
            out = {}
            for p in services.knowledge.db.layout("table").placements:
                xy = (w @ table.pose @ [p.x, p.y, 0.0, 1.0])[:2]
                item = min(truth, key=lambda i: np.linalg.norm(truth[i] - xy))
                if np.linalg.norm(truth[item] - xy) < 0.03:
                    out[p.name] = item
            return out

        assert sorted(set(truth) - set(learned().values())) == ["red_bottle_short", "red_mug"]
        start = services.sim.truth()["base_pose"]
        drive_to(services, (2.0, 0.95, -math.pi / 2))                    # beside the table's middle, facing it
        outcome, _, entries = run(services, """
  sequence:
    - observe: {heads: [[0.4, 0.45], [0.0, 0.5], [-0.4, 0.45]], observations: $across}
    - learn_table: {table: table}
""", blackboard={"observations": bb["observations"]})
        assert outcome.result == "success", failures(entries)
        names = learned()
        assert sorted(names.values()) == sorted(truth) and len(services.knowledge.db.layout("table").placements) == 7
        behind = sorted(n for n, item in names.items() if item in ("red_bottle_short", "red_mug"))

        drive_to(services, start)
        verify = """
  sequence:
    - observe: {heads: [[0.0, 0.4], [0.35, 0.5], [-0.35, 0.5]]}
    - verify_tidy: {table: table}
"""
        outcome, bb, entries = run(services, verify)
        # (a sliver of the bottle beside the box may show, unknown: only the places are checked here)
        assert sorted(bb["verdict"].hidden) == behind and bb["verdict"].missing == []
        assert bb["verdict"].out_of_place == []
        mug = next(n for n in behind if names[n] == "red_mug")
        services.sim.move("red_mug", at=(-0.25, -0.2), yaw=0.0)          # to the near end, in view
        outcome, bb, entries = run(services, verify)
        assert outcome.result == "failure"
        assert mug in bb["verdict"].out_of_place and mug not in bb["verdict"].hidden
    finally:
        services.close()


def test_learn_object_from_views_of_it_turned_by_hand(tmp_path):
    services = lockstep({"scene": "table", "knowledge": str(tmp_path / "site.db")})
    try:
        from hardware.sim.scene import Scene

        scene = Scene.load("table")
        scene.place("cereal_box", (-0.25, 0.0), 0.0)
        scene.place("cola_can", (-0.1, 0.25), 0.0)
        services.sim.load(scene)
        bb = {}
        for k, yaw in enumerate(np.linspace(0, 2 * np.pi, 4, endpoint=False)):
            services.sim.move("cereal_box", at=(-0.25, 0.0), yaw=float(yaw))
            outcome, bb, entries = run(services, "    observe: {append: true}\n",
                                       blackboard={"observations": bb["observations"]} if k else None)
            assert outcome.result == "success", failures(entries)
        observations = bb["observations"]
        outcome, _, entries = run(services, "    learn_object: {object: cereal}\n",
                                  blackboard={"observations": observations})
        assert outcome.result == "success", failures(entries)
        assert [(o.name, o.views) for o in services.knowledge.db.objects()] == [("cereal", 4)]
        outcome, _, entries = run(services, "    learn_object: {object: cereal}\n",
                                  blackboard={"observations": observations})
        assert outcome.result == "failure" and "already in" in failures(entries)[0]
    finally:
        services.close()


def test_an_object_of_another_height_is_not_the_learned_one_it_looks_like(tmp_path):
    """A tall red cup is the learned short red cup in colour, texture and roughly in shape; only its
    height tells them apart, and recognize_objects must not take it for the cup it would restore."""
    from hardware.sim.scene import Scene

    services = lockstep({"scene": "table", "knowledge": str(tmp_path / "site.db")})
    try:
        scene = Scene.load("table")
        scene.place("red_cup_short", (-0.2, 0.1), 0.0, name="cup")
        scene.place("cola_can", (-0.2, -0.15), 0.0, name="can")
        services.sim.load(scene)
        outcome, _, entries = run(services, LEARN)
        assert outcome.result == "success", failures(entries)
        heights = {r.name: r.meta["height"] for r in services.knowledge.db.objects()}
        assert sorted(round(h, 2) for h in heights.values()) == [0.08, 0.12]   # cup 8 cm, can 12 cm

        scene = Scene.load("table")
        scene.place("red_cup_tall", (-0.2, 0.1), 0.0, name="tall")
        scene.place("cola_can", (-0.2, -0.15), 0.0, name="can")
        services.sim.load(scene)
        perceive = """
  sequence:
    - observe: {heads: [[0.0, 0.45]]}
    - detect_table: {learned: table}
    - detect_objects
    - selector:
        - recognize_objects: {table: table}
        - succeed
"""

        def tall_cup_and_the_rest() -> tuple[str | None, list[str | None]]:
            outcome, bb, entries = run(services, perceive)
            assert outcome.result == "success", failures(entries)
            # the table frame's axes are the learned top's: find the tall cup by its height and width
            tall = [o for o in bb["objects"] if abs(o.size[2] - 0.12) < 0.01 and o.size[1] > 0.07]
            assert len(tall) == 1 and len(bb["objects"]) == 2
            return tall[0].label, [o.label for o in bb["objects"] if o is not tall[0]]

        cup = min(heights, key=heights.get)
        can = max(heights, key=heights.get)
        services.perception.settings.height_tolerance = 1.0          # heights ignored: fooled
        assert tall_cup_and_the_rest()[0] == cup
        services.perception.forget()                 # that sure (and wrong) sighting would be recalled
        services.perception.settings.height_tolerance = 0.015
        assert tall_cup_and_the_rest() == (None, [can])
    finally:
        services.close()


def test_an_object_cut_by_the_image_border_is_marked_and_seen_whole_when_looked_at(learned):
    """detect_objects marks what the border cuts (its footprint is the part in view); looked at
    squarely, the same object is whole and its footprint larger."""
    def detect(look):
        outcome, bb, entries = run(learned, f"""
  sequence:
    - look_at: {look}
    - observe
    - detect_table: {{learned: table}}
    - detect_objects
""")
        return bb["objects"] if outcome.result == "success" else []

    for pan in (0.3, -0.3, 0.4, -0.4, 0.5, -0.5):
        objects = detect(f"{{pan: {pan}, tilt: 0.45}}")
        cut = [o for o in objects if o.partial]
        if cut:
            break
    assert cut and any(not o.partial for o in objects)
    part = cut[0]
    again = detect(f"{{table: table, at: [{part.position[0]:.3f}, {part.position[1]:.3f}]}}")
    whole = min(again, key=lambda o: math.dist(o.position, part.position))
    assert not whole.partial and whole.size[0] * whole.size[1] > part.size[0] * part.size[1]


def test_discard_keeps_a_known_object_a_close_look_recognises_and_hands_it_back_known(learned):
    """A known object passed to discard as rubbish: the close look before the pick recognises it, the skill
    fails for good without touching it, and ``objects`` gets it back with its label and memorised place."""
    outcome, bb, entries = run(learned, RECOGNISE)
    assert outcome.result == "success", failures(entries)
    known = max((o for o in bb["objects"] if o.known and not o.partial), key=lambda o: o.confidence)
    as_rubbish = replace(known, label=None, target=None, in_place=None, confidence=0.0, material="paper",
                         burnable=True)
    objects = [as_rubbish if o.id == known.id else o for o in bb["objects"]]
    reason, after = _kept_by_discard(learned, as_rubbish, objects, bb["table"])
    assert f"looks like the known {known.label} from close up" in reason and "put back with the known" in reason
    back = next(o for o in after["objects"] if o.id == known.id)
    assert (back.label, back.target) == (known.label, known.target)
    assert math.dist(back.position, known.position) < 0.03
    assert [o.id for o in after["objects"]] == [o.id for o in objects]


def test_discard_settles_a_twin_by_a_close_look_at_it_too(learned):
    """A known object passed to discard as rubbish while another object carries its name (a distant view
    swapped them): the close look at that twin sees it as itself, so the item is the known object and the
    twin gets its own name back; nothing is thrown and nothing moves."""
    outcome, bb, entries = run(learned, RECOGNISE)
    assert outcome.result == "success", failures(entries)
    sure = sorted((o for o in bb["objects"] if o.known and not o.partial), key=lambda o: -o.confidence)
    known, other = sure[0], sure[1]
    as_rubbish = replace(known, label=None, target=None, in_place=None, confidence=0.0, material="paper",
                         burnable=True)
    twin = replace(other, label=known.label, target=known.target, in_place=False)
    objects = [{known.id: as_rubbish, other.id: twin}.get(o.id, o) for o in bb["objects"]]
    reason, after = _kept_by_discard(learned, as_rubbish, objects, bb["table"])
    assert f"more than {other.id} on the table, taken for it" in reason and f"{other.id} is {other.label}" in reason
    labels = {o.id: (o.label, o.target) for o in after["objects"]}
    assert labels[known.id] == (known.label, known.target) and labels[other.id] == (other.label, other.target)


def _kept_by_discard(services, obj, objects, table) -> tuple[str, dict]:
    """Run discard on ``obj``, which it must keep on the table: its reason and the blackboard after; and
    check that nothing moved and the hand is empty."""
    from skills.discard import Discard
    from skills.teach_bins import TeachBins

    world = services.sim.holder.world
    table_T_world = np.linalg.inv(world.table_frame(world.scene.tables[0].name))
    bins = {b.spec.accepts: [round(float(v), 2) for v in (table_T_world @ [*b.position, 0.72, 1.0])[:2]]
            for b in world.scene.bins}
    before = {o.name: o.pose.copy() for o in world.ground_truth().objects}
    outcome, after, entries = run_skills(services, BLACKBOARD + "  bin: str\n" + f"""root:
  sequence:
    - teach_bins: {{burnable: {bins['burnable']}, unburnable: {bins['unburnable']}}}
    - discard: {{weigh: false}}
""", {**skills(), "teach_bins": TeachBins, "discard": Discard},
        blackboard={"object": obj, "objects": objects, "table": table})
    assert outcome.result == "failure"
    (reason,) = failures(entries)
    truth = world.ground_truth()
    assert truth.objects and all(np.allclose(o.pose, before[o.name]) for o in truth.objects)   # nothing moved
    assert services.sim.truth()["held"] is None
    return reason, after


def restored(services, obj, objects, table) -> tuple[dict, list[str]]:
    """Run restore_object on ``obj``; it must succeed. The blackboard after, and the events."""
    from skills.restore_object import RestoreObject

    outcome, after, entries = run_skills(services, BLACKBOARD + "root:\n  restore_object\n",
                                         {**skills(), "restore_object": RestoreObject},
                                         blackboard={"object": obj, "objects": objects, "table": table})
    assert outcome.result == "success", failures(entries)
    return after, [e["message"] for e in entries if e["kind"] == "event"]


def test_restore_object_recognises_an_unsure_object_from_close_and_leaves_a_look_alike_at_its_own_place(learned):
    """A known object a distant view named, unsurely, as another known one (look-alikes swap labels): the close
    look before anything moves recognises it as itself, at its own place, so it is left there and ``object``
    and ``objects`` say what it is; carried to the other's place, it would have been put on top of that one."""
    outcome, bb, entries = run(learned, RECOGNISE)
    assert outcome.result == "success", failures(entries)
    sure = sorted((o for o in bb["objects"] if o.known and not o.partial), key=lambda o: -o.confidence)
    this, other = sure[0], sure[1]
    as_other = replace(this, label=other.label, target=other.target, target_period=other.target_period,
                       confidence=0.05, in_place=False)
    objects = [as_other if o.id == this.id else o for o in bb["objects"]]
    world = learned.sim.holder.world
    before = {o.name: o.pose.copy() for o in world.ground_truth().objects}
    after, events = restored(learned, as_other, objects, bb["table"])
    assert any(m.startswith(f"{other.label} ({this.id}) is {this.label} from close up") for m in events), events
    assert (after["object"].label, after["object"].target) == (this.label, this.target)
    assert [o for o in after["objects"] if o.id == this.id] == [after["object"]]
    truth = world.ground_truth()
    assert all(np.allclose(o.pose, before[o.name]) for o in truth.objects)         # nothing moved


def test_restore_object_carries_the_rival_that_looks_more_like_it_from_close(learned):
    """restore_object is given an object named as another known one while that one, which recognition on
    its own named so too, was taken for rubbish (the joint assignment gave the name away): the close looks
    at both say the rival is it. The rival is the object restored (here at its place already: nothing
    moves), and the one given gets its own name back from its close look."""
    outcome, bb, entries = run(learned, RECOGNISE)
    assert outcome.result == "success", failures(entries)
    sure = sorted((o for o in bb["objects"] if o.known and not o.partial), key=lambda o: -o.confidence)
    this, other = sure[0], sure[1]
    assert this.detail.meta["recognition"].name == this.label       # recognition named it on its own
    rival = replace(this, label=None, target=None, in_place=None, confidence=0.0)
    given = replace(other, label=this.label, target=this.target, target_period=this.target_period,
                    in_place=False, confidence=0.6)
    objects = [{this.id: rival, other.id: given}.get(o.id, o) for o in bb["objects"]]
    world = learned.sim.holder.world
    before = {o.name: o.pose.copy() for o in world.ground_truth().objects}
    after, events = restored(learned, given, objects, bb["table"])
    assert any(m.startswith(f"{this.label} ({other.id}) looks less like {this.label} from close up than "
                            f"{this.id}") for m in events), events
    assert (after["object"].id, after["object"].label) == (this.id, this.label)
    labels = {o.id: (o.label, o.target) for o in after["objects"]}
    assert labels[this.id] == (this.label, this.target) and labels[other.id] == (other.label, other.target)
    truth = world.ground_truth()
    assert all(np.allclose(o.pose, before[o.name]) for o in truth.objects)         # nothing moved


def test_a_look_alike_far_from_a_known_object_seen_at_its_place_is_not_that_object(tmp_path):
    """A red jar looks like the learned red cup (colour, texture, height within 1 cm). Seen while the
    cup's place is out of view, it was the cup, and restore_object carried it onto the cup. With the
    cup seen at its place earlier in the run, the jar is rubbish; a new run, or a view of the place
    bare (the cup moved by someone), frees the name again."""
    from hardware.sim.scene import Scene

    cup, jar = (-0.3, 0.25), (0.35, -0.2)

    def scene(*placed):
        s = Scene.load("table")
        for item, at, name in placed:
            s.place(item, at, 0.0, name=name)
        return s

    def look(at) -> list:
        """The head aimed at table point ``at``, one capture, its objects recognised: the perception
        service called as the skills call it, within one run (a new run forgets what was seen)."""
        p = services.perception
        pan, tilt, _ = p.aim((services.knowledge.table("table").pose @ [at[0], at[1], 0.0, 1.0])[:3])
        p.look(pan, tilt).wait(5.0)
        observation = p.capture()
        objects = p.detect_objects(observation, p.detect_table(observation, "table"))
        return p.recognize(observation, objects, "table")

    def near(objects, at):
        found = [o for o in objects if math.dist(o.position, at) < 0.05]
        assert len(found) == 1, [(o.id, o.position, o.label) for o in objects]
        return found[0]

    services = lockstep({"scene": "table", "knowledge": str(tmp_path / "site.db")})
    try:
        services.sim.load(scene(("red_cup_short", cup, "cup"), ("cola_can", (0.0, -0.3), "can")))
        outcome, _, entries = run(services, LEARN)
        assert outcome.result == "success", failures(entries)
        services.sim.load(scene(("red_cup_short", cup, "cup"), ("red_jar", jar, "jar"),
                                ("cola_can", (0.0, -0.3), "can")))
        at_place = near(look(cup), cup)
        assert at_place.label is not None and at_place.in_place
        seen = look(jar)
        assert all(math.dist(o.position, cup) > 0.3 for o in seen)          # the cup's place out of view
        assert near(seen, jar).label is None and near(seen, jar).confidence > 0.5

        # a new run forgets that sighting (between runs the table may have been messed up); without
        # it the jar is taken for the cup
        outcome, _, entries = run(services, "  observe\n")
        assert outcome.result == "success", failures(entries)
        assert near(look(jar), jar).label == at_place.label

        services.perception.forget()
        moved = (0.15, 0.2)
        services.sim.load(scene(("red_cup_short", cup, "cup")))
        assert near(look(cup), cup).label == at_place.label
        services.sim.load(scene(("red_cup_short", moved, "cup"), ("cola_can", (0.0, -0.3), "can")))
        assert not [o for o in look(cup) if math.dist(o.position, cup) < 0.1]   # its place bare now
        assert near(look(moved), moved).label == at_place.label
    finally:
        services.close()


def test_restore_object_confirmed_from_close_is_remembered_at_its_place(learned):
    """A known object out of place, named unsurely (0.05) by a distant view: the close look before the grasp
    names it as itself, surely; it takes that look's confidence, goes back to its place, and perception
    remembers it there (with the unsure name it left no memory, and a later view that took it for
    rubbish at its own place would have had it thrown away)."""
    from skills.services.manipulation import free_spots

    outcome, bb, entries = run(learned, RECOGNISE)
    assert outcome.result == "success", failures(entries)
    this = max((o for o in bb["objects"] if o.known and not o.partial and min(o.size[:2]) < 0.07),
               key=lambda o: o.confidence)                    # narrow enough for the gripper
    world = learned.sim.holder.world
    truth = min((o for o in world.ground_truth().objects if o.table_pose is not None),
                key=lambda o: math.dist(o.table_pose[:2], this.position))
    spot = next(s for s in free_spots(bb["table"], bb["objects"], this, this.position, count=40)
                if math.dist(s[:2], this.target[:2]) > 0.08)
    learned.sim.move(truth.name, at=spot[:2], yaw=float(truth.table_pose[2]), table="table")
    unsure = replace(this, position=spot[:2], confidence=0.05, in_place=False)
    objects = [unsure if o.id == this.id else o for o in bb["objects"]]
    learned.perception._placed.clear()
    after, events = restored(learned, unsure, objects, bb["table"])
    assert any(m.startswith(f"{this.label} ({this.id}) is {this.label} from close up too") for m in events), events
    assert after["object"].label == this.label and after["object"].confidence >= 0.3
    x, y, _ = next(o for o in world.ground_truth().objects if o.name == truth.name).table_pose
    assert math.dist((x, y), this.target[:2]) < 0.03
    assert (bb["table"].name, this.label) in learned.perception._placed
