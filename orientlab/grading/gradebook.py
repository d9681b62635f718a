"""The gradebook: SQLite through the standard library.

Tables: ``students``; ``submissions`` (one per student and notebook: path, content hash,
graded-at, status, reason, and ``review``: the reasons a person should look at it); ``results``
(one per submission and exercise: score, max score, status, message, and the mistake the checker
named, its ``diagnosis``).  Each submission is written in one transaction, replacing its earlier
results, so a run killed half way leaves a consistent database.

``reason`` and ``review`` each hold their parts joined by ``"; "`` (:func:`parts` splits them).
Before the ``review`` column the reasons to review were parts of ``reason`` that start with
:data:`REVIEW`; :func:`connect` copies them into the column of an older gradebook, and
:func:`record` takes them from a reason that still holds them.
"""

from __future__ import annotations

import sqlite3
from datetime import datetime, timezone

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
    review TEXT NOT NULL DEFAULT '',     -- what a person should look at (signs of forgery); the score stands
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


#: How a reason to review starts inside ``reason`` (the grader's flags, before the ``review`` column).
REVIEW = "review: "
#: Whether the reasons to review are also written into ``reason`` as REVIEW parts, as before the
#: column (for a reader of the raw ``reason`` written for an older version).  The gradebook's own
#: readers, the exports and the report read only ``review``.  False: ``reason`` holds no REVIEW part
#: and :func:`connect` moves those of older gradebooks out of it.
REVIEW_IN_REASON = False


def parts(text: str) -> list[str]:
    """The parts of a ``reason`` or ``review`` (joined by "; "), stripped, the empty ones left out."""
    return [p for p in (p.strip() for p in (text or "").split("; ")) if p]


def split_reason(reason: str) -> tuple[list[str], list[str]]:
    """A reason's parts as (notes, reasons to review: its REVIEW parts without the prefix)."""
    notes, review = [], []
    for part in parts(reason):
        if part.startswith(REVIEW):
            review.append(part.removeprefix(REVIEW))
        else:
            notes.append(part)
    return notes, review


def _columns(conn, table: str) -> set[str]:
    return {row[1] for row in conn.execute(f"PRAGMA table_info({table})")}


def _move_review_out(conn) -> None:
    """Add the REVIEW parts of each reason to ``review`` (those it does not hold yet: an older
    orientlab may have written some after the column was added) and take them out of ``reason``
    unless REVIEW_IN_REASON; inside the caller's transaction."""
    rows = conn.execute("SELECT id, reason, review FROM submissions WHERE reason LIKE ?",
                        (f"%{REVIEW}%",)).fetchall()
    for sub, reason, review in rows:
        notes, flags = split_reason(reason)
        if flags:
            conn.execute("UPDATE submissions SET reason = ?, review = ? WHERE id = ?",
                         (reason if REVIEW_IN_REASON else "; ".join(notes),
                          "; ".join(dict.fromkeys([*parts(review), *flags])), sub))


def _add_review_column(conn) -> None:
    """Give an older gradebook its ``review`` column, filled from the reasons, in one transaction."""
    conn.execute("BEGIN IMMEDIATE")
    with conn:
        if "review" not in _columns(conn, "submissions"):     # not added meanwhile by another process
            conn.execute("ALTER TABLE submissions ADD COLUMN review TEXT NOT NULL DEFAULT ''")
            _move_review_out(conn)


def connect(path) -> sqlite3.Connection:
    """Open (creating if needed) the gradebook at ``path``, adding the columns an older one lacks."""
    conn = sqlite3.connect(str(path), timeout=30)
    conn.execute("PRAGMA foreign_keys = ON")
    conn.execute("PRAGMA journal_mode = WAL")
    had = _columns(conn, "submissions")
    conn.executescript(SCHEMA)
    if "diagnosis" not in _columns(conn, "results"):     # a gradebook made before the column
        with conn:
            conn.execute("ALTER TABLE results ADD COLUMN diagnosis TEXT NOT NULL DEFAULT ''")
    if had and "review" not in had:                      # a gradebook made before the column
        _add_review_column(conn)
    elif not REVIEW_IN_REASON:
        with conn:
            _move_review_out(conn)
    return conn


def graded_hash(conn, student: str, notebook: str) -> tuple | None:
    """``(sha256, status)`` of the stored submission (sha256 None if it was missing), None if never
    graded."""
    return conn.execute("SELECT sha256, status FROM submissions WHERE student = ? AND notebook = ?",
                        (student, notebook)).fetchone()


