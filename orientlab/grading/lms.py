"""Grades for an LMS gradebook: one CSV for Canvas, one for Moodle, written by ``orientlab report``.

Both hold only what an LMS imports: who the student is and one grade column, the points of the
assignment that was graded (the notebooks in the gradebook, as ``grades.csv``), with its maximum.
No notes, no review flags, no per-exercise columns (each column of a Canvas import becomes an
assignment of its own).

- ``lms-canvas.csv``: Canvas's gradebook columns ``Student, ID, SIS User ID, SIS Login ID,
  Section``, then the assignment, and a ``Points Possible`` row under the header, as Canvas's own
  export has it.  The student id (the submission folder's name) goes into ``Student`` and
  ``SIS Login ID``; ``ID``, ``SIS User ID`` and ``Section`` stay empty.
- ``lms-moodle.csv``: ``Student`` and the assignment.  Moodle asks on import which column
  identifies the user ("Map from") and which user field it holds ("Map to": username, ID number
  or email address), and which grade item each other column fills.

Cells are written as in ``grades.csv``: printable, and a leading ``= + - @`` made harmless.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path

from .exports import class_totals, csv_cell, exporter, write_atomic

CANVAS_COLUMNS = ("Student", "ID", "SIS User ID", "SIS Login ID", "Section")
CANVAS_FILE = "lms-canvas.csv"
MOODLE_FILE = "lms-moodle.csv"
#: The exports this module registers (:data:`.exports.EXPORTS`) and the file each is written to.
FILES = {"canvas": CANVAS_FILE, "moodle": MOODLE_FILE}


def default_assignment(notebooks: list[str]) -> str:
    """The grade column's name when none is given: the notebooks graded."""
    return "orientlab " + ", ".join(notebooks)


def _csv(rows) -> str:
    buf = io.StringIO()
    csv.writer(buf).writerows(rows)
    return buf.getvalue()


def canvas_csv(totals: dict[str, float], maximum: float, assignment: str) -> str:
    """Canvas's import layout: the five identity columns, the assignment, a Points Possible row."""
    rows = [[*CANVAS_COLUMNS, csv_cell(assignment)],
            ["Points Possible", "", "", "", "", f"{maximum:g}"]]
    rows += [[csv_cell(s), "", "", csv_cell(s), "", f"{t:g}"] for s, t in sorted(totals.items())]
    return _csv(rows)


def moodle_csv(totals: dict[str, float], assignment: str) -> str:
    """One identifier column (mapped to a user field on import) and the assignment."""
    return _csv([["Student", csv_cell(assignment)],
                 *([csv_cell(s), f"{t:g}"] for s, t in sorted(totals.items()))])


@exporter("canvas")
def export_canvas(conn, path: Path, assignment: str | None = None) -> None:
    """The gradebook's grades as Canvas imports them (``assignment``: the column's name, by default
    :func:`default_assignment`)."""
    totals, maximum, notebooks = class_totals(conn)
    write_atomic(path, canvas_csv(totals, maximum, assignment or default_assignment(notebooks)))


@exporter("moodle")
def export_moodle(conn, path: Path, assignment: str | None = None) -> None:
    """The gradebook's grades as Moodle imports them."""
    totals, _, notebooks = class_totals(conn)
    write_atomic(path, moodle_csv(totals, assignment or default_assignment(notebooks)))
