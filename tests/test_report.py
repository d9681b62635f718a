"""`orientlab report`: what the class got wrong, counted from the gradebook.

The main tests grade a generated class of 30 with planted mistakes through the command line
(real kernels, sandboxed where bubblewrap exists), run `orientlab report`, and require the planted
counts, exactly, in the HTML (read as tables), the Markdown and the LMS files: the per-student
table and the office-hour lists match the plan student by student.  What the tests expect is
computed from the plan and from the registry's labels, not written down.  The smaller tests pin
the counting rules on gradebooks written directly.
"""

from __future__ import annotations

import csv
import html
import re
import sqlite3
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import nbformat
import pytest

from orientlab.checker import REGISTRY
from orientlab.checker.exercises.base import UNNAMED
from orientlab.grading import cli, gradebook, report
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


def label(exercise_id: str, key: str) -> str:
    """The plain-words label of the (first) diagnosis ``key`` of an exercise."""
    return next(d.label for d in REGISTRY[exercise_id].diagnoses if d.key == key)


SINES = label("principal.rot_x", "transpose")
assert SINES == label("principal.rot_y", "transpose")
FIXED = label("euler.rpy_matrix", "reversed order")
RPY_INVERSE = label("euler.rpy_matrix", "transpose")
DEGREES = label("euler.rpy_from_matrix", "degrees")
NO_LOCK = label("euler.rpy_from_matrix", "no lock branch")

#: label -> exercise -> the students of the plan who make that mistake there
PLANNED = {SINES: {"principal.rot_x": X_TRANSPOSED, "principal.rot_y": Y_TRANSPOSED},
           FIXED: {"euler.rpy_matrix": RPY_REVERSED}, RPY_INVERSE: {"euler.rpy_matrix": RPY_TRANSPOSED},
           DEGREES: {"euler.rpy_from_matrix": RPY_DEGREES},
           NO_LOCK: {"euler.rpy_from_matrix": RPY_NO_LOCK}}
GRADED_IDS = [e.id for e in REGISTRY.values() if e.notebook in ("02-principal-rotations", "04-euler-angles")]


def planned_students(mistake: str) -> set[int]:
    return set().union(*PLANNED[mistake].values())


def planned_answer(i: int, exercise_id: str) -> tuple[str, str]:
    """(status, what the per-student table says) for student i of the plan."""
    wrong = {e: m for m, by_ex in PLANNED.items() for e, who in by_ex.items() if i in who}
    if exercise_id.startswith("euler.") and i not in SUBMITS_04:
        return "not submitted", "not submitted"
    if (exercise_id == "principal.rot_z" and i in Z_NOT_ATTEMPTED) or \
            (exercise_id == "euler.rpy_from_matrix" and i in RPY_NOT_ATTEMPTED):
        return "not-attempted", "not attempted"
    if exercise_id in wrong:
        return "incorrect", wrong[exercise_id]
    return "correct", "correct"


def planned_total(i: int) -> float:
    return sum(REGISTRY[e].points for e in GRADED_IDS if planned_answer(i, e)[0] == "correct")


class Tables(HTMLParser):
    """Every table of a page: the heading (h2 id, h3 text) it is under, its class, and its rows as
    lists of (tag, attributes, text) cells."""

    def __init__(self, page: str):
        super().__init__()
        self.tables, self._h2, self._h3, self._in_h3, self._cell = [], None, "", False, None
        self.feed(page)

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "h2":
            self._h2, self._h3 = a.get("id"), ""
        elif tag == "h3":
            self._in_h3, self._h3 = True, ""
        elif tag == "table":
            self.tables.append({"h2": self._h2, "h3": self._h3, "class": a.get("class", ""), "rows": []})
        elif tag == "tr" and self.tables:
            self.tables[-1]["rows"].append([])
        elif tag in ("td", "th") and self.tables:
            self._cell = [tag, a, ""]

    def handle_endtag(self, tag):
        if tag == "h3":
            self._in_h3 = False
        elif tag in ("td", "th") and self._cell:
            self._cell[2] = " ".join(self._cell[2].split())
            self.tables[-1]["rows"][-1].append(tuple(self._cell))
            self._cell = None

    def handle_data(self, data):
        if self._in_h3:
            self._h3 += data
        if self._cell:
            self._cell[2] += data

    def find(self, h2: str, cls: str = "", h3: str | None = None) -> list[list[tuple]]:
        """The body rows of the one table under ``h2`` (and ``h3``) whose class has ``cls``."""
        found = [t for t in self.tables if t["h2"] == h2 and cls in t["class"].split() + [""]
                 and (h3 is None or t["h3"].strip() == h3)]
        assert len(found) == 1, (h2, cls, h3, [(t["h2"], t["h3"], t["class"]) for t in self.tables])
        return found[0]["rows"][1:]


