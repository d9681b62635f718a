"""What students upload is graded as what they meant: copies' names, several copies, exports."""

import os
import time
from pathlib import Path

import nbformat
import pytest

from orientlab.grading import grade, gradescope
from orientlab.grading.names import export_of, notebook_of

NAMES = ["02-principal-rotations", "04-euler-angles", "06-unit-quaternions"]


@pytest.mark.parametrize("filename, expected", [
    ("06-unit-quaternions.ipynb", "06-unit-quaternions"),
    ("06-unit-quaternions (1).ipynb", "06-unit-quaternions"),
    ("06-unit-quaternions(2).ipynb", "06-unit-quaternions"),
    ("06-unit-quaternions-Copy1.ipynb", "06-unit-quaternions"),
    ("06-unit-quaternions - Copy.ipynb", "06-unit-quaternions"),
    ("06_Unit_Quaternions.ipynb", "06-unit-quaternions"),
    ("06-unit-quaternions.html", None), ("06-unit-quaternions.ipynb.bak", None),
    ("07-comparison.ipynb", None), ("unit-quaternions.ipynb", None)])
def test_a_copy_of_a_notebook_under_another_name_is_that_notebook(filename, expected):
    assert notebook_of(filename, NAMES) == expected


def test_an_export_is_recognised_as_one():
    assert export_of("04-euler-angles.html", NAMES) == "04-euler-angles"
    assert export_of("04-euler-angles.pdf", NAMES) == "04-euler-angles"
    assert export_of("04-euler-angles.ipynb", NAMES) is None and export_of("notes.txt", NAMES) is None


def _nb(text: str) -> bytes:
    return nbformat.writes(nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(text)])).encode()


def test_gradescope_grades_the_newest_copy_and_says_which_and_names_an_export(tmp_path):
    sub, dest = tmp_path / "submission", tmp_path / "dest"
    (sub / "final").mkdir(parents=True)
    dest.mkdir()
    (sub / "02-principal-rotations.ipynb").write_bytes(_nb("old = 1"))
    (sub / "final" / "02-principal-rotations.ipynb").write_bytes(_nb("new = 1"))
    past = time.time() - 3600
    os.utime(sub / "02-principal-rotations.ipynb", (past, past))
    (sub / "06-unit-quaternions (1).ipynb").write_bytes(_nb("q = 1"))
    (sub / "04-euler-angles.html").write_text("<html></html>")
    notes = gradescope._collect(sub, NAMES, dest)
    assert "new = 1" in (dest / "02-principal-rotations.ipynb").read_text()
    assert "q = 1" in (dest / "06-unit-quaternions.ipynb").read_text()
    assert not (dest / "04-euler-angles.ipynb").exists()
    text = "\n".join(notes)
    assert "2 copies were uploaded" in text
    assert "graded the newest, final/02-principal-rotations.ipynb" in text
    assert "graded 06-unit-quaternions (1).ipynb as 06-unit-quaternions.ipynb" in text
    assert "only 04-euler-angles.html was uploaded, an export" in text


def _layout(folder, files):
    """Write ``files`` (relative path -> (text, age in hours)) into ``folder``."""
    for rel, (text, hours) in files.items():
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        if rel.endswith(".ipynb"):
            path.write_bytes(_nb(text))
        else:
            path.write_text(text)
        then = time.time() - hours * 3600
        os.utime(path, (then, then))


#: (files uploaded, notebooks asked for, notebook -> the text graded as it or None)
LAYOUTS = {
    "renamed copy": ({"06-unit-quaternions (1).ipynb": ("q = 1", 1)}, NAMES,
                     {"06-unit-quaternions": "q = 1", "04-euler-angles": None}),
    "older exact name, newer copy": ({"02-principal-rotations.ipynb": ("old = 1", 2),
                                      "02-principal-rotations (1).ipynb": ("new = 1", 1)}, NAMES,
                                     {"02-principal-rotations": "new = 1"}),
    "newer exact name, older copy": ({"02-principal-rotations.ipynb": ("new = 1", 1),
                                      "02-principal-rotations-Copy1.ipynb": ("old = 1", 2)}, NAMES,
                                     {"02-principal-rotations": "new = 1"}),
    "nested folders": ({"hw/week 3/04_Euler_Angles.ipynb": ("e = 1", 1), "notes.txt": ("x", 1)}, NAMES,
                       {"04-euler-angles": "e = 1", "02-principal-rotations": None}),
    "too deep": ({"a/b/c/d/04-euler-angles.ipynb": ("e = 1", 1)}, NAMES, {"04-euler-angles": None}),
    "checkpoints skipped": ({".ipynb_checkpoints/04-euler-angles.ipynb": ("e = 1", 1)}, NAMES,
                            {"04-euler-angles": None}),
    "export only": ({"04-euler-angles.html": ("<html></html>", 1)}, NAMES, {"04-euler-angles": None}),
    "one notebook, any name": ({"my homework.ipynb": ("mine = 1", 1)}, ["04-euler-angles"],
                               {"04-euler-angles": "mine = 1"}),
    "several asked, unknown name": ({"my homework.ipynb": ("mine = 1", 1)}, NAMES[:2],
                                    {"02-principal-rotations": None, "04-euler-angles": None}),
}


