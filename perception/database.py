"""The perception database: every learned model in one SQLite file.

One file holds what the robot learns: the object database (many views per
object, each the three cue histograms), the texture codebook those views
were computed with, the feature configuration, the material map, and per
table the table model (GMM) and the tidy layout. SQLite makes it one
embedded file with transactions: adding or removing an object (with all
its views) is one transaction, so a crash leaves the old state or the new
one, never half an object.

Schema (version 1)::

    meta(key TEXT PRIMARY KEY, value TEXT)          format, schema_version,
                                                    feature_config (JSON),
                                                    sigma (JSON cache)
    objects(id INTEGER PRIMARY KEY, name TEXT UNIQUE, category TEXT,
            created REAL, meta TEXT)                 meta is JSON
    views(id INTEGER PRIMARY KEY, object_id -> objects(id) ON DELETE CASCADE,
          color BLOB, texture BLOB, shape BLOB, meta TEXT)
                                                    histograms as float32 bytes
    models(name TEXT PRIMARY KEY, kind TEXT, data BLOB, meta TEXT, updated REAL)
                                                    data is an .npz archive
                                                    (no pickles); names are
                                                    "codebook", "material", "heft",
                                                    "table/<table>", "layout/<table>"

One ``Database`` may be used from several threads (calls are serialised);
several processes may open the same file (SQLite locks it per transaction).

Views are only comparable with the feature configuration and codebook
they were made with: both are fixed once the first view is stored, and
changing them means learning the objects again into a new file.

A file that is not SQLite, is damaged, is another program's database or
has another schema version raises :class:`DatabaseError` naming the file
and what to do.
"""

from __future__ import annotations

import io
import json
import sqlite3
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np

from perception.features import CUES, FeatureConfig, FeatureExtractor, Features
from perception.recognition import Matching, Recognizer, Views
from perception.texture import Codebook

FORMAT = "tablebot-perception"
SCHEMA_VERSION = 1
# NumPy parses each stored array's header with ast.literal_eval, and CPython 3.11 builds ASTs
# unsafely across threads (python/cpython#106905: an intermittent "SystemError: AST constructor
# recursion depth mismatch" when two threads load models at once): one load at a time per process.
_DECODE_LOCK = threading.Lock()

_SCHEMA = """
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE objects(id INTEGER PRIMARY KEY, name TEXT UNIQUE NOT NULL, category TEXT,
                     created REAL NOT NULL, meta TEXT NOT NULL DEFAULT '{}');
CREATE TABLE views(id INTEGER PRIMARY KEY,
                   object_id INTEGER NOT NULL REFERENCES objects(id) ON DELETE CASCADE,
                   color BLOB NOT NULL, texture BLOB NOT NULL, shape BLOB NOT NULL,
                   meta TEXT NOT NULL DEFAULT '{}');
CREATE INDEX views_object ON views(object_id);
CREATE TABLE models(name TEXT PRIMARY KEY, kind TEXT NOT NULL, data BLOB NOT NULL,
                    meta TEXT NOT NULL DEFAULT '{}', updated REAL NOT NULL);
"""


class DatabaseError(Exception):
    """The database file cannot be used; the message says why and what to do."""


@dataclass(frozen=True)
class ObjectRecord:
    name: str
    category: str | None
    views: int
    meta: dict