def _text(rows) -> list[list[str]]:
    return [[c[2] for c in row] for row in rows]


def _section(page: str, exercise_id: str) -> str:
    start = page.index(f"<h3 id='{exercise_id}'>")
    end = page.find("<h3", start + 1)
    return page[start:end if end > 0 else None]


def _page(graded_class, folder="report") -> str:
    return (graded_class / folder / "index.html").read_text()


@pytest.mark.kernel
def test_the_class_habits_are_plain_words_and_count_each_student_once(graded_class):
    rows = _text(Tables(_page(graded_class)).find("habits"))
    expected = sorted(PLANNED, key=lambda m: (-len(planned_students(m)), m))   # most students first
    assert [r[0] for r in rows] == expected
    for mistake, students, where, _ in rows:
        k = len(planned_students(mistake))
        assert students == f"{k} ({_pct(k, N)})"
        # the exercises in workbook order, each with its own number of students
        assert where == ", ".join(f"{e} ({len(who)})" for e, who in PLANNED[mistake].items())
    assert not {"transpose", "reversed order", "degrees", "no lock branch"} & {r[0] for r in rows}


@pytest.mark.kernel
def test_each_exercise_shows_its_shares_mistakes_and_what_students_were_told(graded_class):
    page = _page(graded_class)
    tables = Tables(page)
    x = _section(page, "principal.rot_x")
    assert f"correct {N - len(X_TRANSPOSED)} ({_pct(N - len(X_TRANSPOSED), N)})" in x
    assert "1 point " in x and "1 points" not in page
    assert "02-principal-rotations § R_x" in x
    told = next(d.message for d in REGISTRY["principal.rot_x"].diagnoses if d.key == "transpose")
    rows = _text(tables.find("exercises", h3="principal.rot_x: R_x, 1 point (02-principal-rotations § R_x)"))
    k = len(X_TRANSPOSED)
    assert rows == [[SINES, f"{k} ({_pct(k, N)})", f"{told} ({k} answers)"]]
    z = _section(page, "principal.rot_z")
    assert f"not attempted {len(Z_NOT_ATTEMPTED)} ({_pct(len(Z_NOT_ATTEMPTED), N)})" in z
    rpy = _section(page, "euler.rpy_from_matrix")
    not_submitted = N - len(SUBMITS_04)
    assert f"not attempted {not_submitted + len(RPY_NOT_ATTEMPTED)}" in rpy
    wrong = N - len(SUBMITS_04 - RPY_DEGREES - RPY_NO_LOCK - RPY_NOT_ATTEMPTED)
    assert f"0 points: {wrong}, 2 points: {N - wrong}" in rpy
    for h3, exercise_id in (("euler.rpy_from_matrix: rpy_from_R", "euler.rpy_from_matrix"),
                            ("euler.rpy_matrix: R_rpy", "euler.rpy_matrix")):
        heading = next(t["h3"].strip() for t in tables.tables if t["h3"].startswith(h3))
        got = {r[0]: r[1] for r in _text(tables.find("exercises", h3=heading))}
        assert got == {m: f"{len(by[exercise_id])} ({_pct(len(by[exercise_id]), N)})"
                       for m, by in PLANNED.items() if exercise_id in by}


