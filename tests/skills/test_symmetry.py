"""Which turns leave a known object looking the same, and what that does to 'in place'."""

import math

from perception.tidy import Placement
from skills.restore_object import in_place
from skills.services.perception import _period
from skills.types import TURN, SceneObject

TOLERANCE = math.radians(10)


def _seen(yaw, period=None, shape="cylinder", size=(0.11, 0.08, 0.1)):
    return SceneObject("obj1", (0.1, 0.2), yaw, size, shape, label="mug", target=(0.1, 0.2, 0.0),
                       yaw_period=period)


def test_a_mug_turned_round_is_out_of_place_only_when_its_handle_says_so():
    assert not in_place(_seen(math.pi, TURN), 0.03, TOLERANCE)          # handle seen: half a turn off
    assert in_place(_seen(0.05, TURN), 0.03, TOLERANCE)
    assert in_place(_seen(math.pi, 0.0), 0.03, TOLERANCE)               # no handle seen: its yaw is noise
    assert in_place(_seen(math.pi, math.pi, "box"), 0.03, TOLERANCE)    # a box half a turn round is the same


def test_the_shape_gives_the_symmetry_when_perception_does_not():
    assert _seen(0.0, shape="box", size=(0.07, 0.07, 0.2)).symmetry == math.pi / 2
    assert _seen(0.0, shape="box").symmetry == math.pi
    assert _seen(0.0, size=(0.07, 0.07, 0.1)).symmetry == 0.0
    assert _seen(0.0).symmetry == TURN


def test_a_mug_s_yaw_is_compared_only_when_its_handle_shows_now_and_did_at_learning():
    mug, box = Placement("mug", 0.1, 0.2, 0.0, TURN), Placement("box", 0.1, 0.2, 0.0, math.pi)
    assert _period(mug, _seen(0.0, TURN)) == TURN
    assert _period(mug, _seen(0.0, math.pi, "box")) == 0.0      # a view without the handle sees a box
    assert _period(mug, _seen(0.0, 0.0)) == 0.0
    assert _period(box, _seen(0.0, math.pi, "box")) == math.pi
    assert _period(box, _seen(0.0, TURN)) == 0.0                 # learned a box, looks like a mug: do not judge
    assert _period(box, _seen(0.0, 0.0)) == 0.0


def test_a_known_object_carries_the_symmetry_its_memorised_yaw_was_learned_with():
    """recognition's placing gives each known object its target and the turn that target's yaw is known
    modulo: a whole one for a mug whose handle showed at learning, whatever the view shows now."""
    from types import SimpleNamespace

    from perception.tidy import Layout
    from skills.services.perception import Perception, Settings

    layout = Layout([Placement("mug", 0.1, 0.2, 1.0, TURN), Placement("box", -0.2, 0.0, 0.3, math.pi)])
    seen = [_seen(0.0, 0.0), SceneObject("obj2", (0.3, 0.1), 0.3, (0.1, 0.05, 0.1), "box", label="box")]
    mug, box = Perception.place(SimpleNamespace(settings=Settings()), seen, layout)
    assert (mug.target, mug.target_period) == ((0.1, 0.2, 1.0), TURN)
    assert (box.target, box.target_period, box.in_place) == ((-0.2, 0.0, 0.3), math.pi, False)
