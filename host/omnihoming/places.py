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
from omnihoming.method import signature
from omnihoming.scanfile import parse_scan

#: Bumped when the table layout changes; a library written by a newer layout is refused, not guessed,
#: and an older one is brought up to this layout in one transaction (``_upgrade``).
SCHEMA_VERSION = 2

_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.:-]{0,63}$")

_SCHEMA = """
CREATE TABLE places (
    name       TEXT PRIMARY KEY,
    created_s  REAL NOT NULL,
    updated_s  REAL NOT NULL,
    scan_json  TEXT NOT NULL,
    note       TEXT NOT NULL DEFAULT ''
);
"""

# Layout 2: what locating needs per place, computed once when it is recorded (``method.signature``;
# ``version`` is its VERSION: a row of another version is recomputed from the scan, never compared).
# Two tables so that the first stage, which reads every place, reads only narrow rows: ``signatures``
# (the summary ``homing places`` lists, and the first stage's cells) and ``place_features`` (the
# feature table verification reads for the few places it verifies).
_SIGNATURES = (
    """CREATE TABLE signatures (
        name       TEXT PRIMARY KEY REFERENCES places (name) ON DELETE CASCADE,
        version    INTEGER NOT NULL,
        n_features INTEGER NOT NULL,
        pose       TEXT,
        cells      BLOB NOT NULL
    )""",
    """CREATE TABLE place_features (
        name       TEXT PRIMARY KEY REFERENCES places (name) ON DELETE CASCADE,
        features   BLOB NOT NULL
    )""",
)


def default_path():
    """Where the library lives when ``--db`` is not given."""
    env = os.environ.get("HOMING_DB")
    if env:
        return Path(env)
    base = os.environ.get("XDG_DATA_HOME") or os.path.join(os.path.expanduser("~"), ".local", "share")
    return Path(base) / "omnihoming" / "places.sqlite"


