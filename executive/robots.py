"""Robot profiles: where the services that skills use come from.

The executive knows nothing of robots. A robot profile is an entry point in
the group ``tablebot.robots``::

    [project.entry-points."tablebot.robots"]
    sim = "hardware.sim.profile:services"

whose target is a factory ``factory(config: Mapping) -> services``. The
returned object exposes each service as an attribute (``services.arm``,
``services.camera``...) and has ``close()``, called once when the run ends.
A factory may also carry a ``services`` attribute listing the names it
provides, so that ``tablebot validate --robot NAME`` can check a tree
without starting the robot.

E-stop: if the services object has ``bind_estop(callback)``, the runner
calls it once the services are built, with its own ``estop(reason)``; the
hardware layer calls that callback (from any thread) when the e-stop
button is pressed or the bus reports a fault, and the tree is halted at
once.

Services are built lazily: a tree whose skills need no services never
loads a profile, which is how trees of built-in nodes and mocked trees run
on any machine. A tree that needs a service the profile lacks is invalid;
the problem points at the first node that needs it.
"""

from __future__ import annotations

import importlib.metadata
from collections.abc import Callable, Mapping
from typing import Any

from .errors import Place, Problem, TreeError
from .source import Y

GROUP = "tablebot.robots"
DEFAULT = "sim"


def profiles() -> dict[str, importlib.metadata.EntryPoint]:
    return {entry.name: entry for entry in importlib.metadata.entry_points(group=GROUP)}


def load_factory(name: str) -> Callable[[Mapping[str, Any]], Any]:
    """The factory of profile ``name``; TreeError saying what is installed if it cannot."""
    available = profiles()
    entry = available.get(name)
    where = Place("<robot>")
    if entry is None:
        listing = ", ".join(sorted(available)) or "none"
        raise TreeError([Problem(where.path, 0, 0, f"no robot profile named '{name}' is installed "
                                 f"(installed: {listing}); profiles register in the entry-point group {GROUP}")])
    try:
        return entry.load()
    except Exception as error:  # noqa: BLE001
        raise TreeError([Problem(where.path, 0, 0, f"robot profile '{name}' ({entry.value}) failed to import: "
                                 f"{type(error).__name__}: {error}")]) from error


def check(profile: str, provided: set[str], needed: Mapping[str, Y]) -> None:
    """Raise TreeError for each needed service (at the node needing it) the profile lacks."""
    missing = [
        Problem(where.path, where.line, where.col,
                f"needs service '{service}', which robot profile '{profile}' does not provide "
                f"(it provides: {', '.join(sorted(provided)) or 'nothing'})")
        for service, where in needed.items() if service not in provided
    ]
    if missing:
        raise TreeError(missing)


def declared_services(factory: Any) -> set[str] | None:
    names = getattr(factory, "services", None)
    return set(names) if names is not None and not callable(names) else None


def provided_services(services: Any) -> set[str]:
    return {name for name in dir(services) if not name.startswith("_")
            and name not in ("close", "bind_estop", "begin_run")}


def bind_estop(services: Any, estop: Callable[[str], None]) -> None:
    """Hand the runner's e-stop to services that ask for it (``bind_estop(callback)``)."""
    bind = getattr(services, "bind_estop", None)
    if callable(bind):
        bind(estop)


def begin_run(services: Any) -> None:
    """Tell services handed in that a new run starts (``begin_run()``): what they remember of the
    world from an earlier run is stale (between two runs the table may have been messed up)."""
    begin = getattr(services, "begin_run", None)
    if callable(begin):
        begin()


def build(profile: str, config: Mapping[str, Any], needed: Mapping[str, Y]) -> Any:
    """Build the services of ``profile`` and check that it provides what the tree needs."""
    factory = load_factory(profile)
    declared = declared_services(factory)
    if declared is not None:
        check(profile, declared, needed)
    try:
        services = factory(config)
    except Exception as error:
        raise TreeError([Problem("<robot>", 0, 0, f"robot profile '{profile}' failed to start: "
                                 f"{type(error).__name__}: {error}")]) from error
    try:
        check(profile, provided_services(services), needed)
    except TreeError:
        close(services)
        raise
    return services


def close(services: Any) -> None:
    closer = getattr(services, "close", None)
    if callable(closer):
        closer()
