"""combine_verdicts: a second look's verdict replaces the first's only where surer, each label once."""

from __future__ import annotations

from dataclasses import replace

from skills.combine_verdicts import combine
from skills.types import SceneObject


def obj(id_, xy, label=None, confidence=0.0, target=None):
    return SceneObject(id_, xy, 0.0, (0.07, 0.07, 0.1), "cylinder", label=label, confidence=confidence,
                       target=target, in_place=None if target is None else False)


def test_the_surer_verdict_on_the_same_object_is_taken_with_the_first_looks_geometry():
    first = [obj("obj1", (0.10, 0.20)), obj("obj2", (-0.30, 0.10), "plate", 0.5, (-0.3, 0.1, 0.0))]
    closer = [obj("obj7", (0.12, 0.22), "can", 0.6, (0.3, 0.2, 0.0)), obj("obj8", (-0.31, 0.10), None, 0.05)]
    can, plate = combine(first, closer, 0.05)
    assert (can.id, can.position, can.label, can.confidence, can.target) == ("obj1", (0.10, 0.20), "can", 0.6,
                                                                             (0.3, 0.2, 0.0))
    assert plate == first[1]                                   # the closer look was less sure of it
    # too far apart to be the same object: nothing taken; standing apart, it is another object, added
    apart = combine(first, [replace(closer[0], position=(0.20, 0.20))], 0.05)
    assert apart[:2] == first and (apart[2].id, apart[2].position, apart[2].label) == ("obj3", (0.20, 0.20), "can")


def test_a_label_taken_twice_stays_with_the_surer_object():
    first = [obj("obj1", (0.10, 0.20), "can", 0.2, (0.3, 0.2, 0.0)), obj("obj2", (-0.30, 0.10), None, 0.1)]
    closer = [obj("obj5", (-0.30, 0.11), "can", 0.7, (0.3, 0.2, 0.0))]
    one, two = combine(first, closer, 0.05)
    assert two.label == "can" and two.confidence == 0.7
    assert one.label is None and one.confidence == 0.0 and one.target is None


def test_names_two_looks_swap_follow_the_surer_look():
    # the first look names the jar "cup" and the cup "jar", both unsure; the closer look is sure of the
    # cup only: the jar takes the closer look's name for it, however unsure
    first = [obj("obj1", (0.10, 0.20), "cup", 0.0, (0.5, 0.0, 0.0)), obj("obj2", (-0.30, 0.10), "jar", 0.0, (0.1, 0.1, 0.0))]
    closer = [obj("obj3", (0.11, 0.20), "jar", 0.0, (0.1, 0.1, 0.0)), obj("obj4", (-0.30, 0.11), "cup", 0.45, (0.5, 0.0, 0.0))]
    jar, cup = combine(first, closer, 0.05)
    assert (cup.label, cup.confidence) == ("cup", 0.45)
    assert (jar.label, jar.target) == ("jar", (0.1, 0.1, 0.0))


def test_an_object_whose_name_a_surer_one_took_takes_the_name_that_one_gave_up():
    # seed 10: the first look named the jar "flask" and the flask "jar", both unsure; the closer look
    # is sure of the flask and takes the jar for rubbish: the jar stays known, as "jar", still unsure
    first = [obj("obj1", (0.10, 0.20), "flask", 0.0, (0.5, 0.0, 0.0)), obj("obj2", (-0.30, 0.10), "jar", 0.0, (0.1, 0.1, 0.0))]
    closer = [obj("obj3", (0.11, 0.20), None, 0.0), obj("obj4", (-0.30, 0.11), "flask", 0.5, (0.5, 0.0, 0.0))]
    jar, flask = combine(first, closer, 0.05)
    assert (flask.label, flask.confidence) == ("flask", 0.5)
    assert (jar.label, jar.confidence, jar.target) == ("jar", 0.0, (0.1, 0.1, 0.0))


