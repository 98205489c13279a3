"""The shape the motion-side skills share: one worker does the job, ``update`` reports it.

A skill of this kind implements ``work(token)``, which runs in a worker
thread (``Skill.spawn``) and either returns (success: ``done(result)`` is
called on the tick thread, where outputs are written) or raises
(``failed(error)`` is called there first, for outputs that still hold). The
errors that mean "this did not work, and here is why" (planning, driving,
localisation, a slip) become ``fail(reason)`` with the message as the
reason (for good when the error is ``final``: a retry would repeat it);
anything else is a bug and fails the node with its traceback.

Halting is the base class's: ``halt`` cancels the job's token, and the
services the work calls stop what they command when they see it (the arm
with ``arm.stop()``, the base with a ramp down, suction off), then raise
``Cancelled``; ``halted`` is True once the worker has returned.
"""

from __future__ import annotations

from typing import Any

from executive import Skill, Status
from skills.services.localisation import LocalisationError
from skills.services.motion import MotionError
from skills.services.navigation import NavigationError

EXPECTED = (MotionError, NavigationError, LocalisationError)


class WorkerSkill(Skill):
    """Base of skills whose whole job runs in one worker; see the module docstring."""

    def start(self) -> None:
        self.job = self.spawn(self.work)

    def work(self, token) -> Any:
        raise NotImplementedError

    def done(self, result: Any) -> Status:
        """On the tick thread after ``work`` returned: write outputs; SUCCESS by default."""
        return Status.SUCCESS

    def update(self) -> Status:
        if not self.job.done():
            return Status.RUNNING
        try:
            result = self.job.result()
        except EXPECTED as error:
            self.failed(error)
            return self.fail(str(error), final=getattr(error, "final", False))
        return self.done(result)

    def failed(self, error: Exception) -> None:
        """On the tick thread after ``work`` raised one of the expected errors: write what still holds
        (where an object was left, say) before the node fails; nothing by default."""
