"""The study's embedded store: one SQLite row a finished case, written in its own transaction.

SQLite's atomic commit (WAL journal) means a study killed at any moment, SIGKILL
included, leaves every committed case whole and no half-written row; the main
process is the only writer.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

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


class Store:
    """Finished cases of a study, by case id."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.conn = sqlite3.connect(self.path, timeout=30)
        self.conn.execute("PRAGMA journal_mode=WAL")
        self.conn.execute("PRAGMA synchronous=FULL")
        with self.conn:
            self.conn.execute(SCHEMA)
            _admit_infeasible(self.conn)

    def close(self) -> None:
        self.conn.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def statuses(self) -> dict[str, str]:
        return dict(self.conn.execute("SELECT id, status FROM cases"))

    def record(self, case_id: str, study: str, mode: str, overrides: dict, outcome: dict, session: str) -> None:
        """Store one finished case (replacing an earlier failed attempt of it)."""
        with self.conn:
            prev = self.conn.execute("SELECT attempts FROM cases WHERE id = ?", (case_id,)).fetchone()
            self.conn.execute(
                "INSERT OR REPLACE INTO cases (id, study, mode, overrides, status, result, error, seconds, build_seconds,"
                " session, attempts, finished_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    case_id, study, mode, json.dumps(overrides, default=str), outcome["status"],
                    json.dumps(outcome.get("result"), allow_nan=False) if outcome.get("result") is not None else None,
                    outcome.get("error"), outcome.get("seconds"), outcome.get("build_seconds"), session,
                    (prev[0] + 1) if prev else 1, time.time(),
                ),
            )

    def rows(self) -> list[dict]:
        cur = self.conn.execute("SELECT * FROM cases ORDER BY finished_at")
        names = [d[0] for d in cur.description]
        out = []
        for row in cur:
            r = dict(zip(names, row))
            r["overrides"] = json.loads(r["overrides"])
            r["result"] = json.loads(r["result"]) if r["result"] else None
            out.append(r)
        return out


def _admit_infeasible(conn: sqlite3.Connection) -> None:
    """A store written before the status 'infeasible' existed (its CHECK admits only ok and failed):
    rebuild the table with the current schema, rows unchanged, in the caller's transaction."""
    (sql,) = conn.execute("SELECT sql FROM sqlite_master WHERE type = 'table' AND name = 'cases'").fetchone()
    if "'infeasible'" in sql:
        return
    conn.execute("ALTER TABLE cases RENAME TO cases_before_infeasible")
    conn.execute(SCHEMA)
    conn.execute("INSERT INTO cases SELECT * FROM cases_before_infeasible")
    conn.execute("DROP TABLE cases_before_infeasible")
