"""The ``knowledge`` service: everything the robot has learned about its site, in one file.

One SQLite file (``perception.database.Database``, ``knowledge.db``) holds
what perception learns (object views, the codebook, the material map, each
table's GMM and tidy layout) and, through :meth:`Knowledge.put` /
:meth:`Knowledge.get`, anything else a skill learns: named NumPy arrays
plus JSON metadata. The names in use:

| name | written by | arrays | meta |
|---|---|---|---|
| ``map/room`` | ``map_room`` | the laser occupancy map | its geometry |
| ``table/<name>/pose`` | ``learn_table`` | ``pose``: 4x4 table frame in the map frame | ``size`` [length, width] m, ``height`` m |
| ``bins/<name>`` | the skill teaching bins | bin places in the map frame | |

A new file is **seeded** from the shipped calibration
(:mod:`skills.calibration`): the 500-word codebook and the material map,
which must exist before any object is learned and are never learned on
site. A file that already holds views keeps its own codebook (views are
only comparable with the codebook they were made with).

Configuration (robot profile): ``knowledge``, the file's path; default
``<user data dir>/tablebot/knowledge.db``. The database may be shared by
several processes; within one, calls are serialised, so skills may use it
from worker threads.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import platformdirs

from perception.database import Database
from skills import calibration

log = logging.getLogger("tablebot.knowledge")

KIND = "knowledge"
# Names perception's own typed API stores models under; put() must not overwrite them.
_RESERVED = ("codebook", "material", "heft")
_RESERVED_PREFIXES = ("layout/",)


def default_path() -> Path:
    return platformdirs.user_data_path("tablebot") / "knowledge.db"


@dataclass(frozen=True)
class MemorisedTable:
    """A table as learned: its top's frame in the map frame, its size and its height."""

    name: str
    pose: np.ndarray                 # 4x4, table frame -> map
    size: tuple[float, float]        # length (along x), width, metres
    height: float                    # top above the floor (map z), metres


class Knowledge:
    """The site's database, with a generic store beside perception's models."""

    def __init__(self, db: Database):
        self.db = db
        self.path = db.path
        self._seed()

    @classmethod
    def open(cls, path: str | Path | None = None) -> "Knowledge":
        path = Path(path) if path else default_path()
        path.parent.mkdir(parents=True, exist_ok=True)
        return cls(Database(path))

    def close(self) -> None:
        self.db.close()

    # -- the generic store ------------------------------------------------------------

    def put(self, name: str, arrays: Mapping[str, np.ndarray] | None = None,
            meta: Mapping[str, Any] | None = None) -> None:
        """Store (or replace) ``arrays`` and ``meta`` (JSON-able) under ``name``."""
        _check_name(name)
        self.db.save_model(name, KIND, dict(arrays or {}), dict(meta or {}))

    def get(self, name: str) -> tuple[dict[str, np.ndarray], dict[str, Any]] | None:
        """(arrays, meta) stored under ``name``, or None if nothing is."""
        return self.db.load_model(name)

    def delete(self, name: str) -> None:
        _check_name(name)
        self.db.delete_model(name)

    def names(self, prefix: str = "") -> list[str]:
        """Names stored with :meth:`put` (those starting with ``prefix``)."""
        return [n for n, kind in self.db.models() if kind == KIND and n.startswith(prefix)]

    # -- tables -----------------------------------------------------------------------

    def set_table(self, table: MemorisedTable) -> None:
        self.put(f"table/{table.name}/pose", {"pose": np.asarray(table.pose, np.float64)},
                 {"size": [float(table.size[0]), float(table.size[1])], "height": float(table.height)})

    def table(self, name: str) -> MemorisedTable | None:
        """The memorised table ``name``, or None if it was never learned."""
        found = self.get(f"table/{name}/pose")
        if found is None:
            return None
        arrays, meta = found
        return MemorisedTable(name, arrays["pose"], tuple(meta["size"]), float(meta["height"]))

    def tables(self) -> list[str]:
        """Names of the tables whose pose was learned."""
        return sorted(n[len("table/"):-len("/pose")] for n in self.names("table/") if n.endswith("/pose"))

    # -- seeding ----------------------------------------------------------------------

    def _seed(self) -> None:
        """Give a new database the shipped codebook, material map and heft model."""
        if self.db.readonly:
            return
        if self.db.codebook is None and not any(o.views for o in self.db.objects()):
            self.db.set_codebook(calibration.codebook())
            log.info("%s: seeded with the shipped codebook", self.path)
        if self.db.material_map() is None:
            self.db.set_material_map(calibration.material_map())
            log.info("%s: seeded with the shipped material map", self.path)
        if self.db.heft_model() is None:
            self.db.set_heft_model(calibration.heft_model())
            log.info("%s: seeded with the shipped heft model", self.path)


def _check_name(name: str) -> None:
    if not name or not isinstance(name, str):
        raise ValueError(f"a knowledge name must be a non-empty string, got {name!r}")
    parts = name.split("/")
    if name in _RESERVED or name.startswith(_RESERVED_PREFIXES) or (parts[0] == "table" and len(parts) == 2):
        raise ValueError(f"knowledge name {name!r} is perception's own (codebook, material, heft, table/<name>, "
                         f"layout/<name>); store it through knowledge.db, or choose another name "
                         f"such as 'table/<name>/pose'")


def build(services: Any, config: Mapping[str, Any]) -> Knowledge:
    return Knowledge.open(config.get("knowledge"))
