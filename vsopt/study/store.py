"""The study's embedded store: one SQLite row a finished case, written in its own transaction.

SQLite's atomic commit (WAL journal) means a study killed at any moment, SIGKILL
included, leaves every committed case whole and no half-written row; the main
process is the only writer.

A new store is built whole beside its final name and linked in, so a ``study.sqlite``
that vsopt did not finish never exists; an existing file is opened without creating
anything and checked (an SQLite database, vsopt's ``cases`` table, intact, writable)
before anything is written to it. A file that fails a check is left exactly as it is
and named in a one-line :class:`StoreError`: it may hold the only copy of finished cases.
"""

from __future__ import annotations

import json
import os
import shutil
import sqlite3
import time
import uuid
from pathlib import Path

from ..errors import VsoptError

SCHEMA = """
CREATE TABLE IF NOT EXISTS cases (
    id TEXT PRIMARY KEY,
    study TEXT NOT NULL,
    mode TEXT NOT NULL,
    overrides TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'infeasible', 'failed')),
    result TEXT,
    error TEXT,
    seconds REAL,
    build_seconds REAL,
    session TEXT NOT NULL,
    attempts INTEGER NOT NULL DEFAULT 1,
    finished_at REAL NOT NULL
)
"""

#: free bytes below which an SQLite I/O error is read as a full disk (SQLite needs a few pages for its WAL and index)
LOW_DISK_BYTES = 1 << 20

#: seconds to wait for another process's lock on the store before giving up
LOCK_TIMEOUT_S = 10.0

ADVICE = {  # by exit code: 2 the file itself must be dealt with, 1 its surroundings (a lock, the disk)
    2: "it was left untouched; move it away (a new store is then built) or choose another --out",
    1: "it was left as it is; a rerun resumes once that is resolved",
}


class StoreError(VsoptError):
    """A study store that cannot be used (damaged, foreign, locked, unwritable); the file is left as it is."""

    def __init__(self, path: Path, problem: str, exit_code: int = 2, advice: str | None = None):
        self.exit_code = exit_code
        super().__init__(f"the study store {path} {problem}; {advice or ADVICE[exit_code]}")


def _columns(conn: sqlite3.Connection) -> list[str]:
    return [row[1] for row in conn.execute("PRAGMA table_info(cases)")]


def _expected_columns() -> list[str]:
    with sqlite3.connect(":memory:") as mem:
        mem.execute(SCHEMA)
        return _columns(mem)


def _sqlite_problem(exc: sqlite3.Error, path: Path) -> tuple[str, int]:
    """What an SQLite error says about the file, and the exit code (1 transient, 2 a file to be fixed)."""
    text = str(exc)
    if "locked" in text or "busy" in text:
        return f"is locked by another process (waited {LOCK_TIMEOUT_S:g} s)", 1
    if "full" in text or "I/O" in text:
        try:
            free = shutil.disk_usage(path.parent).free
        except OSError:
            free = None
        if "full" in text or (free is not None and free < LOW_DISK_BYTES):
            return f"cannot be written: the disk is full ({free} bytes free; SQLite: {text})", 1
        return f"cannot be read or written (SQLite: {text})", 1
    if "not a database" in text:
        return "is not an SQLite database (its header is not SQLite's)", 2
    if "malformed" in text or "corrupt" in text:
        return f"is damaged (SQLite: {text})", 2
    if "readonly" in text or "read-only" in text:
        return f"cannot be written (SQLite: {text})", 1
    return f"cannot be used (SQLite: {text})", 2


