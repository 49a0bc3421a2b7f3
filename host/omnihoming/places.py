"""The place library: named snapshots (omniscan/1 scans) in one SQLite file.

Every write is one transaction, so a process killed mid-write leaves the library as it was before
that write (SQLite's rollback journal). Scans are stored as their omniscan/1 JSON text, never pickled:
the file can be inspected with any SQLite tool and read by any later version that reads omniscan/1.

The default file is ``$HOMING_DB`` if set, else ``$XDG_DATA_HOME/omnihoming/places.sqlite``
(``~/.local/share/omnihoming/places.sqlite``).
"""

import json
import os
import re
import sqlite3
import time
from dataclasses import dataclass
from pathlib import Path

from omnihoming.errors import BadInput

#: Bumped when the table layout changes; a library written by a newer layout is refused, not guessed.
SCHEMA_VERSION = 1

_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.:-]{0,63}")

_SCHEMA = """
CREATE TABLE places (
    name       TEXT PRIMARY KEY,
    created_s  REAL NOT NULL,
    updated_s  REAL NOT NULL,
    scan_json  TEXT NOT NULL,
    note       TEXT NOT NULL DEFAULT ''
);
"""


def default_path():
    """Where the library lives when ``--db`` is not given."""
    env = os.environ.get("HOMING_DB")
    if env:
        return Path(env)
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "omnihoming" / "places.sqlite"


def check_name(name):
    """Refuse names that would be awkward on a command line or in a file name."""
    if not isinstance(name, str) or not _NAME_RE.fullmatch(name):  # ("$" would pass a "\n")
        raise BadInput("invalid place name %r: use 1-64 letters, digits, '_', '.', ':' or '-', "
                       "starting with a letter or digit" % (name,))
    return name


@dataclass(frozen=True)
class Place:
    """One stored place: its name, when it was recorded, and its scan as omniscan/1 JSON text."""

    name: str
    created_s: float
    updated_s: float
    scan_json: str
    note: str = ""

    def scan_dict(self):
        return json.loads(self.scan_json)


class PlaceLibrary:
    """A place library file. Use as a context manager; every method is one transaction."""

    def __init__(self, path=None, create=True):
        self.path = Path(path) if path is not None else default_path()
        if not self.path.exists():
            if not create:
                raise BadInput("no place library at %s (record a place first)" % self.path)
            self.path.parent.mkdir(parents=True, exist_ok=True)
        elif self.path.is_dir():
            raise BadInput("place library %s is a directory, not a file" % self.path)
        try:
            self._db = sqlite3.connect(str(self.path), timeout=10.0, isolation_level=None)
            self._db.execute("PRAGMA foreign_keys = ON")
            self._check_or_create()
        except sqlite3.DatabaseError as exc:
            raise BadInput("place library %s is unreadable or corrupt (%s); "
                           "move it aside and record the places again" % (self.path, exc)) from None

    def _check_or_create(self):
        version = self._db.execute("PRAGMA user_version").fetchone()[0]
        tables = {row[0] for row in self._db.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'")}
        if version == 0 and not tables:
            with self._transaction():
                self._db.execute(_SCHEMA.strip().rstrip(";"))
                self._db.execute("PRAGMA user_version = %d" % SCHEMA_VERSION)
            return
        if version != SCHEMA_VERSION or "places" not in tables:
            raise BadInput("place library %s has layout version %d (this build reads %d)"
                           % (self.path, version, SCHEMA_VERSION))
        problems = self._db.execute("PRAGMA quick_check").fetchall()
        if problems != [("ok",)]:
            raise BadInput("place library %s is corrupt: %s" % (self.path, problems[0][0]))

    def _transaction(self):
        return _Transaction(self._db)

    def close(self):
        self._db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- queries -----------------------------------------------------------------------------

    def names(self):
        return [row[0] for row in self._db.execute("SELECT name FROM places ORDER BY name")]

    def list(self):
        rows = self._db.execute(
            "SELECT name, created_s, updated_s, scan_json, note FROM places ORDER BY name")
        return [Place(*row) for row in rows]

    def get(self, name):
        check_name(name)
        row = self._db.execute("SELECT name, created_s, updated_s, scan_json, note FROM places "
                               "WHERE name = ?", (name,)).fetchone()
        if row is None:
            known = self.names()
            hint = ("known places: %s" % ", ".join(known)) if known else "the library is empty"
            raise BadInput("unknown place %r in %s (%s)" % (name, self.path, hint))
        return Place(*row)

    # --- writes (each one transaction) ---------------------------------------------------------

    def put(self, name, scan, note="", replace=False):
        """Store ``scan`` (an omniscan/1 dict) as ``name``; refuses to overwrite unless ``replace``."""
        check_name(name)
        text = json.dumps(scan, separators=(",", ":"), sort_keys=True)
        now = time.time()
        with self._transaction():
            exists = self._db.execute("SELECT created_s FROM places WHERE name = ?",
                                      (name,)).fetchone()
            if exists and not replace:
                self._refuse_existing(name)
            created = exists[0] if exists else now
            self._db.execute("INSERT OR REPLACE INTO places (name, created_s, updated_s, scan_json, "
                             "note) VALUES (?, ?, ?, ?, ?)", (name, created, now, text, note))
        return self.get(name)

    def check_new(self, name):
        """Refuse ``name`` if it is recorded already (before a caller spends a scan on it)."""
        check_name(name)
        if self._db.execute("SELECT 1 FROM places WHERE name = ?", (name,)).fetchone():
            self._refuse_existing(name)

    def _refuse_existing(self, name):
        raise BadInput("place %r already exists in %s (use --replace to record it again)"
                       % (name, self.path))

    def delete(self, name):
        check_name(name)
        with self._transaction():
            cur = self._db.execute("DELETE FROM places WHERE name = ?", (name,))
            if cur.rowcount == 0:
                raise BadInput("unknown place %r in %s" % (name, self.path))


class _Transaction:
    """BEGIN IMMEDIATE ... COMMIT, or ROLLBACK on any exception (the connection is in autocommit)."""

    def __init__(self, db):
        self._db = db

    def __enter__(self):
        self._db.execute("BEGIN IMMEDIATE")
        return self._db

    def __exit__(self, exc_type, exc, tb):
        if exc_type is None:
            self._db.execute("COMMIT")
        else:
            self._db.execute("ROLLBACK")
        return False
