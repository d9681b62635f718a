"""``orientlab release``: build the student notebooks from the source notebooks.

* A solution region ``### BEGIN SOLUTION`` .. ``### END SOLUTION`` becomes a stub: inside a
  function body ``return ...  # YOUR CODE HERE``; at the top level
  ``<answer variable> = ...  # YOUR CODE HERE`` for the variables the region assigns.
* A hidden-test region ``### BEGIN HIDDEN TESTS`` .. ``### END HIDDEN TESTS`` is removed.
* Outputs, execution counts and cell metadata are cleared.
* The command fails, naming the notebook and cell, if a marker is unbalanced or if any
  line of a solution would survive anywhere in the release notebook.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import nbformat

from ..checker.exercises import REGISTRY, of_notebook
from .exports import write_atomic

BEGIN_SOLUTION = "### BEGIN SOLUTION"
END_SOLUTION = "### END SOLUTION"
BEGIN_HIDDEN = "### BEGIN HIDDEN TESTS"
END_HIDDEN = "### END HIDDEN TESTS"
STUB = "...  # YOUR CODE HERE"

DEFAULT_SOURCE = "notebooks"
DEFAULT_OUT = "release"


class ReleaseError(ValueError):
    """A source notebook cannot be released safely; the message names the cell."""


def _regions(lines, begin, end, where):
    """Yield (start, stop) line indices of marked regions (markers included)."""
    start = None
    for i, line in enumerate(lines):
        text = line.strip()
        if text == begin:
            if start is not None:
                raise ReleaseError(f"{where}: {begin!r} at line {i + 1} inside another region")
            start = i
        elif text == end:
            if start is None:
                raise ReleaseError(f"{where}: {end!r} at line {i + 1} without {begin!r}")
            yield start, i
            start = None
    if start is not None:
        raise ReleaseError(f"{where}: {begin!r} at line {start + 1} is never closed by {end!r}")


def _assigned_names(code: str) -> list[str]:
    """Names assigned at the top level of ``code`` (in order, without repeats)."""
    try:
        tree = ast.parse(code)
    except SyntaxError:
        return []
    names = []
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else \
            [node.target] if isinstance(node, (ast.AnnAssign, ast.AugAssign)) else []
        for t in targets:
            for n in ast.walk(t):
                if isinstance(n, ast.Name) and n.id not in names:
                    names.append(n.id)
    return names


def stub_region(body: list[str], indent: str, answer_names: set[str], where: str) -> list[str]:
    """The release lines that replace one solution region."""
    if indent:
        return [f"{indent}return {STUB}"]
    assigned = _assigned_names("\n".join(body))
    keep = [n for n in assigned if n in answer_names] or assigned[-1:]
    if not keep:
        raise ReleaseError(f"{where}: a top-level solution region must assign the answer variable")
    return [f"{name} = {STUB}" for name in keep]


def release_source(source: str, answer_names: set[str], where: str) -> tuple[str, list[str]]:
    """Strip one cell's source. Returns (release source, the solution lines removed)."""
    lines = source.split("\n")
    for start, stop in reversed(list(_regions(lines, BEGIN_HIDDEN, END_HIDDEN, where))):
        del lines[start:stop + 1]
    removed = []
    for start, stop in reversed(list(_regions(lines, BEGIN_SOLUTION, END_SOLUTION, where))):
        body = lines[start + 1:stop]
        removed += body
        marker = lines[start]
        indent = marker[:len(marker) - len(marker.lstrip())]
        lines[start:stop + 1] = stub_region(body, indent, answer_names, where)
    return "\n".join(lines), removed


def _significant(line: str) -> str | None:
    """A solution line worth searching for in the release (not blank, a comment or a stub)."""
    text = line.strip()
    if len(text) < 6 or text.startswith("#") or text in ("return", "pass"):
        return None
    if re.fullmatch(r"(return\s+)?[\w, ]*=?\s*\.\.\..*", text):
        return None
    return text


