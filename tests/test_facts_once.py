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
