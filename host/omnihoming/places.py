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
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from omnihoming.errors import BadInput, OutputError
from omnihoming.method import signature
from omnihoming.scanfile import parse_scan, scan_to_doc

#: The table layout, one step per version: ``_LAYOUT_STEPS[n]`` takes a library from version n - 1
#: to n (step 1 creates it). A later layout adds a step; a library is brought up to
#: ``SCHEMA_VERSION`` in one transaction, and one written by a newer layout is refused, not guessed.
_LAYOUT_STEPS = {
    1: ("""CREATE TABLE places (
            name       TEXT PRIMARY KEY,
            created_s  REAL NOT NULL,
            updated_s  REAL NOT NULL,
            scan_json  TEXT NOT NULL,
            note       TEXT NOT NULL DEFAULT ''
        )""",),
    # What locating needs per place, computed when it is recorded (``method.signature``; a row's
    # ``version`` is signature.VERSION: one of another version is recomputed, never compared). Two
    # tables so that the first stage, which reads every place, reads only narrow rows; step 2 also
    # fills them from the stored scans (``_upgrade``).
    2: ("""CREATE TABLE signatures (
            name       TEXT PRIMARY KEY REFERENCES places (name) ON DELETE CASCADE,
            version    INTEGER NOT NULL,
            cells      BLOB NOT NULL
        )""",
        """CREATE TABLE place_features (
            name       TEXT PRIMARY KEY REFERENCES places (name) ON DELETE CASCADE,
            features   BLOB NOT NULL
        )"""),
}
SCHEMA_VERSION = max(_LAYOUT_STEPS)
#: The tables a library of the current layout has (checked on open).
_TABLES = ("places", "signatures", "place_features")

#: How long a command waits for a library another process holds locked before saying it is busy
#: (``$HOMING_DB_WAIT_S`` overrides); the wait is announced after ``_BUSY_NOTICE_S``.
BUSY_WAIT_S = 30.0
_BUSY_NOTICE_S = 0.25
_BUSY_TRY_S = 0.2  # SQLite's own wait per try

_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.:-]{0,63}")
_COLUMNS = "name, created_s, updated_s, scan_json, note"
#: Timestamps outside this range (seconds since 1970) are a damaged row, not a date.
_MAX_TIME_S = 1e11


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


def busy_wait_s():
    try:
        value = float(os.environ.get("HOMING_DB_WAIT_S", BUSY_WAIT_S))
    except ValueError:
        raise BadInput("$HOMING_DB_WAIT_S=%r: expected seconds" % os.environ["HOMING_DB_WAIT_S"]) \
            from None
    if not 0 <= value <= 86400:
        raise BadInput("$HOMING_DB_WAIT_S=%r: expected 0 to 86400 seconds" % value)
    return value


@dataclass(frozen=True)
class Place:
    """One stored place: its name, when it was recorded, and its scan as omniscan/1 JSON text.

    ``damage`` says what is wrong with a row another tool damaged (its scan not a JSON object,
    a timestamp that is not a time); such a place is listed, and refused when it is used."""

    name: str
    created_s: float
    updated_s: float
    scan_json: str
    note: str = ""
    damage: str | None = None
    scan_damaged: bool = False

    @classmethod
    def from_row(cls, row):
        name, created_s, updated_s, scan_json, note = row
        damage = None
        if not isinstance(scan_json, str):
            damage = "its scan is %s, not JSON text" % ("NULL" if scan_json is None
                                                         else type(scan_json).__name__)
        else:
            try:
                doc = json.loads(scan_json)
                if not isinstance(doc, dict):
                    damage = "its scan is a JSON %s, not an object" % type(doc).__name__
            except (ValueError, RecursionError) as exc:
                damage = "its scan is not JSON (%s)" % (str(exc)[:60],)
        scan_damaged = damage is not None
        times = []
        for label, t in (("created", created_s), ("updated", updated_s)):
            if not isinstance(t, (int, float)) or not (0 <= t <= _MAX_TIME_S):
                damage = damage or "its %s time %r is not a time" % (label, t)
                t = 0.0
            times.append(float(t))
        return cls(name=str(name), created_s=times[0], updated_s=times[1],
                   scan_json=scan_json if isinstance(scan_json, str) else "",
                   note=note if isinstance(note, str) else "", damage=damage,
                   scan_damaged=scan_damaged)

    def scan_dict(self):
        """The scan as a dict; a place whose scan is damaged is refused naming it."""
        if self.scan_damaged:
            raise BadInput("place %r is damaged: %s; record it again (homing record %s --replace)"
                           % (self.name, self.damage, self.name))
        return json.loads(self.scan_json)


