"""verify_tidy: is the table back in its memorised tidy state?"""

from __future__ import annotations

from executive import Skill, Status
from skills.services.perception import PerceptionError
from skills.types import Observation, TidyVerdict


class VerifyTidy(Skill):
    """Compare the table as observed with its memorised layout; succeed only if it is tidy.

    Detects, recognises and looks for debris afresh in each observation
    (best: from the head poses the table was learned from; views are
    combined, so a place one view misses or misjudges is judged by the
    others), then: every learned object within 3 cm and 15 degrees of its
    place (yaw modulo its symmetry), no rubbish, no extra known object,
    less debris than 5 cm^2. A learned object no view sees, whose place no
    view shows bare while one sees something in front of it (it stands
    behind another object), is taken to stand there, and the record says so.
    ``verdict`` (with the tidy score, 0-1) is written either way and an
    annotated image attached to the run record; when the table is not tidy
    the skill fails saying what differs, and the tree goes round again.
    """

    class Params(Skill.Params):
        table: str = "table"
        """The learned table to compare with."""

    inputs = {"observations": list[Observation]}
    outputs = {"verdict": TidyVerdict}
    services = ("perception",)

    def start(self) -> None:
        observations = list(self.read("observations"))
        perception = self.service("perception")

        def work(token):
            verdict, objects, debris = perception.verify(observations, self.params.table)
            title = f"{'tidy' if verdict.tidy else 'not tidy'}, score {verdict.score:.2f}"
            self.attach("verdict.png", perception.annotate(observations[0], objects, debris, title))
            return verdict

        self.job = self.spawn(work)

    def update(self) -> Status:
        if not self.job.done():
            return Status.RUNNING
        try:
            verdict = self.job.result()
        except PerceptionError as exc:
            return self.fail(str(exc))
        self.write("verdict", verdict)
        if verdict.hidden:
            self.event(f"not seen, but no view shows where {'it stands' if len(verdict.hidden) == 1 else 'they stand'}"
                       f" (behind another object): {', '.join(verdict.hidden)} taken as in place")
        self.event(f"tidy score {verdict.score:.2f}", tidy=verdict.tidy, out_of_place=verdict.out_of_place,
                   missing=verdict.missing, rubbish=verdict.rubbish, debris_area=verdict.debris_area,
                   hidden=verdict.hidden)
        if verdict.tidy:
            return Status.SUCCESS
        problems = []
        if verdict.out_of_place:
            problems.append("out of place: " + ", ".join(verdict.out_of_place))
        if verdict.missing:
            problems.append("not seen: " + ", ".join(verdict.missing))
        if verdict.rubbish:
            problems.append(f"{verdict.rubbish} rubbish item(s) left")
        extra = verdict.detail.extra if verdict.detail is not None else []
        if extra:
            problems.append("extra known object(s): " + ", ".join(s.name for s in extra))
        if verdict.debris_area > self.service("perception").settings.debris_tolerance:
            problems.append(f"{verdict.debris_area * 1e4:.0f} cm^2 of debris")
        return self.fail(f"the table is not tidy (score {verdict.score:.2f}): " + "; ".join(problems))
