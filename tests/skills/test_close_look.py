"""discard's reading of the close look it takes before a throw (``skills.discard.twin_of``)."""

from dataclasses import replace

from skills.discard import twin_of
from skills.types import SceneObject

RUBBISH = SceneObject("obj3", (0.2, -0.1), 0.0, (0.07, 0.07, 0.1), "cylinder")
SEEN = replace(RUBBISH, label="grey_can", confidence=0.6, target=(-0.3, 0.1, 0.0), in_place=False)


def _other(label, in_place, confidence=0.8):
    return SceneObject("obj5", (-0.3, 0.1), 0.0, (0.07, 0.07, 0.1), "cylinder", label=label, confidence=confidence,
                       target=(-0.3, 0.1, 0.0), in_place=in_place)


def test_a_known_label_no_other_object_carries_makes_it_that_known_object():
    assert twin_of(SEEN, RUBBISH, [RUBBISH, _other("red_cup", True)]) is None


def test_a_label_another_object_carries_leaves_both_in_doubt_wherever_that_one_stands():
    for in_place, confidence in ((True, 0.8), (True, 0.3), (False, 0.8)):
        twin = _other("grey_can", in_place, confidence)
        assert twin_of(SEEN, RUBBISH, [RUBBISH, twin]) == twin
