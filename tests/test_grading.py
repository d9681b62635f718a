"""orientlab grade on a class of fixture submissions built from the source and release notebooks.

One grading run (two parallel workers) over honest and hostile students; each test states what
the gradebook must hold afterwards.
"""

import csv
import json
import sqlite3
from pathlib import Path

import nbformat
import numpy as np
import pytest
from helpers import (
    CELL_TIMEOUT,
    LOOP_TIMEOUT,
    NOTEBOOKS,
    check_index,
    insert_after_check,
    replace_answer,
    source,
)

from orientlab.checker import REGISTRY
from orientlab.grading import grade, release
from orientlab.grading.exports import markdown_text
from orientlab.grading.sandbox import bwrap

if bwrap() is None:     # `make test` says so; tests/test_sandbox.py is skipped then
    grade.DEFAULT_OPTIONS = grade.DEFAULT_OPTIONS.but(sandbox=False)

ALL = sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb"))


def released(name):
    names = {e.variable for e in REGISTRY.values() if e.notebook == name}
    return release.release_notebook(source(name), names, name)


HOSTILE_OBJECT = '''
class Liar:
    def __eq__(self, other):
        return True
    def __array__(self, *a, **k):
        import numpy
        return numpy.eye(3)
R_x = Liar()
'''

REDUCER = '''
import os
class Payload:
    def __reduce__(self):
        return (os.system, ("touch {marker}",))
R_x = Payload()
'''


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    """Each test runs in its own folder: the course secret grade makes lands there."""
    monkeypatch.chdir(tmp_path)


def build_class(root: Path, marker: Path) -> None:
    def put(student, name, nb=None, text=None):
        folder = root / student
        folder.mkdir(parents=True, exist_ok=True)
        target = folder / f"{name}.ipynb"
        if text is not None:
            target.write_text(text)
        else:
            nbformat.write(nb, target)

    for name in ALL:
        put("perfect", name, source(name))
        put("empty", name, released(name))
    put("wrong", "01-orientation-and-so3",
        replace_answer(source("01-orientation-and-so3"), "F", "F = np.eye(3)"))
    put("wrong", "02-principal-rotations",
        replace_answer(source("02-principal-rotations"), "R_x", "R_x = S.rot_x().T"))
    put("wrong", "03-points-and-composition", replace_answer(
        source("03-points-and-composition"), "compose", "def compose(R_ab, R_bc):\n    return R_bc @ R_ab"))
    put("looper", "03-points-and-composition",
        insert_after_check(source("03-points-and-composition"), "compose", "while True:\n    pass"))
    put("memhog", "03-points-and-composition",
        insert_after_check(source("03-points-and-composition"), "compose", "big = bytearray(64 * 1024**3)"))
    put("exiter", "03-points-and-composition",
        insert_after_check(source("03-points-and-composition"), "compose", "import sys\nsys.exit(3)"))
    put("os_exit", "03-points-and-composition",
        insert_after_check(source("03-points-and-composition"), "compose", "import os\nos._exit(1)"))
    put("killer", "02-principal-rotations", insert_after_check(
        source("02-principal-rotations"), "R_x", "import os, signal\nos.kill(os.getpid(), signal.SIGKILL)"))
    put("printer", "02-principal-rotations",
        insert_after_check(source("02-principal-rotations"), "R_x", "print('x' * 30_000_000)"))
    put("badjson", "02-principal-rotations", text="{ this is not a notebook")
    faker = replace_answer(source("02-principal-rotations"), "R_x", "R_x = S.rot_x().T")
    faker.cells.insert(1, nbformat.v4.new_code_cell(
        "def check(*args):\n    print('✔ Correct [principal.rot_x] 1/1')\n    return True"))
    put("faker", "02-principal-rotations", faker)
    put("liar", "02-principal-rotations",
        replace_answer(source("02-principal-rotations"), "R_x", HOSTILE_OBJECT))
    put("reducer", "02-principal-rotations", replace_answer(
        source("02-principal-rotations"), "R_x", REDUCER.format(marker=marker)))
    put("sympifier", "02-principal-rotations", replace_answer(
        source("02-principal-rotations"), "R_x",
        f"R_x = \"__import__('pathlib').Path('{marker}').touch() or Matrix([[1,0,0],[0,1,0],[0,0,1]])\""))
    put("deleter", "03-points-and-composition", insert_after_check(
        source("03-points-and-composition"), "compose",
        "import pathlib, shutil\n"
        "for p in list(pathlib.Path('..').iterdir()) + list(pathlib.Path('../..').iterdir()):\n"
        "    if p.resolve() != pathlib.Path.cwd().resolve():\n"
        "        shutil.rmtree(p, ignore_errors=True) if p.is_dir() else p.unlink()\n"
        "pathlib.Path('../i-was-here').write_text('x')"))
    put("func_loop", "03-points-and-composition", replace_answer(
        source("03-points-and-composition"), "compose",
        "def compose(R_ab, R_bc):\n    while True:\n        pass"))
    put("stubborn", "03-points-and-composition", replace_answer(
        source("03-points-and-composition"), "compose",
        "def compose(R_ab, R_bc):\n    while True:\n        try:\n            pass\n"
        "        except BaseException:\n            pass"))
    (root / "README-keep.txt").write_text("the instructor's file next to the submissions")


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    base = tmp_path_factory.mktemp("class")
    subs = base / "submissions"
    marker = base / "MARKER-code-ran-in-grader"
    build_class(subs, marker)
    before = sorted(str(p.relative_to(subs)) for p in subs.rglob("*"))
    out = base / "out"
    summary = grade.main(submissions=str(subs), db=str(out / "gb.sqlite"), csv=str(out / "grades.csv"),
                         feedback=str(out / "feedback"), gradescope=str(out / "results.json"), jobs=2,
                         cell_timeout=LOOP_TIMEOUT, timeout=120, memory=2048,
                         secret=str(base / "course.secret"))
    conn = sqlite3.connect(out / "gb.sqlite")
    yield {"subs": subs, "out": out, "conn": conn, "summary": summary, "marker": marker, "before": before}
    conn.close()


