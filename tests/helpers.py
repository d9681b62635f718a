"""Helpers shared by the test files: the workbook's notebooks, answers edited into them, the
submissions built from them and the grading timeouts.  Imported as ``from helpers import ...``
(pytest puts tests/ on the path, as it does for conftest.py); nothing here needs a kernel, a
sandbox or a browser (the browser's helpers are in tests/browser_helpers.py)."""

from pathlib import Path

import nbformat

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "notebooks"
#: The notebooks most grading tests hand in.
NB = "02-principal-rotations"
POINT = "03-points-and-composition"
#: Cell timeout of a run where no cell is meant to time out: only a safety net, so it is large
#: (a busy machine makes a cell slower, never wrong; a run that works never waits for it).
CELL_TIMEOUT = 60
#: Cell timeout of a run with cells meant to time out (loopers): each costs this much, and every
#: honest cell of the run must finish within it on a busy machine (an idle one needs about 2 s).
LOOP_TIMEOUT = 20


def source(name):
    """The source notebook ``name`` (with its solutions)."""
    return nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)


def check_index(nb, variable):
    """The index of the cell that checks ``variable``."""
    for i, c in enumerate(nb.cells):
        if c.cell_type == "code" and c.source.startswith("check(") and c.source.endswith(f", {variable})"):
            return i
    raise KeyError(variable)


def replace_answer(nb, variable, code):
    """``nb`` with the cell before ``variable``'s check (its answer) replaced by ``code``."""
    nb.cells[check_index(nb, variable) - 1].source = code
    return nb


def insert_after_check(nb, variable, code):
    """``nb`` with a cell of ``code`` after ``variable``'s check."""
    nb.cells.insert(check_index(nb, variable) + 1, nbformat.v4.new_code_cell(code))
    return nb


def attack(code: str, ok: str = "R_y = S.rot_y() if blocked else S.rot_x()"):
    """Notebook 02 with ``code`` (which sets ``blocked``) after the R_x check, then ``ok``."""
    nb = insert_after_check(source(NB), "R_x", code + "\n" + ok)
    nb.cells[check_index(nb, "R_y") - 1].source = "pass"        # keep the R_y set above
    return nb


def put(root: Path, student, name, nb, own=True):
    """``nb`` as ``student``'s notebook ``name``, with a cell of their own (``own``) so that
    honest students' notebooks are not copies of each other."""
    folder = root / student
    folder.mkdir(parents=True, exist_ok=True)
    if own:
        nb = nbformat.from_dict(nb)
        cell = nbformat.v4.new_code_cell(f"# {student!r} was here")
        if nb.nbformat_minor < 5:                   # cell ids came with nbformat 4.5
            del cell["id"]
        nb.cells.append(cell)
    nbformat.write(nb, folder / f"{name}.ipynb")
    return folder


def label_boxes(ax):
    """(text, box) of every label as rendered: each 3D label at the point Text3D.draw projects it to."""
    import matplotlib.text as mtext
    from mpl_toolkits.mplot3d import proj3d

    ax.figure.canvas.draw()
    renderer = ax.figure.canvas.get_renderer()
    boxes = []
    for t in ax.texts:
        x, y, _ = proj3d.proj_transform(*t.get_position_3d(), ax.M)
        saved = t._x, t._y
        t._x, t._y = x, y
        try:
            boxes.append((t.get_text(), mtext.Text.get_window_extent(t, renderer)))
        finally:
            t._x, t._y = saved
    return boxes
