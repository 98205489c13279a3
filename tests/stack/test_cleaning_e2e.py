"""The product's main job end to end: learn_table on a tidy table, then clean_table on a mess of it.

The shipped trees run on the simulated robot (every skill, perception,
planning, the world); the world's truth afterwards is the answer key
(``hardware.sim.grade``): known objects back within 3 cm / 15 deg, rubbish
in the bin of its material, the debris vacuumed. The default run uses the
lockstep robot (virtual time) on rubbish alone; the whole job on a small
mess, and on the whole stack (Zenoh, hardware node, emulated servos) with
a generated mess, are slow and expected to fail today (xfail: the
benchmark's figures and failure reasons are in docs/benchmarks.md).
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import trees
from executive.loader import Loader
from executive.record import RunRecord
from executive.runner import Runner
from hardware.sim import generate
from hardware.sim.grade import grade
from hardware.sim.stage import current_scene

sys.path[:0] = [str(Path(__file__).resolve().parents[1] / "skills" / sub) for sub in ("motion", "")]
import motion_stage  # noqa: E402  (the motion skills' staging: a blackboard for one object)


def run(services, name: str, record=None, **params):
    """A shipped tree on ``services``: (outcome, failure messages)."""
    failures = []
    tree = Loader().load(trees.path(name), {k: str(v) for k, v in params.items()})
    clock = getattr(services.clock, "runner_clock", None)
    outcome = Runner(tree, services=services, clock=clock() if clock else None,
                     record=RunRecord(record) if record else None,
                     observers=[lambda _r, batch: failures.extend(
                         f"{e['node']}: {e['message']}" for e in batch if e["kind"] in ("failure", "error"))]).run()
    return outcome, failures


def free_spots(scene, count: int, clearance: float = 0.2) -> list[tuple[float, float]]:
    """Table-frame spots on the near half of the table, ``clearance`` from every object and each other."""
    table = scene.tables[0]
    hx, hy = table.spec.size[0] / 2, table.spec.size[1] / 2
    taken = [o.pose[:2] for o in scene.objects if o.table == table.name]
    spots = []
    for x in np.arange(-hx + 0.15, 0.05, 0.05):
        for y in np.arange(-hy + 0.15, hy - 0.14, 0.05):
            if all(math.dist((x, y), t) > clearance for t in taken + spots):
                spots.append((round(float(x), 3), round(float(y), 3)))
                if len(spots) == count:
                    return spots
    raise AssertionError(f"no {count} free spots on {table.name}")


def make_mess(services, *, move: bool, rubbish=("paper_cup", "crushed_can"), spill: str | None = "sugar") -> dict:
    """Rubbish added (a paper cup: burnable, a crushed can: not), optionally a known object moved and sugar spilt."""
    scene = current_scene(services.sim.holder.world)
    table = scene.tables[0].name
    moved = scene.objects[0].name
    spots = free_spots(scene, len(rubbish) + 2)
    for k, item in enumerate(rubbish):
        scene.place(item, spots[k], yaw=0.4 - 1.2 * k, on=table)
    if spill:
        scene.spill(spill, spots[-2], radius=0.035, seed=11, on=table)
    truth = services.sim.load(scene)
    return services.sim.move(moved, at=spots[-1], yaw=1.0, table=table) if move else truth


@pytest.fixture
def lockstep_robot(tmp_path):
    from skills.robots.sim import lockstep

    scene = tmp_path / "tidy.yaml"
    scene.write_text(generate.tidy(2, n_objects=3, graspable=True).to_yaml())
    services = lockstep({"scene": str(scene), "knowledge": str(tmp_path / "site.db")})
    yield services
    services.close()


def test_rubbish_goes_into_the_bin_of_its_material_and_the_known_objects_stay(lockstep_robot, tmp_path):
    """Learn, then clean a table with a crushed can added: it ends in the unburnable bin, nothing else moves;
    and a known object handed to discard as rubbish stays on the table."""
    robot = lockstep_robot
    tidy = robot.sim.truth()
    learned, failures = run(robot, "learn_table", tmp_path / "learn")
    assert learned.result == "success", failures
    messy = make_mess(robot, move=False, rubbish=("crushed_can",), spill=None)
    assert not grade(tidy, messy).rubbish                 # the mess is one the grader sees
    run(robot, "clean_table", tmp_path / "clean", max_rounds=1)
    now = robot.sim.truth()
    g = grade(tidy, now)
    assert g.rubbish and g.known, g.problems
    assert {o["name"]: o["bin"] for o in now["objects"]}["crushed_can"] == "unburnable_bin"
    assert (tmp_path / "clean" / "events.jsonl").is_file()

    # A known object that a distant view took for rubbish is not thrown away: discard looks first.
    known = next(o for o in tidy["objects"] if o["kind"] == "known")
    bb = motion_stage.work_on(robot, known["name"])
    bb["object"] = dataclasses.replace(bb["object"], label=None, material="paper", burnable=True)
    outcome, _, entries = motion_stage.run(robot, "  discard\n", blackboard=bb)
    assert outcome.result == "failure" and "from close up" in motion_stage.failures(entries)[-1]
    assert grade(tidy, robot.sim.truth()).known                 # still at its place



def test_the_sweep_from_the_long_sides_vacuums_a_spill_behind_an_object_and_moves_nothing(lockstep_robot, tmp_path):
    """Coffee grains spilt 15 cm beyond the tall red cup, as seen from the end of the table the views
    look from: sweep_debris, looking from beside the table, finds and takes them up, and every object
    stays where it stood (it sets none aside)."""
    robot = lockstep_robot
    learned, failures = run(robot, "learn_table", tmp_path / "learn")
    assert learned.result == "success", failures
    scene = current_scene(robot.sim.holder.world)
    cup = next(o for o in scene.objects if o.item == "red_cup_tall")
    scene.spill("coffee_grains", (cup.pose[0] + 0.15, cup.pose[1] - 0.03), radius=0.03, seed=3, on=cup.table)
    before = robot.sim.load(scene)
    swept, failures = run(robot, "sweep_debris", tmp_path / "sweep")
    assert swept.result == "success", failures
    now = robot.sim.truth()
    assert now["debris_remaining"] < 0.05, now["debris"]
    where = {o["name"]: o["position"] for o in before["objects"]}
    assert all(math.dist(o["position"], where[o["name"]]) < 0.002 for o in now["objects"])


@pytest.mark.slow
@pytest.mark.xfail(reason="known gaps (issue 7 notes): long boxes are missed by the grasp, a spill on a "
                          "light table top goes unseen", strict=False)
def test_a_learned_table_is_cleaned_back_to_its_tidy_state(lockstep_robot, tmp_path):
    """The whole job on a small mess: a known object moved, rubbish of both bins, sugar spilt."""
    robot = lockstep_robot
    tidy = robot.sim.truth()
    learned, failures = run(robot, "learn_table", tmp_path / "learn")
    assert learned.result == "success", failures
    messy = make_mess(robot, move=True)
    assert not grade(tidy, messy).success
    cleaned, failures = run(robot, "clean_table", tmp_path / "clean", max_rounds=2)
    g = grade(tidy, robot.sim.truth())
    assert g.success, (g.problems, failures[-5:])
    assert cleaned.result == "success", failures[-5:]     # and the robot saw it tidy itself


@pytest.mark.slow
@pytest.mark.xfail(reason="known gaps (issue 7 notes): see benchmarks/cleaning.py's failure reasons", strict=False)
def test_a_generated_mess_is_cleaned_on_the_whole_stack(tmp_path):
    """The full stack in real time: Zenoh, hardware node, emulated servos, ``sim serve``."""
    from skills.robots.sim import full_stack

    seed = 4
    scene = tmp_path / "tidy.yaml"
    scene.write_text(generate.tidy(seed, graspable=True).to_yaml())
    robot = full_stack({"scene": str(scene), "knowledge": str(tmp_path / "site.db")})
    try:
        tidy = robot.sim.truth()
        learned, failures = run(robot, "learn_table")
        assert learned.result == "success", failures
        robot.sim.mess(seed, graspable=True)
        cleaned, failures = run(robot, "clean_table", tmp_path / "clean")
        g = grade(tidy, robot.sim.truth())
        assert g.success, (g.problems, failures[-5:])
    finally:
        robot.close()