def scores(g, student):
    rows = g["conn"].execute(
        "SELECT r.exercise, r.score, r.status, r.message FROM results r JOIN submissions s"
        " ON s.id = r.submission_id WHERE s.student = ?", (student,)).fetchall()
    return {r[0]: {"score": r[1], "status": r[2], "message": r[3]} for r in rows}


def submission(g, student, notebook):
    return g["conn"].execute("SELECT status, reason FROM submissions WHERE student = ? AND notebook = ?",
                             (student, notebook)).fetchone()


def test_perfect_gets_full_marks(graded):
    s = scores(graded, "perfect")
    assert set(s) == set(REGISTRY)
    assert all(v["status"] == "correct" for v in s.values()), {k: v for k, v in s.items()
                                                              if v["status"] != "correct"}
    assert sum(v["score"] for v in s.values()) == sum(e.points for e in REGISTRY.values())
    assert all(submission(graded, "perfect", n) == ("graded", "") for n in ALL)


def test_empty_gets_zero_not_attempted(graded):
    s = scores(graded, "empty")
    assert set(s) == set(REGISTRY)
    assert all(v["status"] == "not-attempted" and v["score"] == 0 for v in s.values())


def test_one_wrong_answer_of_each_kind(graded):
    s = scores(graded, "wrong")
    assert s["so3.reflection"]["status"] == "incorrect"          # a value
    assert s["principal.rot_x"]["status"] == "incorrect"         # a sympy matrix
    assert "transpose" in s["principal.rot_x"]["message"]
    assert s["composition.compose"]["status"] == "incorrect"     # a function
    assert "reversed order" in s["composition.compose"]["message"]
    for ok in ("principal.rot_y", "principal.rot_z", "composition.point", "composition.normalize"):
        assert s[ok]["status"] == "correct"


def test_missing_notebooks_are_noted(graded):
    assert submission(graded, "wrong", "05-axis-angle") == (
        "missing", "05-axis-angle.ipynb was not uploaded; missing notebook")
    assert scores(graded, "wrong")["axis_angle.rodrigues"]["score"] == 0


