"""Notebook 05 (axis-angle): Rodrigues' formula and its inverse, robust at 0 and at pi."""

from __future__ import annotations

import numpy as np

from orientlab.axis_angle import axis_angle_from_matrix, matrix_from_axis_angle
from orientlab.so3 import hat, rot_z

from .base import (
    AWAY,
    AXIS_NOT_NORMALISED,
    DECADES,
    NEAR_SINGULAR,
    Diagnosis,
    Exercise,
    Probe,
    axes,
    degrees_input,
    degrees_output,
    draw_axis,
    jittered,
    nan_at,
    public_rng,
    rotations,
    tagged,
    wrong_at,
)


def _redraw_angle(angle_of):
    """A fresh (axis, angle) of the class: a random axis of random length, ``angle_of(rng)``."""
    return lambda rng: (draw_axis(rng), angle_of(rng))


def axis_angle_probes(name):
    """Inputs (axis, angle) for the functions that take an axis and an angle: ordinary ones, and
    angles at every decade from 0 and from pi, where a first-order shortcut or a wrong branch
    shows."""
    ax = axes(name, (1.0, 2.5, 0.4, 1.0, 3.0, 1.0, 1.0, 0.7))
    rng = public_rng(name + "-decades")
    probes = [
        Probe("an axis (not unit length) and an angle", (ax[1], 0.9), tagged("non-unit")),
        Probe("a unit axis and an angle", (ax[0], 2.1)),
        Probe("a short axis and a negative angle", (ax[2], -1.3), tagged("non-unit", "negative")),
        Probe("angle pi", (ax[4], np.pi), tagged("pi", "non-unit"),
              lambda r: (draw_axis(r), float(r.choice([-1, 1]) * np.pi)), "angle +-pi"),
        Probe("angle 0", (ax[5], 0.0), tagged("identity")),
        Probe("the z axis and 90 degrees", (np.array([0.0, 0.0, 1.0]), np.pi / 2), tagged("exact")),
        Probe("an angle beyond pi (4 rad)", (ax[7], 4.0), tagged("beyond pi", "non-unit"),
              _redraw_angle(lambda r: float(r.choice([-1, 1]) * r.uniform(np.pi + 0.1, 3 * np.pi))),
              "an angle beyond +-pi"),
        Probe("an angle beyond -2 pi (-7.5 rad)", (ax[0], -7.5), tagged("beyond pi", "negative"))]
    for i, d in enumerate(DECADES):
        sign = 1.0 if i % 2 == 0 else -1.0
        probes.append(Probe(f"a small angle, {sign * d:.0e}", (draw_axis(rng), sign * d), tagged("small"),
                            _redraw_angle(lambda r, d=d: float(r.choice([-1, 1]) * jittered(r, d))),
                            f"an angle of about {d:.0e}"))
        probes.append(Probe(f"angle pi - {d:.0e}", (draw_axis(rng), sign * (np.pi - d)), tagged("pi"),
                            _redraw_angle(lambda r, d=d: float(r.choice([-1, 1]) * (np.pi - jittered(r, d)))),
                            f"an angle about {d:.0e} from +-pi"))
    return probes


def draw_axis_angle(rng):
    """A random axis and an angle at least AWAY from 0 and from +-pi (nearer is their classes)."""
    return (draw_axis(rng), float(rng.choice([-1, 1]) * rng.uniform(AWAY, np.pi - AWAY)))


def _matrix_redraw(angle_of):
    return lambda rng: (matrix_from_axis_angle(draw_axis(rng), angle_of(rng)),)


def _probes_axis_angle_of():
    """Random rotations, the identity, angle pi (exactly, and about a random axis), and angles at
    every decade from 0 and from pi, where the arccos formula and the division by sin(phi) lose
    precision (judged to the tolerance those inputs allow)."""
    probes = [Probe("a random rotation", (R,)) for R in rotations("axis-angle-of", 4)]
    ax = axes("axis-angle-of-pi", (1.0, 1.0, 1.0))
    rng = public_rng("axis-angle-of-decades")
    probes += [Probe("the identity", (np.eye(3),), tagged("identity", "exact")),
               Probe("angle pi", (matrix_from_axis_angle(ax[0], np.pi),), tagged("pi", NEAR_SINGULAR),
                     _matrix_redraw(lambda r: np.pi), "angle pi"),
               Probe("angle pi about x, exactly", (np.diag([1.0, -1.0, -1.0]),), tagged("pi", "exact")),
               Probe("a rotation about z", (rot_z(2.0),))]
    for d in DECADES:
        probes.append(Probe(f"an angle of {d:.0e}", (matrix_from_axis_angle(draw_axis(rng), d),),
                            tagged("small", NEAR_SINGULAR), _matrix_redraw(lambda r, d=d: jittered(r, d)),
                            f"an angle of about {d:.0e}"))
        probes.append(Probe(f"angle pi - {d:.0e}", (matrix_from_axis_angle(draw_axis(rng), np.pi - d),),
                            tagged("pi", NEAR_SINGULAR),
                            _matrix_redraw(lambda r, d=d: np.pi - jittered(r, d)),
                            f"an angle about {d:.0e} from pi"))
    return probes


