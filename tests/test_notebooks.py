"""The workbook's structure: every exercise in its notebook, solutions marked, committed clean."""

import ast
from pathlib import Path

import nbformat
import pytest

import orientlab as ol

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
PATHS = sorted(NOTEBOOKS.glob("*.ipynb"))


def _read(path):
    return nbformat.read(path, as_version=4)


def test_notebooks_are_numbered_in_lecture_order():
    names = [p.stem for p in PATHS]
    assert names[0].startswith("00-") and len(names) >= 8
    assert [n[:2] for n in names] == [f"{i:02d}" for i in range(len(names))]


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_committed_clean(path):
    nb = _read(path)
    nbformat.validate(nb)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, path.name
    assert set(nb.metadata) <= {"kernelspec", "language_info"}


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_every_notebook_opens_the_same_way(path):
    cells = _read(path).cells
    assert cells[0].cell_type == "markdown" and cells[0].source.startswith(f"# {path.stem[:2]} · ")
    assert "What you will learn" in cells[0].source or "what you will learn" in cells[0].source
    assert cells[1].source.startswith("from orientlab.notebook import *")


@pytest.mark.parametrize("exercise", ol.exercises(), ids=[e["id"] for e in ol.exercises()])
def test_each_exercise_has_a_solution_and_a_check_right_after(exercise):
    nb = _read(NOTEBOOKS / f"{exercise['notebook']}.ipynb")
    cells = [c for c in nb.cells if c.cell_type == "code"]
    check_src = f'check("{exercise["id"]}", {exercise["variable"]})'
    index = [i for i, c in enumerate(cells) if c.source.strip() == check_src]
    assert len(index) == 1, f"no check cell {check_src!r} in {exercise['notebook']}"
    answer = cells[index[0] - 1].source
    assert "### BEGIN SOLUTION" in answer and "### END SOLUTION" in answer
    tree = ast.parse(answer)
    defined = {t.id for node in ast.walk(tree) if isinstance(node, ast.Assign)
               for t in node.targets if isinstance(t, ast.Name)}
    defined |= {node.name for node in ast.walk(tree) if isinstance(node, ast.FunctionDef)}
    assert exercise["variable"] in defined


def test_lecture_errata_are_marked():
    text = "".join(c.source for p in PATHS for c in _read(p).cells if c.cell_type == "markdown")
    assert text.count("⚠") >= 3
    assert "p^a = q_{ab}\\, p^b\\, q_{ab}^*" in text
    assert "q_1..q_4" in text and "det" in text