class Store:
    """Finished cases of a study, by case id."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(
                self.path,
                f"cannot be created: its folder cannot be made ({exc.strerror or exc})",
                1,
                "choose another --out",
            ) from None
        if self.path.is_dir():
            raise StoreError(self.path, "is a directory, not a study store")
        if not self.path.exists():
            self._create()
        self.conn = self._open()

    def _create(self) -> None:
        """Build an empty store beside and link it in: the final name never holds a half-made file."""
        tmp = self.path.with_name(f".{self.path.name}.new-{uuid.uuid4().hex[:8]}")
        try:
            conn = sqlite3.connect(tmp)
            try:
                conn.execute("PRAGMA journal_mode=WAL")
                with conn:
                    conn.execute(SCHEMA)
            finally:
                conn.close()
            try:
                os.link(tmp, self.path)  # never replaces: a store made meanwhile by another process wins
            except FileExistsError:
                pass
            except OSError:  # a filesystem without hard links: a rename, after a last look that the name is free
                if not self.path.exists():
                    os.replace(tmp, self.path)
        except (OSError, sqlite3.Error) as exc:
            raise StoreError(self.path, f"cannot be created ({exc})", 1, "choose another --out") from None
        finally:
            for leftover in (tmp, tmp.with_name(tmp.name + "-wal"), tmp.with_name(tmp.name + "-shm")):
                leftover.unlink(missing_ok=True)

    def _open(self) -> sqlite3.Connection:
        """Open the existing file read-write without creating it, and check it before any write."""
        try:
            size = self.path.stat().st_size
        except OSError as exc:  # e.g. a dangling symbolic link
            raise StoreError(self.path, f"cannot be read ({exc.strerror or exc})") from None
        if size == 0:
            raise StoreError(self.path, "is empty (0 bytes), not a study store (vsopt never leaves an empty one)")
        if not os.access(self.path, os.W_OK):
            raise StoreError(
                self.path, "is read-only (no write permission)", 1, "make it writable or choose another --out"
            )
        try:
            conn = sqlite3.connect(self.path.resolve().as_uri() + "?mode=rw", uri=True, timeout=LOCK_TIMEOUT_S)
        except sqlite3.Error as exc:
            problem, code = _sqlite_problem(exc, self.path)
            raise StoreError(self.path, problem, code) from None
        try:
            tables = [r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")]
            if "cases" not in tables:
                found = ", ".join(sorted(tables)[:5]) or "none"
                raise StoreError(self.path, f"has no 'cases' table (tables: {found}), so it is not a vsopt study store")
            columns = set(_columns(conn))
            missing = [c for c in _expected_columns() if c not in columns]  # more columns (a newer vsopt) may be fine
            if missing:
                raise StoreError(
                    self.path,
                    f"has a 'cases' table without the columns {', '.join(missing)} "
                    f"(it has {', '.join(sorted(columns))}), so it is not a vsopt study store",
                )
            check = [r[0] for r in conn.execute("PRAGMA quick_check")]
            if check != ["ok"]:
                raise StoreError(self.path, f"is damaged (SQLite's check: {check[0]})")
            conn.execute("BEGIN IMMEDIATE")  # can we write? (a lock held elsewhere shows here, not at the first case)
            conn.execute("ROLLBACK")
            conn.execute("PRAGMA journal_mode=WAL")
            conn.execute("PRAGMA synchronous=FULL")
            with conn:
                _admit_infeasible(conn)
        except StoreError:
            conn.close()
            raise
        except sqlite3.Error as exc:
            conn.close()
            problem, code = _sqlite_problem(exc, self.path)
            raise StoreError(self.path, problem, code) from None
        return conn

    def close(self) -> None:
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def statuses(self) -> dict[str, str]:
        return dict(self._read("SELECT id, status FROM cases")[1])

    def _read(self, sql: str) -> tuple[list[str], list[tuple]]:
        """Column names and all rows (read whole, so that a damaged page is reported here, as one line)."""
        try:
            cur = self.conn.execute(sql)
            return [d[0] for d in cur.description], cur.fetchall()
        except sqlite3.Error as exc:
            problem, code = _sqlite_problem(exc, self.path)
            raise StoreError(self.path, problem, code) from None

    def record(self, case_id: str, study: str, mode: str, overrides: dict, outcome: dict, session: str) -> None:
        """Store one finished case (replacing an earlier failed attempt of it)."""
        try:
            with self.conn:
                prev = self.conn.execute("SELECT attempts FROM cases WHERE id = ?", (case_id,)).fetchone()
                self.conn.execute(
                    "INSERT OR REPLACE INTO cases (id, study, mode, overrides, status, result, error, seconds,"
                    " build_seconds, session, attempts, finished_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    (
                        case_id,
                        study,
                        mode,
                        json.dumps(overrides, default=str),
                        outcome["status"],
                        None if outcome.get("result") is None else json.dumps(outcome["result"], allow_nan=False),
                        outcome.get("error"),
                        outcome.get("seconds"),
                        outcome.get("build_seconds"),
                        session,
                        (prev[0] + 1) if prev else 1,
                        time.time(),
                    ),
                )
        except sqlite3.Error as exc:
            problem, code = _sqlite_problem(exc, self.path)
            raise StoreError(self.path, problem, code, "the cases stored before are kept; a rerun resumes") from None

    def rows(self) -> list[dict]:
        names, rows = self._read("SELECT * FROM cases ORDER BY finished_at")
        out = []
        for row in rows:
            r = dict(zip(names, row))
            r["overrides"] = json.loads(r["overrides"])
            r["result"] = json.loads(r["result"]) if r["result"] else None
            out.append(r)
        return out


def _admit_infeasible(conn: sqlite3.Connection) -> None:
    """A store written before the status 'infeasible' existed (its CHECK admits only ok and failed):
    rebuild the table with the current schema, rows unchanged, in one transaction (the caller commits)."""
    (sql,) = conn.execute("SELECT sql FROM sqlite_master WHERE type = 'table' AND name = 'cases'").fetchone()
    if "'infeasible'" in sql:
        return
    conn.execute("BEGIN IMMEDIATE")  # DDL opens no transaction by itself: all four steps or none
    conn.execute("ALTER TABLE cases RENAME TO cases_before_infeasible")
    conn.execute(SCHEMA)
    new = [r[1] for r in conn.execute("PRAGMA table_info(cases)")]
    old = {r[1] for r in conn.execute("PRAGMA table_info(cases_before_infeasible)")}
    cols = ", ".join(c for c in new if c in old)
    conn.execute(f"INSERT INTO cases ({cols}) SELECT {cols} FROM cases_before_infeasible")
    conn.execute("DROP TABLE cases_before_infeasible")
