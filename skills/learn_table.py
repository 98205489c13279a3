"""learn_table: the learning phase: memorise the tidy table, its objects and their places."""

from __future__ import annotations

from executive import Skill, Status
from skills.services.perception import PerceptionError
from skills.types import Observation


class LearnTable(Skill):
    """Memorise a tidy table from observations of it (best from several viewpoints).

    Stores in the knowledge database: the table's pose in the map frame,
    size and height (``table/<name>/pose``); the clean table's appearance
    (its GMM, for debris); every object standing on it, each learned from
    all its views (views of one object are told apart from others by their
    table-frame position); and the layout, each object's place. Objects are
    named by ``names``, left to right as the first observation shows them
    (the skill fails, naming the positions, if the count differs), or else
    get stable names from their colour and shape (``red_cylinder``,
    ``white_box_2``). An image of the first observation with the names is
    attached to the run record.

    ``extent`` holds views that count for the table's extent only (not its
    objects or appearance): from its near end the TOF camera does not
    reach the far end of a long or dark top, and a memorised rectangle
    that stops short of it makes clean_table take that end, seen from
    beside the table, for a robot not where it thinks. Empty: the
    observations' tops alone. ``across`` holds views that count for the
    objects only: from beside the table, objects that stand behind others
    in every view from its end (which learning would miss, and the clean
    would throw away as rubbish once the mess has moved them).
    """

    class Params(Skill.Params):
        table: str = "table"
        """The name to memorise the table under."""
        names: list[str] | None = None
        """The objects' names, left to right as seen in the first observation; None: generated."""
        replace: bool = True
        """Replace objects already learned under these names (False: fail instead)."""

    inputs = {"observations": list[Observation], "extent": list[Observation], "across": list[Observation]}
    services = ("perception",)

    def start(self) -> None:
        observations, extent, across = (list(self.read(key)) for key in ("observations", "extent", "across"))
        perception = self.service("perception")
        p = self.params

        def work(token):
            learned = perception.learn_table(observations, p.table, p.names, p.replace, extent, across)
            self.attach("learned.png", perception.annotate(learned.first, learned.shown,
                                                           title=f"learned {p.table}"))
            return learned

        self.job = self.spawn(work)

    def update(self) -> Status:
        if not self.job.done():
            return Status.RUNNING
        try:
            learned = self.job.result()
        except (PerceptionError, ValueError) as exc:
            return self.fail(str(exc))
        self.event(f"learned table {learned.name}: {len(learned.objects)} object(s) from "
                   f"{learned.observations} observation(s)",
                   pose=learned.pose[:3, 3].tolist(), size=list(learned.size),
                   objects=[{"name": o.name, "position": [round(v, 3) for v in o.position],
                             "yaw": round(o.yaw, 3), "views": o.views} for o in learned.objects])
        return Status.SUCCESS

