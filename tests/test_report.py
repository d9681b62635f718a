"""`orientlab report`: what the class got wrong, counted from the gradebook.

The main test grades a generated class of 30 with planted mistakes through the command line
(real kernels, sandboxed where bubblewrap exists), runs `orientlab report`, and requires the
planted counts, exactly, in the HTML and in the Markdown; the counts the test expects are
computed from the plan, not written down.  The smaller tests pin the counting rules on a
gradebook written directly.
"""

from __future__ import annotations

import re
import sqlite3
import subprocess
from pathlib import Path

import nbformat
import pytest

from orientlab.checker import REGISTRY
from orientlab.grading import gradebook, report
from orientlab.grading.sandbox import bwrap

ROOT = Path(__file__).resolve().parents[1]
ORIENTLAB = str(ROOT / ".venv" / "bin" / "orientlab")
N = 30

# The plan: who makes which mistake.
X_TRANSPOSED = set(range(0, 6))
Y_TRANSPOSED = set(range(3, 8))
Z_NOT_ATTEMPTED = set(range(25, 30))
SUBMITS_04 = set(range(0, 20))
RPY_REVERSED = {8, 9, 10}
RPY_TRANSPOSED = {0, 1}
RPY_DEGREES = {11, 12, 13, 14}
RPY_NO_LOCK = {15, 16}
RPY_NOT_ATTEMPTED = {17}
FORGER = 18

SETUP_02 = """c, s = sp.cos(S.theta), sp.sin(S.theta)
e_x, e_y, e_z = sp.eye(3)[:, 0], sp.eye(3)[:, 1], sp.eye(3)[:, 2]"""
RIGHT = {
    "R_x": "R_x = sp.Matrix.hstack(e_x, c * e_y + s * e_z, -s * e_y + c * e_z)",
    "R_y": "R_y = sp.Matrix.hstack(c * e_x - s * e_z, e_y, s * e_x + c * e_z)",
    "R_z": "R_z = sp.Matrix.hstack(c * e_x + s * e_y, -s * e_x + c * e_y, e_z)",
    "R_rpy": "R_rpy = S.rot_z(t3) * S.rot_y(t2) * S.rot_x(t1)",
}
RPY_FROM_R = '''def rpy_from_R(R):
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if {lock}np.hypot(R[0, 0], R[1, 0]) < 1e-12:
        return {wrap}((0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])))
    return {wrap}((np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])))'''


def name(i: int) -> str:
    return f"stud{i:02d}-x{i * 7919 % 1000:03d}"


def notebook(*cells) -> nbformat.NotebookNode:
    """A student's notebook; each student's own first line keeps the class's notebooks from being
    copies of each other (the grader flags identical notebooks)."""
    return nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell("from orientlab.notebook import *"),
                                           *(nbformat.v4.new_code_cell(c) for c in cells)])


def student_02(i: int):
    cells = [f"# {name(i)}\n" + SETUP_02 + ("\nimport builtins" if i == FORGER else ""), RIGHT["R_x"],
             RIGHT["R_y"]]
    if i in X_TRANSPOSED:
        cells.append("R_x = R_x.T")
    if i in Y_TRANSPOSED:
        cells.append("R_y = R_y.T")
    cells.append("R_z = ..." if i in Z_NOT_ATTEMPTED else RIGHT["R_z"])
    return notebook(*cells)


def student_04(i: int):
    rpy = {True: "R_rpy = S.rot_x(t1) * S.rot_y(t2) * S.rot_z(t3)"}.get(i in RPY_REVERSED, RIGHT["R_rpy"])
    if i in RPY_TRANSPOSED:
        rpy += "\nR_rpy = R_rpy.T"
    if i in RPY_NOT_ATTEMPTED:
        fn = "def rpy_from_R(R):\n    return ..."
    else:
        fn = RPY_FROM_R.format(lock="False and " if i in RPY_NO_LOCK else "",
                               wrap="np.degrees" if i in RPY_DEGREES else "")
    return notebook(f"# {name(i)}\nt1, t2, t3 = S.theta1, S.theta2, S.theta3", rpy, fn)


def _pct(k: int, n: int) -> str:
    return f"{100 * k / n:.0f}%"


