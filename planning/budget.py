"""Planning budgets in wall seconds, or in work counted as seconds, for runs that repeat.

An anytime planner stopped by the wall clock returns what the machine's
load let it find: the same request gives another path when the machine is
busy, and every plan after it differs too (OMPL's generators are
long-lived). A :class:`Budget` made with a work counter and a ``rate``
(units of work per nominal second) spends its seconds as that work, so the
same requests in the same order give the same paths under any load: what
tests and benchmarks on the virtual-time simulation need. Without them it
is the wall clock, as a robot wants.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from ompl import base as ob


class Budget:
    """Seconds spent since :meth:`start`, and termination conditions for what is left of a budget."""

    def __init__(self, work: Callable[[], int] | None = None, rate: float | None = None):
        if (work is None) != (rate is None):
            raise ValueError("a work-counted budget needs both the counter and its rate")
        self._work, self._rate = work, rate
        self._t0 = self._w0 = 0.0

    @property
    def repeatable(self) -> bool:
        return self._work is not None

    def start(self) -> None:
        self._t0 = time.perf_counter()
        self._w0 = self._work() if self._work else 0

    def spent(self) -> float:
        """Seconds used so far: wall time, or work done over the rate."""
        if self._work is None:
            return time.perf_counter() - self._t0
        return (self._work() - self._w0) / self._rate

    def until(self, seconds: float) -> ob.PlannerTerminationCondition:
        """An OMPL termination condition that fires ``seconds`` from now, in this budget's seconds."""
        if self._work is None:
            return ob.timedPlannerTerminationCondition(max(0.0, seconds))
        limit = self._work() + max(0.0, seconds) * self._rate
        return ob.PlannerTerminationCondition(lambda: self._work() >= limit)
