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
