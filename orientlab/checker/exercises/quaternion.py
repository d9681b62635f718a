"""Notebook 06 (unit quaternions): the Hamilton product, rotating a point, the matrix of q,
and q from an axis and an angle."""

from __future__ import annotations

import numpy as np

from orientlab.quaternion import (
    quat_conjugate,
    quat_from_axis_angle,
    quat_from_xyzw,
    quat_multiply,
    quat_normalize,
    quat_rotate,
    quat_to_xyzw,
)

from ..tolerances import UNIT
from .axis_angle import axis_angle_probes, draw_axis_angle, small_angle_shortcut
from .base import (
    AXIS_NOT_NORMALISED,
    ENTRYWISE_PRODUCT,
    Q_STAR_P_Q,
    SCALAR_LAST,
    Diagnosis,
    Exercise,
    Probe,
    degrees_input,
    public_rng,
    reversed_order,
    scalar_last_output,
    tagged,
    unit,
    unit_quats,
)


def _sym():
    from orientlab import symbolic as S
    return S


def _probes_quat_multiply():
    qs = unit_quats("multiply", 8)
    rng = public_rng("multiply-scale")
    probes = [Probe("two random unit quaternions", (qs[i], qs[i + 1])) for i in range(0, 6, 2)]
    probes += [
        Probe("i times j", (np.array([0.0, 1, 0, 0]), np.array([0.0, 0, 1, 0])), tagged("exact")),
        Probe("a quaternion times the identity", (qs[0], np.array([1.0, 0, 0, 0])), tagged("identity")),
        Probe("two quaternions that are not of unit length",
              (qs[6] * rng.uniform(1.5, 3), qs[7] * rng.uniform(0.2, 0.7)), tagged("non-unit"),
              _draw_non_unit_pair, "two quaternions not of unit length"),
        Probe("a non-unit quaternion times itself", (2.0 * qs[2], 2.0 * qs[2]), tagged("non-unit")),
    ]
    return probes


def _draw_pair(rng):
    """Two random unit quaternions (non-unit ones are the class of their public probe)."""
    return tuple(quat_normalize(rng.standard_normal(4)) for _ in range(2))


def _draw_non_unit_pair(rng):
    return tuple(quat_normalize(rng.standard_normal(4)) * rng.uniform(0.1, 5) for _ in range(2))


def _probes_quat_rotate():
    qs = unit_quats("rotate", 5)
    rng = public_rng("rotate-x")
    probes = [Probe("a random unit quaternion and point", (q, rng.standard_normal(3))) for q in qs]
    probes += [
        Probe("90 degrees about z, the point (1, 0, 0)",
              (np.array([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]), np.array([1.0, 0.0, 0.0]))),
        Probe("the identity quaternion", (np.array([1.0, 0, 0, 0]), np.array([0.3, -2.0, 1.0])),
              tagged("identity")),
        Probe("180 degrees about x, exactly", (np.array([0.0, 1, 0, 0]), np.array([0.0, 1.0, 2.0])),
              tagged("pi", "exact")),
        Probe("q with a negative scalar part", (-qs[0], rng.standard_normal(3))),
    ]
    return probes


def _draw_rotate(rng):
    return (quat_normalize(rng.standard_normal(4)), rng.standard_normal(3) * rng.uniform(0.1, 10))


def _quat_multiply_xyzw(p, q):
    return quat_to_xyzw(quat_multiply(quat_from_xyzw(p), quat_from_xyzw(q)))


def _raw_axis_quat(axis, angle):
    return np.r_[np.cos(angle / 2), np.sin(angle / 2) * np.asarray(axis, float)]


def _normalised_product(outputs, probes, wrong):
    """Right for unit inputs; for non-unit ones the result has norm 1 (the product was normalised)."""
    return any(w and abs(np.linalg.norm(o) - 1) < UNIT for o, w in zip(outputs, wrong, strict=True))


def _not_unit(outputs, probes, wrong):
    return any(np.isfinite(o).all() and not unit(o) for o in outputs)