@pytest.mark.kernel
def test_where_students_stopped_in_exercise_order_and_who_is_flagged(graded_class):
    tables = Tables(_page(graded_class))
    assert _text(tables.find("stopped", h3="02-principal-rotations")) == [
        ["stopped before principal.rot_z", str(len(Z_NOT_ATTEMPTED))],
        ["attempted every exercise", str(N - len(Z_NOT_ATTEMPTED))]]
    assert _text(tables.find("stopped", h3="04-euler-angles")) == [
        ["not submitted", str(N - len(SUBMITS_04))],
        ["stopped before euler.rpy_from_matrix", str(len(RPY_NOT_ATTEMPTED))],
        ["attempted every exercise", str(len(SUBMITS_04 - RPY_NOT_ATTEMPTED))]]
    review = _text(tables.find("review"))
    assert len(review) == 1 and review[0][:2] == [name(FORGER), "02-principal-rotations"]
    assert "touches builtins" in review[0][2]


@pytest.mark.kernel
def test_the_per_student_table_matches_the_plan(graded_class):
    rows = Tables(_page(graded_class)).find("students", "students")
    got = {row[0][2]: row[1:] for row in rows}
    assert list(got) == [name(i) for i in range(N)]                 # sorted by name, every student
    for i in range(N):
        total, *cells = got[name(i)]
        assert total[2] == f"{planned_total(i):g}", name(i)
        for exercise_id, (_, attrs, text) in zip(GRADED_IDS, cells, strict=True):
            status, words = planned_answer(i, exercise_id)
            assert (attrs["class"], text[2:]) == (status, words), (name(i), exercise_id)


@pytest.mark.kernel
def test_on_paper_each_student_is_a_line_of_what_was_not_correct(graded_class):
    items = dict(re.findall(r"<li data-student='([^']+)'>(.*?)</li>", _page(graded_class)))
    assert list(items) == [name(i) for i in range(N)]
    maximum = sum(REGISTRY[e].points for e in GRADED_IDS)
    for i in range(N):
        text = html.unescape(re.sub(r"<[^>]+>", "", items[name(i)]))
        missed = [(e, words) for e in GRADED_IDS
                  for status, words in [planned_answer(i, e)] if status != "correct"]
        assert text.startswith(f"{name(i)}, {planned_total(i):g} of {maximum:g} points: "), text
        assert [e for e in GRADED_IDS if e in text] == [e for e, _ in missed], text
        assert all(words in text for _, words in missed) and (missed or text.endswith("all correct"))


@pytest.mark.kernel
def test_office_hour_invitations_list_exactly_the_students_of_each_mistake(graded_class):
    rows = Tables(_page(graded_class)).find("invitations")
    got = {row[0][2]: (row[1][2], row[2][2], set(row[3][2].split(", "))) for row in rows}
    assert set(got) == set(PLANNED)
    for mistake in PLANNED:
        who = {name(i) for i in planned_students(mistake)}
        assert got[mistake] == (", ".join(PLANNED[mistake]), str(len(who)), who)


@pytest.mark.kernel
def test_the_lms_files_hold_the_planned_totals_and_nothing_else(graded_class):
    maximum = sum(REGISTRY[e].points for e in GRADED_IDS)
    canvas = list(csv.reader((graded_class / "report" / "lms-canvas.csv").open(newline="")))
    assert canvas[0] == ["Student", "ID", "SIS User ID", "SIS Login ID", "Section",
                         "orientlab 02-principal-rotations, 04-euler-angles"]
    assert canvas[1] == ["Points Possible", "", "", "", "", f"{maximum:g}"]
    assert canvas[2:] == [[name(i), "", "", name(i), "", f"{planned_total(i):g}"] for i in range(N)]
    moodle = list(csv.reader((graded_class / "report" / "lms-moodle.csv").open(newline="")))
    assert moodle == [["Student", canvas[0][-1]], *([name(i), f"{planned_total(i):g}"] for i in range(N))]
    grades = {r["student"]: r["total"] for r in csv.DictReader((graded_class / "g.csv").open())}
    assert grades == {r[0]: r[1] for r in moodle[1:]}                # the same totals as grades.csv


@pytest.mark.kernel
def test_the_markdown_summary_has_the_counts_and_no_names(graded_class):
    md = (graded_class / "report" / "summary.md").read_text()
    k = len(planned_students(SINES))
    assert f"- **{SINES}**: {k} of {N} students ({_pct(k, N)})" in md
    assert f"- **{DEGREES}**: {len(RPY_DEGREES)} of {N} students" in md
    assert (f"| `principal.rot_x` | {N - len(X_TRANSPOSED)} ({_pct(N - len(X_TRANSPOSED), N)}) | "
            f"{len(X_TRANSPOSED)} ({_pct(len(X_TRANSPOSED), N)}) |") in md
    assert not any(name(i) in md for i in range(N))


