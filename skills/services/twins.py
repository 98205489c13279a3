"""Two objects taken for one known object: which is it? (``discard`` and ``restore_object`` ask.)

Each learned object stands on the table at most once, so when a close look
names an object as one that another carries, one of the two names is wrong.
A distant view is no judge (trusting the other's distant verdict threw known
objects away: a brick, twice); close looks at both, from where the base
stands, are alike enough to compare.
"""

from __future__ import annotations

from skills.types import SceneObject


def twin_of(seen: SceneObject, obj: SceneObject, objects: list[SceneObject]) -> SceneObject | None:
    """The other object in ``objects`` that carries the label a close look gave rubbish ``obj``, if any.

    With none, ``obj`` is that known object. With one, one of the two
    recognitions is wrong: :func:`settle_twin` decides which.
    """
    return next((o for o in objects if o.label == seen.label and o.id != obj.id), None)


def settle_twin(mine: SceneObject, theirs: SceneObject | None, margin: float, min_confidence: float) -> str:
    """Which of two objects is the known one both were taken for, from a close look at each.

    ``mine``: one object's close look, with the label in question (in
    ``discard``, the rubbish item's; in ``restore_object``, the rival's);
    ``theirs``: the other's, None if that look did not find it (or not
    whole: undecided). "twin": the other looks more like the label by
    ``margin`` (likelihood). "this": the first does, or the other's close
    look surely (``min_confidence``) names it otherwise. "undecided":
    neither; nothing is thrown or carried on a coin toss.
    """
    if theirs is None or theirs.partial:
        return "undecided"
    if theirs.label != mine.label:
        return "this" if theirs.confidence >= min_confidence else "undecided"
    if theirs.likelihood >= mine.likelihood + margin:
        return "twin"
    if mine.likelihood >= theirs.likelihood + margin:
        return "this"
    return "undecided"


def contender_of(obj: SceneObject, objects: list[SceneObject]) -> SceneObject | None:
    """An object taken for rubbish that recognition, on its own, named as ``obj``'s label: the other
    candidate for the name, which the joint assignment gave ``obj`` (the surest such, if several).

    A crushed can beside a jar's place can get the jar's name from a view
    that shows the jar badly; carried to the place, it would hide the jar
    for good (perception remembers what the robot put at a place).
    """
    def named(o: SceneObject):
        recognition = o.detail.meta.get("recognition") if o.detail is not None else None
        return recognition if recognition is not None and recognition.name == obj.label else None

    rivals = [o for o in objects if o.id != obj.id and o.label is None and not o.partial and named(o)]
    return max(rivals, key=lambda o: named(o).verdict, default=None)


def not_labelled(seen: SceneObject, label: str) -> SceneObject:
    """The twin as its close look saw it, but not as ``label``: the item has that name now."""
    if seen.label != label:
        return seen
    return seen.unnamed()


def said_of(seen: SceneObject | None, label: str) -> str:
    """What a close look ``seen`` says of ``label``, for a message: its likelihood, or what it saw instead."""
    if seen is None:
        return "not found when looked at"
    if seen.label != label:
        return f"seen as {seen.label or 'rubbish'} ({seen.confidence:.2f} sure)"
    return f"{seen.likelihood:.2f}"
