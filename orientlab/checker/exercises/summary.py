"""Notebook 07 (comparison): the inverse of a rotation."""

from __future__ import annotations

import numpy as np

from .base import Diagnosis, Exercise, Probe, draw_rotation, rotations, tagged

EXERCISES = [
    Exercise(
        id="summary.inverse", notebook="07-comparison", variable="inverse", points=1,
        kind="function", expects="a function inverse(R_ab) returning R_ba (a 3x3 array)",
        reference=lambda R: R.T, output="matrix",
        probes=lambda: [*(Probe("a random rotation", (R,)) for R in rotations("inverse", 5)),
                        Probe("the identity", (np.eye(3),), tagged("identity")),
                        Probe("a rotation by pi about z, exactly", (np.diag([-1.0, -1.0, 1.0]),),
                              tagged("pi", "exact"))],
        draw=lambda rng: (draw_rotation(rng),), section="Important properties",
        diagnoses=(
            Diagnosis("identity", "You returned R_ab itself; the inverse undoes it: R_ba R_ab = 1.",
                      variant=lambda R: R, hint="R_ba R_ab = 1.", label="returned R itself, not its inverse",
                      stronger_hint="For a rotation R^-1 = R^T (the lecture's SO(3) slide): return the "
                                    "transpose of R_ab."),
            Diagnosis("elementwise", "1 / R inverts every entry; the inverse of a rotation is its "
                      "transpose.", variant=lambda R: 1 / R,
                      hint="1 / R divides entry by entry; the inverse undoes the matrix product.",
                      stronger_hint="For a rotation R^-1 = R^T: return `R_ab.T` (or "
                                    "np.linalg.inv(R_ab)), not `1 / R_ab`.",
                      label="1 / R entry by entry, not R^T"),
        ),
        hints=("The inverse R_ba undoes R_ab: R_ba R_ab = 1.",
               "For an orthonormal matrix R^-1 = R^T."),
    ),
]
