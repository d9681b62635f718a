"""What ``orientlab.checker`` is inside a grading sandbox: the names the workbook imports, inert.

Every grading sandbox binds this folder, read-only, over the checker's own folder
(:func:`orientlab.grading.sandbox.checker_folders`), so the checker's registry, its references and
its reading code are not in the sandbox at all: not importable, not reachable through
``sys.modules`` or ``importlib``, not readable from a path.  ``import orientlab as ol`` and
``from orientlab.notebook import *`` work as in a student's own kernel; ``check(...)`` returns
None at once (the grader reads each answer back itself, with reading code it sends, and judges it
in its own process), ``reveal(...)`` shows its note, ``ol.exercises()`` lists nothing.

Standard library only: nothing here may import the real checker.
"""

from .core import check, exercises, reset_attempts
from .result import Result


class _Entry:
    """What the sandbox knows of an exercise: the name :func:`orientlab.notebook.reveal`'s note
    shows, nothing else."""

    def __init__(self, exercise_id):
        self.id = str(exercise_id)
        self.variable = self.id.rpartition(".")[2]

    def __repr__(self):
        return f"<exercise {self.id!r}: not in a grading kernel>"


class _Registry(dict):
    """Empty: any exercise id gives an :class:`_Entry` with no reference, probes or judge."""

    def __missing__(self, exercise_id):
        return _Entry(exercise_id)


REGISTRY = _Registry()

__all__ = ["check", "exercises", "reset_attempts", "Result", "REGISTRY"]
