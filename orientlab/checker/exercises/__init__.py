"""The exercise registry: every exercise defined once, as data, one module per notebook.

The notebooks' check cells, :func:`orientlab.check` and the grader all read this one registry.
The parts an exercise is made of (probes, diagnoses, the factories for recurring mistakes) are
in :mod:`.base`.
"""

from __future__ import annotations

from types import MappingProxyType

from . import axis_angle, composition, euler, intro, principal, quaternion, summary
from .base import Diagnosis, Exercise, Probe

_EXERCISES = [*intro.EXERCISES, *principal.EXERCISES, *composition.EXERCISES, *euler.EXERCISES,
              *axis_angle.EXERCISES, *quaternion.EXERCISES, *summary.EXERCISES]

#: id -> Exercise, read-only, in the order of the notebooks.
REGISTRY = MappingProxyType({e.id: e for e in _EXERCISES})

__all__ = ["REGISTRY", "Diagnosis", "Exercise", "Probe"]
