"""Notebook 03 (points and composition): transform_point, compose, normalize_rotation."""

from __future__ import annotations

import numpy as np

from orientlab.so3 import is_rotation_matrix, project_to_so3, rot_x, rot_z

from ..tolerances import ORTHONORMAL
from .base import (
    ENTRYWISE_PRODUCT,
    NOT_ORTHONORMAL,
    Diagnosis,
    Exercise,
    Probe,
    draw_rotation,
    not_orthonormal,
    orthonormal,
    public_rng,
    reversed_order,
    rotations,
    tagged,
    transposed_output,
)

#: rot_x(pi / 2) with exact entries (0, +-1), as a hand-written frame has.
EXACT_QUARTER_X = np.array([[1.0, 0, 0], [0, 0, -1], [0, 1, 0]])


def _probes_compose():
    Rs = rotations("compose", 8)
    probes = [Probe("two random rotations", (Rs[i], Rs[i + 1])) for i in range(0, 8, 2)]
    probes.append(Probe("a rotation and the identity", (Rs[0], np.eye(3)), tagged("identity")))
    probes.append(Probe("two rotations by pi", (np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1])),
                        tagged("pi", "exact")))
    probes.append(Probe("an exact quarter turn and a rotation", (EXACT_QUARTER_X, Rs[3]),
                        tagged("exact")))
    return probes


def _probes_point():
    Rs = rotations("point", 5)
    rng = public_rng("point-x")
    probes = [Probe("a random rotation and point", (R, rng.standard_normal(3))) for R in Rs]
    probes.append(Probe("the identity", (np.eye(3), np.array([1.0, 2.0, 3.0])), tagged("identity")))
    probes.append(Probe("an exact quarter turn about x", (EXACT_QUARTER_X, np.array([0.0, 1.0, 0.0])),
                        tagged("exact")))
    return probes


def _reflection_trap():
    """A matrix near a reflection: its plain U V^T has det = -1."""
    return np.diag([1.0, 1.0, -1.0]) @ rot_z(0.3) * 1.01 + 1e-3 * np.eye(3)


def _probes_normalize():
    rng = public_rng("normalize")
    probes = []
    for R in rotations("normalize", 4):
        probes.append(Probe("a rotation that drifted out of SO(3)",
                            (R + 1e-3 * rng.standard_normal((3, 3)),)))
    probes.append(Probe("a matrix whose plain U V^T is a reflection", (_reflection_trap(),),
                        tagged("reflection")))
    probes.append(Probe("an exact rotation", (rot_x(0.4),)))
    probes.append(Probe("the identity", (np.eye(3),), tagged("identity")))
    probes.append(Probe("a rotation scaled by 2", (2.0 * rotations("normalize-scaled", 1)[0],),
                        tagged("non-unit")))
    return probes


def _draw_drifted(rng):
    return (draw_rotation(rng) + 1e-3 * rng.standard_normal((3, 3)),)


def _reflection_output(outputs, probes, wrong):
    """Every result orthonormal, and det -1 for some input: U V^T without the det fix (a result
    that is not orthonormal elsewhere is another mistake, columns divided by their lengths say)."""
    return all(orthonormal(o) for o in outputs) and any(np.linalg.det(o) < 0 for o in outputs)


def _columns_normalised(M):
    """Each column divided by its length: unit columns, not perpendicular ones."""
    return M / np.linalg.norm(M, axis=0)


def _qr_reflection(outputs, probes, wrong):
    """Some result is a reflection and some orthonormal det +1 result is not the nearest rotation:
    QR or Gram-Schmidt (whose Q may have det -1), not the lecture's U V^T (which is the nearest
    rotation wherever its det is +1)."""
    far = any(orthonormal(o) and np.linalg.det(o) > 0
              and np.abs(o - project_to_so3(p.args[0])).max() > ORTHONORMAL
              for o, p in zip(outputs, probes, strict=True))
    return far and _reflection_output(outputs, probes, wrong)


def _rotation_not_nearest(outputs, probes, wrong):
    return all(is_rotation_matrix(o) for o in outputs)


def _svd_v_not_vt(M):
    """U diag(1, 1, d) V with V^T where V belongs (np.linalg.svd returns V^T already)."""
    U, _, Vt = np.linalg.svd(M)
    return U @ np.diag([1.0, 1.0, np.linalg.det(U @ Vt.T)]) @ Vt.T


def _gram_schmidt(M):
    Q, R = np.linalg.qr(M)
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else Q * [1, 1, -1]


