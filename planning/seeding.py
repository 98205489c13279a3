"""Seeding OMPL, whose random generator is process-wide.

OMPL draws every planner's seed from one global generator, and
``RNG.setSeed`` only takes effect before anything has sampled (later calls
are ignored with a warning). So benchmarks and tests that want repeatable
plans call :func:`seed_ompl` once, first; the arm and base planners accept
``seed=`` and forward it here.
"""

from ompl import util as ou

ou.setLogLevel(ou.LOG_WARN)
_seeded = False


def seed_ompl(seed: int) -> None:
    """Seed OMPL's process-wide RNG; effective only the first time and before anything sampled."""
    global _seeded
    if not _seeded:
        ou.RNG.setSeed(max(1, int(seed)))       # OMPL takes 0 as 1, with a warning
        _seeded = True
