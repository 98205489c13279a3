"""The cleaning grade: what counts as clean (the benchmark's and the end-to-end tests' answer key)."""

from __future__ import annotations

import copy
import math

from hardware.sim import generate
from hardware.sim.grade import grade
from hardware.sim.stage import truth_dict
from hardware.sim.world import World


def truths(seed: int = 3):
    tidy = generate.tidy(seed, graspable=True)
    return truth_dict(World(tidy)), truth_dict(World(generate.mess(tidy, seed, graspable=True)))


def test_the_tidy_table_passes_and_its_mess_fails_every_criterion():
    tidy, mess = truths()
    assert grade(tidy, tidy).success and grade(tidy, tidy).problems == []
    n = len(tidy["objects"])
    assert grade(tidy, tidy).known_count == (n, n) and grade(tidy, tidy).rubbish_count == (0, 0)
    g = grade(tidy, mess)
    assert not (g.known or g.rubbish or g.debris) and g.debris_removed == 0.0
    moved = sum(1 for o in mess["objects"] for t in tidy["objects"]
                if o["name"] == t["name"] and o["position"] != t["position"])
    rubbish = sum(o["kind"] == "rubbish" for o in mess["objects"])
    assert g.known_count == (n - moved, n) and g.rubbish_count == (0, rubbish)
    assert any("not in the burnable bin" in p for p in g.problems)


def test_tolerances_and_symmetry_decide_a_known_object():
    tidy, _ = truths(seed=2)                                # holds blue_block, a 6 cm cube
    now = copy.deepcopy(tidy)
    target = next(o for o in now["objects"] if o["item"] != "blue_block")
    target["position"][0] += 0.025                          # 2.5 cm off: within 3 cm
    assert grade(tidy, now).known
    target["position"][0] += 0.01                           # 3.5 cm off
    g = grade(tidy, now)
    assert not g.known and g.problems == [f"{target['name']}: 3.5 cm, 0 deg from its place"]
    target["position"][0] -= 0.035
    cube = next(o for o in now["objects"] if o["item"] == "blue_block")
    cube["table_pose"][2] += math.pi / 2                    # a cube a quarter turn round looks the same
    assert grade(tidy, now).known
    cube["table_pose"][2] += math.radians(20)
    assert grade(tidy, now).problems == [f"{cube['name']}: 0.0 cm, 20 deg from its place"]


def test_rubbish_must_be_in_the_bin_of_its_material_and_debris_mostly_gone():
    tidy, mess = truths()
    now = copy.deepcopy(mess)
    for o in now["objects"]:
        if o["kind"] == "known":
            o.update(next(t for t in tidy["objects"] if t["name"] == o["name"]))
        else:
            o.update(table=None, table_pose=None, bin="burnable_bin" if o["burnable"] else "unburnable_bin")
    now["debris_remaining"] = 0.04
    assert grade(tidy, now).success
    wrong = next(o for o in now["objects"] if o["kind"] == "rubbish")
    wrong["bin"] = "unburnable_bin" if wrong["burnable"] else "burnable_bin"
    g = grade(tidy, now)
    assert g.known and not g.rubbish and g.debris and "bin, not the" in g.problems[0]
    now["debris_remaining"] = 0.06
    assert not grade(tidy, now).debris
    spill, *gone = now["debris"]
    spill["area"] = spill["initial_area"] / 4                # a quarter of one spill left, the others gone
    for d in gone:
        d["area"] = 0.0
    assert grade(tidy, now).problems[-1] == f"debris: 94 % removed (at least 95 % wanted); left: {spill['kind']} 25 %"