EXERCISES = [
    Exercise(
        id="composition.point", notebook="03-points-and-composition", variable="transform_point",
        points=1, kind="function",
        expects="a function transform_point(R_ab, x_b) returning x_a (a 3-vector)",
        reference=lambda R, x: R @ x, output="vector", probes=_probes_point,
        draw=lambda rng: (draw_rotation(rng), rng.standard_normal(3) * rng.uniform(0.1, 10)),
        section="Action on points",
        diagnoses=(
            Diagnosis("transpose",
                      "This maps the other way: R_ab^T x = R_ba x takes a point from frame a to "
                      "frame b. (x @ R is the same as R^T x.) Use x^a = R_ab x^b.",
                      variant=lambda R, x: R.T @ x, label="maps the point the wrong way (R^T x)",
                      hint="The source frame is the right index of R_ab: x_b goes on the right.",
                      stronger_hint="The lecture's x^a = R_ab x^b: write `R_ab @ x_b`, with neither "
                                    "`x_b @ R_ab` nor `R_ab.T`."),
            Diagnosis("elementwise product",
                      "`*` multiplies entry by entry (R_ab * x_b is a 3x3 array); use the matrix "
                      "product `R_ab @ x_b`.", variant=lambda R, x: R * x, raw=True,
                      label=ENTRYWISE_PRODUCT,
                      hint="`@` is the matrix product in numpy; `*` is entry by entry.",
                      stronger_hint="Replace `*` by `@`: `R_ab @ x_b` is the lecture's "
                                    "x^a = R_ab x^b, a 3-vector."),
            Diagnosis("elementwise product",
                      "`*` multiplies entry by entry; summing (R * x) over its rows is not R x. Use "
                      "the matrix product `R_ab @ x_b`.",
                      variant=lambda R, x: (R * x).sum(axis=0), label=ENTRYWISE_PRODUCT,
                      hint="`@` is the matrix product in numpy; `*` is entry by entry.",
                      stronger_hint="Replace the `*` and the sum by one matrix product: "
                                    "`R_ab @ x_b` (row i of R_ab times x_b gives entry i)."),
        ),
        hints=("The source frame is the right index of R_ab.",
               "The lecture's action on points: x^a = R_ab x^b, the matrix times the point with "
               "numpy's matrix product `@`."),
    ),
    Exercise(
        id="composition.compose", notebook="03-points-and-composition", variable="compose", points=1,
        kind="function", expects="a function compose(R_ab, R_bc) returning R_ac (a 3x3 array)",
        reference=lambda R_ab, R_bc: R_ab @ R_bc, output="matrix", probes=_probes_compose,
        draw=lambda rng: (draw_rotation(rng), draw_rotation(rng)), section="Composition",
        diagnoses=(
            reversed_order("The product is in the reversed order: R_bc R_ab. Use the index rule: "
                           "R_ac = R_ab R_bc, the inner indices (b, b) are equal.",
                           variant=lambda A, B: B @ A,
                           hint="Indices pair up: destination, intermediate, source.",
                           stronger_hint="x^a = R_ab R_bc x^c: return `R_ab @ R_bc`, with R_ab on "
                                         "the left.",
                           label="product in the reversed order (R_bc R_ab)"),
            Diagnosis("elementwise product",
                      "This is the elementwise product: `*` multiplies numpy arrays entry by "
                      "entry. Use the matrix product `@`.", variant=lambda A, B: A * B,
                      label=ENTRYWISE_PRODUCT,
                      hint="`@` is the matrix product in numpy; `*` is entry by entry.",
                      stronger_hint="Replace `*` by `@`: R_ac = `R_ab @ R_bc` is the matrix "
                                    "product."),
            transposed_output("The result is the transpose (inverse) of R_ac: that is R_ca = R_ac^T.",
                              hint="R_ac takes points from frame c to frame a.",
                              stronger_hint="Do not transpose the product: return `R_ab @ R_bc` "
                                            "itself (its transpose is R_ca).",
                              label="the inverse of the product (R_ca for R_ac)"),
            Diagnosis("transpose",
                      "One factor is transposed: R_ab^T = R_ba goes the other way.",
                      variant=lambda A, B: A.T @ B, label="one factor transposed (R_ba for R_ab)",
                      hint="R_ab already takes points from frame b to frame a: use it as it is.",
                      stronger_hint="Drop the `.T` on R_ab: R_ac = `R_ab @ R_bc`, each factor as "
                                    "given."),
            Diagnosis("transpose",
                      "One factor is transposed: R_bc^T = R_cb goes the other way.",
                      variant=lambda A, B: A @ B.T, label="one factor transposed (R_ba for R_ab)",
                      hint="R_bc already takes points from frame c to frame b: use it as it is.",
                      stronger_hint="Drop the `.T` on R_bc: R_ac = `R_ab @ R_bc`, each factor as "
                                    "given."),
        ),
        hints=("Write x^a = R_ab x^b and x^b = R_bc x^c, and substitute.",
               "Indices pair up: destination, intermediate, source."),
    ),
    Exercise(
        id="composition.normalize", notebook="03-points-and-composition", variable="normalize_rotation",
        reference_calls=("ol.project_to_so3",),
        points=1, kind="function",
        expects="a function normalize_rotation(M) returning the nearest rotation matrix (3x3, det +1)",
        reference=project_to_so3, output="matrix", probes=_probes_normalize, draw=_draw_drifted,
        section="Normalisation",
        diagnoses=(
            Diagnosis("columns normalised",
                      "You divided each column by its length: the columns are unit vectors, but not "
                      "perpendicular to each other, so the result is not a rotation (and for an input "
                      "near a reflection it keeps det -1). The nearest rotation comes from the SVD: "
                      "U diag(1, 1, det(U V^T)) V^T.", variant=_columns_normalised,
                      hint="Unit columns are not enough: a rotation's columns are also perpendicular "
                           "(R^T R = 1).",
                      stronger_hint="Replace the division by the column lengths by the SVD: U, S, Vt = "
                                    "np.linalg.svd(M), then U @ np.diag([1, 1, d]) @ Vt with "
                                    "d = np.linalg.det(U @ Vt).",
                      label="columns divided by their lengths, not made perpendicular"),
            Diagnosis("qr reflection",
                      "For one input your result has det = -1 (a reflection, not a rotation), and "
                      "where it is a rotation it is not the nearest one: that is QR or Gram-Schmidt, "
                      "whose Q may come out with det -1 and which keeps the first column's direction "
                      "and pushes the error into the others. The nearest rotation is the SVD's "
                      "U diag(1, 1, det(U V^T)) V^T.", test=_qr_reflection,
                      hint="QR gives an orthonormal Q, but neither det +1 nor the nearest rotation.",
                      stronger_hint="Use the SVD instead of QR: U, S, Vt = np.linalg.svd(M), then "
                                    "U @ np.diag([1, 1, d]) @ Vt with d = np.linalg.det(U @ Vt).",
                      label="QR or Gram-Schmidt: a reflection, and not the nearest"),
            Diagnosis("reflection",
                      "For one input your result has det = -1: it is a reflection, not a rotation. "
                      "That is what the lecture's U V^T gives when det(U V^T) = -1; use "
                      "U diag(1, 1, det(U V^T)) V^T.", test=_reflection_output,
                      hint="Check np.linalg.det of your result for an input close to a reflection.",
                      stronger_hint="Put d = np.linalg.det(U @ Vt) between the factors: "
                                    "U @ np.diag([1, 1, d]) @ Vt, the lecture's U V^T with the det "
                                    "fix.",
                      label="a reflection: U V^T without the det fix"),
            Diagnosis("not orthonormal",
                      "Your result is not orthonormal (R^T R is not the identity), so it is not "
                      "a rotation. Take the SVD M = U S V^T and drop S.", test=not_orthonormal,
                      label=NOT_ORTHONORMAL,
                      hint="np.linalg.svd(M) returns U, S and V^T (already transposed).",
                      stronger_hint="The nearest rotation drops S: from U, S, Vt = "
                                    "np.linalg.svd(M) return U @ np.diag([1, 1, d]) @ Vt with "
                                    "d = np.linalg.det(U @ Vt)."),
            Diagnosis("V for V^T",
                      "You transposed V^T once more: np.linalg.svd returns U, S and V^T (already "
                      "transposed), so the nearest rotation is U diag(1, 1, d) Vt, not U ... Vt.T.",
                      variant=_svd_v_not_vt, label="V^T transposed once too often (Vt.T)",
                      hint="U, S, Vt = np.linalg.svd(M): Vt is V^T.",
                      stronger_hint="Replace `Vt.T` by `Vt` in your product: "
                                    "U @ np.diag([1, 1, d]) @ Vt."),
            Diagnosis("gram-schmidt",
                      "Your result is a rotation, but not the nearest one: Gram-Schmidt (or QR) keeps "
                      "the first column's direction and pushes the whole error into the others. The "
                      "SVD spreads it: U diag(1, 1, det(U V^T)) V^T.", variant=_gram_schmidt,
                      label="Gram-Schmidt or QR: a rotation, not the nearest",
                      hint="The nearest rotation comes from the SVD, not from QR.",
                      stronger_hint="Replace the Gram-Schmidt (or QR) steps by the SVD: U, S, Vt = "
                                    "np.linalg.svd(M), then U @ np.diag([1, 1, d]) @ Vt with "
                                    "d = np.linalg.det(U @ Vt)."),
            Diagnosis("not nearest",
                      "Your result is a rotation, but not the nearest one to M. The SVD gives the "
                      "nearest: U diag(1, 1, det(U V^T)) V^T.", test=_rotation_not_nearest,
                      label="a rotation, but not the nearest one",
                      hint="The nearest rotation comes from the SVD: M = U S V^T.",
                      stronger_hint="Keep U and V^T of M's own SVD and replace S by "
                                    "diag(1, 1, det(U V^T)); rotate or scale nothing afterwards."),
        ),
        hints=("np.linalg.svd(M) returns U, S and V^T (already transposed).",
               "Check np.linalg.det of your result for an input close to a reflection."),
    ),
]
