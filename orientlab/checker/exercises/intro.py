"""Notebook 00 (how this workbook works) and 01 (orientation and SO(3)): typed matrices."""

from __future__ import annotations

import numpy as np

import orientlab as ol

from .base import NOT_ORTHONORMAL, Diagnosis, Exercise, Probe, not_orthonormal


def _value_probe():
    return [Probe("your matrix", ())]


def _is_reflection(M):
    return np.abs(M.T @ M - np.eye(3)).max() <= 1e-6 and np.linalg.det(M) < 0


def _det_plus(outputs, probes, wrong):
    return ol.is_rotation_matrix(outputs[0])


EXERCISES = [
    Exercise(
        id="intro.identity", notebook="00-how-this-workbook-works", variable="I", points=0,
        kind="value", expects="the 3x3 rotation matrix that rotates nothing (a numpy array)",
        reference=lambda: np.eye(3), output="matrix", probes=_value_probe,
        section="Your first exercise",
        diagnoses=(Diagnosis("not orthonormal", "This matrix is not a rotation: R^T R must be 1.",
                             test=not_orthonormal, label=NOT_ORTHONORMAL),),
        hints=("The matrix that rotates nothing sends every basis vector to itself: its columns "
               "are e_x, e_y and e_z.",),
    ),
    Exercise(
        id="so3.reflection", notebook="01-orientation-and-so3", variable="F", points=1, kind="value",
        expects="a 3x3 orthonormal matrix with det = -1 (any one)",
        reference=lambda: np.diag([1.0, 1.0, -1.0]), output="matrix", probes=_value_probe,
        accept=_is_reflection, section="What about det R = -1?",
        diagnoses=(
            Diagnosis("rotation", "This matrix is orthonormal with det = +1: a rotation, not a "
                      "reflection. Flip the sign of one column.", test=_det_plus,
                      label="a rotation (det +1), not a reflection"),
            Diagnosis("not orthonormal", "This matrix is not orthonormal: R R^T is not the identity, "
                      "so its det says nothing about reflections yet.", test=not_orthonormal,
                      label=NOT_ORTHONORMAL),
        ),
        hints=("A mirror in the xy plane sends z to -z.",),
    ),
]
