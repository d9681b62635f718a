"""orientlab release: stubs for solutions, no hidden tests, clean cells, and a refusal to leak."""

from pathlib import Path

import nbformat
import pytest

from orientlab.grading import release

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def _nb(*sources, kinds=None):
    nb = nbformat.v4.new_notebook()
    for i, s in enumerate(sources):
        kind = (kinds or {}).get(i, "code")
        cell = nbformat.v4.new_code_cell(s) if kind == "code" else nbformat.v4.new_markdown_cell(s)
        if kind == "code":
            cell.outputs = [nbformat.v4.new_output("stream", text="old output")]
            cell.execution_count = 7
        nb.cells.append(cell)
    return nb


def test_release_of_the_workbook(tmp_path):
    written = release.main(source=str(NOTEBOOKS), out=str(tmp_path))
    assert [p.name for p in written] == sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))
    for path in written:
        nb = nbformat.read(path, as_version=4)
        text = "\n".join(c.source for c in nb.cells)
        assert "BEGIN SOLUTION" not in text and "END SOLUTION" not in text
        for c in nb.cells:
            if c.cell_type == "code":
                assert c.outputs == [] and c.execution_count is None
    nb = nbformat.read(tmp_path / "03-points-and-composition.ipynb", as_version=4)
    text = "\n".join(c.source for c in nb.cells)
    assert "    return ...  # YOUR CODE HERE" in text
    assert "return R_ab @ R_bc" not in text and "np.linalg.svd(M)\n    d =" not in text
    nb = nbformat.read(tmp_path / "02-principal-rotations.ipynb", as_version=4)
    assert any(c.source == "R_x = ...  # YOUR CODE HERE" for c in nb.cells)


def test_stub_rules():
    src, removed = release.release_source(
        "x = 1\n### BEGIN SOLUTION\ntmp = 2\nR_x = tmp\n### END SOLUTION\nprint(x)", {"R_x"}, "c")
    assert src == "x = 1\nR_x = ...  # YOUR CODE HERE\nprint(x)"
    assert removed == ["tmp = 2", "R_x = tmp"]
    src, _ = release.release_source(
        "def f(a):\n    '''doc'''\n    ### BEGIN SOLUTION\n    return a\n    ### END SOLUTION", set(), "c")
    assert src == "def f(a):\n    '''doc'''\n    return ...  # YOUR CODE HERE"


def test_hidden_tests_are_removed():
    src, _ = release.release_source(
        "check(1)\n### BEGIN HIDDEN TESTS\nassert secret == 42\n### END HIDDEN TESTS\n", set(), "c")
    assert "secret" not in src and "HIDDEN" not in src


def test_outputs_metadata_and_ids_cleared():
    nb = _nb("a = 1")
    nb.metadata["widgets"] = {"state": 1}
    nb.cells[0].metadata["collapsed"] = True
    out = release.release_notebook(nb, set(), "x.ipynb")
    assert out.cells[0].outputs == [] and out.cells[0].execution_count is None
    assert "widgets" not in out.metadata and out.cells[0].metadata == {}


@pytest.mark.parametrize("source, words", [
    ("### BEGIN SOLUTION\nx = 1", "never closed"),
    ("x = 1\n### END SOLUTION", "without"),
    ("### BEGIN SOLUTION\n### BEGIN SOLUTION\nx=1\n### END SOLUTION", "inside another region"),
    ("### BEGIN SOLUTION\nprint('hi')\n### END SOLUTION", "must assign the answer variable"),
])
def test_malformed_regions_name_the_cell(source, words):
    with pytest.raises(release.ReleaseError, match=f"nb.ipynb, cell 1: .*{words}"):
        release.release_notebook(_nb("x = 0", source), set(), "nb.ipynb")


def test_refuses_when_solution_text_survives():
    nb = _nb("### BEGIN SOLUTION\nanswer = secret_formula(42)\n### END SOLUTION",
             "print(secret_formula(42))\nanswer = secret_formula(42)")
    with pytest.raises(release.ReleaseError, match=r"cell 0: solution text would survive.*secret_formula"):
        release.release_notebook(nb, {"answer"}, "nb.ipynb")


def test_failure_writes_nothing(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    nbformat.write(_nb("x = 1"), src / "a.ipynb")
    nbformat.write(_nb("### BEGIN SOLUTION\nx = 1"), src / "b.ipynb")
    with pytest.raises(release.ReleaseError, match="b.ipynb"):
        release.main(source=str(src), out=str(tmp_path / "out"))
    assert not (tmp_path / "out").exists()


def test_empty_source_is_an_error(tmp_path):
    with pytest.raises(release.ReleaseError, match="no notebooks"):
        release.main(source=str(tmp_path), out=str(tmp_path / "out"))


@pytest.mark.parametrize("shown", ["S.rot_x()", "S.rot_x(), S.rot_y()", "R = S.rot_x()\nR",
                                   "M = S.principal_rotation('x')\n(M, 1)"])
def test_a_cell_that_displays_the_answer_is_refused(shown):
    nb = _nb("### BEGIN SOLUTION\nR_x = S.rot_x()\n### END SOLUTION", 'check("principal.rot_x", R_x)',
             shown)
    with pytest.raises(release.ReleaseError, match=r"cell 2: displays an exercise's answer.*reveal"):
        release.release_notebook(nb, {"R_x"}, "nb")


@pytest.mark.parametrize("fine", ['reveal("principal.rot_x", R_x, S.rot_x())',
                                  "sp.simplify(S.rot_x().det()) == 1", "x = S.rot_x()",
                                  "np.allclose(sp.lambdify(S.theta, S.rot_x())(0.3), ol.rot_x(0.3))"])
def test_using_the_answer_without_showing_it_is_allowed(fine):
    nb = _nb("### BEGIN SOLUTION\nR_x = S.rot_x()\n### END SOLUTION", 'check("principal.rot_x", R_x)',
             fine)
    release.release_notebook(nb, {"R_x"}, "nb")
    before = _nb("S.rot_x()", 'check("principal.rot_x", R_x)')      # before its check: no answer yet
    release.release_notebook(before, {"R_x"}, "nb")


def test_released_files_are_readable_by_others(tmp_path):
    import os
    old = os.umask(0o022)
    try:
        written = release.main(source=str(NOTEBOOKS), out=str(tmp_path / "out"))
    finally:
        os.umask(old)
    assert all(p.stat().st_mode & 0o777 == 0o644 for p in written)


def test_reveal_shows_only_a_solved_answer():
    from orientlab import symbolic as S
    from orientlab.notebook import reveal

    assert reveal("principal.rot_x", S.rot_x(), "shown") == "shown"
    hidden = reveal("principal.rot_x", ..., "shown")
    assert "Shown once `R_x` is correct" in repr(hidden)
    shown = hidden._repr_html_()                 # what JupyterLab renders: code, not backticks
    assert "<code>R_x</code>" in shown and "`" not in shown
    assert reveal("principal.rot_x", S.rot_x().T, "a", "b") != ("a", "b")