@pytest.mark.kernel
def test_figures_are_files_and_inlined_with_alt_text_and_no_names(graded_class):
    out = graded_class / "report"
    page = (out / "index.html").read_text()
    for fig in ("status", "mistakes", "totals"):
        assert (out / f"{fig}.png").read_bytes().startswith(b"\x89PNG")
    images = re.findall(r"<img src='data:image/png;base64,[A-Za-z0-9+/=]+' alt='([^']+)'>", page)
    assert len(images) == 3 and all(len(alt) > 30 for alt in images)
    assert not re.search(r"(src|href)=['\"]?(https?:)?//", page)     # nothing fetched from outside
    class_level = page[:page.index("id='students'")]
    assert not any(name(i) in class_level for i in range(N))


@pytest.mark.kernel
def test_every_bar_has_its_number(graded_class):
    """Each status segment's count is written in it or under its bar; each total and each mistake
    bar has its count."""
    import matplotlib

    counts = report.read_counts(graded_class / "g.sqlite")
    with matplotlib.rc_context(report.FIG_RC):
        fig, _ = report.status_figure(counts)
        ax = fig.axes[0]
        for row, e in enumerate(e for e in counts.exercises.values() if e.total):
            said = " ".join(t.get_text() for t in ax.texts if abs(t.get_position()[1] - row) < 0.5)
            for status in report.STATUSES:
                if e.status[status]:
                    assert re.search(rf"(^|\s){e.status[status]}(\s|$)", said), (e.id, status, said)
        fig, _ = report.totals_figure(counts)
        from collections import Counter
        shown = sorted(int(t.get_text()) for t in fig.axes[0].texts)
        assert shown == sorted(Counter(counts.totals.values()).values())
        fig, _ = report.mistakes_figure(counts)
        shown = [t.get_text() for t in fig.axes[0].texts]
        assert shown == [f"{len(planned_students(m))} ({_pct(len(planned_students(m)), N)})"
                         for m in sorted(PLANNED, key=lambda m: (-len(planned_students(m)), m))]


@pytest.mark.kernel
def test_anonymous_report_names_nobody_and_leaves_out_the_per_student_parts(graded_class):
    page = _page(graded_class, "anon")
    assert not any(name(i) in page for i in range(N))
    assert "id='students'" not in page and "id='invitations'" not in page
    assert not list((graded_class / "anon").glob("lms-*.csv"))
    review = page[page.index("id='review'"):]
    assert re.search(r"<th scope='row'>student \d\d</th><td data-label='notebook'>02-principal-rotations"
                     r"</td><td data-label='why'>[^<]*touches builtins", review)


# --- a second run, side by side ------------------------------------------------------------------

SECTION_B = 10
B_X_TRANSPOSED = {0, 1, 2, 3, 4}              # half of section B
B_POINT_TRANSPOSED = {5}                      # an exercise the first run did not grade


def _section_b(path: Path) -> None:
    conn = gradebook.connect(path)
    for i in range(SECTION_B):
        x = _r("principal.rot_x", "incorrect", "transpose") if i in B_X_TRANSPOSED else \
            _r("principal.rot_x", "correct", None, 1.0)
        _record(conn, f"b{i}", "02-principal-rotations", [x])
        point = _r("composition.point", "incorrect", "transpose") if i in B_POINT_TRANSPOSED else \
            _r("composition.point", "correct", None, 1.0)
        _record(conn, f"b{i}", "03-points-and-composition", [point])
    conn.close()


