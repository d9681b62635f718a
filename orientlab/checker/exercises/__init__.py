"""The exercise registry: every exercise defined once, as data, one module per notebook.

The notebooks' check cells, :func:`orientlab.check` and the grader all read this one registry,
which also answers what is asked of it in several places: a notebook's exercises
(:func:`of_notebook`), the notebooks that have any (:func:`notebooks`); an exercise's check cell
(``Exercise.check_cell``) and the calls of orientlab that are its answer
(``Exercise.reference_calls``, ``Exercise.reference_names``), and the references of the answers an
exercise calls (:func:`dependencies`).  The parts an exercise is made of
(probes, diagnoses, the factories for recurring mistakes) are in :mod:`.base`.
"""

from __future__ import annotations

from types import MappingProxyType

from . import axis_angle, composition, euler, intro, principal, quaternion, summary
from .base import Diagnosis, Exercise, Probe

_EXERCISES = [*intro.EXERCISES, *principal.EXERCISES, *composition.EXERCISES, *euler.EXERCISES,
              *axis_angle.EXERCISES, *quaternion.EXERCISES, *summary.EXERCISES]

#: id -> Exercise, read-only, in the order of the notebooks.
REGISTRY = MappingProxyType({e.id: e for e in _EXERCISES})


def of_notebook(notebook: str) -> list[Exercise]:
    """The exercises of one notebook (by its stem, ``02-principal-rotations``), in order."""
    return [ex for ex in REGISTRY.values() if ex.notebook == notebook]


def dependencies(ex: Exercise) -> dict:
    """The answers ``ex`` calls, as name -> [module, attribute] of their references (for
    read_answer's ``depends``)."""
    by_variable = {e.variable: e for e in REGISTRY.values()}
    refs = {v: by_variable[v].reference for v in ex.depends_on if v in by_variable}
    return {v: [f.__module__, f.__name__] for v, f in refs.items()}


def notebooks() -> list[str]:
    """The notebooks that have exercises (their stems), sorted."""
    return sorted({ex.notebook for ex in REGISTRY.values()})


__all__ = ["REGISTRY", "Diagnosis", "Exercise", "Probe", "dependencies", "notebooks", "of_notebook"]
