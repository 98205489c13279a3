"""vacuum_regions never keeps what it set aside in the gripper: a put-back that fails sets it down
where it was set aside, or fails for good saying it still holds it."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import skills.services.manipulation as manipulation
import skills.vacuum_regions as vr
from skills.services.motion import MotionError
from skills.types import SceneObject, TableEstimate

BOX = SceneObject("obj2", (-0.16, 0.13), 0.5, (0.09, 0.05, 0.035), "box", label="soap_box", confidence=0.9,
                  target=(-0.15, 0.15, -2.1), in_place=True)
ASIDE = (0.30, -0.20, 0.5)


@pytest.fixture
def skill(monkeypatch):
    """The skill's put-back with the motion calls recorded: a put at the object's own place fails (a
    neighbour in the way), others as ``allowed`` says."""
    calls = {"put": []}

    def put(m, nav, gripper, held, target, table, objects, token, **kw):
        calls["put"].append(tuple(round(v, 3) for v in target))
        if not calls["allowed"](target):
            raise MotionError(f"no way to put {held.object.id} at ({target[0]:+.2f}, {target[1]:+.2f})")
        return tuple(target)

    monkeypatch.setattr(vr, "put", put)
    monkeypatch.setattr(manipulation, "put", put)          # under set_down's put_first
    s = vr.VacuumRegions.__new__(vr.VacuumRegions)
    s.table = TableEstimate("table", np.eye(4), (1.2, 0.8), 0.72, 0.0)
    s.events = []
    s.event = lambda message, **data: s.events.append(message)
    s.service = lambda name: SimpleNamespace()
    return s, calls


def test_a_put_back_that_fails_sets_it_down_where_it_was_set_aside(skill):
    s, calls = skill
    calls["allowed"] = lambda target: tuple(target[:2]) != BOX.position
    s._put_back(None, SimpleNamespace(object=BOX), BOX, ASIDE, [BOX], SimpleNamespace(id="debris1"), None, {})
    assert calls["put"] == [(-0.16, 0.13, 0.5), ASIDE]
    assert any("could not be put back" in e and "+0.30, -0.20" in e for e in s.events)


def test_a_put_back_that_fails_everywhere_fails_for_good_saying_it_still_holds_it(skill):
    s, calls = skill
    calls["allowed"] = lambda target: False
    with pytest.raises(MotionError, match="still holding soap_box") as error:
        s._put_back(None, SimpleNamespace(object=BOX), BOX, ASIDE, [BOX], SimpleNamespace(id="debris1"), None, {})
    assert error.value.final and len(calls["put"]) > 2        # its place, where it was set aside, free spots


@pytest.fixture
def clearing(monkeypatch):
    """The skill's clearing of a spill with the motion calls replaced: each pass fails while an object
    ``blocking`` names is still where it stood, and what is set aside and put back is recorded."""
    calls = {"aside": [], "back": [], "passes": 0}
    objects = [SceneObject(f"obj{k}", (0.1 * k, 0.1), 0.0, (0.06, 0.06, 0.12), "cylinder") for k in (1, 2, 3)]
    monkeypatch.setattr(vr, "free_spots", lambda *a, **kw: [(0.4, -0.3, 0.0)])
    monkeypatch.setattr(vr, "fetch", lambda m, nav, perception, gripper, obj, *a, **kw: SimpleNamespace(object=obj))
    monkeypatch.setattr(vr, "retreat", lambda *a, **kw: None)
    monkeypatch.setattr(vr, "Reach", lambda *a, **kw: None)
    s = vr.VacuumRegions.__new__(vr.VacuumRegions)
    s.table, s.objects, s.events = TableEstimate("table", np.eye(4), (1.2, 0.8), 0.72, 0.0), objects, []
    s.event = lambda message, **data: s.events.append(message)
    s.service = lambda name: SimpleNamespace()
    s._set_down = lambda m, held, spots, objs, token, common: calls["aside"].append(held.object.id) or spots[0]
    s._put_back = lambda m, held, obj, spot, objs, region, token, common: calls["back"].append(obj.id)

    def vacuum_pass(m, vac, reach, region, token):
        calls["passes"] += 1
        named = [i for i in calls["blocking"] if i not in calls["aside"]]
        if named:
            raise MotionError("the line collides: " + ", ".join(f"wrist_roll_link touches obj:{i}" for i in named[:1]))
        return 0.3

    s._pass = vacuum_pass
    return s, calls, SimpleNamespace(placed={}, set_scene=lambda *a: None)


def test_a_spill_among_objects_has_the_next_in_the_way_set_aside_too(clearing):
    """Only the first object in the way shows until it is gone: the next one goes too, within move_aside."""
    s, calls, m = clearing
    s.params = vr.VacuumRegions.Params(move_aside=2)
    calls["blocking"] = ["obj1", "obj3"]
    length = s._cleared(m, None, SimpleNamespace(id="debris1", box=(0.0, 0.0, 0.05, 0.05)), s.objects[:1], None)
    assert length == 0.3 and calls["passes"] == 2
    assert calls["aside"] == ["obj1", "obj3"] and calls["back"] == ["obj3", "obj1"]     # back in reverse order
    assert any("obj3 in the way too" in e for e in s.events)


def test_a_spill_that_needs_more_objects_moved_than_allowed_fails_with_them_all_back(clearing):
    s, calls, m = clearing
    s.params = vr.VacuumRegions.Params(move_aside=1)
    calls["blocking"] = ["obj1", "obj3"]
    with pytest.raises(MotionError, match="obj:obj3"):
        s._cleared(m, None, SimpleNamespace(id="debris1", box=(0.0, 0.0, 0.05, 0.05)), s.objects[:1], None)
    assert calls["aside"] == ["obj1"] and calls["back"] == ["obj1"]


def test_an_object_is_set_aside_with_its_whole_footprint_a_hands_width_from_the_pass():
    """Spots to set aside on keep the object's footprint circle ``ASIDE`` beyond the pass (the region's box
    grown by its pad), nearest first: by the centre alone, a box stood in the fingers' way."""
    from skills.types import DebrisRegion

    table = TableEstimate("table", np.eye(4), (1.2, 0.8), 0.72, 0.0)
    region = DebrisRegion("sugar", (-0.05, -0.05, 0.05, 0.05), 0.01)
    spots = vr.aside_spots(table, [BOX], BOX, region, pad=0.015, count=5)
    assert len(spots) == 5
    gaps = [np.hypot(max(abs(x) - 0.05, 0.0), max(abs(y) - 0.05, 0.0)) for x, y, _ in spots]
    assert min(gaps) >= 0.015 + vr.ASIDE + BOX.reach
    near = [np.hypot(x - BOX.position[0], y - BOX.position[1]) for x, y, _ in spots]
    assert near == sorted(near)