@pytest.mark.kernel
def test_compare_puts_two_runs_side_by_side_per_mistake(graded_class, tmp_path):
    _section_b(tmp_path / "b.sqlite")
    report.main(db=graded_class / "g.sqlite", out=tmp_path / "r", compare=tmp_path / "b.sqlite")
    rows = {r[0]: r[1:] for r in _text(Tables((tmp_path / "r" / "index.html").read_text()).find("compare"))}
    a_sines, b_sines = len(planned_students(SINES)), len(B_X_TRANSPOSED)
    assert rows[SINES] == [f"{a_sines} ({_pct(a_sines, N)})", f"{b_sines} ({_pct(b_sines, SECTION_B)})",
                           f"{100 * a_sines / N - 100 * b_sines / SECTION_B:+.0f}"]
    point = label("composition.point", "transpose")
    assert rows[point] == ["not graded", f"1 ({_pct(1, SECTION_B)})", ""]   # run A has no notebook 03
    assert rows[DEGREES] == [f"{len(RPY_DEGREES)} ({_pct(len(RPY_DEGREES), N)})", "not graded", ""]
    assert set(rows) == set(PLANNED) | {point}


def test_compare_refuses_a_file_that_is_not_a_gradebook_and_leaves_it_alone(tmp_path):
    _section_b(tmp_path / "a.sqlite")
    (tmp_path / "grades.csv").write_text("student,total\nann,3\n")
    with pytest.raises(report.ReportError, match=r"--compare .*grades\.csv is not a gradebook .*expected "
                                                 r"the SQLite gradebook that `orientlab grade` writes"):
        report.main(db=tmp_path / "a.sqlite", out=tmp_path / "r", compare=tmp_path / "grades.csv")
    other = tmp_path / "other.sqlite"
    sqlite3.connect(other).execute("CREATE TABLE notes (x TEXT)").connection.commit()
    before = other.read_bytes()
    with pytest.raises(report.ReportError, match="is not a gradebook \\(no table results, students, "
                                                 "submissions\\)"):
        report.main(db=tmp_path / "a.sqlite", out=tmp_path / "r", compare=other)
    assert other.read_bytes() == before                              # nothing written into it
    with pytest.raises(report.ReportError, match="--compare: no gradebook at"):
        report.main(db=tmp_path / "a.sqlite", out=tmp_path / "r", compare=tmp_path / "none.sqlite")


def test_report_flags_reach_report_main(monkeypatch, tmp_path):
    seen = {}
    monkeypatch.setattr(report, "main", lambda **kw: seen.update(kw) or [tmp_path / "index.html"])
    assert cli.main(["report", "--compare", "b.sqlite", "--assignment", "Lab 2"]) == 0
    assert seen["compare"] == "b.sqlite" and seen["assignment"] == "Lab 2"


# --- the counting rules, on a gradebook written directly ----------------------------------------


def _record(conn, student, notebook, results, reason=""):
    gradebook.record(conn, student=student, notebook=notebook, path=None, sha256=student, status="graded",
                     reason=reason, results=results)


def _r(ex, status, diagnosis=None, score=0.0, max_score=2.0, message="m"):
    return {"exercise_id": ex, "score": score, "max_score": max_score, "status": status, "message": message,
            "diagnosis": diagnosis}


def test_two_mistakes_in_one_answer_count_for_both_and_other_keys_are_no_habit(tmp_path):
    conn = gradebook.connect(tmp_path / "g.sqlite")
    both = "degrees+no lock branch"
    _record(conn, "a", "04-euler-angles", [_r("euler.rpy_from_matrix", "incorrect", both)])
    _record(conn, "b", "04-euler-angles", [_r("euler.rpy_from_matrix", "incorrect", "exception")])
    _record(conn, "c", "04-euler-angles", [_r("euler.rpy_from_matrix", "correct", None, 2.0)])
    counts = report.count(conn)
    ex = counts.exercises["euler.rpy_from_matrix"]
    assert ex.mistakes == {DEGREES: 1, NO_LOCK: 1}
    assert ex.other == {"exception": 1}
    assert [k for k, _, _ in counts.ranked_habits()] == sorted([DEGREES, NO_LOCK])
    assert ex.status == {"incorrect": 2, "correct": 1}
    assert counts.totals == {"a": 0.0, "b": 0.0, "c": 2.0}
    assert counts.answers["b"]["euler.rpy_from_matrix"].mistakes == (UNNAMED["exception"],)


def _message(exercise_id, key, which=0):
    return [d.message for d in REGISTRY[exercise_id].diagnoses if d.key == key][which]