def record(conn, *, student: str, notebook: str, path: str | None, sha256: str | None,
           status: str, reason: str, results: list[dict], seconds: float | None = None,
           review: list[str] | None = None) -> None:
    """Write one submission and its results in a single transaction.  ``review``: the reasons to
    review it; REVIEW parts of ``reason`` are reasons to review too (how they were given before)."""
    notes, given = split_reason(reason)
    flags = [*(review or []), *given]
    if review and REVIEW_IN_REASON:
        reason = "; ".join(filter(None, [reason, *(REVIEW + why for why in review)]))
    elif given and not REVIEW_IN_REASON:
        reason = "; ".join(notes)
    now = datetime.now(timezone.utc).isoformat(timespec="seconds")
    with conn:
        conn.execute("INSERT OR IGNORE INTO students (id) VALUES (?)", (student,))
        conn.execute("DELETE FROM submissions WHERE student = ? AND notebook = ?", (student, notebook))
        cur = conn.execute(
            "INSERT INTO submissions (student, notebook, path, sha256, graded_at, status, reason, seconds,"
            " review) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
            (student, notebook, path, sha256, now, status, reason, seconds, "; ".join(flags)))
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


def add_review(conn, student: str, notebook: str, why: str) -> bool:
    """Add a reason to review to a stored submission, once; whether it was added."""
    why = why.strip()
    row = conn.execute("SELECT reason, review FROM submissions WHERE student = ? AND notebook = ?",
                       (student, notebook)).fetchone()
    if row is None or why in parts(row[1]):
        return False
    reason = "; ".join(filter(None, [row[0], REVIEW + why])) if REVIEW_IN_REASON else row[0]
    with conn:
        conn.execute("UPDATE submissions SET reason = ?, review = ? WHERE student = ? AND notebook = ?",
                     (reason, "; ".join(filter(None, [row[1], why])), student, notebook))
    return True


def graded_notebooks(conn) -> set[str]:
    """The notebooks this gradebook holds submissions of (an assignment of a few notebooks holds
    only those): what the CSV and the report are scoped to."""
    return {r[0] for r in conn.execute("SELECT DISTINCT notebook FROM submissions")}


def students(conn) -> list[str]:
    return [r[0] for r in conn.execute("SELECT id FROM students ORDER BY id")]


def submissions(conn, student: str) -> list[dict]:
    """A student's submissions: id, notebook, status, reason, and its parts as ``notes`` (the
    reason's parts, not reasons to review) and ``review`` (the reasons to review)."""
    rows = conn.execute("SELECT id, notebook, status, reason, review FROM submissions WHERE student = ?"
                        " ORDER BY notebook", (student,)).fetchall()
    return [{"id": r[0], "notebook": r[1], "status": r[2], "reason": r[3],
             "notes": split_reason(r[3])[0], "review": parts(r[4])} for r in rows]


def results(conn, submission_id: int) -> list[dict]:
    rows = conn.execute("SELECT exercise, score, max_score, status, message, diagnosis FROM results"
                        " WHERE submission_id = ? ORDER BY exercise", (submission_id,)).fetchall()
    return [{"exercise_id": r[0], "score": r[1], "max_score": r[2], "status": r[3], "message": r[4],
             "diagnosis": r[5]} for r in rows]


def all_results(conn) -> list[dict]:
    """Every result with its student, notebook and submission status, reason and reasons to review
    (``review``, a list)."""
    rows = conn.execute(
        "SELECT s.student, s.notebook, s.status, s.reason, r.exercise, r.score, r.max_score, r.status,"
        " r.diagnosis, s.review FROM results r JOIN submissions s ON s.id = r.submission_id"
        " ORDER BY s.student, s.notebook, r.exercise").fetchall()
    return [{"student": r[0], "notebook": r[1], "submission_status": r[2], "reason": r[3],
             "exercise_id": r[4], "score": r[5], "max_score": r[6], "status": r[7], "diagnosis": r[8],
             "review": parts(r[9])} for r in rows]


def scores(conn) -> dict[str, dict[str, float]]:
    """student -> exercise -> score."""
    out: dict[str, dict[str, float]] = {s: {} for s in students(conn)}
    for student, exercise, score in conn.execute(
            "SELECT s.student, r.exercise, r.score FROM results r"
            " JOIN submissions s ON s.id = r.submission_id"):
        out.setdefault(student, {})[exercise] = score
    return out