def check_name(name):
    """Refuse names that would be awkward on a command line or in a file name."""
    if not isinstance(name, str) or not _NAME_RE.match(name):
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
                for sql in _SIGNATURES:
                    self._db.execute(sql)
                self._db.execute("PRAGMA user_version = %d" % SCHEMA_VERSION)
            return
        if version == 1 and "places" in tables:
            self._upgrade(version)
            version, tables = SCHEMA_VERSION, tables | {"signatures"}
        if version != SCHEMA_VERSION or "places" not in tables:
            raise BadInput("place library %s has layout version %d (this build reads %d)"
                           % (self.path, version, SCHEMA_VERSION))
        problems = self._db.execute("PRAGMA quick_check").fetchall()
        if problems != [("ok",)]:
            raise BadInput("place library %s is corrupt: %s" % (self.path, problems[0][0]))

    def _upgrade(self, version):
        """Layout 1 → 2: the signatures table, filled from every stored scan (one transaction)."""
        if version == 1:
            try:
                with self._transaction():
                    for sql in _SIGNATURES:
                        self._db.execute(sql)
                    self._fill_signatures(self._db.execute(
                        "SELECT name, scan_json FROM places").fetchall())
                    self._db.execute("PRAGMA user_version = 2")
            except sqlite3.OperationalError as exc:
                raise BadInput("place library %s has the older layout version 1; bringing it up to "
                               "%d needs write access (%s)" % (self.path, SCHEMA_VERSION, exc)) from None

    def _fill_signatures(self, rows):
        """Compute and store the signature of each (name, scan_json) (inside a transaction)."""
        for name, text in rows:
            try:
                scan = parse_scan(json.loads(text), path="place %r in %s" % (name, self.path))
            except (BadInput, ValueError) as exc:
                raise BadInput("place library %s: cannot compute the signature of place %r (%s); "
                               "record it again or delete it" % (self.path, name, exc)) from None
            self._store_signature(_signature_rows(name, scan))

    def _store_signature(self, rows):
        self._db.execute(_INSERT_SIGNATURE, rows[0])
        self._db.execute(_INSERT_FEATURES, rows[1])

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
        self.put_many([(name, scan)], note=note, replace=replace)
        return self.get(name)

    def put_many(self, items, note="", replace=False):
        """Store every (name, omniscan/1 dict[, its parsed Scan]) of ``items`` in one transaction:
        all or nothing.

        Each place's signature (``method.signature``) is computed here, from the scan as
        ``scanfile.parse_scan`` reads it (the parsed Scan when the caller has it), so what locating
        compares is what ``go`` would load.
        """
        rows, sig_rows, seen = [], [], set()
        for item in items:
            name, doc = item[0], item[1]
            check_name(name)
            if name in seen:
                raise BadInput("place %r is given twice" % (name,))
            seen.add(name)
            scan = item[2] if len(item) > 2 else parse_scan(doc, path="place %r" % (name,))
            rows.append((name, json.dumps(doc, separators=(",", ":"), sort_keys=True)))
            sig_rows.append(_signature_rows(name, scan))
        now = time.time()
        with self._transaction():
            for (name, text), sig_row in zip(rows, sig_rows):
                exists = self._db.execute("SELECT created_s FROM places WHERE name = ?",
                                          (name,)).fetchone()
                if exists and not replace:
                    self._refuse_existing(name)
                created = exists[0] if exists else now
                self._db.execute("INSERT OR REPLACE INTO places (name, created_s, updated_s, "
                                 "scan_json, note) VALUES (?, ?, ?, ?, ?)",
                                 (name, created, now, text, note))
                self._store_signature(sig_row)
        return len(rows)

    # --- what listing and locating read -----------------------------------------------------

    def count(self):
        return self._db.execute("SELECT COUNT(*) FROM places").fetchone()[0]

    def summaries(self, limit=None):
        """[(name, updated_s, note, n_features, pose dict or None)] in name order, at most ``limit``
        (None: all), without reading any scan."""
        sql = ("SELECT p.name, p.updated_s, p.note, s.n_features, s.pose FROM places p "
               "LEFT JOIN signatures s ON s.name = p.name ORDER BY p.name")
        args = ()
        if limit is not None:
            sql += " LIMIT ?"
            args = (int(limit),)
        return [(n, u, note, nf, json.loads(pose) if pose else None)
                for n, u, note, nf, pose in self._db.execute(sql, args)]

    def first_stage(self):
        """(names, cell blobs) of every place, in name order: what the first stage of locating reads.

        A place whose stored signature is of another ``signature.VERSION`` (or missing) has it
        recomputed from its scan first, in one transaction; a library that cannot be written is then
        refused with the reason, so a signature of another definition is never compared.
        """
        n_stale = self._db.execute("SELECT COUNT(*) FROM signatures WHERE version != ?",
                                   (signature.VERSION,)).fetchone()[0]
        n_places = self._db.execute("SELECT COUNT(*) FROM places").fetchone()[0]
        n_sigs = self._db.execute("SELECT COUNT(*) FROM signatures").fetchone()[0]
        if n_stale or n_sigs != n_places:
            rows = self._db.execute(
                "SELECT p.name, p.scan_json FROM places p LEFT JOIN signatures s ON s.name = p.name "
                "WHERE s.version IS NOT ?", (signature.VERSION,)).fetchall()
            try:
                with self._transaction():
                    self._fill_signatures(rows)
            except sqlite3.OperationalError as exc:
                raise BadInput("place library %s holds %d place(s) without a current signature "
                               "(version %d) and cannot be updated (%s): open it once with write "
                               "access (e.g. homing record)"
                               % (self.path, len(rows), signature.VERSION, exc)) from None
        rows = self._db.execute("SELECT name, cells FROM signatures ORDER BY name").fetchall()
        return [r[0] for r in rows], [r[1] for r in rows]

    def feature_tables(self, names):
        """{name: (n, 9) feature table (``signature.feature_table``)} for the given names."""
        out = {}
        names = list(names)
        for k in range(0, len(names), 500):
            chunk = names[k:k + 500]
            for name, blob in self._db.execute(
                    "SELECT name, features FROM place_features WHERE name IN (%s)"
                    % ",".join("?" * len(chunk)), chunk):
                out[name] = signature.table_from_blob(blob)
        return out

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


_INSERT_SIGNATURE = ("INSERT OR REPLACE INTO signatures (name, version, n_features, pose, cells) "
                     "VALUES (?, ?, ?, ?, ?)")
_INSERT_FEATURES = "INSERT OR REPLACE INTO place_features (name, features) VALUES (?, ?)"


def _signature_rows(name, scan):
    """The signatures and place_features rows of a parsed ``Scan`` stored as ``name``."""
    table = signature.feature_table(scan)
    pose = (scan.meta or {}).get("pose") if isinstance(scan.meta, dict) else None
    return ((name, signature.VERSION, len(table),
             json.dumps(pose, sort_keys=True) if isinstance(pose, dict) else None,
             signature.cells_blob(table)),
            (name, signature.table_blob(table)))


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
