"""The one setup call every notebook starts with: ``from orientlab.notebook import *``.

It imports what the notebooks use under the names they use (``np``, ``sp``, ``ol``,
``S`` for :mod:`orientlab.symbolic`, ``plot`` for :mod:`orientlab.plot`, ``check``),
sets readable numpy printing and sympy's LaTeX output, and provides :func:`reveal`, which shows
a worked result only once the exercise it answers is correct.
"""

import html

import numpy as np
import sympy as sp

import orientlab as ol
from orientlab import plot
from orientlab import symbolic as S
from orientlab.checker import check
from orientlab.checker.core import quiet_check

__all__ = ["np", "sp", "ol", "S", "plot", "check", "reveal"]


class _Hidden:
    """What :func:`reveal` shows before the exercise is solved."""

    def __init__(self, exercise_id, variable):
        self.exercise_id, self.variable = exercise_id, variable
        self.text = (f"(Shown once `{variable}` is correct: run the check cell of {exercise_id} "
                     "above until it says Correct.)")

    def __repr__(self):
        return self.text

    def _repr_html_(self):
        """The note as the notebook shows code: names in <code>, no literal backticks."""
        variable, exercise = html.escape(self.variable), html.escape(self.exercise_id)
        return (f"<p style='font-style:italic'>(Shown once <code>{variable}</code> is correct: run "
                f"the check cell of <code>{exercise}</code> above until it says Correct.)</p>")


def reveal(exercise_id: str, answer, *shown):
    """``shown`` (one object or a tuple) if ``answer`` is correct for ``exercise_id``, else a note.

    A cell after an exercise uses it to display the worked result without giving the answer away
    in the practice copy; ``orientlab release`` refuses a cell that displays it any other way.
    """
    res = quiet_check(exercise_id, answer)
    if not res:
        return _Hidden(exercise_id, ol.checker.REGISTRY[exercise_id].variable)
    return shown[0] if len(shown) == 1 else shown


def _figures_with_alt_text() -> None:
    """Show every matplotlib figure as :func:`orientlab.plot.figure_bundle` (an image with alt
    text) instead of a bare PNG; rendered once. Outside IPython, nothing to do."""
    from IPython import get_ipython
    from IPython.display import publish_display_data

    shell = get_ipython()
    if shell is None:
        return

    def show(fig):
        publish_display_data(plot.figure_bundle(fig))
        return True

    shell.display_formatter.ipython_display_formatter.for_type_by_name(
        "matplotlib.figure", "Figure", show)


def _watch_answer_cells() -> None:
    """Make check() say so when the last cell that defines an answer raised (it would otherwise
    judge the value from before). Outside IPython, nothing to do."""
    from IPython import get_ipython

    from orientlab.checker import stale

    shell = get_ipython()
    if shell is not None:
        stale.watch(shell, sorted({ex.variable for ex in ol.checker.REGISTRY.values()}))


np.set_printoptions(precision=4, suppress=True)
sp.init_printing(use_latex="mathjax")
_figures_with_alt_text()
_watch_answer_cells()
