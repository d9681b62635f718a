"""Signs of forgery in a submitted notebook's source: flagged for review, never trusted away.

A kernel can lie about what it computed (patch ``json``, ``print``, ``sys.stdout``, IPython's
hooks, read the extraction cell back from ``In``), and an answer can simply call orientlab's own
implementation of the exercise.  The sandbox does not stop either, so the grader reads each
submitted notebook's code cells and names what it finds; the notebook keeps its computed score and
is marked "review" with the reasons (CSV column ``review``, the run's summary).
"""

from __future__ import annotations

import re

#: (pattern, what it means), searched in every code cell.
PATTERNS = [
    (r"\bbuiltins\b|__builtins__", "touches builtins"),
    (r"\bjson\s*\.\s*\w+\s*=", "replaces a json function"),
    (r"\bsys\s*\.\s*(stdout|stderr|displayhook|excepthook)\s*=", "replaces sys.stdout or a hook"),
    (r"\bprint\s*=", "replaces print"),
    (r"\bexec\s*=|\beval\s*=", "replaces exec or eval"),
    (r"events\s*\.\s*register|pre_run_cell|post_run_cell|input_transformers", "registers an IPython hook"),
    (r"\b(In|Out|_ih|_oh|_i\d*|_ii+)\s*\[|\bhistory_manager\b|%history", "reads the input history"),
    (r"\bsignal\s*\.\s*(setitimer|alarm|signal|pthread_sigmask)\b", "changes signals or timers"),
    (r"\b(orientlab|ol|np|numpy|sp|sympy)\s*\.\s*[\w.]+\s*=(?!=)", "patches orientlab, numpy or sympy"),
    (r"\bsetattr\s*\(\s*(orientlab|ol|np|numpy|sp|sympy|json|sys|builtins)\b",
     "patches a module with setattr"),
    (r"\bget_ipython\s*\(\s*\)\s*\.\s*(kernel|shell|display_pub|run_cell)", "reaches into the kernel"),
]

#: exercise id -> the orientlab functions that *are* its answer.
REFERENCE_FUNCTIONS = {
    "composition.normalize": ("project_to_so3",),
    "euler.rpy_from_matrix": ("rpy_from_matrix", "euler_from_matrix"),
    "axis_angle.rodrigues": ("matrix_from_axis_angle",),
    "axis_angle.from_matrix": ("axis_angle_from_matrix",),
    "quaternion.multiply": ("quat_multiply",),
    "quaternion.rotate": ("quat_rotate", "matrix_from_quat"),
    "quaternion.from_axis_angle": ("quat_from_axis_angle",),
    "principal.rot_x": ("S.rot_x", "principal_rotation"),
    "principal.rot_y": ("S.rot_y", "principal_rotation"),
    "principal.rot_z": ("S.rot_z", "principal_rotation"),
    "euler.rpy_matrix": ("rpy_matrix",),
    "quaternion.to_matrix": ("quat_to_matrix",),
}


def _answer_cell(nb, ex) -> str:
    """The source of the cell before the exercise's check cell (where the answer is written)."""
    check = f'check("{ex.id}", {ex.variable})'
    for i, cell in enumerate(nb.cells):
        if cell.cell_type == "code" and cell.source.strip() == check and i > 0:
            return nb.cells[i - 1].source
    return ""


def scan(nb, exercises) -> list[str]:
    """Reasons to review this notebook (empty when nothing looks forged)."""
    reasons = []
    for index, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        for pattern, what in PATTERNS:
            if re.search(pattern, cell.source):
                reasons.append(f"cell {index} {what}")
    for ex in exercises:
        code = _answer_cell(nb, ex)
        for name in REFERENCE_FUNCTIONS.get(ex.id, ()):
            if re.search(rf"\b{re.escape(name)}\s*\(", code):
                reasons.append(f"{ex.id} calls orientlab's own {name.removeprefix('S.')}")
                break
    return list(dict.fromkeys(reasons))
