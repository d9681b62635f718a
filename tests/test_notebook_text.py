"""The words of the workbook: formulas that stay whole on a line, the errata marked and proved,
printed arrays without ``-0.``, the sentences that once taught the wrong thing."""

import re
from pathlib import Path

import nbformat
import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
PATHS = sorted(NOTEBOOKS.glob("*.ipynb"))

#: TeX that MathJax may break a line after when it stands at the top level of an inline formula.
BREAKABLE = re.compile(r"(=|\+|-|<|>|,|\\to\b|\\mapsto\b|\\sim\b|\\neq?\b|\\[lg]eq?\b|\\times\b|"
                       r"\\cdot\b|\\approx\b|\\in\b|\\mid\b|\\quad\b)")


def _markdown(path):
    return [c.source for c in nbformat.read(path, as_version=4).cells if c.cell_type == "markdown"]


def inline_formulas(text: str) -> list[str]:
    """The $...$ formulas of a markdown text (not $$...$$ displays, not `code`)."""
    text = re.sub(r"\$\$.*?\$\$", " ", text, flags=re.S)
    text = re.sub(r"`[^`]*`", " ", text)
    return re.findall(r"\$([^$]+)\$", text)


def top_level(formula: str) -> str:
    """The characters of ``formula`` outside every {...} group."""
    depth, out = 0, []
    for i, ch in enumerate(formula):
        if ch == "{" and (i == 0 or formula[i - 1] != "\\"):
            depth += 1
        elif ch == "}" and (i == 0 or formula[i - 1] != "\\"):
            depth -= 1
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def test_the_check_sees_a_formula_that_can_break():
    assert top_level("x^a = R_{ab} x^b") == "x^a = R_ x^b"
    assert BREAKABLE.search(top_level("x^a = R_{ab} x^b"))
    assert not BREAKABLE.search(top_level("{x^a = R_{ab} x^b}"))
    assert inline_formulas("maps $x^a = R x^b$ and $$a = b$$ `$c = d$`") == ["x^a = R x^b"]


@pytest.mark.parametrize("path", PATHS, ids=[p.stem for p in PATHS])
def test_inline_formulas_stay_whole_on_a_line(path):
    """00 showed "x^a" at a line's end and "= R_ab x^b" on the next; 04 showed "R" and
    "= Rz(yaw)...". A formula wrapped in one {...} group is one unit MathJax does not break."""
    broken = [f for text in _markdown(path) for f in inline_formulas(text) if BREAKABLE.search(top_level(f))]
    assert broken == []


def _text():
    return "\n".join(s for p in PATHS for s in _markdown(p))


def test_the_lecture_slips_are_marked_with_a_proof():
    text = _text()
    unit = text[text.index("### ⚠ What the slide leaves out: $v$ must be a unit vector"):]
    assert "(v v^T)^2 = (v^T v)" in unit[:600]
    euler = text[text.index("### ⚠ Where the lecture's slide says more than the theorem"):]
    assert r"\det(R - \mathbf{1}) = \det(R^T)\det(R - \mathbf{1})" in euler[:1200]
    assert "translation" in euler[:1200]


def test_the_sentences_the_issue_named_are_gone():
    text = _text()
    assert "without case distinctions" not in text
    assert "A **reflection**. An orthonormal matrix" not in text
    assert r"minus sign of $R_y$ sits in the *lower* left: $e_z \mapsto" not in text
    assert r"e_x \mapsto \cos\theta\, e_x - \sin\theta\, e_z" in text
    assert "point inversion" in text and "improper rotation" in text


def test_recovery_after_a_restart_is_taught_in_00():
    text = "\n".join(_markdown(NOTEBOOKS / "00-how-this-workbook-works.ipynb"))
    assert "Kernel > Restart" in text and "Run All Above Selected Cell" in text
    assert "NameError: name 'check' is not defined" in text
    assert "Idle" in text and "Busy" in text and "broken chain" in text


def test_no_plot_word_in_markdown():
    """The browser test counts a cell that mentions the plotting module's name followed by a dot as
    a plotting cell that must show a picture; markdown never shows one."""
    assert not [s for s in _text().split("\n") if "plot." in s or "plt." in s]
