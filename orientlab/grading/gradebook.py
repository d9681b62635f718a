"""The gradebook: SQLite through the standard library.

Tables: ``students``; ``submissions`` (one per student and notebook: path, content hash,
graded-at, status, reason); ``results`` (one per submission and exercise: score, max score,
status, message, and the mistake the checker named, its ``diagnosis``).  Each submission is
written in one transaction, replacing its earlier results, so a run killed half way leaves a
consistent database.
"""

from __future__ import annotations

import sqlite3
from datetime import datetime, timezone
from pathlib import Path

SCHEMA = """
CREATE TABLE IF NOT EXISTS students (
    id TEXT PRIMARY KEY
);
CREATE TABLE IF NOT EXISTS submissions (
    id INTEGER PRIMARY KEY,
    student TEXT NOT NULL REFERENCES students(id),
    notebook TEXT NOT NULL,
    path TEXT,
    sha256 TEXT,
    graded_at TEXT NOT NULL,
    status TEXT NOT NULL,          -- graded, partial, missing, invalid-file, error
    reason TEXT NOT NULL DEFAULT '',
    seconds REAL,
    UNIQUE (student, notebook)
);
CREATE TABLE IF NOT EXISTS results (
    submission_id INTEGER NOT NULL REFERENCES submissions(id) ON DELETE CASCADE,
    exercise TEXT NOT NULL,
    score REAL NOT NULL,
    max_score REAL NOT NULL,
    status TEXT NOT NULL,
    message TEXT NOT NULL,
    diagnosis TEXT NOT NULL DEFAULT '',   -- the named mistake ("transpose", "degrees+..."), or ''
    PRIMARY KEY (submission_id, exercise)
);
"""


def connect(path) -> sqlite3.Connection:
    """Open (creating if needed) the gradebook at ``path``."""
    conn = sqlite3.connect(str(path), timeout=30)
    conn.execute("PRAGMA foreign_keys = ON")
    conn.execute("PRAGMA journal_mode = WAL")
    conn.executescript(SCHEMA)
    columns = {row[1] for row in conn.execute("PRAGMA table_info(results)")}
    if "diagnosis" not in columns:                       # a gradebook made before the column
        with conn:
            conn.execute("ALTER TABLE results ADD COLUMN diagnosis TEXT NOT NULL DEFAULT ''")
    return conn


def graded_hash(conn, student: str, notebook: str) -> tuple | None:
    """``(sha256, status)`` of the stored submission (sha256 None if it was missing), None if never
    graded."""
    return conn.execute("SELECT sha256, status FROM submissions WHERE student = ? AND notebook = ?",
                        (student, notebook)).fetchone()


def record(conn, *, student: str, notebook: str, path: str | None, sha256: str | None,
           status: str, reason: str, results: list[dict], seconds: float | None = None) -> None:
    """Write one submission and its results in a single transaction."""
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    with conn:
        conn.execute("INSERT OR IGNORE INTO students (id) VALUES (?)", (student,))
        conn.execute("DELETE FROM submissions WHERE student = ? AND notebook = ?", (student, notebook))
        cur = conn.execute(
            "INSERT INTO submissions (student, notebook, path, sha256, graded_at, status, reason, seconds)"
            " VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
            (student, notebook, path, sha256, now, status, reason, seconds))
        sub = cur.lastrowid
        conn.executemany(
            "INSERT INTO results (submission_id, exercise, score, max_score, status, message, diagnosis)"
            " VALUES (?, ?, ?, ?, ?, ?, ?)",
            [(sub, r["exercise_id"], r["score"], r["max_score"], r["status"], r["message"],
              r.get("diagnosis") or "") for r in results])


def points(conn, student: str, notebook: str) -> float:
    """The points a stored submission earned (0 if none is stored)."""
    (total,) = conn.execute("SELECT COALESCE(SUM(r.score), 0) FROM results r JOIN submissions s ON"
                            " s.id = r.submission_id WHERE s.student = ? AND s.notebook = ?",
                            (student, notebook)).fetchone()
    return float(total)


def add_review(conn, student: str, notebook: str, why: str, prefix: str = "review: ") -> bool:
    """Add a reason to review to a stored submission's reason, once; whether it was added."""
    row = conn.execute("SELECT reason FROM submissions WHERE student = ? AND notebook = ?",
                       (student, notebook)).fetchone()
    if row is None or prefix + why in row[0].split("; "):
        return False
    with conn:
        conn.execute("UPDATE submissions SET reason = ? WHERE student = ? AND notebook = ?",
                     ("; ".join(filter(None, [row[0], prefix + why])), student, notebook))
    return True


def graded_notebooks(conn) -> set[str]:
    """The notebooks this gradebook holds submissions of (an assignment of a few notebooks holds
    only those): what the CSV and the report are scoped to."""
    return {r[0] for r in conn.execute("SELECT DISTINCT notebook FROM submissions")}


def students(conn) -> list[str]:
    return [r[0] for r in conn.execute("SELECT id FROM students ORDER BY id")]


def submissions(conn, student: str) -> list[dict]:
    rows = conn.execute("SELECT id, notebook, status, reason FROM submissions WHERE student = ?"
                        " ORDER BY notebook", (student,)).fetchall()
    return [{"id": r[0], "notebook": r[1], "status": r[2], "reason": r[3]} for r in rows]


def results(conn, submission_id: int) -> list[dict]:
    rows = conn.execute("SELECT exercise, score, max_score, status, message, diagnosis FROM results"
                        " WHERE submission_id = ? ORDER BY exercise", (submission_id,)).fetchall()
    return [{"exercise_id": r[0], "score": r[1], "max_score": r[2], "status": r[3], "message": r[4],
             "diagnosis": r[5]} for r in rows]


def all_results(conn) -> list[dict]:
    """Every result with its student, notebook and submission status and reason: what the
    report counts."""
    rows = conn.execute(
        "SELECT s.student, s.notebook, s.status, s.reason, r.exercise, r.score, r.max_score, r.status,"
        " r.diagnosis FROM results r JOIN submissions s ON s.id = r.submission_id"
        " ORDER BY s.student, s.notebook, r.exercise").fetchall()
    return [{"student": r[0], "notebook": r[1], "submission_status": r[2], "reason": r[3],
             "exercise_id": r[4], "score": r[5], "max_score": r[6], "status": r[7], "diagnosis": r[8]}
            for r in rows]


def scores(conn) -> dict[str, dict[str, float]]:
    """student -> exercise -> score."""
    out: dict[str, dict[str, float]] = {s: {} for s in students(conn)}
    for student, exercise, score in conn.execute(
            "SELECT s.student, r.exercise, r.score FROM results r"
            " JOIN submissions s ON s.id = r.submission_id"):
        out.setdefault(student, {})[exercise] = score
    return out


def ensure_parent(path) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