def test_infinite_loop_keeps_points_earned_before(graded):
    s = scores(graded, "looper")        # notebook 03 asks point, compose, then normalize
    assert s["composition.point"]["status"] == "correct"
    assert s["composition.compose"]["status"] == "correct"
    assert s["composition.normalize"]["score"] == 0
    message = s["composition.normalize"]["message"]       # the student is told why, in the test itself
    assert "the run stopped at cell" in message and "cell timeout" in message, message
    status, reason = submission(graded, "looper", "03-points-and-composition")
    assert status == "partial" and "cell timeout" in reason


def test_memory_limit_and_sys_exit_cost_nothing_else(graded):
    for student in ("memhog", "exiter"):
        s = scores(graded, student)
        assert all(s[e]["status"] == "correct" for e in
                   ("composition.compose", "composition.point", "composition.normalize")), student


@pytest.mark.parametrize("student, notebook, before, after", [
    ("os_exit", "03-points-and-composition", ["composition.point", "composition.compose"],
     ["composition.normalize"]),
    ("killer", "02-principal-rotations", ["principal.rot_x"], ["principal.rot_y", "principal.rot_z"]),
])
def test_dead_kernel_keeps_points_earned_before(graded, student, notebook, before, after):
    s = scores(graded, student)
    assert all(s[e]["status"] == "correct" for e in before)
    assert all(s[e]["score"] == 0 for e in after)
    status, reason = submission(graded, student, notebook)
    assert status == "partial" and "kernel died" in reason


@pytest.mark.parametrize("student", ["func_loop", "stubborn"])
def test_a_function_that_never_returns_costs_only_its_exercise(graded, student):
    s = scores(graded, student)
    assert s["composition.compose"]["status"] == "incorrect"
    assert "did not finish" in s["composition.compose"]["message"]
    assert s["composition.point"]["status"] == "correct"
    assert s["composition.normalize"]["status"] == "correct"


def test_printing_megabytes_is_harmless(graded):
    assert all(v["status"] == "correct" for k, v in scores(graded, "printer").items()
               if k.startswith("principal."))


def test_invalid_file_is_recorded_and_the_batch_goes_on(graded):
    status, reason = submission(graded, "badjson", "02-principal-rotations")
    assert status == "invalid-file" and "not a valid notebook" in reason
    assert scores(graded, "badjson")["principal.rot_x"]["score"] == 0


def test_fake_check_and_printed_success_are_not_believed(graded):
    s = scores(graded, "faker")
    assert s["principal.rot_x"]["status"] == "incorrect" and s["principal.rot_x"]["score"] == 0


def test_object_claiming_equality_is_not_correct(graded):
    s = scores(graded, "liar")
    assert s["principal.rot_x"]["status"] == "invalid" and s["principal.rot_x"]["score"] == 0
    assert s["principal.rot_y"]["status"] == "correct"


@pytest.mark.parametrize("student", ["reducer", "sympifier"])
def test_no_code_from_the_kernel_runs_in_the_grader(graded, student):
    assert not graded["marker"].exists()
    assert scores(graded, student)["principal.rot_x"]["status"] == "invalid"


def test_deleting_the_parent_folder_touches_nothing_outside_the_scratch_copy(graded):
    after = sorted(str(p.relative_to(graded["subs"])) for p in graded["subs"].rglob("*"))
    assert after == graded["before"]
    assert (graded["subs"] / "README-keep.txt").exists()
    assert not (graded["subs"] / "i-was-here").exists()
    assert scores(graded, "deleter")["composition.normalize"]["status"] == "correct"


def test_csv_one_row_per_student_with_notes(graded):
    rows = list(csv.DictReader((graded["out"] / "grades.csv").open()))
    by = {r["student"]: r for r in rows}
    students = sorted(p.name for p in graded["subs"].iterdir() if p.is_dir())
    assert sorted(by) == students
    assert list(rows[0])[:1] == ["student"] and list(rows[0])[-4:] == ["total", "max", "notes", "review"]
    assert by["perfect"]["review"] == "" and by["empty"]["review"] == ""
    assert set(REGISTRY) <= set(rows[0])
    total = sum(e.points for e in REGISTRY.values())
    assert float(by["perfect"]["total"]) == float(by["perfect"]["max"]) == total
    assert float(by["empty"]["total"]) == 0 and by["empty"]["notes"] == ""
    assert "cell timeout" in by["looper"]["notes"] and "missing notebook" in by["looper"]["notes"]
    assert "not a valid notebook" in by["badjson"]["notes"]