def test_rubbish_replaces_a_known_name_only_when_surer_by_the_margin():
    # seed 25: a black jar, 0.37 sure in the first look, taken for rubbish 0.43 sure by the other: kept
    first = [obj("obj1", (0.10, 0.20), "jar", 0.37, (0.1, 0.2, 0.0))]
    jar, = combine(first, [obj("obj5", (0.11, 0.20), None, 0.43)], 0.05, rubbish_margin=0.2)
    assert (jar.label, jar.confidence, jar.target) == ("jar", 0.37, (0.1, 0.2, 0.0))
    gone, = combine(first, [obj("obj5", (0.11, 0.20), None, 0.6)], 0.05, rubbish_margin=0.2)
    assert gone.label is None and gone.confidence == 0.6
    # another known name needs no margin, nor does a name for what the first look took for rubbish
    can, = combine(first, [obj("obj5", (0.11, 0.20), "can", 0.43, (0.3, 0.2, 0.0))], 0.05, rubbish_margin=0.2)
    assert can.label == "can"
    named, = combine([obj("obj1", (0.10, 0.20), None, 0.37)], [obj("obj5", (0.11, 0.20), "jar", 0.43)], 0.05,
                     rubbish_margin=0.2)
    assert named.label == "jar"


def test_objects_only_the_other_look_shows_are_added_numbered_on_after_the_first_looks():
    # seed 40: the first look saw part of the table; the closer one a wool ball beyond it too
    first = [obj("obj1", (0.10, 0.20), "can", 0.9, (0.1, 0.2, 0.0)), obj("obj2", (-0.30, 0.10), None, 0.0)]
    closer = [obj("obj1", (0.11, 0.20), "can", 0.95, (0.1, 0.2, 0.0)),
              obj("obj2", (0.40, -0.20), None, 1.0),                       # only here: added
              obj("obj3", (-0.25, 0.10), None, 0.5),                       # beside obj2's footprint: the same one
              obj("obj4", (0.40, 0.30), "can", 0.4, (0.1, 0.2, 0.0)),      # the first look's can elsewhere: not added
              obj("obj5", (-0.40, -0.30), "jar", 0.6, (0.2, 0.1, 0.0))]    # a known one only here: added
    out = combine(first, closer, 0.05)
    assert [o.id for o in out] == ["obj1", "obj2", "obj3", "obj4"]
    assert [(o.position, o.label) for o in out[2:]] == [((0.40, -0.20), None), ((-0.40, -0.30), "jar")]
    assert out[3].target == (0.2, 0.1, 0.0) and out[3].confidence == 0.6
    assert len({o.label for o in out if o.label}) == sum(o.known for o in out)     # each label once


def test_an_object_the_first_look_merged_with_another_is_added_when_the_other_look_shows_them_apart():
    """Seed 4: from the table's end a white cup 9 cm in front of a can made one footprint, centred at the
    can's top; the closer look shows the cup and the can apart. The cup is added; a part the closer look
    shows touching the first look's object (a piece of it) is not, nor one beside an object it has no
    match for."""
    merged = replace(obj("obj1", (-0.084, -0.171)), size=(0.19, 0.08, 0.12))
    can = obj("obj1", (-0.079, -0.174), None, 0.0)
    cup = obj("obj2", (-0.196, -0.141), "cup", 0.48, (-0.19, -0.14, 0.0))
    out = combine([merged], [can, cup], 0.05)
    assert [(o.id, o.label, o.position) for o in out] == [("obj1", None, (-0.084, -0.171)),
                                                          ("obj2", "cup", (-0.196, -0.141))]
    piece = obj("obj2", (-0.12, -0.16), None, 0.3)                  # its circle meets the can's
    assert len(combine([merged], [can, piece], 0.05)) == 1
    assert len(combine([merged], [cup], 0.05)) == 1                 # no match for the first look's object
    box = replace(obj("obj1", (0.0, 0.0), "box", 0.8), size=(0.19, 0.07, 0.05))
    cut = [replace(obj("obj1", (-0.045, 0.0), "box", 0.7), size=(0.06, 0.07, 0.05)),
           replace(obj("obj2", (0.07, 0.0)), size=(0.06, 0.07, 0.05))]   # apart, but on the box's footprint
    assert len(combine([box], cut, 0.05)) == 1
