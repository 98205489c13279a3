"""combine_verdicts: one look's objects, with another look's verdict on each where that is surer."""

from __future__ import annotations

import dataclasses
import itertools
import math

from executive import Skill, Status
from skills.types import SceneObject


class CombineVerdicts(Skill):
    """Each of ``objects`` (one look), with the verdict a second look (``other``) gave the same object
    when that verdict is surer; and the second look's objects that the first did not show.

    A look from closer that is unsure of one object is still surer of others
    (it knew a tea can the first look took for rubbish, which was thrown
    away), yet may not show every object the first look did: so the first
    look's objects stay, with their geometry and masks, and only the label,
    its confidence and the place verdict come from the other look. It may
    show objects the first did not, too (the first look saw part of the
    table): those it shows apart from every object of the first look (their
    footprints' circles do not meet, or only that of one it shows as another
    object apart from them: the first look merged the two), under no label
    the first look's objects hold, are added, numbered on after them (seed
    40's wool ball, seen by the closer look alone, was dropped and left on
    the table). The same
    object is the nearest one within ``within``. Each learned object is on
    the table once: when two objects end up with one label, the surer keeps
    it and the other takes a known name still free: the other look's on it,
    else the one the winner's first look gave (the looks swapped two names),
    no surer than it was; only with none is it unknown (its other look's
    verdict, else confidence 0). Throwing a known object away cannot be
    undone; one put at a wrong place is put right by the close look that an
    unsure restore starts with. So the other look's "rubbish" replaces a
    known name only when surer by ``rubbish_margin`` (seed 25: a black jar,
    named 0.37 sure in one look and rubbish 0.43 sure in the other, was
    thrown away).
    """

    class Params(Skill.Params):
        within: float = 0.05
        """Metres between an object's positions in the two looks for it to be the same one."""
        rubbish_margin: float = 0.2
        """How much surer than a known name the other look's "rubbish" must be to replace it."""

    inputs = {"objects": list[SceneObject], "other": list[SceneObject]}
    outputs = {"objects": list[SceneObject]}

    def update(self) -> Status:
        objects = self.read("objects")
        combined = combine(objects, self.read("other"), self.params.within, self.params.rubbish_margin)
        changed = [f"{o.id} {o.label or 'rubbish'} ({o.confidence:.2f}, was {_said(p)})"
                   for o, p in zip(combined, objects) if (o.label, o.confidence) != (p.label, p.confidence)]
        added = [f"{o.id} {o.label or 'rubbish'} ({o.confidence:.2f})" for o in combined[len(objects):]]
        self.write("objects", combined)
        if changed:
            self.event("surer from the other look: " + ", ".join(changed))
        if added:
            self.event("seen in the other look only: " + ", ".join(added))
        return Status.SUCCESS


def combine(objects: list[SceneObject], other: list[SceneObject], within: float,
            rubbish_margin: float = 0.0) -> list[SceneObject]:
    """``objects`` with ``other``'s verdicts where surer (see :class:`CombineVerdicts`)."""
    def seen_again(o: SceneObject) -> SceneObject | None:
        near = min(other, key=lambda p: math.dist(p.position, o.position), default=None)
        return near if near is not None and math.dist(near.position, o.position) <= within else None

    def surer(a: SceneObject | None, o: SceneObject) -> bool:
        if a is None:
            return False
        margin = rubbish_margin if o.known and not a.known else 0.0     # a known name taken for rubbish
        return a.confidence > o.confidence + margin

    again = [seen_again(o) for o in objects]
    out = [_verdict_of(o, a) if surer(a, o) else o for o, a in zip(objects, again)]
    for label in {o.label for o in out if o.label}:
        holders = sorted((i for i, o in enumerate(out) if o.label == label), key=lambda i: -out[i].confidence)
        winner = objects[holders[0]]
        for i in holders[1:]:
            # the other verdict of the two looks, if its label is free; else the name the winner gave up
            # (the looks swapped two names), as unsure as this object's first verdict; else unknown
            held = {o.label for k, o in enumerate(out) if k != i}
            swapped = dataclasses.replace(winner, confidence=min(winner.confidence, objects[i].confidence))
            choices = [v for v in (objects[i], again[i]) if v is not None and v.label != label]
            known = [v for v in (*choices, swapped) if v.label is not None and v.label != label]
            free = next((v for v in known if v.label not in held), None) or \
                next((v for v in choices if v.label is None), None)
            out[i] = _verdict_of(objects[i], free) if free is not None else objects[i].unnamed()
    return out + only_in(other, out, again)


def only_in(other: list[SceneObject], objects: list[SceneObject],
            matches: list[SceneObject | None]) -> list[SceneObject]:
    """The objects of ``other`` that carry no label one of ``objects`` holds and stand apart from each
    of those (their footprints' circles do not meet), numbered on after them; or, their centre off
    its footprint, apart from the object ``other`` shows for it (``matches``: each one's object in
    ``other``, or None): the first look merged the two.

    Seed 4's white cup stood 9 cm in front of a can as seen from the table's end, one footprint
    there with the can's top for its centre; the closer look showed the two apart, and the cup,
    whose circle met the merged one, was not added (it was never put back). A piece of a box that
    an object in front cuts in two has its centre on the box's footprint: not added."""
    held = {o.label for o in objects if o.label}
    numbers = [int(o.id[3:]) for o in objects if o.id.startswith("obj") and o.id[3:].isdigit()]
    ids = itertools.count(max(numbers, default=0) + 1)

    def beside(p: SceneObject, o: SceneObject, match: SceneObject | None) -> bool:
        """``p`` is another object than ``o``: their circles do not meet, or the first look merged the
        two (``p``'s centre is off ``o``'s footprint, and ``o``'s match is apart from ``p``)."""
        d = math.dist(p.position, o.position)
        return d > p.reach + o.reach or (
            d > o.reach and match is not None and match is not p
            and math.dist(p.position, match.position) > p.reach + match.reach)

    out = []
    for p in other:
        if (p.label is not None and p.label in held) or \
                not all(beside(p, o, m) for o, m in zip(objects, matches)):
            continue
        out.append(dataclasses.replace(p, id=f"obj{next(ids)}"))
        if p.label is not None:
            held.add(p.label)
    return out


def _verdict_of(o: SceneObject, verdict: SceneObject) -> SceneObject:
    """``o`` (its geometry and masks) with ``verdict``'s label, confidence and place verdict."""
    return dataclasses.replace(o, label=verdict.label, likelihood=verdict.likelihood, confidence=verdict.confidence,
                               target=verdict.target, target_period=verdict.target_period, in_place=verdict.in_place)


def _said(o: SceneObject) -> str:
    return f"{o.label or 'rubbish'} {o.confidence:.2f}"