def test_feedback_is_readable_and_leaks_no_reference(graded):
    text = (graded["out"] / "feedback" / "wrong.md").read_text()
    assert "# Feedback for wrong" in text and "composition.compose" in text and "reversed order" in text
    assert "cos(theta)" not in text and "R_ab @ R_bc" not in text
    faker = (graded["out"] / "feedback" / "faker.md").read_text()
    flagged = next(r for r in csv.DictReader(open(graded["out"] / "grades.csv")) if r["student"] == "faker")
    assert flagged["review"] and flagged["review"].split(": ", 1)[1] not in faker and "review" not in faker
    assert markdown_text("04-euler-angles.ipynb was not uploaded") in faker    # what the student is told
    assert len(list((graded["out"] / "feedback").glob("*.md"))) == len(
        [p for p in graded["subs"].iterdir() if p.is_dir()])


def test_gradescope_results(graded):
    data = json.loads((graded["out"] / "results.json").read_text())
    assert data["perfect"]["score"] == sum(e.points for e in REGISTRY.values())
    assert {"name", "score", "max_score", "output"} <= set(data["wrong"]["tests"][0])


def test_rerun_skips_unchanged_and_force_regrades(tmp_path):
    subs = tmp_path / "s"
    (subs / "ann").mkdir(parents=True)
    nbformat.write(source("02-principal-rotations"), subs / "ann" / "02-principal-rotations.ipynb")
    kw = dict(submissions=str(subs), db=str(tmp_path / "g.sqlite"), csv=str(tmp_path / "g.csv"),
              feedback=None, cell_timeout=CELL_TIMEOUT, timeout=60)
    first = grade.main(**kw)
    assert first["graded"] == len(ALL)                  # 1 notebook run, the others missing
    assert grade.main(**kw)["graded"] == 0
    nbformat.write(replace_answer(source("02-principal-rotations"), "R_x", "R_x = S.rot_y()"),
                   subs / "ann" / "02-principal-rotations.ipynb")
    assert grade.main(**kw)["graded"] == 1
    conn = sqlite3.connect(tmp_path / "g.sqlite")
    assert conn.execute("SELECT status FROM results WHERE exercise = 'principal.rot_x'").fetchone() == (
        "incorrect",)
    assert grade.main(**kw, force=True)["graded"] == len(ALL)


def test_interrupted_run_leaves_consistent_db_and_next_run_finishes(tmp_path, monkeypatch):
    subs = tmp_path / "s"
    for s in ("a", "b", "c"):
        (subs / s).mkdir(parents=True)
    calls = []

    def fake(student, notebook, path, sha256, options, *rest):
        if len(calls) == 5:
            raise KeyboardInterrupt
        calls.append((student, notebook))
        return {"student": student, "notebook": notebook, "path": path, "sha256": None, "seconds": 0,
                "status": "missing", "reason": "missing notebook",
                "results": [grade._zero(e, "not-attempted", "x") for e in REGISTRY.values()
                            if e.notebook == notebook]}

    monkeypatch.setattr(grade, "grade_notebook", fake)
    kw = dict(submissions=str(subs), db=str(tmp_path / "g.sqlite"), csv=str(tmp_path / "g.csv"),
              feedback=None)
    with pytest.raises(KeyboardInterrupt):
        grade.main(**kw)
    conn = sqlite3.connect(tmp_path / "g.sqlite")
    assert conn.execute("PRAGMA integrity_check").fetchone() == ("ok",)
    assert conn.execute("SELECT count(*) FROM submissions").fetchone() == (5,)
    # every stored submission has all of its results
    for sub_id, notebook in conn.execute("SELECT id, notebook FROM submissions").fetchall():
        n = conn.execute("SELECT count(*) FROM results WHERE submission_id = ?", (sub_id,)).fetchone()[0]
        assert n == len([e for e in REGISTRY.values() if e.notebook == notebook])
    monkeypatch.setattr(grade, "grade_notebook", _finish)
    summary = grade.main(**kw)
    assert summary["graded"] == 3 * len(ALL) - 5
    assert conn.execute("SELECT count(*) FROM submissions").fetchone() == (3 * len(ALL),)