EXERCISES = [
    Exercise(
        id="quaternion.multiply", notebook="06-unit-quaternions", variable="quat_mult", points=2,
        reference_calls=("ol.quat_multiply",),
        kind="function",
        expects="a function quat_mult(p, q) returning the Hamilton product p q, scalar first",
        reference=quat_multiply, output="quaternion-exact", probes=_probes_quat_multiply,
        draw=_draw_pair, section="The Hamilton product",
        diagnoses=(
            reversed_order("You computed q p, not p q: the Hamilton product is not commutative "
                           "(the sign of the cross-product term decides).",
                           variant=lambda p, q: quat_multiply(q, p),
                           hint="The Hamilton product is not commutative: which of p and q comes "
                                "first in its cross-product term?",
                           stronger_hint="p q = (p0 q0 - p·q, p0 q + q0 p + p × q): "
                                         "np.cross(p[1:], q[1:]), with p first.",
                           label="product in the reversed order (q p for p q)"),
            Diagnosis("scalar-last",
                      "You read the quaternions scalar-last [x, y, z, w]; in this workbook they are "
                      "scalar-first [q0, q1, q2, q3] with q0 the real part.",
                      variant=_quat_multiply_xyzw, hint="p[0] is the real part p0.", label=SCALAR_LAST,
                      stronger_hint="Read p0, p1, p2, p3 = p (and q alike): the scalar is index 0 and "
                                    "the vector part is p[1:]; return the scalar first too."),
            Diagnosis("elementwise product",
                      "This is the elementwise product of the arrays; the Hamilton product mixes "
                      "components: (p0 q0 - p·q, p0 q + q0 p + p × q).",
                      variant=lambda p, q: p * q,
                      hint="`*` on numpy arrays multiplies entry by entry.", label=ENTRYWISE_PRODUCT,
                      stronger_hint="Write the product out: scalar p0 q0 - p·q, vector "
                                    "p0 q + q0 p + p × q (np.dot and np.cross on p[1:] and q[1:])."),
            Diagnosis("normalised product",
                      "Right for unit quaternions, but you normalised the result: the Hamilton "
                      "product of quaternions that are not of unit length is not of unit length "
                      "(|p q| = |p| |q|). Normalise where a rotation needs it, not in the product.",
                      test=_normalised_product, where=tagged("non-unit"),
                      hint="|p q| = |p| |q|: the product of quaternions not of unit length is not of "
                           "unit length either.",
                      stronger_hint="Remove the division by the norm (or quat_normalize) from your "
                                    "quat_mult: return the product as it is.",
                      label="normalised the product"),
        ),
        hints=("Expand (p0 + p1 i + p2 j + p3 k)(q0 + q1 i + q2 j + q3 k) with ij = k, jk = i, "
               "ki = j and ji = -k, ...",
               "p q = (p0 q0 - p·q, p0 q + q0 p + p × q), with the scalar first: p = [p0, p1, p2, p3]."),
    ),
    Exercise(
        id="quaternion.rotate", notebook="06-unit-quaternions", variable="rotate_point", points=2,
        reference_calls=("ol.quat_rotate", "ol.matrix_from_quat"),
        kind="function",
        expects="a function rotate_point(q, x) returning x rotated by the unit quaternion q (a 3-vector)",
        reference=quat_rotate, output="vector", probes=_probes_quat_rotate, draw=_draw_rotate,
        depends_on=("quat_mult",), section="Action on points",
        diagnoses=(
            Diagnosis("conjugate",
                      "You computed q* p q, which rotates the other way (by q*): the rotation of "
                      "x^b to x^a is p^a = q p^b q*.",
                      variant=lambda q, x: quat_rotate(quat_conjugate(q), x),
                      hint="q first, then p, then q*.", label=Q_STAR_P_Q,
                      stronger_hint="Compute quat_mult(quat_mult(q, p), q_conj) with p = [0, x, y, z] "
                                    "and q_conj = [q0, -q1, -q2, -q3]: the conjugate goes on the "
                                    "right."),
            Diagnosis("scalar-last",
                      "You read q scalar-last [x, y, z, w]; in this workbook q0 (the first entry) is "
                      "the scalar.", variant=lambda q, x: quat_rotate(quat_from_xyzw(q), x),
                      hint="q[0] is the real part.", label=SCALAR_LAST,
                      stronger_hint="Use q as it is, q = [q0, q1, q2, q3] with q0 the real part, and "
                                    "put the point's zero first too: p = [0, x, y, z]."),
        ),
        hints=("Embed x as p = (0, x), compute q p q* with your quat_mult and return the vector part.",
               "p = [0, x, y, z] and q* = [q0, -q1, -q2, -q3]; the answer is entries 1, 2, 3 of "
               "quat_mult(quat_mult(q, p), q*)."),
    ),
    Exercise(
        id="quaternion.to_matrix", notebook="06-unit-quaternions", variable="R_q", points=2,
        kind="sympy",
        expects="a 3x3 sympy Matrix in q0, q1, q2, q3 (q0 the scalar part)",
        reference=lambda: _sym().quat_to_matrix(), symbols=("q0", "q1", "q2", "q3"),
        unit_quaternion=True, section="The matrix of a unit quaternion",
        reference_calls=("S.quat_to_matrix",),
        diagnoses=(
            Diagnosis("transpose",
                      "This is the transpose: the matrix of q* (the inverse rotation), which is what "
                      "q* p q gives. The rotation is p -> q p q*.",
                      variant=lambda: _sym().quat_to_matrix().T,
                      hint="Compute q p q*, with q on the left.", label=Q_STAR_P_Q,
                      stronger_hint="Multiply out S.quat_multiply(S.quat_multiply(q, p), q*) with "
                                    "p = x i + y j + z k and read the coefficients of x, y and z as "
                                    "the columns; q* p q gives the transpose."),
            Diagnosis("scalar-last",
                      "You used q3 as the scalar part (scalar-last). Here q = q0 + q1 i + q2 j + q3 k.",
                      variant=lambda: (lambda S: S.quat_to_matrix((S.q3, S.q0, S.q1, S.q2)))(_sym()),
                      hint="q0 is the real part.", label=SCALAR_LAST,
                      stronger_hint="q = q0 + q1 i + q2 j + q3 k: the slide's q1..q4 are this "
                                    "workbook's q0..q3, so its q1 is q0 here (entry (1, 1) is "
                                    "1 - 2(q2² + q3²))."),
        ),
        hints=("Multiply out q p q* with p = x i + y j + z k and read off the coefficients of x, y, z.",
               "orientlab.symbolic.quat_multiply does the Hamilton product of symbols."),
    ),
    Exercise(
        id="quaternion.from_axis_angle", notebook="06-unit-quaternions", variable="q_from_axis_angle",
        reference_calls=("ol.quat_from_axis_angle",),
        points=1, kind="function",
        expects="a function q_from_axis_angle(axis, angle) returning a unit quaternion, scalar first",
        reference=quat_from_axis_angle, output="quaternion",
        probes=lambda: axis_angle_probes("qaa"), draw=draw_axis_angle,
        section="From axis-angle to quaternion",
        diagnoses=(
            Diagnosis("full angle",
                      "You used the full angle: a quaternion holds the half angle, "
                      "q0 = cos(φ / 2) and [q1, q2, q3] = sin(φ / 2) v.",
                      variant=lambda a, t: quat_from_axis_angle(a, 2.0 * t),
                      hint="A quaternion holds half the rotation angle.",
                      stronger_hint="q0 = cos(φ / 2) and [q1, q2, q3] = sin(φ / 2) v: divide the angle "
                                    "by 2 inside cos and sin.",
                      label="full angle where the quaternion has φ/2"),
            Diagnosis("unnormalised axis",
                      "Your quaternion is not a unit quaternion for an axis that is not of unit "
                      "length: normalise the axis first.", variant=_raw_axis_quat,
                      hint="The axis-angle slide's v is a unit vector: is yours?",
                      stronger_hint="Start with v = axis / np.linalg.norm(axis) and use v in "
                                    "sin(φ / 2) v.",
                      label=AXIS_NOT_NORMALISED),
            scalar_last_output("Your quaternion is scalar-last [x, y, z, w]; this workbook is "
                               "scalar-first [q0, q1, q2, q3]."),
            degrees_input(quat_from_axis_angle),
            Diagnosis("unnormalised quaternion", "Your quaternion does not have norm 1.", test=_not_unit,
                      hint="A rotation's quaternion has q0^2 + q1^2 + q2^2 + q3^2 = 1.",
                      stronger_hint="With a unit axis v, cos²(φ/2) + sin²(φ/2) |v|² = 1: normalise "
                                    "the axis and put no other factor in front.",
                      label="quaternion not of unit length"),
            small_angle_shortcut("[1, (φ/2) v]", "[cos(φ/2), sin(φ/2) v]"),
        ),
        hints=("The real part of q holds the angle and the vector part the axis (the lecture's unit "
               "quaternion slide).",
               "The axis-angle slide: q0 = cos(φ/2), [q1 q2 q3] = sin(φ/2) v."),
        notes_if_negated=("Your quaternion is the negative of the usual one: q and -q are the same "
                          "rotation (the double cover), so this is correct."),
    ),
]