def test_each_explanation_students_were_shown_is_counted_under_its_own_mistake(tmp_path):
    """composition.compose has three 'transpose' diagnoses: the result transposed, or one factor
    (R_ab^T or R_bc^T). They are two mistakes, and the report shows the message each student read."""
    conn = gradebook.connect(tmp_path / "g.sqlite")
    ex = "composition.compose"
    whole, first, second = (_message(ex, "transpose", k) for k in range(3))
    for student, message in (("a", first), ("b", first), ("c", second), ("d", whole)):
        _record(conn, student, "03-points-and-composition",
                [_r(ex, "incorrect", "transpose", message=message)])
    counts = report.count(conn)
    factor, inverse = label(ex, "transpose"), [d.label for d in REGISTRY[ex].diagnoses
                                               if d.key == "transpose"][1]
    e = counts.exercises[ex]
    assert factor != inverse
    assert e.mistakes == {factor: 1, inverse: 3}
    assert e.told[inverse] == {first: 2, second: 1} and e.told[factor] == {whole: 1}


def test_one_key_in_different_exercises_is_different_mistakes_and_one_label_is_one_habit(tmp_path):
    """'transpose' is R^T x in composition.point, the sign of the sin term in Rodrigues and q* p q
    in the quaternion's matrix: three mistakes. q* p q in rotate_point (key 'conjugate') is the same
    misconception as in the matrix: one habit, the student counted once."""
    conn = gradebook.connect(tmp_path / "g.sqlite")
    _record(conn, "a", "03-points-and-composition", [_r("composition.point", "incorrect", "transpose")])
    _record(conn, "a", "05-axis-angle", [_r("axis_angle.rodrigues", "incorrect", "transpose")])
    _record(conn, "a", "06-unit-quaternions", [_r("quaternion.to_matrix", "incorrect", "transpose"),
                                                _r("quaternion.rotate", "incorrect", "conjugate")])
    habits = {k: (len(who), list(by_ex)) for k, who, by_ex in report.count(conn).ranked_habits()}
    q_star = label("quaternion.to_matrix", "transpose")
    assert q_star == label("quaternion.rotate", "conjugate")
    assert habits == {label("composition.point", "transpose"): (1, ["composition.point"]),
                      label("axis_angle.rodrigues", "transpose"): (1, ["axis_angle.rodrigues"]),
                      q_star: (1, ["quaternion.rotate", "quaternion.to_matrix"])}


def test_tables_list_exercises_in_workbook_order_not_by_count(tmp_path):
    conn = gradebook.connect(tmp_path / "g.sqlite")
    for i in range(4):
        x = _r("principal.rot_x", "incorrect", "transpose") if i == 0 else _r("principal.rot_x", "correct")
        _record(conn, f"s{i}", "02-principal-rotations", [x, _r("principal.rot_y", "incorrect", "transpose")])
    conn.close()
    report.main(db=tmp_path / "g.sqlite", out=tmp_path / "r")
    rows = _text(Tables((tmp_path / "r" / "index.html").read_text()).find("habits"))
    assert rows[0][2] == "principal.rot_x (1), principal.rot_y (4)"


def test_every_diagnosis_has_a_plain_words_label():
    """A label is words a student would use, never the internal key (no 'V for V^T', 'nan at
    identity', 'gram-schmidt' headings); what the checker names without a diagnosis has one too."""
    for ex in REGISTRY.values():
        for d in ex.diagnoses:
            assert d.label and d.label != d.key and " " in d.label, (ex.id, d.key)
            assert d.label.lower() not in {"v for v^t", "nan at identity", "gram-schmidt", "transpose"}
    assert all(" " in words for words in UNNAMED.values())


def test_a_gradebook_from_before_the_diagnosis_column_is_upgraded(tmp_path):
    db = tmp_path / "old.sqlite"
    old = sqlite3.connect(db)
    old.executescript(re.sub(r"\n\s*diagnosis TEXT[^\n]*", "", gradebook.SCHEMA))
    old.close()
    assert "diagnosis" not in {r[1] for r in sqlite3.connect(db).execute("PRAGMA table_info(results)")}
    conn = gradebook.connect(db)
    _record(conn, "a", "02-principal-rotations", [_r("principal.rot_x", "incorrect", "transpose")])
    assert report.count(conn).exercises["principal.rot_x"].mistakes == {SINES: 1}


