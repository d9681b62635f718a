"""Notebook 00 (how this workbook works) and 01 (orientation and SO(3)): typed matrices."""

from __future__ import annotations

import numpy as np

from orientlab.so3 import is_rotation_matrix

from .base import NOT_ORTHONORMAL, Diagnosis, Exercise, Probe, not_orthonormal, orthonormal


def _value_probe():
    return [Probe("your matrix", ())]


def _is_reflection(M):
    return orthonormal(M) and np.linalg.det(M) < 0


def _det_plus(outputs, probes, wrong):
    return is_rotation_matrix(outputs[0])


EXERCISES = [
    Exercise(
        id="intro.identity", notebook="00-how-this-workbook-works", variable="I", points=0,
        kind="value", expects="the 3x3 rotation matrix that rotates nothing (a numpy array)",
        reference=lambda: np.eye(3), output="matrix", probes=_value_probe,
        section="Your first exercise",
        diagnoses=(Diagnosis("not orthonormal", "This matrix is not a rotation: R^T R must be 1.",
                             test=not_orthonormal, label=NOT_ORTHONORMAL,
                             hint="The lecture's orthonormal matrix: every column has length 1, and "
                                  "any two columns are orthogonal.",
                             stronger_hint="Compute I.T @ I for your matrix: every diagonal entry "
                                           "that is not 1 is a column of the wrong length, every "
                                           "off-diagonal entry that is not 0 two columns that are "
                                           "not orthogonal."),),
        hints=("The matrix that rotates nothing sends every basis vector to itself: its columns "
               "are e_x, e_y and e_z.",
               "Column j of a rotation is where the basis vector e_j goes (the lecture's "
               "construction from basis vectors): if nothing moves, column j is e_j itself."),
    ),
    Exercise(
        id="so3.reflection", notebook="01-orientation-and-so3", variable="F", points=1, kind="value",
        expects="a 3x3 orthonormal matrix with det = -1 (any one)",
        reference=lambda: np.diag([1.0, 1.0, -1.0]), output="matrix", probes=_value_probe,
        accept=_is_reflection, section="What about det R = -1?",
        diagnoses=(
            Diagnosis("rotation", "This matrix is orthonormal with det = +1: a rotation, not a "
                      "reflection. Flip the sign of one column.", test=_det_plus,
                      label="a rotation (det +1), not a reflection",
                      hint="R R^T = 1 leaves det = +1 or -1 (the lecture's slide); yours is +1.",
                      stronger_hint="Multiply one column of your matrix by -1 (F[:, 2] *= -1): the "
                                    "columns stay orthonormal and np.linalg.det(F) becomes -1."),
            Diagnosis("not orthonormal", "This matrix is not orthonormal: R R^T is not the identity, "
                      "so its det says nothing about reflections yet.", test=not_orthonormal,
                      label=NOT_ORTHONORMAL,
                      hint="First the columns: each of length 1, any two orthogonal (F.T @ F = 1); "
                           "only then is det = +1 or -1.",
                      stronger_hint="Start from a matrix you know is orthonormal, a rotation or the "
                                    "identity, and negate one of its columns."),
        ),
        hints=("A mirror in the xy plane sends z to -z.",
               "R R^T = 1 gives det R = +1 or -1 (the lecture's slide): keep the columns "
               "orthonormal and make one of them point the other way."),
    ),
]
