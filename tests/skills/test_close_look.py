"""Which of two look-alikes is the known object (``skills.services.twins``: discard and restore_object ask)."""

from dataclasses import replace
from types import SimpleNamespace

from skills.services.twins import contender_of, settle_twin, twin_of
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


def _look(label, likelihood, confidence=0.6):
    return replace(RUBBISH, label=label, likelihood=likelihood, confidence=confidence)


def test_two_close_looks_settle_which_of_two_look_alikes_is_the_known_object():
    mine = _look("grey_can", 0.40)
    assert settle_twin(mine, _look("grey_can", 0.70), 0.25, 0.2) == "twin"      # the twin is the can: throw
    assert settle_twin(mine, _look("grey_can", 0.10), 0.25, 0.2) == "this"      # this is the can
    assert settle_twin(mine, _look("grey_can", 0.55), 0.25, 0.2) == "undecided"  # too close: throw nothing
    assert settle_twin(mine, _look("red_cup", 0.8), 0.25, 0.2) == "this"        # the twin is another object
    assert settle_twin(mine, _look(None, 0.0, confidence=0.9), 0.25, 0.2) == "this"   # ... or rubbish
    assert settle_twin(mine, _look(None, 0.0, confidence=0.05), 0.25, 0.2) == "undecided"


def test_a_twin_not_found_or_cut_by_the_border_from_close_settles_nothing():
    mine = _look("grey_can", 0.40)
    assert settle_twin(mine, None, 0.25, 0.2) == "undecided"
    cut = replace(_look("grey_can", 0.05), detail=SimpleNamespace(meta={"partial": True}))
    assert settle_twin(mine, cut, 0.25, 0.2) == "undecided"


def test_the_rival_for_a_name_is_an_object_taken_for_rubbish_that_recognition_alone_named_so():
    def recognised(id_, label, named, verdict):
        meta = {"recognition": SimpleNamespace(name=named, verdict=verdict)}
        return replace(RUBBISH, id=id_, label=label, detail=SimpleNamespace(meta=meta))

    given = recognised("obj1", "grey_can", "grey_can", 0.5)
    others = [recognised("obj2", None, "grey_can", 0.4), recognised("obj3", None, "grey_can", 0.7),
              recognised("obj4", None, "red_cup", 0.9), recognised("obj5", "red_cup", "grey_can", 0.8)]
    assert contender_of(given, [given, *others]).id == "obj3"          # the surer of the two unnamed ones
    assert contender_of(given, [given, others[2], others[3]]) is None   # named otherwise, or carrying a name