def test_report_refuses_an_empty_gradebook_and_a_file_that_is_not_one(tmp_path):
    gradebook.connect(tmp_path / "empty.sqlite").close()
    with pytest.raises(report.ReportError, match="no students yet"):
        report.main(db=tmp_path / "empty.sqlite", out=tmp_path / "r")
    (tmp_path / "junk.sqlite").write_text("not a database")
    with pytest.raises(report.ReportError, match="junk.sqlite is not a gradebook"):
        report.main(db=tmp_path / "junk.sqlite", out=tmp_path / "r")


def test_hostile_student_names_are_escaped_in_the_page_and_the_lms_files(tmp_path):
    conn = gradebook.connect(tmp_path / "g.sqlite")
    evil = "<script>alert(1)</script>\u202e=cmd"
    _record(conn, evil, "02-principal-rotations", [_r("principal.rot_x", "correct", None, 1.0, 1.0)],
            reason="review: cell 1 touches builtins")
    _record(conn, "=HYPERLINK(1)", "02-principal-rotations", [_r("principal.rot_x", "correct", None, 1.0)])
    conn.close()
    report.main(db=tmp_path / "g.sqlite", out=tmp_path / "r")
    page = (tmp_path / "r" / "index.html").read_text()
    assert "<script>alert" not in page and "\u202e" not in page
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in page
    for lms in ("lms-canvas.csv", "lms-moodle.csv"):
        cells = [c for row in csv.reader((tmp_path / "r" / lms).open()) for c in row]
        assert "'=HYPERLINK(1)" in cells and not any(c.startswith("=") for c in cells)


@pytest.mark.kernel
def test_the_report_and_the_csv_cover_only_the_notebooks_graded(graded_class):
    """Graded with --notebooks 02,04: only those notebooks' exercises, their own maximum."""
    graded = {"02-principal-rotations", "04-euler-angles"}
    ids = [e.id for e in REGISTRY.values() if e.notebook in graded]
    rows = list(csv.DictReader((graded_class / "g.csv").open()))
    assert list(rows[0])[1:-4] == ids
    assert {r["max"] for r in rows} == {f"{sum(REGISTRY[i].points for i in ids):g}"}
    page = _page(graded_class)
    stopped = page[page.index("id='stopped'"):page.index("id='students'")]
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


def test_plural_says_1_point_and_2_points():
    assert [report.plural(k, "point") for k in (0, 1, 2, 0.5)] == ["0 points", "1 point", "2 points",
                                                                    "0.5 points"]


def test_every_value_in_the_page_is_escaped_unless_it_is_markup(tmp_path):
    """The page is rendered from templates that escape every value: a student's name and a reason
    to review that quote HTML, and a name that closes an attribute, stay text everywhere."""
    assert report.render("<p title='$t'>$x $y</p>", t="a'b", x="<b>", y=report.Markup("<i>y</i>")) == \
        "<p title='a&#x27;b'>&lt;b&gt; <i>y</i></p>"
    conn = gradebook.connect(tmp_path / "g.sqlite")
    evil = "<script>alert(1)</script>"
    quote = "x' onmouseover='alert(2)"
    for who in (evil, quote):
        _record(conn, who, "02-principal-rotations", [_r("principal.rot_x", "incorrect", "transpose")],
                reason=f"review: the same cells as {evil!r}")
    counts = report.count(conn)
    conn.close()

    class Tags(HTMLParser):
        def __init__(self, page):
            super().__init__()
            self.tags = []
            self.feed(page)

        def handle_starttag(self, tag, attrs):
            self.tags.append((tag, dict(attrs)))

    for page in (report.html_page(counts, {}), report.html_page(counts, {}, None, (counts, (evil, quote)))):
        tags = Tags(page).tags
        assert [t for t, _ in tags].count("script") == 1            # the page's own sorting script
        assert not [a for _, attrs in tags for a in attrs if a.startswith("on")]
        assert {a["data-student"] for t, a in tags if "data-student" in a} == {evil, quote}
        assert page.count(html.escape(evil)) >= 6       # student table, paper list, invitations, review