class PlaceLibrary:
    """A place library file. Use as a context manager; every method is one transaction.

    ``create=False`` (the commands that only read) never writes: a missing file is refused and an
    empty one reads as an empty library. With ``create`` a missing file is made only when the first
    place is written (until then it reads as an empty library), so a command refused before it
    stores anything leaves no new file behind. Errors name the real cause: missing, not writable, busy
    (another process holds it locked; waited for first), corrupt, or of a newer layout.
    """

    def __init__(self, path=None, create=True, say=None):
        self.path = Path(path) if path is not None else default_path()
        self._say = say or (lambda msg: print("homing: %s" % msg, file=sys.stderr, flush=True))
        self._db = None
        self._pending = False  # a new library: the file is made by the first write
        self.version = SCHEMA_VERSION
        if self.path.is_dir():
            raise BadInput("place library %s is a directory, not a file" % self.path)
        if self.path.exists() and not self.path.is_file():
            raise BadInput("place library %s is not a regular file (a device or a FIFO)" % self.path)
        if not self.path.exists():
            if not create:
                raise BadInput("no place library at %s (record a place first)" % self.path)
            self._make_parent()
            self._pending, self.version = True, 0
            return
        self._connect(create)

    def _connect(self, create):
        try:
            self._db = sqlite3.connect(str(self.path), timeout=_BUSY_TRY_S, isolation_level=None)
            # Damage is found in the pages a command reads, not by reading the whole file on every
            # open (a full quick_check costs seconds at 10⁵ places): SQLite checks each page's
            # structure as it reads it, and cell_size_check adds the check of every cell's extent
            # (so a damaged page is refused before its cells are used or written over); any
            # "malformed" on the way is named corrupt (``_error``).
            self._db.execute("PRAGMA cell_size_check = ON")
            self._retry(self._check_or_create, create)
        except sqlite3.Error as exc:
            self.close()
            raise self._error(exc, "open") from None
        except BaseException:
            self.close()
            raise

    def _made(self):
        """The file of a new library, made now (a write is about to happen); another process may
        have made it meanwhile (the layout check takes either)."""
        if self._pending:
            self._pending, self.version = False, SCHEMA_VERSION
            self._connect(True)

    def _make_parent(self):
        parent = self.path.parent
        try:
            parent.mkdir(parents=True, exist_ok=True)
        except (FileExistsError, NotADirectoryError):
            raise BadInput("cannot create the place library %s: %s is not a directory"
                           % (self.path, _first_non_dir(parent))) from None
        except OSError as exc:
            raise BadInput("cannot create the place library %s: %s"
                           % (self.path, exc.strerror or exc)) from None
        why = self._why_not_writable()
        if why:
            raise BadInput("cannot create the place library %s: %s" % (self.path, why))

    # --- errors and waiting -----------------------------------------------------------------

    def _error(self, exc, doing):
        """The BadInput an sqlite3 error stands for, naming the real cause."""
        text = str(exc)
        low = text.lower()
        if "locked" in low or "busy" in low:
            return BadInput("place library %s is busy: another process has held it locked for "
                            "more than %.0f s; try again when it has finished"
                            % (self.path, busy_wait_s()))
        if "readonly" in low or "read-only" in low or "unable to open" in low \
                or "permission" in low:
            return BadInput("place library %s is not writable (%s): %s" % (
                self.path, text, self._why_not_writable() or "check its permissions"))
        if "disk is full" in low or "disk i/o" in low:
            return OutputError("place library %s: %s" % (self.path, text))
        return BadInput("place library %s is unreadable or corrupt (%s while trying to %s); "
                        "move it aside and record the places again" % (self.path, text, doing))

    def _why_not_writable(self):
        parent = self.path.parent
        try:
            if os.statvfs(parent).f_flag & os.ST_RDONLY:
                return "the filesystem is read-only"
        except OSError:
            pass
        if self.path.exists() and not os.access(self.path, os.W_OK):
            return "the file is read-only"
        if not os.access(parent, os.W_OK | os.X_OK):
            return "directory %s is not writable (SQLite writes its journal beside the file)" % parent
        return None

    def _retry(self, fn, *args):
        """``fn(*args)``, tried again while another process holds the library locked, for up to
        ``busy_wait_s()`` (the wait is announced once)."""
        deadline = time.monotonic() + busy_wait_s()
        announced = False
        started = time.monotonic()
        while True:
            try:
                return fn(*args)
            except sqlite3.OperationalError as exc:
                low = str(exc).lower()
                if ("locked" not in low and "busy" not in low) or time.monotonic() >= deadline:
                    raise
                if not announced and time.monotonic() - started >= _BUSY_NOTICE_S:
                    self._say("place library %s is busy (another process is using it); waiting "
                              "up to %.0f s" % (self.path, busy_wait_s()))
                    announced = True
                time.sleep(0.1)

    def _run(self, doing, fn, *args):
        try:
            return self._retry(fn, *args)
        except sqlite3.Error as exc:
            raise self._error(exc, doing) from None

    # --- layout ------------------------------------------------------------------------------

    def _layout(self):
        """(user_version, table names) read in one transaction (a consistent snapshot)."""
        self._db.execute("BEGIN")
        try:
            version = self._db.execute("PRAGMA user_version").fetchone()[0]
            tables = {row[0] for row in self._db.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
        finally:
            self._db.execute("COMMIT")
        return version, tables

    def _check_or_create(self, create):
        version, tables = self._layout()
        if version == 0 and not tables:
            if not create:
                self.version = 0  # an empty file: an empty library, left untouched
                return
            with self._transaction():  # under the write lock: another creator may have won
                version = self._db.execute("PRAGMA user_version").fetchone()[0]
                self._upgrade(version)
            version, tables = self._layout()
        if version > SCHEMA_VERSION or (version == SCHEMA_VERSION
                                        and not set(_TABLES) <= tables):
            raise BadInput("place library %s has layout version %d (this build reads %d)"
                           % (self.path, version, SCHEMA_VERSION))
        if version < SCHEMA_VERSION:
            if not create:
                raise BadInput("place library %s has the older layout version %d; any command "
                               "that records brings it up to %d" % (self.path, version, SCHEMA_VERSION))
            with self._transaction():
                self._upgrade(self._db.execute("PRAGMA user_version").fetchone()[0])

    def _upgrade(self, version):
        """Apply the layout steps after ``version`` (inside the caller's write transaction)."""
        for step in range(version + 1, SCHEMA_VERSION + 1):
            for sql in _LAYOUT_STEPS[step]:
                self._db.execute(sql)
        if version < 2:  # step 2's tables are filled from the scans already stored
            self._fill_signatures(self._db.execute("SELECT name, scan_json FROM places").fetchall())
        self._db.execute("PRAGMA user_version = %d" % SCHEMA_VERSION)

    def _fill_signatures(self, rows):
        """Store the signature of each (name, scan_json) (inside the caller's write transaction).
        A damaged row gets an empty one: it is never found, and is named when it is used."""
        for name, text in rows:
            try:
                scan = parse_scan(json.loads(text), path="place %r" % (name,))
            except (BadInput, TypeError, ValueError, RecursionError):
                scan = None
            self._store_signature(_signature_rows(name, scan))

    def _store_signature(self, rows):
        self._db.execute("INSERT OR REPLACE INTO signatures (name, version, cells) VALUES (?, ?, ?)",
                         rows[0])
        self._db.execute("INSERT OR REPLACE INTO place_features (name, features) VALUES (?, ?)",
                         rows[1])

    def _transaction(self):
        return _Transaction(self._db)

    def close(self):
        if self._db is not None:
            self._db.close()
            self._db = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- queries -----------------------------------------------------------------------------

    def _query(self, sql, args=()):
        if self.version == 0:  # an empty file opened for reading: no tables yet
            return []
        return self._run("read it", lambda: self._db.execute(sql, args).fetchall())

    def names(self):
        return [row[0] for row in self._query("SELECT name FROM places ORDER BY name")]

    def list(self, limit=None):
        """Every place (the first ``limit`` in name order), damaged rows too (``Place.damage``
        says what is wrong)."""
        sql, args = "SELECT %s FROM places ORDER BY name" % _COLUMNS, ()
        if limit:
            sql, args = sql + " LIMIT ?", (int(limit),)
        return [Place.from_row(row) for row in self._query(sql, args)]

    def count(self):
        rows = self._query("SELECT COUNT(*) FROM places")
        return rows[0][0] if rows else 0

    def first_stage(self):
        """(names, cell blobs) of every place, in name order: what the first stage of locating reads.

        A place whose signature is of another ``signature.VERSION`` (or missing) has it recomputed
        from its scan first, in one transaction; a library that cannot be written is then refused
        with the reason, so a signature of another definition is never compared.
        """
        if self.version == 0:
            return [], []
        n_stale = self._query("SELECT COUNT(*) FROM signatures WHERE version != ?",
                              (signature.VERSION,))[0][0]
        if n_stale or self._query("SELECT COUNT(*) FROM signatures")[0][0] != self.count():
            rows = self._query("SELECT p.name, p.scan_json FROM places p LEFT JOIN signatures s "
                               "ON s.name = p.name WHERE s.version IS NOT ?", (signature.VERSION,))
            reason = self._why_not_writable()
            if reason:
                raise BadInput("place library %s holds %d place(s) without a current signature "
                               "(version %d) and is not writable (%s): open it once with write "
                               "access (homing places --db %s)"
                               % (self.path, len(rows), signature.VERSION, reason, self.path))

            def fill():
                with self._transaction():
                    self._fill_signatures(rows)

            self._run("write it", fill)
        # joined with places: a signature left behind by a deletion elsewhere is never searched
        rows = self._query("SELECT s.name, s.cells FROM signatures s JOIN places p ON p.name = s.name "
                           "ORDER BY s.name")
        names, blobs = [r[0] for r in rows], [r[1] for r in rows]
        damage = signature.cells_damage(blobs)
        if damage:
            self._refuse_damaged(names[damage[0]], damage[1])
        return names, blobs

    def feature_tables(self, names):
        """{name: (n, 9) feature table (``signature.feature_table``)} for the given names."""
        out = {}
        names = list(names)
        for k in range(0, len(names), 500):
            chunk = names[k:k + 500]
            for name, blob in self._query("SELECT name, features FROM place_features WHERE name IN "
                                          "(%s)" % ",".join("?" * len(chunk)), chunk):
                why = signature.table_damage(blob)
                if why:
                    self._refuse_damaged(name, why)
                out[name] = signature.table_from_blob(blob)
        return out

    def _refuse_damaged(self, name, why):
        """A locating row another tool or a damaged page spoiled: refused, the place named."""
        raise BadInput("place library %s is corrupt: place %r is damaged (%s); record it again "
                       "(homing record %s --replace) or --delete it" % (self.path, name, why, name))

    def get(self, name):
        check_name(name)
        rows = self._query("SELECT %s FROM places WHERE name = ?" % _COLUMNS, (name,))
        if not rows:
            known = [str(n) for n in self.names()]
            hint = ("known places: %s" % ", ".join(known)) if known else "the library is empty"
            raise BadInput("unknown place %r in %s (%s)" % (name, self.path, hint))
        return Place.from_row(rows[0])

    def scan(self, name):
        """The stored scan of place ``name`` as a ``scanfile.Scan``, checked as a scan file is
        (refused with the place named if damaged)."""
        return parse_scan(self.get(name).scan_dict(), path="place %r in %s" % (name, self.path))

    # --- writes (each one transaction) ---------------------------------------------------------

    def record(self, name, scan, note="", replace=False):
        """Store the ``scanfile.Scan`` ``scan`` as place ``name`` (``put`` with its omniscan/1
        document); refuses to overwrite unless ``replace``. → the stored ``Place``."""
        return self.put(name, scan_to_doc(scan), note=note, replace=replace)

    def check_writable(self):
        """Refuse, before a scan is spent, a library this process cannot write: takes the write
        lock and lets go (busy waits as every write does; read-only file, directory or filesystem
        are named)."""
        reason = self._why_not_writable()
        if reason:
            raise BadInput("place library %s is not writable: %s" % (self.path, reason))

        def probe():
            self._db.execute("BEGIN IMMEDIATE")
            self._db.execute("ROLLBACK")

        if not self._pending:  # a new library's directory was checked above: nothing to lock yet
            self._run("write it", probe)

    def put(self, name, scan, note="", replace=False):
        """Store ``scan`` (an omniscan/1 dict) as ``name``; refuses to overwrite unless ``replace``."""
        self.put_many([(name, scan)], note=note, replace=replace)
        return self.get(name)

    def put_many(self, items, note="", replace=False):
        """Store every (name, omniscan/1 dict[, its parsed Scan]) of ``items`` (any iterable: each
        is turned into its rows as it comes, so a generator keeps one scan in memory at a time) in
        one transaction: all or nothing; refuses to overwrite unless ``replace``.

        Each place's signature (``method.signature``) is computed here, from the scan as
        ``scanfile.parse_scan`` reads it (the parsed Scan when the caller has it), so what locating
        compares is what ``go`` would load. Returns the number stored.
        """
        rows, seen = [], set()
        for item in items:
            name, doc = item[0], item[1]
            check_name(name)
            if name in seen:
                raise BadInput("place %r is given twice" % (name,))
            seen.add(name)
            scan = item[2] if len(item) > 2 else parse_scan(doc, path="place %r" % (name,))
            rows.append((name, json.dumps(doc, separators=(",", ":"), sort_keys=True),
                         _signature_rows(name, scan)))

        def write():
            now = time.time()
            with self._transaction():
                for name, text, sig in rows:
                    exists = self._db.execute("SELECT created_s FROM places WHERE name = ?",
                                              (name,)).fetchone()
                    if exists and not replace:
                        self._refuse_existing(name)
                    created = exists[0] if exists and isinstance(exists[0], (int, float)) \
                        and 0 <= exists[0] <= _MAX_TIME_S else now
                    self._db.execute("INSERT OR REPLACE INTO places (%s) VALUES (?, ?, ?, ?, ?)"
                                     % _COLUMNS, (name, created, now, text, note))
                    self._store_signature(sig)

        self._made()
        self._run("write it", write)
        return len(rows)

    def check_new(self, name):
        """Refuse ``name`` if it is recorded already (before a caller spends a scan on it)."""
        check_name(name)
        if self._query("SELECT 1 FROM places WHERE name = ?", (name,)):
            self._refuse_existing(name)

    def _refuse_existing(self, name):
        raise BadInput("place %r already exists in %s (use --replace to record it again)"
                       % (name, self.path))

    def delete(self, name):
        check_name(name)

        def remove():
            with self._transaction():
                # the locating tables by hand: SQLite enforces ON DELETE CASCADE only with
                # PRAGMA foreign_keys on, which a library opened by another tool may not have
                for table in ("signatures", "place_features"):
                    self._db.execute("DELETE FROM %s WHERE name = ?" % table, (name,))
                return self._db.execute("DELETE FROM places WHERE name = ?", (name,)).rowcount

        if self.version == 0 or self._run("write it", remove) == 0:
            raise BadInput("unknown place %r in %s" % (name, self.path))


def _signature_rows(name, scan):
    """The signatures and place_features rows of a parsed ``Scan`` (None: no features) as ``name``."""
    table = signature.feature_table(scan)
    return ((name, signature.VERSION, signature.cells_blob(table)),
            (name, signature.table_blob(table)))


def _first_non_dir(path):
    """The first existing component of ``path`` that is not a directory."""
    for p in reversed([path] + list(path.parents)):
        if p.exists() and not p.is_dir():
            return p
    return path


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
            try:
                self._db.execute("ROLLBACK")
            except sqlite3.Error:  # the failed statement already ended the transaction
                pass
        return False
