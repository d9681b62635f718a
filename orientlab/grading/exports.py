"""The exports of the gradebook: the CSV for the LMS, per-student feedback, Gradescope's results,
each written atomically (:func:`write_atomic`, also used by the release and the report).

Each export is registered by name in :data:`EXPORTS` (:func:`exporter`): a function that writes it
from the open gradebook to a path, ``write(conn, path, **options)``.  The exports of ``orientlab
grade`` are named by the :class:`~.options.GradeOptions` field that gives their path (``csv``,
``feedback``, ``gradescope``: :func:`export_all` writes them); ``orientlab report`` writes the LMS
files, which :mod:`.lms` registers (``canvas``, ``moodle``).  A new export is one function and its
name.

Everything a submission influenced (folder names, reasons, messages quoting a student's exception)
is escaped on the way out: printable and on one line everywhere, no leading ``= + - @`` in a CSV cell
(a spreadsheet would run it as a formula), Markdown specials escaped in the feedback, and feedback
file names reduced to safe characters.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import re
import tempfile
from collections.abc import Callable
from pathlib import Path

from ..checker.exercises import REGISTRY, notebooks, of_notebook
from ..checker.result import STATUS_ICONS
from . import gradebook
from .options import GradingError

#: name -> the function that writes that export: ``write(conn, path, **options)``.
EXPORTS: dict[str, Callable[..., None]] = {}


def exporter(name: str):
    """Register the decorated function as the export ``name`` (a name is registered once)."""
    def register(write):
        if name in EXPORTS:
            raise ValueError(f"the export {name!r} is registered already ({EXPORTS[name].__qualname__})")
        EXPORTS[name] = write
        return write
    return register


def export(name: str, conn, path, **options) -> None:
    """Write the export ``name`` of the gradebook ``conn`` to ``path``; GradingError for a name that
    is not one."""
    if name not in EXPORTS:
        raise GradingError(f"unknown export {name!r}; the exports are {', '.join(sorted(EXPORTS))}")
    EXPORTS[name](conn, Path(path), **options)


def export_all(conn, options) -> list[str]:
    """Write every export that an option of ``options`` (a GradeOptions) gives a path, to that path,
    in the order they were registered; the names written."""
    written = [name for name in EXPORTS if getattr(options, name, None)]
    for name in written:
        export(name, conn, getattr(options, name))
    return written


def write_atomic(path: Path, text: str | bytes, mode: int | None = None) -> None:
    """Write ``text`` (UTF-8) or bytes to ``path`` through a temporary file and a rename.

    The file gets ``mode``, by default what a new file gets under the current umask (0644 for
    the usual 022), not mkstemp's private 0600: a release is meant to be read by others.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    if mode is None:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with (os.fdopen(fd, "wb") if isinstance(text, bytes) else
              os.fdopen(fd, "w", encoding="utf-8")) as f:
            f.write(text)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def printable(text, limit: int = 1000) -> str:
    """One line of text without control or bidirectional-override characters."""
    clean = "".join(ch if ch.isprintable() else " " for ch in str(text))
    return " ".join(clean.split())[:limit]


def csv_cell(text) -> str:
    """A CSV cell a spreadsheet shows as text: printable, and a leading = + - @ made harmless."""
    t = printable(text)
    return "'" + t if t[:1] in ("=", "+", "-", "@", "\t", "\r") else t


def markdown_text(text) -> str:
    """Printable text with Markdown's special characters escaped."""
    return re.sub(r"([\\`*_{}\[\]()#+\-.!|<>~])", r"\\\1", printable(text))


def safe_filename(name: str) -> str:
    """A file name from a student folder's name: safe characters, and a short hash when changed
    or when the name ends like a hash (so ``x-fb a`` -> ``x-fb_a-<hash>`` and a folder named
    ``x-fb_a-<hash>`` never share a file).

    >>> safe_filename("ann") == "ann" and safe_filename("x y") != safe_filename(safe_filename("x y"))
    True
    """
    clean = re.sub(r"[^A-Za-z0-9._-]", "_", printable(name))[:80].lstrip(".") or "student"
    if clean != name or re.search(r"-[0-9a-f]{8}$", name):
        clean += "-" + hashlib.sha256(name.encode("utf-8", "surrogateescape")).hexdigest()[:8]
    return clean


def graded_exercises(conn) -> list:
    """The exercises of the notebooks the gradebook holds (those graded), in workbook order."""
    graded = gradebook.graded_notebooks(conn)
    return [ex for nb in notebooks() if nb in graded for ex in of_notebook(nb)]


def class_totals(conn) -> tuple[dict[str, float], float, list[str]]:
    """Each student's points in the exercises graded, their maximum, and the notebooks graded in
    workbook order: the CSV's total and max, and what the LMS files hold."""
    exercises = graded_exercises(conn)
    totals = {student: sum(by_ex.get(ex.id, 0.0) for ex in exercises)
              for student, by_ex in gradebook.scores(conn).items()}
    return (totals, sum(float(ex.points) for ex in exercises),
            list(dict.fromkeys(ex.notebook for ex in exercises)))