def _draw_axis_angle_of(rng):
    """A random rotation by an angle at least AWAY from 0 and from pi (nearer is their classes)."""
    return (matrix_from_axis_angle(draw_axis(rng), rng.uniform(AWAY, np.pi - AWAY)),)


def small_angle_shortcut(formula: str, exact: str) -> Diagnosis:
    """Right for ordinary angles, wrong only for small ones: a first-order shortcut below some
    threshold (``formula``), where the full form (``exact``) needs no branch."""
    return Diagnosis(
        "small angle shortcut",
        "Right for ordinary angles, wrong for small ones: a shortcut there, such as the first "
        f"order {formula}, is off by about φ²/2 and is not a rotation. The full formula is accurate "
        "at small angles too: use it for every angle.",
        test=wrong_at("small"), where=tagged("small"),
        hint="Compare your result at φ = 1e-4 with the full formula: which terms did your small-angle "
             "branch drop?",
        stronger_hint=f"Remove the special case for small angles: {exact} needs no branch (at φ = 0 "
                      "it gives the identity rotation).",
        label="a first-order shortcut at small angles")


def _rodrigues_raw_axis(axis, angle):
    v = np.asarray(axis, float)
    c, s = np.cos(angle), np.sin(angle)
    return c * np.eye(3) + (1 - c) * np.outer(v, v) + s * hat(v)


def _normalise_axis(o, *args):
    n = np.linalg.norm(o[:3])
    return np.r_[o[:3] / n, o[3]] if n > 0 else o


def _transpose_axis_angle(o, *args):
    return np.r_[o[:3], -o[3]]


