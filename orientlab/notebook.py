"""The one setup call every notebook starts with: ``from orientlab.notebook import *``.

It imports what the notebooks use under the names they use (``np``, ``sp``, ``ol``,
``S`` for :mod:`orientlab.symbolic`, ``plot`` for :mod:`orientlab.plot`, ``check``),
sets readable numpy printing and sympy's LaTeX output.
"""

import numpy as np
import sympy as sp

import orientlab as ol
from orientlab import plot
from orientlab import symbolic as S
from orientlab.checker import check

__all__ = ["np", "sp", "ol", "S", "plot", "check"]

np.set_printoptions(precision=4, suppress=True)
sp.init_printing(use_latex="mathjax")
