"""No stale verdicts: an answer whose defining cell last raised is never judged as the answer.

In a notebook (a real kernel through nbclient), editing the cell of a correct ``R_x`` into a
SyntaxError and running it makes the check below say so instead of "Correct"; fixing the cell
brings "Correct" back.  At grading, a SyntaxError in that cell leaves ``R_x`` undefined, and the
feedback names the cell and its error.
"""

import nbformat
import pytest
from helpers import CELL_TIMEOUT, NB, replace_answer, source
from nbclient import NotebookClient

from orientlab.checker import REGISTRY, stale
from orientlab.checker.core import judge_payload
from orientlab.grading.kernel import notebook_exercises, run_notebook
from orientlab.grading.sandbox import bwrap


def _run(cells: list[str]) -> list[str]:
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    NotebookClient(nb, timeout=120, kernel_name="python3", allow_errors=True).execute()
    return ["".join(o.get("text", "") or o.get("data", {}).get("text/plain", "") for o in c.outputs)
            for c in nb.cells]


def test_a_check_after_a_failed_cell_says_the_value_is_old_and_a_fixed_cell_is_judged():
    out = _run(["from orientlab.notebook import *",
                "R_x = S.rot_x()",
                "check('principal.rot_x', R_x)",
                "R_x = S.rot_x(",                              # edited into a SyntaxError
                "check('principal.rot_x', R_x)",
                "R_x = S.rot_x().T\n1 / 0",                    # assigns, then raises: a new value
                "check('principal.rot_x', R_x)",
                "R_x = S.rot_x()",
                "check('principal.rot_x', R_x)"])
    assert "Correct" in out[2]
    assert "Correct" not in out[4] and "older value" in out[4] and "SyntaxError" in out[4], out[4]
    assert "Not yet" in out[6] and "transpose" in out[6], out[6]     # judged: the cell did assign
    assert "Correct" in out[8] and "older value" not in out[8], out[8]


@pytest.mark.parametrize("source_text, expected", [
    ("R_x = S.rot_x()", True), ("R_x: sp.Matrix = S.rot_x()", True), ("def R_x(t):\n    pass", True),
    ("  R_x=1", True), ("R_x == 1", False), ("print(R_x)", False), ("R_xy = 1", False)])
def test_defines_recognises_an_assignment_or_a_def(source_text, expected):
    assert stale.defines(source_text, "R_x") is expected


@pytest.mark.parametrize("sandboxed", [False, True])
def test_grading_names_the_cell_whose_error_left_the_answer_undefined(tmp_path, sandboxed):
    if sandboxed and bwrap() is None:
        pytest.skip("needs bubblewrap")
    nb = replace_answer(source(NB), "R_x", "R_x = S.rot_x(")
    at = next(i for i, c in enumerate(nb.cells) if c.source == "R_x = S.rot_x(")
    exercises = notebook_exercises(NB)
    report = run_notebook(nb, tmp_path, exercises, cell_timeout=CELL_TIMEOUT, timeout=120,
                          memory_mb=2048, sandboxed=sandboxed, notebook_name=NB)
    results = {r["exercise_id"]: r for r in judge_payload(exercises, report.payload, "")}
    r = results["principal.rot_x"]
    assert r["score"] == 0 and f"cell {at} raised SyntaxError" in r["message"], r["message"]
    assert results["principal.rot_y"]["score"] == REGISTRY["principal.rot_y"].points