@pytest.mark.parametrize("layout", LAYOUTS)
def test_orientlab_grade_and_gradescope_take_the_same_file_and_say_the_same(tmp_path, layout):
    """The same upload, graded by `orientlab grade` (a student folder) and by the Gradescope
    bundle (/autograder/submission): the same file graded as each notebook, the same notes."""
    files, names, expected = LAYOUTS[layout]
    _layout(tmp_path / "subs" / "ann", files)
    _layout(tmp_path / "submission", files)
    dest = tmp_path / "dest"
    dest.mkdir()
    gs_notes = gradescope._collect(tmp_path / "submission", names, dest)
    tasks = {t.notebook: t for t in grade.collect(tmp_path / "subs", names)}
    for nb, text in expected.items():
        graded = tasks[nb].path
        if text is None:
            assert graded is None and not (dest / f"{nb}.ipynb").exists(), (layout, nb)
        else:
            assert text in Path(graded).read_text() and text in (dest / f"{nb}.ipynb").read_text()
    grade_notes = [n for nb in names for n in tasks[nb].notes]
    assert set(grade_notes) <= set(gs_notes) and set(gs_notes) - set(grade_notes) <= {
        n for n in gs_notes if n.startswith("ignored")}
    ignored = [n for n in gs_notes if n.startswith("ignored")]
    for nb in names:
        if tasks[nb].path is None:         # a missing notebook says why, and what was there instead
            assert tasks[nb].notes and set(ignored) <= set(tasks[nb].notes), (layout, nb)


def test_grade_says_which_copy_it_graded(tmp_path):
    _layout(tmp_path / "ann", {"02-principal-rotations.ipynb": ("old = 1", 2),
                               "final/02-principal-rotations.ipynb": ("new = 1", 1)})
    (task,) = grade.collect(tmp_path, ["02-principal-rotations"])
    assert task.path.endswith("final/02-principal-rotations.ipynb")
    assert task.notes == ("02-principal-rotations: 2 copies were uploaded (final/02-principal-rotations"
                          ".ipynb, 02-principal-rotations.ipynb); graded the newest, "
                          "final/02-principal-rotations.ipynb",)


def test_a_single_notebook_assignment_takes_the_notebook_whatever_its_name(tmp_path):
    sub, dest = tmp_path / "submission", tmp_path / "dest"
    sub.mkdir()
    dest.mkdir()
    (sub / "my homework.ipynb").write_bytes(_nb("mine = 1"))
    (sub / "notes.txt").write_text("scratch")
    notes = gradescope._collect(sub, ["04-euler-angles"], dest)
    assert "mine = 1" in (dest / "04-euler-angles.ipynb").read_text()
    text = "\n".join(notes)
    assert "graded my homework.ipynb as 04-euler-angles.ipynb" in text
    assert "ignored (not a notebook of this assignment): notes.txt" in text
    files = gradescope.files_test(["04-euler-angles.ipynb"], notes)
    assert files["visibility"] == "visible" and files["max_score"] == 0
    assert files["output"].splitlines()[0] == "graded: 04-euler-angles.ipynb"


def test_with_several_notebooks_asked_for_an_unknown_name_is_ignored_and_said(tmp_path):
    sub, dest = tmp_path / "submission", tmp_path / "dest"
    sub.mkdir()
    dest.mkdir()
    (sub / "my homework.ipynb").write_bytes(_nb("mine = 1"))
    notes = gradescope._collect(sub, ["02-principal-rotations", "04-euler-angles"], dest)
    assert list(dest.iterdir()) == []
    text = "\n".join(notes)
    assert "02-principal-rotations.ipynb was not uploaded" in text
    assert "ignored (not a notebook of this assignment): my homework.ipynb" in text
    assert gradescope.files_test([], notes)["status"] == "failed"