EXERCISES = [
    Exercise(
        id="axis_angle.rodrigues", notebook="05-axis-angle", variable="rodrigues", points=2,
        reference_calls=("ol.matrix_from_axis_angle",),
        kind="function",
        expects="a function rodrigues(axis, angle) returning the 3x3 rotation matrix",
        reference=matrix_from_axis_angle, output="matrix",
        probes=lambda: axis_angle_probes("rodrigues"), draw=draw_axis_angle,
        section="Rodrigues' formula",
        diagnoses=(
            Diagnosis("unnormalised axis",
                      "Right for a unit axis, wrong for a longer or shorter one: normalise the axis "
                      "first (v = axis / |axis|).", variant=_rodrigues_raw_axis,
                      hint="Rodrigues' formula needs a unit vector v: is your axis of length 1 for "
                           "every input?",
                      stronger_hint="Start with v = axis / np.linalg.norm(axis) and use v, not axis, "
                                    "in v v^T and in v^.",
                      label=AXIS_NOT_NORMALISED),
            Diagnosis("transpose",
                      "This is the transpose: the rotation by -angle. Check the sign of the "
                      "sin(φ) v^ term and your hat matrix.", repair=lambda o, *a: o.T,
                      hint="v^ x = v × x: the hat matrix of e_z sends e_x to e_y.",
                      stronger_hint="The lecture's v^ is [[0, -v3, v2], [v3, 0, -v1], [-v2, v1, 0]] and "
                                    "its term is + sin(φ) v^: check the signs of your hat matrix and "
                                    "of the sin term.",
                      label="sign of the sin(φ) term flipped: the rotation by -φ"),
            degrees_input(matrix_from_axis_angle),
            Diagnosis("half angle",
                      "You rotated by half the angle: φ / 2 belongs in the quaternion, not in "
                      "Rodrigues' formula.", variant=lambda a, t: matrix_from_axis_angle(a, t / 2),
                      hint="cos(φ) and sin(φ), with the full angle.",
                      stronger_hint="R = cos(φ) 1 + (1 - cos(φ)) v v^T + sin(φ) v^ with φ itself: "
                                    "remove the / 2 (the half angle belongs to the quaternion).",
                      label="half the angle in Rodrigues' formula"),
            small_angle_shortcut("I + φ v^", "cos(φ) 1 + (1 - cos(φ)) v v^T + sin(φ) v^"),
        ),
        hints=("The lecture's axis-angle slide builds R from v and φ in three terms: one along the "
               "identity, one along v v^T, one along v^ (with v a unit vector).",
               "R = cos(φ) 1 + (1 - cos(φ)) v v^T + sin(φ) v^, with v a unit vector."),
    ),
    Exercise(
        id="axis_angle.from_matrix", notebook="05-axis-angle", variable="axis_angle_of", points=2,
        reference_calls=("ol.axis_angle_from_matrix",),
        kind="function",
        expects="a function axis_angle_of(R) returning (axis, angle): a unit axis and the angle",
        reference=axis_angle_from_matrix, output="axis-angle", probes=_probes_axis_angle_of,
        draw=_draw_axis_angle_of, section="Back from the matrix",
        diagnoses=(
            Diagnosis("nan at identity",
                      "Your function returns NaN (or inf) for the identity (angle 0): there "
                      "R - R^T = 0 and sin(φ) = 0. Any unit axis with angle 0 is right: return "
                      "one (e.g. [1, 0, 0]) when the angle is 0.",
                      test=nan_at("identity"), where=tagged("identity"),
                      hint="Test for φ == 0 (or a tiny sin φ) before dividing by it.",
                      stronger_hint="When tr R = 3 (φ = 0) return a unit axis such as [1, 0, 0] with "
                                    "angle 0, before dividing R - R^T by 2 sin(φ).",
                      label="returns NaN at angle 0"),
            Diagnosis("nan at pi",
                      "Your function returns NaN (or inf) at angle π: there R - R^T = 0, so "
                      "dividing by sin(φ) fails. At φ = π, R + 1 = 2 v v^T: its largest "
                      "column is along the axis.", test=nan_at("pi"), where=tagged("pi"),
                      hint="At φ = π, R - R^T = 0: the axis has to come from the symmetric part of "
                           "R there.",
                      stronger_hint="At φ = π, R + 1 = 2 v v^T: take its column with the largest "
                                    "diagonal entry and divide it by its length.",
                      label="returns NaN at angle π"),
            Diagnosis("wrong at pi",
                      "Right for ordinary rotations, wrong at (or very near) angle π: there "
                      "R - R^T is almost 0, so (R - R^T) / (2 sin φ) is rounding noise. Use the "
                      "symmetric part there: R + R^T - 2 cos(φ) 1 = 2 (1 - cos φ) v v^T.",
                      test=wrong_at("pi"), where=tagged("pi"),
                      hint="Near φ = π, sin(φ) is tiny and (R - R^T) / (2 sin φ) is mostly rounding "
                           "noise.",
                      stronger_hint="For φ near π (π - φ below 1e-3, say) take the axis from "
                                    "B = (R + R^T) / 2 - cos(φ) 1 = (1 - cos φ) v v^T: its column with "
                                    "the largest diagonal entry, normalised, with the sign of "
                                    "vee(R - R^T).",
                      label="wrong at or near angle π"),
            Diagnosis("unnormalised axis",
                      "Your axis is not a unit vector (sin(φ) v or 2 sin(φ) v, say): divide it by "
                      "its length.", repair=_normalise_axis,
                      hint="The axis you return must have length 1.",
                      stronger_hint="Divide it by its length before you return it: "
                                    "axis / np.linalg.norm(axis).",
                      label="returned axis not of unit length"),
            degrees_output("Your angle is in degrees; the workbook works in radians.", which=3),
            Diagnosis("transpose",
                      "This is the axis-angle of R^T, the inverse rotation: check the sign of "
                      "your (R - R^T) term.", repair=_transpose_axis_angle,
                      hint="R - R^T = 2 sin(φ) v^: its (3, 2) entry is 2 sin(φ) v1.",
                      stronger_hint="v = [r32 - r23, r13 - r31, r21 - r12] / (2 sin φ): check the "
                                    "order of each subtraction.",
                      label="the axis-angle of the inverse rotation (R^T)"),
        ),
        hints=("tr R = 1 + 2 cos(φ) and R - R^T = 2 sin(φ) v^.",
               "At φ = π, R = 2 v v^T - 1: the largest column of R + 1 points along v."),
    ),
]
