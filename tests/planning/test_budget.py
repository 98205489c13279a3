"""Budgets counted in work: the same search stops after the same work however loaded the machine is."""

from __future__ import annotations

import time

import pytest

from planning.arm import ArmPlanner
from planning.arm.planner import CHECK_RATE
from planning.budget import Budget
from planning.failure import Reason

from test_planner import _blocked_swing


def test_a_work_budget_spends_its_seconds_as_work_and_a_wall_budget_as_time():
    work = [0]
    budget = Budget(lambda: work[0], rate=1000.0)
    budget.start()
    done = budget.until(0.5)
    time.sleep(0.05)
    assert budget.spent() == 0.0 and not done()             # no work done: no time spent
    work[0] = 499
    assert not done() and budget.spent() == pytest.approx(0.499)
    work[0] = 500
    assert done()
    wall = Budget()
    wall.start()
    ends = wall.until(0.02)
    assert not ends()
    time.sleep(0.03)
    assert ends() and wall.spent() >= 0.03
    with pytest.raises(ValueError, match="needs both"):
        Budget(lambda: 0)


def test_a_repeatable_search_stops_after_its_budget_in_checks(tablebot):
    """A swing round a post, with a budget too small to find the detour: the repeatable planner gives up
    after the budget's sphere checks (not its seconds, which a loaded machine would cut short), and says so."""
    qa, qb = _blocked_swing(tablebot)
    budget = 4e-4                                             # s: 100 checks at CHECK_RATE
    res = ArmPlanner(tablebot, seed=31, repeatable=True).plan(qa, qb, time_budget=budget)
    assert res.reason is Reason.TIME_BUDGET and "budget" in res.message
    assert budget * CHECK_RATE <= res.checks < budget * CHECK_RATE + 100      # the last extension may overshoot