def _displayed_answers(source: str, calls: set[str]) -> list[str]:
    """What the cell's last expression displays that builds an answer (``S.rot_x()``, or a name
    bound to it in the cell); ``reveal(...)`` is the way to display it."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return []
    if not tree.body or not isinstance(tree.body[-1], ast.Expr):
        return []
    bound = {t.id for node in tree.body if isinstance(node, ast.Assign)
             and isinstance(node.value, ast.Call) and ast.unparse(node.value.func) in calls
             for t in node.targets if isinstance(t, ast.Name)}
    shown = tree.body[-1].value
    items = shown.elts if isinstance(shown, ast.Tuple) else [shown]
    return [ast.unparse(e) for e in items
            if (isinstance(e, ast.Call) and ast.unparse(e.func) in calls)
            or (isinstance(e, ast.Name) and e.id in bound)]


def check_displayed_answers(nb, name: str) -> None:
    """Refuse a release whose cells display an exercise's answer after that exercise."""
    pending: set[str] = set()
    by_check = {ex.check_cell: ex for ex in REGISTRY.values()}
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        ex = by_check.get(cell.source.strip())
        if ex is not None:
            pending |= set(ex.reference_calls)
            continue
        shown = _displayed_answers(cell.source, pending)
        if shown:
            raise ReleaseError(f"{name}, cell {index}: displays an exercise's answer "
                               f"({', '.join(shown)}) in the practice copy; wrap it in "
                               "reveal(exercise_id, answer, ...) so it shows only once solved")


def release_notebook(nb, answer_names: set[str], name: str):
    """The release version of one notebook (a new NotebookNode)."""
    out = nbformat.v4.new_notebook(metadata={k: v for k, v in nb.metadata.items()
                                             if k in ("kernelspec", "language_info")})
    out.nbformat_minor = nb.get("nbformat_minor", 4)
    solutions = []
    for index, cell in enumerate(nb.cells):
        where = f"{name}, cell {index}"
        src, removed = release_source(cell.source, answer_names, where)
        solutions += [(where, s) for s in map(_significant, removed) if s]
        if cell.cell_type == "code":
            new = nbformat.v4.new_code_cell(src)
        elif cell.cell_type == "markdown":
            new = nbformat.v4.new_markdown_cell(src)
        else:
            new = nbformat.v4.new_raw_cell(src)
        if out.nbformat_minor < 5:
            new.pop("id", None)
        out.cells.append(new)
    text = "\n".join(c.source for c in out.cells)
    for where, line in solutions:
        if line in text:
            raise ReleaseError(f"{where}: solution text would survive in the release: {line!r}")
    check_displayed_answers(out, name)
    for index, cell in enumerate(out.cells):
        for marker in (BEGIN_SOLUTION, END_SOLUTION, BEGIN_HIDDEN, END_HIDDEN):
            if marker in cell.source:
                raise ReleaseError(f"{name}, cell {index}: marker {marker!r} survives in the release")
    return out


def main(*, source: str = DEFAULT_SOURCE, out: str = DEFAULT_OUT) -> list[Path]:
    """Release every notebook of ``source`` into ``out``; returns the paths written.

    Every notebook is checked before any is written, so a failure leaves ``out`` as it was.
    """
    src = Path(source)
    paths = sorted(src.glob("*.ipynb"))
    if not paths:
        raise ReleaseError(f"no notebooks (*.ipynb) in {src}")
    released = []
    for path in paths:
        try:
            nb = nbformat.read(path, as_version=4)
        except Exception as exc:  # noqa: BLE001 - report any unreadable file by name
            raise ReleaseError(f"{path}: not a readable notebook ({exc})") from None
        names = {e.variable for e in of_notebook(path.stem)}
        released.append((path.name, release_notebook(nb, names, path.name)))
    written = []
    for name, nb in released:
        target = Path(out) / name
        write_atomic(target, nbformat.writes(nb) + "\n")
        written.append(target)
    return written
