"""Each fact of the checker is written once: its tolerances in orientlab/checker/tolerances.py."""

from __future__ import annotations

import ast
from pathlib import Path

import orientlab.checker

CHECKER = Path(orientlab.checker.__file__).parent


def _tolerance_literals(path: Path) -> list[int]:
    """Lines of ``path`` with a float literal of the checker's tolerances written out."""
    values = {1e-4, 1e-6, 1e-8, 1e-9}
    tree = ast.parse(path.read_text())
    return [n.lineno for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and type(n.value) is float and n.value in values]


def test_the_checkers_tolerances_are_named_in_one_module():
    found = {str(p.relative_to(CHECKER)): lines for p in sorted(CHECKER.rglob("*.py"))
             if p.name != "tolerances.py" and (lines := _tolerance_literals(p))}
    assert found == {}, f"tolerances written out, not named (checker/tolerances.py): {found}"
    assert _tolerance_literals(CHECKER / "tolerances.py")


def test_the_registry_answers_which_exercises_a_notebook_has():
    from orientlab.checker.exercises import REGISTRY, notebooks, of_notebook
    from orientlab.grading import grade, kernel

    assert grade.notebooks() == notebooks() == sorted({ex.notebook for ex in REGISTRY.values()})
    for nb in notebooks():
        assert kernel.notebook_exercises(nb) == of_notebook(nb)
        assert [ex.notebook for ex in of_notebook(nb)] == [nb] * len(of_notebook(nb))
    assert sum(len(of_notebook(nb)) for nb in notebooks()) == len(REGISTRY)


def test_each_exercise_has_its_check_cell_in_its_notebook_and_the_release_knows_it():
    import nbformat

    from orientlab.checker.exercises import REGISTRY
    from orientlab.grading.release import ReleaseError, check_displayed_answers

    root = CHECKER.parent.parent / "notebooks"
    for ex in REGISTRY.values():
        nb = nbformat.read(root / f"{ex.notebook}.ipynb", as_version=4)
        assert ex.check_cell in [c.source.strip() for c in nb.cells if c.cell_type == "code"], ex.id
    ex = REGISTRY["principal.rot_x"]
    shown = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(ex.check_cell),
                                            nbformat.v4.new_code_cell(f"{ex.reference_calls[0]}()")])
    try:
        check_displayed_answers(shown, "test")
    except ReleaseError as exc:
        assert ex.reference_calls[0] in str(exc)
    else:
        raise AssertionError("a display of the answer after its check cell was not refused")


def test_the_grader_flags_the_reference_calls_the_registry_names():
    from orientlab.checker.exercises import REGISTRY
    from orientlab.grading.tamper import _references

    for ex in REGISTRY.values():
        assert set(_references([ex])) == set(ex.reference_names)
        assert all(call.endswith(name) for call, name in zip(ex.reference_calls, ex.reference_names,
                                                               strict=True))


def test_each_job_of_the_old_core_has_its_module_and_core_still_names_them_all():
    from orientlab.checker import attempts, core, expect, grader, judging, student

    assert core.check is student.check and core.quiet_check is student.quiet_check
    assert core.exercises is student.exercises and core.reset_attempts is attempts.reset_attempts
    assert core.judge is judging.judge and core.judge_records is judging.judge_records
    assert core.judge_payload is grader.judge_payload and core.JUDGE_SECONDS == grader.JUDGE_SECONDS
    assert expect.VARIABLE == "ORIENTLAB_EXPECT"
    assert all(hasattr(core, name) for name in core.__all__)


def test_the_checkers_orthonormality_threshold_is_the_numeric_cores():
    """A matrix the checker calls orthonormal is one ``is_rotation_matrix`` accepts by default: the
    checker's module is sent to the grading kernel as source and imports nothing, so the number is
    written twice, and this holds them together."""
    from orientlab._arrays import ROTATION_ATOL
    from orientlab.checker.tolerances import ORTHONORMAL

    assert ORTHONORMAL == ROTATION_ATOL
