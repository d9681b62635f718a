"""What students upload is graded as what they meant: copies' names, several copies, exports."""

import os
import time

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


def test_orientlab_grade_takes_a_renamed_copy_when_the_notebook_is_missing(tmp_path):
    (tmp_path / "ann").mkdir()
    (tmp_path / "ann" / "06-unit-quaternions (1).ipynb").write_bytes(_nb("q = 1"))
    (tmp_path / "ann" / "02-principal-rotations.ipynb").write_bytes(_nb("r = 1"))
    (tmp_path / "ann" / "02-principal-rotations (1).ipynb").write_bytes(_nb("stale = 1"))
    tasks = {nb: path for _, nb, path, _ in grade.collect(tmp_path, NAMES)}
    assert tasks["06-unit-quaternions"].endswith("06-unit-quaternions (1).ipynb")
    assert tasks["02-principal-rotations"].endswith("/02-principal-rotations.ipynb")   # the exact name
    assert tasks["04-euler-angles"] is None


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