class Database:
    """A perception database file; use as a context manager or call :meth:`close`."""

    def __init__(self, path: str | Path, *, create: bool = True, readonly: bool = False,
                 config: FeatureConfig | None = None):
        self.path = Path(path)
        self.readonly = readonly
        self._lock = threading.RLock()
        exists = self.path.exists()
        if not exists and (readonly or not create):
            raise DatabaseError(f"{self.path}: no such perception database; learn the objects "
                                f"first (or pass the right path)")
        if exists and self.path.is_dir():
            raise DatabaseError(f"{self.path}: is a directory, not a perception database file")
        try:
            uri = f"file:{self.path}?mode=ro" if readonly else f"file:{self.path}"
            # One connection shared by the threads of one process (skills run in worker
            # threads), serialised by ``_lock``; other processes get SQLite's file locks.
            self._db = sqlite3.connect(uri, uri=True, timeout=10.0, isolation_level=None,
                                       check_same_thread=False)
            self._db.execute("PRAGMA foreign_keys = ON")
            if exists and self.path.stat().st_size > 0:
                self._check()
            else:
                self._create(config or FeatureConfig())
        except sqlite3.DatabaseError as exc:
            raise DatabaseError(f"{self.path}: not a readable SQLite database ({exc}); it is "
                                f"damaged or another kind of file: restore it from a backup "
                                f"or delete it and learn the objects again") from None
        self._config = FeatureConfig.from_dict(json.loads(self._meta("feature_config")))

    # -- life cycle -------------------------------------------------------------------

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> "Database":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @contextmanager
    def transaction(self):
        """All statements inside commit together or not at all."""
        with self._lock:
            self._db.execute("BEGIN IMMEDIATE")
            try:
                yield self._db
            except BaseException:
                self._db.execute("ROLLBACK")
                raise
            self._db.execute("COMMIT")

    def _read(self, sql: str, args=()) -> list:
        with self._lock:
            return self._db.execute(sql, args).fetchall()

    def _create(self, config: FeatureConfig) -> None:
        with self.transaction() as db:
            for statement in filter(str.strip, _SCHEMA.split(";")):
                db.execute(statement)
            db.executemany("INSERT INTO meta(key, value) VALUES (?, ?)", [
                ("format", FORMAT), ("schema_version", str(SCHEMA_VERSION)),
                ("feature_config", json.dumps(config.to_dict())), ("created", str(time.time()))])

    def _check(self) -> None:
        tables = {r[0] for r in self._db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if "meta" not in tables:
            raise DatabaseError(f"{self.path}: an SQLite file but not a tablebot perception "
                                f"database (no meta table); pass the right file")
        meta = dict(self._db.execute("SELECT key, value FROM meta"))
        if meta.get("format") != FORMAT:
            raise DatabaseError(f"{self.path}: not a tablebot perception database "
                                f"(format {meta.get('format')!r}); pass the right file")
        version = int(meta.get("schema_version", "0"))
        if version > SCHEMA_VERSION:
            raise DatabaseError(f"{self.path}: schema version {version} was written by a newer "
                                f"tablebot (this one reads {SCHEMA_VERSION}); upgrade tablebot")
        if version < SCHEMA_VERSION:
            raise DatabaseError(f"{self.path}: schema version {version} is older than "
                                f"{SCHEMA_VERSION} and cannot be migrated; move it aside and "
                                f"learn the objects again")
        missing = {"objects", "views", "models"} - tables
        if missing:
            raise DatabaseError(f"{self.path}: damaged, tables {sorted(missing)} are missing; "
                                f"restore it from a backup or learn the objects again")
        status = self._db.execute("PRAGMA quick_check").fetchone()[0]
        if status != "ok":
            raise DatabaseError(f"{self.path}: damaged ({status}); restore it from a backup or "
                                f"delete it and learn the objects again")

    def _meta(self, key: str) -> str | None:
        rows = self._read("SELECT value FROM meta WHERE key = ?", (key,))
        return rows[0][0] if rows else None

    # -- features ---------------------------------------------------------------------

    @property
    def feature_config(self) -> FeatureConfig:
        return self._config

    def set_feature_config(self, config: FeatureConfig) -> None:
        """Change how features are computed; only while no views are stored."""
        self._refuse_if_views("change the feature configuration")
        with self.transaction() as db:
            db.execute("UPDATE meta SET value = ? WHERE key = 'feature_config'",
                       (json.dumps(config.to_dict()),))
        self._config = config

    @property
    def codebook(self) -> Codebook | None:
        model = self.load_model("codebook")
        return None if model is None else Codebook(model[0]["words"])

    def set_codebook(self, codebook: Codebook) -> None:
        """Store the texture codebook; only while no views are stored."""
        self._refuse_if_views("replace the codebook")
        self.save_model("codebook", "codebook", {"words": codebook.words})

    def extractor(self) -> FeatureExtractor:
        """A feature extractor consistent with the stored views."""
        return FeatureExtractor(self._config, self.codebook)

    def _refuse_if_views(self, what: str) -> None:
        n = self._read("SELECT COUNT(*) FROM views")[0][0]
        if n:
            raise DatabaseError(f"{self.path}: cannot {what}: {n} stored views were computed "
                                f"with the current one; learn the objects again into a new "
                                f"database instead")

    # -- objects ----------------------------------------------------------------------

    def add_object(self, name: str, views: Iterable[Features], *, category: str | None = None,
                   meta: dict | None = None, replace: bool = False) -> int:
        """Store an object and its views in one transaction; returns the number of views."""
        views = list(views)
        if not views:
            raise ValueError(f"object {name!r}: no views to learn from")
        if self.codebook is None:
            raise DatabaseError(f"{self.path}: no codebook stored; set one (set_codebook) before "
                                f"adding objects, texture histograms depend on it")
        sizes = self._sizes()
        rows = []
        for i, v in enumerate(views):
            for cue in CUES:
                if v.cue(cue).shape != (sizes[cue],):
                    raise ValueError(f"object {name!r} view {i}: {cue} histogram has shape "
                                     f"{v.cue(cue).shape}, the database expects ({sizes[cue]},): "
                                     f"compute views with Database.extractor()")
            rows.append(tuple(np.asarray(v.cue(c), np.float32).tobytes() for c in CUES))
        with self.transaction() as db:
            if replace:
                db.execute("DELETE FROM objects WHERE name = ?", (name,))
            elif db.execute("SELECT 1 FROM objects WHERE name = ?", (name,)).fetchone():
                raise ValueError(f"object {name!r} is already in {self.path}; remove it first "
                                 f"or pass replace=True")
            cur = db.execute("INSERT INTO objects(name, category, created, meta) VALUES (?, ?, ?, ?)",
                             (name, category, time.time(), json.dumps(meta or {})))
            oid = cur.lastrowid
            db.executemany("INSERT INTO views(object_id, color, texture, shape) VALUES (?, ?, ?, ?)",
                           [(oid, *r) for r in rows])
            db.execute("DELETE FROM meta WHERE key = 'sigma'")
        return len(rows)

    def remove_object(self, name: str) -> None:
        with self.transaction() as db:
            cur = db.execute("DELETE FROM objects WHERE name = ?", (name,))
            if cur.rowcount == 0:
                raise KeyError(f"object {name!r} is not in {self.path}")
            db.execute("DELETE FROM meta WHERE key = 'sigma'")

    def objects(self) -> list[ObjectRecord]:
        rows = self._read(
            "SELECT o.name, o.category, COUNT(v.id), o.meta FROM objects o "
            "LEFT JOIN views v ON v.object_id = o.id GROUP BY o.id ORDER BY o.name")
        return [ObjectRecord(n, c, k, json.loads(m)) for n, c, k, m in rows]

    def views(self) -> Views:
        sizes = self._sizes()
        names, cols = [], {c: [] for c in CUES}
        for name, *blobs in self._read(
                "SELECT o.name, v.color, v.texture, v.shape FROM views v "
                "JOIN objects o ON o.id = v.object_id ORDER BY o.name, v.id"):
            names.append(name)
            for cue, blob in zip(CUES, blobs):
                arr = np.frombuffer(blob, np.float32)
                if arr.size != sizes[cue]:
                    raise DatabaseError(f"{self.path}: a {cue} histogram of {name!r} has "
                                        f"{arr.size} bins, expected {sizes[cue]}; the file is "
                                        f"damaged: learn that object again")
                cols[cue].append(arr)
        empty = {c: np.zeros((0, sizes[c]), np.float32) for c in CUES}
        return Views(np.array(names, dtype=object),
                     **{c: np.stack(cols[c]) if cols[c] else empty[c] for c in CUES})

    def recognizer(self, matching: Matching | None = None) -> Recognizer:
        """A recognizer over the stored views; sigma is cached in the file until objects change."""
        views = self.views()
        if len(views) == 0:
            raise DatabaseError(f"{self.path}: no objects learned yet; learn some first")
        cached = self._meta("sigma")
        sigma = json.loads(cached) if cached else {}
        if len(views.objects) > 1 and not all(c in sigma for c in CUES):
            sigma = {c: views.sigma(c) for c in CUES}
            if not self.readonly:
                with self.transaction() as db:
                    db.execute("INSERT OR REPLACE INTO meta(key, value) VALUES ('sigma', ?)",
                               (json.dumps(sigma),))
        return Recognizer(views, matching, sigma or None)

    def _sizes(self) -> dict[str, int]:
        cb = self.load_model("codebook")
        c = self._config
        return {"color": c.hue_bins * c.saturation_bins,
                "texture": 0 if cb is None else len(cb[0]["words"]), "shape": c.shape_bins}

    # -- other models -----------------------------------------------------------------

    def save_model(self, name: str, kind: str, arrays: dict[str, np.ndarray],
                   meta: dict | None = None) -> None:
        """Store named arrays (as an .npz archive) and JSON metadata under ``name``."""
        buf = io.BytesIO()
        np.savez(buf, **{k: np.asarray(v) for k, v in arrays.items()})
        with self.transaction() as db:
            db.execute("INSERT OR REPLACE INTO models(name, kind, data, meta, updated) "
                       "VALUES (?, ?, ?, ?, ?)",
                       (name, kind, buf.getvalue(), json.dumps(meta or {}), time.time()))

    def load_model(self, name: str) -> tuple[dict[str, np.ndarray], dict] | None:
        rows = self._read("SELECT data, meta FROM models WHERE name = ?", (name,))
        if not rows:
            return None
        row = rows[0]
        try:
            with _DECODE_LOCK, np.load(io.BytesIO(row[0]), allow_pickle=False) as npz:
                arrays = {k: npz[k] for k in npz.files}
        except (ValueError, OSError) as exc:
            raise DatabaseError(f"{self.path}: model {name!r} is damaged ({exc}); learn it "
                                f"again") from None
        return arrays, json.loads(row[1])

    def delete_model(self, name: str) -> None:
        with self.transaction() as db:
            db.execute("DELETE FROM models WHERE name = ?", (name,))

    def models(self) -> list[tuple[str, str]]:
        return [tuple(r) for r in self._read("SELECT name, kind FROM models ORDER BY name")]

    # -- the models other stages learn ------------------------------------------------

    def material_map(self):
        """The stored material map, or None."""
        from perception.material import MaterialMap

        model = self.load_model("material")
        return None if model is None else MaterialMap.from_arrays(*model)

    def set_material_map(self, material_map) -> None:
        self.save_model("material", "material_map", *material_map.to_arrays())

    def heft_model(self):
        """The stored heft model (material from weight for size), or None."""
        from perception.heft import HeftModel

        model = self.load_model("heft")
        return None if model is None else HeftModel.from_arrays(*model)

    def set_heft_model(self, heft_model) -> None:
        self.save_model("heft", "heft_model", *heft_model.to_arrays())

    def table_model(self, table: str):
        """The GMM of table ``table``, or None."""
        from perception.debris import TableModel

        model = self.load_model(f"table/{table}")
        return None if model is None else TableModel.from_arrays(*model)

    def set_table_model(self, table: str, model) -> None:
        self.save_model(f"table/{table}", "table_model", *model.to_arrays())

    def layout(self, table: str):
        """The memorised tidy layout of table ``table``, or None."""
        from perception.tidy import Layout

        model = self.load_model(f"layout/{table}")
        return None if model is None else Layout.from_dict(model[1])

    def set_layout(self, table: str, layout) -> None:
        self.save_model(f"layout/{table}", "layout", {}, layout.to_dict())

    def tables(self) -> list[str]:
        """Names of the tables with a stored model or layout."""
        names = {n.split("/", 1)[1] for n, _ in self.models() if "/" in n}
        return sorted(names)
