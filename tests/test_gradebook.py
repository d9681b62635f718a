"""The gradebook keeps the reasons to review a submission in their own column, apart from the notes
in its reason; a gradebook written before that column opens with its flags moved into it."""

from __future__ import annotations

import csv
import json
import re
import sqlite3

import pytest

from orientlab.grading import exports, gradebook, report

NB = "02-principal-rotations"
#: The submissions table before the review column (as older versions created it).
OLD_SCHEMA = re.sub(r"\n\s*review TEXT[^\n]*", "", gradebook.SCHEMA)
OLD_REASON = "timeout: cell 3; review: cell 1 touches builtins, imports os; review: the same cells as 'b'"
FLAGS = ["cell 1 touches builtins, imports os", "the same cells as 'b'"]


def _result(score=1.0):
    return [{"exercise_id": "principal.rot_x", "score": score, "max_score": 1.0, "status": "correct",
             "message": "right", "diagnosis": None}]


def _old_gradebook(path):
    """A gradebook as an older version wrote it: the flags are REVIEW parts of the reason."""
    old = sqlite3.connect(path)
    old.executescript(OLD_SCHEMA)
    old.execute("INSERT INTO students VALUES ('a'), ('b')")
    old.execute("INSERT INTO submissions (id, student, notebook, graded_at, status, reason) VALUES "
                "(1, 'a', ?, 'then', 'partial', ?), (2, 'b', ?, 'then', 'graded', '')", (NB, OLD_REASON, NB))
    old.execute("INSERT INTO results VALUES (1, 'principal.rot_x', 1, 1, 'correct', 'right', ''), "
                "(2, 'principal.rot_x', 1, 1, 'correct', 'right', '')")
    old.commit()
    old.close()
    assert "review" not in {r[1] for r in sqlite3.connect(path).execute("PRAGMA table_info(submissions)")}


def _shown(conn, tmp_path) -> dict:
    """What the exports and the report show of a's notes and flags."""
    exports.export_csv(conn, tmp_path / "g.csv")
    row = next(r for r in csv.DictReader((tmp_path / "g.csv").open()) if r["student"] == "a")
    feedback = exports.feedback_markdown(conn, "a")
    return {"notes": row["notes"], "review": row["review"],
            "feedback": [line for line in feedback.splitlines() if "Note" in line],
            "gradescope": exports.gradescope_results(conn, "a").get("extra_data"),
            "report": report.count(conn).flagged}


EXPECTED = {"notes": f"{NB}: timeout: cell 3", "review": "; ".join(f"{NB}: {f}" for f in FLAGS),
            "feedback": ["*Note: timeout: cell 3.*"],
            "gradescope": {"review": [f"{NB}: {f}" for f in FLAGS]},
            "report": [("a", NB, "; ".join(FLAGS))]}


@pytest.mark.parametrize("in_reason", [True, False])
def test_an_older_gradebook_opens_with_its_flags_in_their_column(tmp_path, monkeypatch, in_reason):
    monkeypatch.setattr(gradebook, "REVIEW_IN_REASON", in_reason)
    _old_gradebook(tmp_path / "old.sqlite")
    conn = gradebook.connect(tmp_path / "old.sqlite")
    reason, review = conn.execute("SELECT reason, review FROM submissions WHERE id = 1").fetchone()
    assert review == "; ".join(FLAGS)
    assert reason == (OLD_REASON if in_reason else "timeout: cell 3")
    assert _shown(conn, tmp_path) == EXPECTED
    conn.close()
    conn = gradebook.connect(tmp_path / "old.sqlite")                 # opening again changes nothing
    assert conn.execute("SELECT reason, review FROM submissions WHERE id = 1").fetchone() == (reason, review)
    assert gradebook.add_review(conn, "a", NB, FLAGS[1]) is False      # a moved flag is not added twice


def test_the_exports_and_the_report_read_the_flags_from_their_column(tmp_path, monkeypatch):
    """With the reason free of REVIEW parts, what the instructor sees is what the column holds."""
    monkeypatch.setattr(gradebook, "REVIEW_IN_REASON", False)
    conn = gradebook.connect(tmp_path / "g.sqlite")
    gradebook.record(conn, student="a", notebook=NB, path=None, sha256="1", status="partial",
                     reason="timeout: cell 3", results=_result(), review=FLAGS[:1])
    gradebook.record(conn, student="b", notebook=NB, path=None, sha256="2", status="graded", reason="",
                     results=_result())
    assert gradebook.add_review(conn, "a", NB, FLAGS[1]) is True
    assert gradebook.add_review(conn, "a", NB, FLAGS[1]) is False
    (reason,) = conn.execute("SELECT reason FROM submissions WHERE student = 'a'").fetchone()
    assert reason == "timeout: cell 3"
    assert _shown(conn, tmp_path) == EXPECTED
    assert gradebook.submissions(conn, "b")[0]["review"] == []


def test_flags_given_inside_the_reason_still_reach_the_column(tmp_path, monkeypatch):
    """The grader that packs its flags into the reason (as before the column) is understood."""
    for in_reason in (True, False):
        monkeypatch.setattr(gradebook, "REVIEW_IN_REASON", in_reason)
        conn = gradebook.connect(tmp_path / f"{in_reason}.sqlite")
        gradebook.record(conn, student="a", notebook=NB, path=None, sha256="1", status="partial",
                         reason="timeout: cell 3; review: cell 1 touches builtins, imports os",
                         results=_result())
        gradebook.record(conn, student="b", notebook=NB, path=None, sha256="2", status="graded",
                         reason="", results=_result())
        gradebook.add_review(conn, "a", NB, FLAGS[1])
        assert _shown(conn, tmp_path) == EXPECTED
        stored = conn.execute("SELECT reason FROM submissions WHERE student = 'a'").fetchone()[0]
        assert ("review: " in stored) is in_reason
        assert json.dumps(exports.gradescope_results(conn, "a")).count("touches builtins") == 2


def test_flags_an_older_orientlab_writes_after_the_migration_are_kept(tmp_path):
    """The column exists; an older orientlab then writes a flag into a reason (its way): the next
    open moves it into the column beside the flags already there, and loses none."""
    _old_gradebook(tmp_path / "old.sqlite")
    gradebook.connect(tmp_path / "old.sqlite").close()                  # migrated
    old = sqlite3.connect(tmp_path / "old.sqlite")                      # the older version writes
    old.execute("UPDATE submissions SET reason = 'review: an edited check cell' WHERE id = 1")
    old.commit()
    old.close()
    conn = gradebook.connect(tmp_path / "old.sqlite")
    reason, review = conn.execute("SELECT reason, review FROM submissions WHERE id = 1").fetchone()
    assert gradebook.parts(review) == [*FLAGS, "an edited check cell"] and reason == ""
    conn.close()
