"""The services skills receive: a robot's devices plus the services built on them.

A robot profile (``skills/robots``) supplies the devices (arm, head,
gripper, vacuum, base, camera, laser, estop, clock: the Protocols of
``hardware.interfaces``). The higher services (knowledge, localisation,
perception, motion, navigation) are built from them on first use, each by
the ``build(services, config)`` function of its module here, so a tree that
never plans an arm never loads the planner.
"""

from __future__ import annotations

import importlib
import threading
from collections.abc import Callable, Mapping
from typing import Any

DEVICES = ("arm", "head", "gripper", "vacuum", "base", "camera", "laser", "estop", "clock")
BUILT = {
    "knowledge": "skills.services.knowledge",
    "localisation": "skills.services.localisation",
    "perception": "skills.services.perception",
    "motion": "skills.services.motion",
    "navigation": "skills.services.navigation",
}
NAMES = DEVICES + tuple(BUILT)


class Services:
    """Devices by attribute, built services on first access, ``close()`` in reverse order."""

    def __init__(self, devices: Mapping[str, Any], config: Mapping[str, Any] | None = None,
                 on_close: Callable[[], None] | None = None):
        missing = [name for name in DEVICES if name not in devices]
        if missing:
            raise ValueError(f"robot profile provides no {', '.join(missing)}")
        self._devices = dict(devices)
        self._config = dict(config or {})
        self._built: dict[str, Any] = {}
        self._lock = threading.RLock()
        self._on_close = on_close
        self._estop: Callable[[str], None] | None = None

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        if name in self._devices:
            return self._devices[name]
        if name not in BUILT:
            raise AttributeError(f"no service named {name!r} (services: {', '.join(NAMES)})")
        with self._lock:
            if name not in self._built:
                self._built[name] = importlib.import_module(BUILT[name]).build(self, self._config)
            return self._built[name]

    def __dir__(self) -> list[str]:
        return sorted(NAMES)

    @property
    def config(self) -> Mapping[str, Any]:
        return self._config

    def bind_estop(self, callback: Callable[[str], None]) -> None:
        """The runner's e-stop; devices that see an e-stop call ``services.estop_triggered``."""
        self._estop = callback

    def estop_triggered(self, reason: str) -> None:
        if self._estop is not None:
            self._estop(reason)

    def begin_run(self) -> None:
        """A tree run starts on these services: the built ones that remember the world (perception's
        sightings) forget it, since it may have changed since the last run (the table messed up)."""
        with self._lock:
            for service in self._built.values():
                begin = getattr(service, "begin_run", None)
                if begin is not None:
                    begin()

    def close(self) -> None:
        with self._lock:
            for name in reversed(list(self._built)):
                closer = getattr(self._built.pop(name), "close", None)
                if closer is not None:
                    closer()
        if self._on_close is not None:
            self._on_close()