@exporter("csv")
def export_csv(conn, path: Path) -> None:
    """One row per student: id, one column per exercise of the notebooks graded (those in the
    gradebook, in workbook order), total, max (of those exercises), notes, and ``review`` (what a
    person should look at: signs of forgery the grader found in the source)."""
    exercises = graded_exercises(conn)
    ids = [ex.id for ex in exercises]
    maxima = {ex.id: float(ex.points) for ex in exercises}
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["student", *ids, "total", "max", "notes", "review"])
    for student, by_ex in gradebook.scores(conn).items():
        notes, review = [], []
        for s in gradebook.submissions(conn, student):
            notes += [f"{s['notebook']}: {part}" for part in s["notes"]]
            review += [f"{s['notebook']}: {part}" for part in s["review"]]
        row = [by_ex.get(i, 0.0) for i in ids]
        w.writerow([csv_cell(student), *[f"{v:g}" for v in row], f"{sum(row):g}",
                    f"{sum(maxima.values()):g}", csv_cell("; ".join(notes)), csv_cell("; ".join(review))])
    write_atomic(path, buf.getvalue())




def feedback_markdown(conn, student: str) -> str:
    """The student's feedback: each exercise's status and the checker's message, and the notes on
    each notebook's file (not the reasons to review it: those are for the instructor, in the CSV)."""
    subs = gradebook.submissions(conn, student)
    total = maximum = 0.0
    lines = [f"# Feedback for {markdown_text(student)}", ""]
    for s in subs:
        lines.append(f"## {s['notebook']}")
        if s["notes"]:                            # reasons to review are the instructor's
            lines.append(f"*Note: {markdown_text('; '.join(s['notes']))}.*")
        lines.append("")
        for r in gradebook.results(conn, s["id"]):
            total += r["score"]
            maximum += r["max_score"]
            msg = printable(r["message"])
            lines.append(f"- {STATUS_ICONS.get(r['status'], '?')} **{r['exercise_id']}** "
                         f"({r['score']:g}/{r['max_score']:g}, {r['status']}): {msg}")
        lines.append("")
    lines.insert(2, f"**Total: {total:g} / {maximum:g}**\n")
    return "\n".join(lines)


@exporter("feedback")
def export_feedback(conn, folder: Path) -> None:
    for student in gradebook.students(conn):
        write_atomic(folder / f"{safe_filename(student)}.md", feedback_markdown(conn, student))


def gradescope_results(conn, student: str) -> dict:
    """One student's results in Gradescope's results.json format: one test per exercise, in
    notebook order, named by exercise and variable, with the checker's message as its output and
    the named mistake as its tag; notes on the notebooks (not submitted, timeout) in ``output``;
    the reasons to review a notebook in ``extra_data``, which the student does not see."""
    order = {ex_id: i for i, ex_id in enumerate(REGISTRY)}
    rows, notes, review = [], [], []
    for s in gradebook.submissions(conn, student):
        notes += [f"{s['notebook']}: {printable(part, 300)}" for part in s["notes"]]
        review += [f"{s['notebook']}: {printable(part, 300)}" for part in s["review"]]
        rows += gradebook.results(conn, s["id"])
    rows.sort(key=lambda r: order.get(r["exercise_id"], len(order)))
    tests = []
    for k, r in enumerate(rows, 1):
        ex = REGISTRY.get(r["exercise_id"])
        tests.append({
            "name": f"{r['exercise_id']} ({ex.variable})" if ex else r["exercise_id"],
            "number": str(k), "score": r["score"], "max_score": r["max_score"],
            "status": "passed" if r["status"] == "correct" else "failed",
            "output": f"{r['status']}: {printable(r['message'])}", "output_format": "text",
            "tags": [t for t in (r.get("diagnosis") or "").split("+") if t], "visibility": "visible"})
    out = {"score": sum(r["score"] for r in rows), "tests": tests, "output_format": "text",
           "stdout_visibility": "hidden"}
    if notes:
        out["output"] = "\n".join(notes)
    if review:                  # for the instructor (stored by Gradescope, not shown to the student)
        out["extra_data"] = {"review": review}
        tests.append({"name": "Review (instructor only)", "number": str(len(tests) + 1), "score": 0.0,
                      "max_score": 0.0, "status": "failed", "output_format": "text",
                      "visibility": "hidden",
                      "output": "Flagged for review; the score stands:\n" + "\n".join(review)})
    return out


@exporter("gradescope")
def export_gradescope(conn, path: Path) -> None:
    """Gradescope's results.json: the format itself for one student, keyed by student for several."""
    studs = gradebook.students(conn)
    data = gradescope_results(conn, studs[0]) if len(studs) == 1 else {
        s: gradescope_results(conn, s) for s in studs}
    write_atomic(path, json.dumps(data, indent=1))