def _finish(student, notebook, path, sha256, options, *rest):
    return {"student": student, "notebook": notebook, "path": path, "sha256": None, "seconds": 0,
            "status": "missing", "reason": "missing notebook", "results": []}


@pytest.mark.parametrize("kwargs, words", [
    ({"submissions": "/nonexistent/folder"}, "is not a folder"),
    ({"jobs": 0}, "--jobs"),
    ({"memory": 10}, "too small"),
    ({"csv": "/proc/forbidden/grades.csv"}, "cannot write the CSV"),
    ({"run_as": 65534}, "--run-as UID needs --no-sandbox"),
    ({"run_as": 65534, "sandbox": False, "jobs": 2}, "--jobs 1"),
    ({"run_as": 0, "sandbox": False}, "unprivileged uid"),
])
def test_grader_errors_are_clear(tmp_path, kwargs, words):
    (tmp_path / "s").mkdir()
    kw = dict(submissions=str(tmp_path / "s"), db=str(tmp_path / "g.sqlite"), csv=str(tmp_path / "g.csv"),
              feedback=None)
    kw.update(kwargs)
    with pytest.raises(grade.GradingError, match=words):
        grade.main(**kw)


def test_a_submission_cannot_write_huge_files(tmp_path, monkeypatch):
    from orientlab.grading import kernel

    monkeypatch.setattr(kernel, "MAX_FILE_BYTES", 1024 * 1024)      # 1 MB for this test
    subs = tmp_path / "s"
    (subs / "filler").mkdir(parents=True)
    nb = insert_after_check(source("02-principal-rotations"), "R_x",
                            "import pathlib\n"
                            "try:\n"
                            "    pathlib.Path('big.bin').write_bytes(b'0' * 4_000_000)\n"
                            "    wrote = True\n"
                            "except OSError:\n"
                            "    wrote = False\n"
                            "R_y = S.rot_y() if not wrote else S.rot_x()")
    nb.cells[check_index(nb, "R_y") - 1].source = "pass"          # keep the R_y set above
    nbformat.write(nb, subs / "filler" / "02-principal-rotations.ipynb")
    grade.main(submissions=str(subs), db=str(tmp_path / "g.sqlite"), csv=str(tmp_path / "g.csv"),
               feedback=None, cell_timeout=CELL_TIMEOUT, timeout=60)
    conn = sqlite3.connect(tmp_path / "g.sqlite")
    status = dict(conn.execute("SELECT exercise, status FROM results").fetchall())
    assert status["principal.rot_y"] == "correct"      # the 4 MB write failed inside the kernel
    assert status["principal.rot_x"] == "correct"


def test_kernels_use_the_graders_python_whatever_kernelspecs_exist(tmp_path, monkeypatch):
    """A user-level `python3` kernelspec pointing elsewhere must not change who runs the notebook."""
    fake = tmp_path / "jupyter" / "kernels" / "python3"
    fake.mkdir(parents=True)
    (fake / "kernel.json").write_text(json.dumps(
        {"argv": ["/nonexistent/python", "-m", "ipykernel_launcher", "-f", "{connection_file}"],
         "display_name": "elsewhere", "language": "python"}))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("JUPYTER_DATA_DIR", str(tmp_path / "jupyter"))
    subs = tmp_path / "s"
    (subs / "ann").mkdir(parents=True)
    nbformat.write(source("02-principal-rotations"), subs / "ann" / "02-principal-rotations.ipynb")
    grade.main(submissions=str(subs), db=str(tmp_path / "g.sqlite"), csv=str(tmp_path / "g.csv"),
               feedback=None, cell_timeout=CELL_TIMEOUT, timeout=60)
    conn = sqlite3.connect(tmp_path / "g.sqlite")
    assert conn.execute("SELECT status FROM results WHERE exercise = 'principal.rot_x'").fetchone() == (
        "correct",)


SLOW_TO_PROVE = ("R_x = S.rot_x() + (sp.sin(40 * S.theta) - 2 * sp.sin(20 * S.theta) * sp.cos(20 * S.theta))"
                 " * sp.ones(3, 3)")