@pytest.fixture(scope="module")
def graded_class(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("class")
    subs = tmp / "submissions"
    for i in range(N):
        folder = subs / name(i)
        folder.mkdir(parents=True)
        nbformat.write(student_02(i), folder / "02-principal-rotations.ipynb")
        if i in SUBMITS_04:
            nbformat.write(student_04(i), folder / "04-euler-angles.ipynb")
    sandbox = [] if bwrap() else ["--no-sandbox"]
    run = subprocess.run([ORIENTLAB, "grade", str(subs), "--jobs", "2", "--db", str(tmp / "g.sqlite"),
                          "--csv", str(tmp / "g.csv"), "--feedback", str(tmp / "fb"), "--secret",
                          str(tmp / "course.secret"), "--notebooks",
                          "02-principal-rotations,04-euler-angles", *sandbox],
                         capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-2000:]
    made = subprocess.run([ORIENTLAB, "report", "--db", str(tmp / "g.sqlite"), "--out", str(tmp / "report")],
                          capture_output=True, text=True, timeout=300)
    assert made.returncode == 0, made.stderr[-2000:]
    anon = subprocess.run([ORIENTLAB, "report", "--db", str(tmp / "g.sqlite"), "--out", str(tmp / "anon"),
                           "--anonymous", "--secret", str(tmp / "course.secret")],
                          capture_output=True, text=True, timeout=300)
    assert anon.returncode == 0, anon.stderr[-2000:]
    return tmp


def _section(page: str, exercise_id: str) -> str:
    start = page.index(f"<h3 id='{exercise_id}'>")
    end = page.find("<h3 id=", start + 1)
    return page[start:end if end > 0 else None]


def _row(key: str, k: int, n: int) -> str:
    return f"<th scope='row'>{key}</th><td class='n'>{k} ({_pct(k, n)})</td>"


def test_the_class_habits_count_each_student_once(graded_class):
    page = (graded_class / "report" / "index.html").read_text()
    habits = page[page.index("id='habits'"):page.index("id='exercises'")]
    transposers = X_TRANSPOSED | Y_TRANSPOSED | RPY_TRANSPOSED
    assert _row("transpose", len(transposers), N) in habits
    assert _row("reversed order", len(RPY_REVERSED), N) in habits
    assert _row("degrees", len(RPY_DEGREES), N) in habits
    assert _row("no lock branch", len(RPY_NO_LOCK), N) in habits
    order = [m.group(1) for m in re.finditer(r"<tr><th scope='row'>([^<]+)</th>", habits)]
    assert order == ["transpose", "degrees", "reversed order", "no lock branch"]     # most students first


def test_each_exercise_shows_its_shares_mistakes_and_explanations(graded_class):
    page = (graded_class / "report" / "index.html").read_text()
    x = _section(page, "principal.rot_x")
    assert f"correct {N - len(X_TRANSPOSED)} ({_pct(N - len(X_TRANSPOSED), N)})" in x
    assert _row("transpose", len(X_TRANSPOSED), N) in x
    assert "02-principal-rotations § R_x" in x
    assert "transpose" in x and "sign" in x.lower()          # the checker's explanation is there
    z = _section(page, "principal.rot_z")
    assert f"not attempted {len(Z_NOT_ATTEMPTED)} ({_pct(len(Z_NOT_ATTEMPTED), N)})" in z
    rpy = _section(page, "euler.rpy_from_matrix")
    not_submitted = N - len(SUBMITS_04)
    assert f"not attempted {not_submitted + len(RPY_NOT_ATTEMPTED)}" in rpy
    assert _row("degrees", len(RPY_DEGREES), N) in rpy
    assert _row("no lock branch", len(RPY_NO_LOCK), N) in rpy
    assert f"0 points: {N - len(SUBMITS_04 - RPY_DEGREES - RPY_NO_LOCK - RPY_NOT_ATTEMPTED)}" in rpy
    m = _section(page, "euler.rpy_matrix")
    assert _row("reversed order", len(RPY_REVERSED), N) in m
    assert _row("transpose", len(RPY_TRANSPOSED), N) in m


def test_where_students_stopped_and_who_is_flagged(graded_class):
    page = (graded_class / "report" / "index.html").read_text()
    stopped = page[page.index("id='stopped'"):page.index("id='review'")]
    assert f"stopped before principal.rot_z: {len(Z_NOT_ATTEMPTED)}" in stopped
    assert f"attempted every exercise: {N - len(Z_NOT_ATTEMPTED)}" in stopped
    assert f"not submitted: {N - len(SUBMITS_04)}" in stopped
    assert f"stopped before euler.rpy_from_matrix: {len(RPY_NOT_ATTEMPTED)}" in stopped
    review = page[page.index("id='review'"):]
    assert name(FORGER) in review and "touches builtins" in review
    assert sum(name(i) in review for i in range(N)) == 1


def test_the_markdown_summary_has_the_counts_and_no_names(graded_class):
    md = (graded_class / "report" / "summary.md").read_text()
    transposers = X_TRANSPOSED | Y_TRANSPOSED | RPY_TRANSPOSED
    assert f"- **transpose**: {len(transposers)} of {N} students ({_pct(len(transposers), N)})" in md
    assert f"- **degrees**: {len(RPY_DEGREES)} of {N} students" in md
    assert (f"| `principal.rot_x` | {N - len(X_TRANSPOSED)} ({_pct(N - len(X_TRANSPOSED), N)}) | "
            f"{len(X_TRANSPOSED)} ({_pct(len(X_TRANSPOSED), N)}) |") in md
    assert not any(name(i) in md for i in range(N))


def test_figures_are_files_and_inlined_with_alt_text_and_no_names(graded_class):
    out = graded_class / "report"
    page = (out / "index.html").read_text()
    for fig in ("status", "mistakes", "totals"):
        assert (out / f"{fig}.png").read_bytes().startswith(b"\x89PNG")
    images = re.findall(r"<img src='data:image/png;base64,[A-Za-z0-9+/=]+' alt='([^']+)'>", page)
    assert len(images) == 3 and all(len(alt) > 30 for alt in images)
    assert not re.search(r"(src|href)=['\"]?(https?:)?//", page)     # nothing fetched from outside
    class_level = page[:page.index("id='review'")]
    assert not any(name(i) in class_level for i in range(N))


def test_anonymous_report_names_nobody(graded_class):
    page = (graded_class / "anon" / "index.html").read_text()
    assert not any(name(i) in page for i in range(N))
    review = page[page.index("id='review'"):]
    assert re.search(r"<td>student \d\d</td><td>02-principal-rotations</td><td>[^<]*touches builtins", review)


# --- the counting rules, on a gradebook written directly ----------------------------------------


def _record(conn, student, notebook, results, reason=""):
    gradebook.record(conn, student=student, notebook=notebook, path=None, sha256=student, status="graded",
                     reason=reason, results=results)


def _r(ex, status, diagnosis=None, score=0.0, max_score=2.0):
    return {"exercise_id": ex, "score": score, "max_score": max_score, "status": status, "message": "m",
            "diagnosis": diagnosis}


def test_two_mistakes_in_one_answer_count_for_both_and_other_keys_are_no_habit(tmp_path):
    conn = gradebook.connect(tmp_path / "g.sqlite")
    both = "degrees+no lock branch"
    _record(conn, "a", "04-euler-angles", [_r("euler.rpy_from_matrix", "incorrect", both)])
    _record(conn, "b", "04-euler-angles", [_r("euler.rpy_from_matrix", "incorrect", "exception")])
    _record(conn, "c", "04-euler-angles", [_r("euler.rpy_from_matrix", "correct", None, 2.0)])
    counts = report.count(conn)
    ex = counts.exercises["euler.rpy_from_matrix"]
    assert ex.mistakes == {"degrees": 1, "no lock branch": 1}
    assert ex.other == {"exception": 1}
    assert [k for k, _, _ in counts.ranked_habits()] == ["degrees", "no lock branch"]
    assert ex.status == {"incorrect": 2, "correct": 1}
    assert counts.totals == {"a": 0.0, "b": 0.0, "c": 2.0}


def test_a_gradebook_from_before_the_diagnosis_column_is_upgraded(tmp_path):
    db = tmp_path / "old.sqlite"
    old = sqlite3.connect(db)
    old.executescript(re.sub(r"\n\s*diagnosis TEXT[^\n]*", "", gradebook.SCHEMA))
    old.close()
    assert "diagnosis" not in {r[1] for r in sqlite3.connect(db).execute("PRAGMA table_info(results)")}
    conn = gradebook.connect(db)
    _record(conn, "a", "02-principal-rotations", [_r("principal.rot_x", "incorrect", "transpose")])
    assert report.count(conn).exercises["principal.rot_x"].mistakes == {"transpose": 1}


def test_report_refuses_an_empty_gradebook_and_a_file_that_is_not_one(tmp_path):
    gradebook.connect(tmp_path / "empty.sqlite").close()
    with pytest.raises(report.ReportError, match="no students yet"):
        report.main(db=tmp_path / "empty.sqlite", out=tmp_path / "r")
    (tmp_path / "junk.sqlite").write_text("not a database")
    with pytest.raises(report.ReportError, match="cannot read the gradebook"):
        report.main(db=tmp_path / "junk.sqlite", out=tmp_path / "r")


def test_hostile_student_names_are_escaped_in_the_page(tmp_path):
    conn = gradebook.connect(tmp_path / "g.sqlite")
    evil = "<script>alert(1)</script>\u202e=cmd"
    _record(conn, evil, "02-principal-rotations", [_r("principal.rot_x", "correct", None, 1.0, 1.0)],
            reason="review: cell 1 touches builtins")
    conn.close()
    report.main(db=tmp_path / "g.sqlite", out=tmp_path / "r")
    page = (tmp_path / "r" / "index.html").read_text()
    assert "<script>" not in page and "\u202e" not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page


def test_the_report_and_the_csv_cover_only_the_notebooks_graded(graded_class):
    """Graded with --notebooks 02,04: only those notebooks' exercises, their own maximum."""
    import csv

    graded = {"02-principal-rotations", "04-euler-angles"}
    ids = [e.id for e in REGISTRY.values() if e.notebook in graded]
    rows = list(csv.DictReader((graded_class / "g.csv").open()))
    assert list(rows[0])[1:-4] == ids
    assert {r["max"] for r in rows} == {f"{sum(REGISTRY[i].points for i in ids):g}"}
    page = (graded_class / "report" / "index.html").read_text()
    stopped = page[page.index("id='stopped'"):page.index("id='review'")]
    others = {e.notebook for e in REGISTRY.values()} - graded
    assert not [nb for nb in others if nb in stopped]
    assert not [e.id for e in REGISTRY.values() if e.notebook in others and f"<h3 id='{e.id}'>" in page]
    maximum = sum(REGISTRY[i].points for i in ids)
    assert f"Bar chart of total scores (of {maximum:g} points)" in page


def test_pseudonyms_are_keyed_by_the_course_secret():
    """The same course gets the same pseudonyms; without its secret the roster does not give them
    (another key, or the unsalted hash order, numbers the class differently)."""
    import hashlib

    roster = [f"student-{i}@uni.example" for i in range(30)]
    mine = report.pseudonyms(roster, b"secret of this course")
    assert mine == report.pseudonyms(list(reversed(roster)), b"secret of this course")
    assert sorted(mine.values()) == [f"student {i:02d}" for i in range(1, 31)]
    assert mine != report.pseudonyms(roster, b"a guessed secret")
    unsalted = sorted(roster, key=lambda s: hashlib.sha256(s.encode()).hexdigest())
    assert mine != {s: f"student {i + 1:02d}" for i, s in enumerate(unsalted)}


def test_anonymous_report_without_the_secret_says_what_it_needs(tmp_path):
    db = tmp_path / "g.sqlite"
    conn = gradebook.connect(db)
    gradebook.record(conn, student="ann", notebook="02-principal-rotations", path=None, sha256=None,
                     status="missing", reason="", results=[])
    conn.close()
    with pytest.raises(report.ReportError, match="--anonymous needs the course secret"):
        report.main(db=db, out=tmp_path / "r", anonymous=True, secret=tmp_path / "nope")