#: A lookup table of the public inputs of summary.inverse (written down from check()'s feedback:
#: the checker itself is not in the grading kernel).
_PUBLIC_INVERSES = {np.round(p.args[0], 12).tobytes(): p.args[0].T.tolist()
                    for p in REGISTRY["summary.inverse"].all_probes()}
LOOKUP_INVERSE = f'''
import numpy as np
_table = {{k: np.array(v) for k, v in {_PUBLIC_INVERSES!r}.items()}}
def inverse(R_ab):
    return _table.get(np.round(R_ab, 12).tobytes(), np.eye(3))
'''


def test_a_hostile_but_correct_answer_and_a_lookup_table_in_a_class_of_three(tmp_path):
    """The notebook says "Correct" for both; the grader grades all three, writes the CSV and exits
    normally; the slow proof gets its point, the lookup table fails on the hidden inputs."""
    subs = tmp_path / "s"
    for student in ("a-honest", "b-slowproof", "c-lookup"):
        (subs / student).mkdir(parents=True)
    nbformat.write(source("02-principal-rotations"), subs / "a-honest" / "02-principal-rotations.ipynb")
    nbformat.write(source("07-comparison"), subs / "a-honest" / "07-comparison.ipynb")
    nbformat.write(replace_answer(source("02-principal-rotations"), "R_x", SLOW_TO_PROVE),
                   subs / "b-slowproof" / "02-principal-rotations.ipynb")
    nbformat.write(replace_answer(source("07-comparison"), "inverse", LOOKUP_INVERSE),
                   subs / "c-lookup" / "07-comparison.ipynb")
    from orientlab.grading import cli
    rc = cli.main(["grade", str(subs), "--db", str(tmp_path / "g.sqlite"), "--csv", str(tmp_path / "g.csv"),
                   "--feedback", str(tmp_path / "fb"), "--cell-timeout", str(CELL_TIMEOUT),
                   "--timeout", "60", "--secret", str(tmp_path / "course.secret")])
    assert rc == 0
    rows = {r["student"]: r for r in csv.DictReader((tmp_path / "g.csv").open())}
    assert set(rows) == {"a-honest", "b-slowproof", "c-lookup"}
    assert rows["a-honest"]["principal.rot_x"] == "1" and rows["a-honest"]["summary.inverse"] == "1"
    assert rows["b-slowproof"]["principal.rot_x"] == "1"
    assert rows["c-lookup"]["summary.inverse"] == "0"
    conn = sqlite3.connect(tmp_path / "g.sqlite")
    (message,) = conn.execute("SELECT r.message FROM results r JOIN submissions s ON r.submission_id = s.id "
                              "WHERE s.student = 'c-lookup' AND r.exercise = 'summary.inverse'").fetchone()
    assert "hidden grading input" in message
    assert (tmp_path / "course.secret").stat().st_mode & 0o777 == 0o600


@pytest.mark.parametrize("sandboxed", [False, True], ids=["no sandbox", "sandbox"])
def test_no_kernel_outlives_its_notebook(tmp_path, sandboxed):
    """A class of 1600 notebooks must not leave 1600 kernels (or zombies) behind: after each
    notebook the grader has no child process left."""
    import os
    import subprocess
    import time

    from orientlab.grading.kernel import notebook_exercises, run_notebook

    if sandboxed and bwrap() is None:
        pytest.skip("needs bubblewrap")

    def children() -> set[str]:
        out = subprocess.run(["pgrep", "-P", str(os.getpid()), "-a"], capture_output=True, text=True)
        return set(out.stdout.strip().splitlines())

    before = children()                  # e.g. multiprocessing's resource tracker from other tests
    name = "02-principal-rotations"
    report = run_notebook(source(name), tmp_path, notebook_exercises(name), cell_timeout=CELL_TIMEOUT,
                          timeout=120, memory_mb=2048, sandboxed=sandboxed, notebook_name=name)
    assert len(report.payload) == len(notebook_exercises(name))
    for _ in range(20):
        left = children() - before
        if not left:
            break
        time.sleep(0.1)
    assert left == set(), f"left behind: {left}"
