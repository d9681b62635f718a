"""The exercise registry: every exercise defined once, as data.

Each :class:`Exercise` names its notebook, the answer variable the notebook assigns,
its points and answer kind, the reference, the inputs a function answer is called on
(random and edge cases, fixed by a seed so the student's check and the grader agree),
the misconceptions it recognises and the hints it escalates through.  The notebooks'
check cells, :func:`orientlab.check` and the grader all read this one registry.
"""

from __future__ import annotations

import warnings
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

import orientlab as ol


@dataclass(frozen=True)
class Probe:
    """One input a function answer is called on, with a label a student may read."""

    label: str
    args: tuple


@dataclass(frozen=True)
class Diagnosis:
    """A misconception: the answer a student with it would give, and what to tell them.

    ``variant`` builds that answer: for a sympy exercise ``variant()`` returns the
    wrong Matrix; for a function exercise ``variant(*probe.args)`` returns the wrong
    output.  ``test(outputs, probes, wrong)`` instead recognises it from the student's
    outputs (``wrong[i]`` says whether output i differs from the reference).
    """

    key: str
    message: str
    variant: Callable | None = None
    test: Callable | None = None


@dataclass(frozen=True)
class Exercise:
    id: str
    notebook: str
    variable: str
    points: float
    kind: str                    # "sympy", "function" or "value" (a numeric answer)
    expects: str                 # what the answer must be, in words
    reference: Callable          # sympy: () -> Matrix; function: (*args) -> output
    output: str = "matrix"       # function exercises: matrix, vector, quaternion (sign-free),
    #                              quaternion-exact, rpy (judged by the matrix it builds)
    symbols: tuple = ()          # sympy exercises: the symbol names allowed
    unit_quaternion: bool = False
    probes: Callable | None = None
    diagnoses: tuple = ()
    hints: tuple = ()
    notes_if_negated: str = ""
    accept: Callable | None = None   # value exercises: any answer with accept(output) is correct

    def summary(self) -> dict:
        """The public description: id, notebook, variable, points, kind (sympy, function or
        value), what it returns (sympy, matrix, vector, quaternion, rpy, axis-angle) and what it
        expects, in words."""
        return {"id": self.id, "notebook": self.notebook, "variable": self.variable,
                "points": self.points, "kind": self.kind,
                "returns": "sympy" if self.kind == "sympy" else self.output,
                "expects": self.expects}


# --- references and variants ----------------------------------------------------------

def _sym():
    from orientlab import symbolic as S
    return S


def _principal(axis):
    return lambda: _sym().principal_rotation(axis)


def _rng(name):
    """A generator seeded by the name, so the student's check and the grader see the same inputs."""
    return np.random.default_rng(zlib.crc32(name.encode()))


def _rotations(name, n=6):
    rng = _rng(name)
    return [ol.random_rotations(rng=rng) for _ in range(n)]


def _reflection_trap():
    """A matrix near a reflection: its plain U V^T has det = -1."""
    return np.diag([1.0, 1.0, -1.0]) @ ol.rot_z(0.3) * 1.01 + 1e-3 * np.eye(3)


def _probes_compose():
    Rs = _rotations("compose", 8)
    probes = [Probe("two random rotations", (Rs[i], Rs[i + 1])) for i in range(0, 8, 2)]
    probes.append(Probe("a rotation and the identity", (Rs[0], np.eye(3))))
    probes.append(Probe("two rotations by pi", (ol.rot_x(np.pi), ol.rot_y(np.pi))))
    return probes


def _probes_point():
    Rs = _rotations("point", 5)
    rng = _rng("point-x")
    probes = [Probe("a random rotation and point", (R, rng.standard_normal(3))) for R in Rs]
    probes.append(Probe("the identity", (np.eye(3), np.array([1.0, 2.0, 3.0]))))
    return probes


def _probes_normalize():
    rng = _rng("normalize")
    probes = []
    for R in _rotations("normalize", 4):
        probes.append(Probe("a rotation that drifted out of SO(3)",
                            (R + 1e-3 * rng.standard_normal((3, 3)),)))
    probes.append(Probe("a matrix whose plain U V^T is a reflection", (_reflection_trap(),)))
    probes.append(Probe("an exact rotation", (ol.rot_x(0.4),)))
    return probes


def _probes_rpy():
    probes = [Probe("a random rotation", (R,)) for R in _rotations("rpy", 5)]
    probes.append(Probe("the identity", (np.eye(3),)))
    probes.append(Probe("pitch = +90 degrees (gimbal lock)",
                        (ol.matrix_from_rpy(0.3, np.pi / 2, -0.5),)))
    probes.append(Probe("pitch = -90 degrees (gimbal lock)",
                        (ol.matrix_from_rpy(-0.7, -np.pi / 2, 1.2),)))
    probes.append(Probe("yaw near 180 degrees", (ol.matrix_from_rpy(0.1, 0.2, np.pi - 1e-3),)))
    return probes


def _axes(name, lengths):
    """Random axes of the given lengths."""
    rng = _rng(name)
    v = rng.standard_normal((len(lengths), 3))
    return list(v / np.linalg.norm(v, axis=1, keepdims=True) * np.array(lengths)[:, None])


def _probes_axis_angle(name):
    axes = _axes(name, (1.0, 2.5, 0.4, 1.0, 3.0, 1.0))
    probes = [Probe("an axis (not unit length) and an angle", (axes[1], 0.9)),
              Probe("a unit axis and an angle", (axes[0], 2.1)),
              Probe("a unit axis and a small angle", (axes[3], 0.05)),
              Probe("a short axis and a negative angle", (axes[2], -1.3)),
              Probe("angle pi", (axes[4], np.pi)),
              Probe("angle 0", (axes[5], 0.0)),
              Probe("the z axis and 90 degrees", (np.array([0.0, 0.0, 1.0]), np.pi / 2))]
    return probes


def _unit_quats(name, n):
    rng = _rng(name)
    return [ol.quat_normalize(rng.standard_normal(4)) for _ in range(n)]


def _probes_quat_multiply():
    qs = _unit_quats("multiply", 8)
    probes = [Probe("two random unit quaternions", (qs[i], qs[i + 1])) for i in range(0, 8, 2)]
    probes.append(Probe("i times j", (np.array([0.0, 1, 0, 0]), np.array([0.0, 0, 1, 0]))))
    probes.append(Probe("a quaternion times the identity", (qs[0], np.array([1.0, 0, 0, 0]))))
    return probes


def _probes_quat_rotate():
    qs = _unit_quats("rotate", 5)
    rng = _rng("rotate-x")
    probes = [Probe("a random unit quaternion and point", (q, rng.standard_normal(3))) for q in qs]
    probes.append(Probe("90 degrees about z, the point (1, 0, 0)",
                        (np.array([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]),
                         np.array([1.0, 0.0, 0.0]))))
    return probes


def _swap_rpy(R):
    r, p, y = ol.rpy_from_matrix(R)
    return np.array([y, p, r])


def _rpy(R):
    r, p, y = ol.rpy_from_matrix(R)
    return np.array([r, p, y])


def _euler_xyz(R):
    """The angles of R = Rx(a) Ry(b) Rz(c), returned as if they were (roll, pitch, yaw)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ol.GimbalLockWarning)
        return ol.euler_from_matrix(R, "XYZ")


def _probes_axis_angle_of():
    probes = [Probe("a random rotation", (R,)) for R in _rotations("axis-angle-of", 4)]
    axes = _axes("axis-angle-of-pi", (1.0, 1.0))
    probes += [Probe("angle pi", (ol.matrix_from_axis_angle(axes[0], np.pi),)),
               Probe("angle pi - 1e-9", (ol.matrix_from_axis_angle(axes[1], np.pi - 1e-9),)),
               Probe("a small angle", (ol.matrix_from_axis_angle(axes[1], 1e-3),)),
               Probe("a rotation about z", (ol.rot_z(2.0),))]
    return probes


def _naive_sin_axis(R):
    w = ol.vee(0.5 * (R - R.T))
    phi = np.arctan2(np.linalg.norm(w), 0.5 * (np.trace(R) - 1))
    return w, phi


def _nan_at_pi(outputs, probes, wrong):
    return any(o is not None and not np.isfinite(o).all() and "pi" in p.label
               for o, p in zip(outputs, probes, strict=True))


def _wrong_only_near_pi(outputs, probes, wrong):
    return any(wrong) and all("pi" in p.label for w, p in zip(wrong, probes, strict=True) if w)


def _quat_full_angle(axis, angle):
    return ol.quat_from_axis_angle(axis, 2.0 * angle)


def _quat_multiply_xyzw(p, q):
    return ol.quat_to_xyzw(ol.quat_multiply(ol.quat_from_xyzw(p), ol.quat_from_xyzw(q)))


def _rodrigues_raw_axis(axis, angle):
    v = np.asarray(axis, float)
    c, s = np.cos(angle), np.sin(angle)
    return c * np.eye(3) + (1 - c) * np.outer(v, v) + s * ol.hat(v)


def _raw_axis_quat(axis, angle):
    return np.r_[np.cos(angle / 2), np.sin(angle / 2) * np.asarray(axis, float)]


def _nan_at_lock(outputs, probes, wrong):
    return any(o is not None and np.isnan(o).any() and "gimbal lock" in p.label
               for o, p in zip(outputs, probes, strict=True))


def _reflection_output(outputs, probes, wrong):
    """An orthonormal result with det -1 for some input: U V^T without the det fix."""
    return any(o is not None and np.isfinite(o).all() and np.linalg.det(o) < 0
               and np.abs(o.T @ o - np.eye(3)).max() <= 1e-6 for o in outputs)


def _not_orthonormal(outputs, probes, wrong):
    return any(o is not None and np.isfinite(o).all() and
               np.abs(o.T @ o - np.eye(3)).max() > 1e-6 for o in outputs)


def _rotation_not_nearest(outputs, probes, wrong):
    return all(o is not None and ol.is_rotation_matrix(o) for o in outputs)


def _not_unit(outputs, probes, wrong):
    return any(o is not None and np.isfinite(o).all() and abs(np.linalg.norm(o) - 1) > 1e-6
               for o in outputs)


def _deg(f):
    return lambda axis, angle: f(axis, np.deg2rad(angle))


# --- the registry ---------------------------------------------------------------------

_EXERCISES = [
    *[
        Exercise(
            id=f"principal.rot_{a}", notebook="02-principal-rotations", variable=f"R_{a}", points=1,
            kind="sympy", expects=f"a 3x3 sympy Matrix in the symbol theta: R_{a}(theta)",
            reference=_principal(a), symbols=("theta",),
            diagnoses=(
                Diagnosis("transpose",
                          "The signs of the sines are swapped: this is the transpose, R^T = "
                          f"R_{a}(-theta), the rotation the other way (R_ba instead of R_ab). "
                          "Column j must be where basis vector j goes.",
                          variant=lambda a=a: _principal(a)().T),
                *[Diagnosis("wrong axis",
                            f"This is the rotation about the {b} axis, not the {a} axis: the {a} axis "
                            f"must stay fixed, so column {'xyz'.index(a) + 1} is e_{a}.",
                            variant=lambda b=b: _principal(b)())
                  for b in "xyz" if b != a],
            ),
            hints=("Write where e_x, e_y and e_z go when rotated by theta about the "
                   f"{a} axis; those images are the columns.",
                   f"Only the plane perpendicular to the {a} axis turns: in it, a vector at "
                   "angle 0 goes to (cos theta, sin theta) in the next two axes (in cyclic order)."),
        )
        for a in "xyz"
    ],
    Exercise(
        id="composition.compose", notebook="03-points-and-composition", variable="compose", points=1,
        kind="function", expects="a function compose(R_ab, R_bc) returning R_ac (a 3x3 array)",
        reference=lambda R_ab, R_bc: R_ab @ R_bc, output="matrix", probes=_probes_compose,
        diagnoses=(
            Diagnosis("reversed order",
                      "The product is in the reversed order: R_bc R_ab. Use the index rule: "
                      "R_ac = R_ab R_bc, the inner indices (b, b) are equal.",
                      variant=lambda A, B: B @ A),
            Diagnosis("elementwise product",
                      "This is the elementwise product: `*` multiplies numpy arrays entry by "
                      "entry. Use the matrix product `@`.", variant=lambda A, B: A * B),
            Diagnosis("transpose",
                      "The result is the transpose (inverse) of R_ac: that is R_ca = R_ac^T.",
                      variant=lambda A, B: (A @ B).T),
            Diagnosis("transpose",
                      "One factor is transposed: R_ab^T = R_ba goes the other way.",
                      variant=lambda A, B: A.T @ B),
            Diagnosis("transpose",
                      "One factor is transposed: R_bc^T = R_cb goes the other way.",
                      variant=lambda A, B: A @ B.T),
        ),
        hints=("Write x^a = R_ab x^b and x^b = R_bc x^c, and substitute.",
               "Indices pair up: destination, intermediate, source."),
    ),
    Exercise(
        id="composition.point", notebook="03-points-and-composition", variable="transform_point",
        points=1, kind="function",
        expects="a function transform_point(R_ab, x_b) returning x_a (a 3-vector)",
        reference=lambda R, x: R @ x, output="vector", probes=_probes_point,
        diagnoses=(
            Diagnosis("transpose",
                      "This maps the other way: R_ab^T x = R_ba x takes a point from frame a to "
                      "frame b. (x @ R is the same as R^T x.) Use x^a = R_ab x^b.",
                      variant=lambda R, x: R.T @ x),
            Diagnosis("elementwise product",
                      "`*` multiplies entry by entry; use the matrix product `R_ab @ x_b`.",
                      variant=lambda R, x: (R * x).sum(axis=0)),
        ),
        hints=("The source frame is the right index of R_ab.",),
    ),
    Exercise(
        id="composition.normalize", notebook="03-points-and-composition", variable="normalize_rotation",
        points=1, kind="function",
        expects="a function normalize_rotation(M) returning the nearest rotation matrix (3x3, det +1)",
        reference=ol.project_to_so3, output="matrix", probes=_probes_normalize,
        diagnoses=(
            Diagnosis("reflection",
                      "For one input your result has det = -1: it is a reflection, not a rotation. "
                      "That is what the lecture's U V^T gives when det(U V^T) = -1; use "
                      "U diag(1, 1, det(U V^T)) V^T.", test=_reflection_output),
            Diagnosis("not orthonormal",
                      "Your result is not orthonormal (R^T R is not the identity), so it is not "
                      "a rotation. Take the SVD M = U S V^T and drop S.", test=_not_orthonormal),
            Diagnosis("not nearest",
                      "Your result is a rotation, but not the nearest one (Gram-Schmidt favours the "
                      "first column). The SVD gives the nearest: U V^T with the det fix.",
                      test=_rotation_not_nearest),
        ),
        hints=("np.linalg.svd(M) returns U, S and V^T (already transposed).",
               "Check np.linalg.det of your result for an input close to a reflection."),
    ),
    Exercise(
        id="euler.rpy_matrix", notebook="04-euler-angles", variable="R_rpy", points=2, kind="sympy",
        expects="a 3x3 sympy Matrix in theta1, theta2, theta3: Rz(theta3) Ry(theta2) Rx(theta1)",
        reference=lambda: _sym().rpy_matrix(), symbols=("theta1", "theta2", "theta3"),
        diagnoses=(
            Diagnosis("reversed order",
                      "The product is in the reversed order, Rx(theta1) Ry(theta2) Rz(theta3). "
                      "That is the same rotations about the fixed axes instead of the moving ones "
                      "(intrinsic vs extrinsic). The lecture's sequence is Rz(theta3) Ry(theta2) Rx(theta1).",
                      variant=lambda: (lambda S: S.rot_x(S.theta1) * S.rot_y(S.theta2)
                                       * S.rot_z(S.theta3))(_sym())),
            Diagnosis("swapped angles",
                      "Roll and yaw are swapped: theta1 (roll) belongs to Rx and theta3 (yaw) to Rz.",
                      variant=lambda: (lambda S: S.rot_z(S.theta1) * S.rot_y(S.theta2)
                                       * S.rot_x(S.theta3))(_sym())),
            Diagnosis("transpose",
                      "This is the transpose (inverse) of the roll-pitch-yaw matrix: check the "
                      "signs of the sines in your principal rotations.",
                      variant=lambda: _sym().rpy_matrix().T),
        ),
        hints=("Multiply the three principal rotations; sympy does the algebra.",
               "The rightmost factor acts first on a point: roll, then pitch, then yaw."),
    ),
    Exercise(
        id="euler.rpy_from_matrix", notebook="04-euler-angles", variable="rpy_from_R", points=2,
        kind="function",
        expects="a function rpy_from_R(R) returning (roll, pitch, yaw) in radians",
        reference=_rpy, output="rpy", probes=_probes_rpy,
        diagnoses=(
            Diagnosis("nan at gimbal lock",
                      "Your function returns NaN at gimbal lock (pitch = +-90 degrees). There roll and "
                      "yaw are not unique; any pair with the right combination is correct, so set "
                      "one of them (e.g. roll = 0) and solve for the other with atan2.",
                      test=_nan_at_lock),
            Diagnosis("swapped angles",
                      "You returned (yaw, pitch, roll); the order asked for is (roll, pitch, yaw).",
                      variant=_swap_rpy),
            Diagnosis("degrees",
                      "Your angles are in degrees; the workbook works in radians.",
                      variant=lambda R: np.rad2deg(_rpy(R))),
            Diagnosis("transpose",
                      "These are the angles of R^T (the inverse rotation): check which entries "
                      "hold -sin(pitch), and the signs in your atan2 calls.",
                      variant=lambda R: _rpy(R.T)),
            Diagnosis("intrinsic vs extrinsic",
                      "You decomposed R as Rx(roll) Ry(pitch) Rz(yaw), the other order (the same "
                      "rotations about the fixed axes instead of the moving ones). Roll-pitch-yaw "
                      "is R = Rz(yaw) Ry(pitch) Rx(roll): r31 = -sin(pitch).",
                      variant=lambda R: _euler_xyz(R)),
        ),
        hints=("r31 = -sin(theta2); use atan2 on pairs of entries for theta1 and theta3.",
               "At gimbal lock r31 = -+1 and only theta1 - theta3 (or theta1 + theta3) is determined."),
    ),
    Exercise(
        id="axis_angle.rodrigues", notebook="05-axis-angle", variable="rodrigues", points=2,
        kind="function",
        expects="a function rodrigues(axis, angle) returning the 3x3 rotation matrix",
        reference=ol.matrix_from_axis_angle, output="matrix",
        probes=lambda: _probes_axis_angle("rodrigues"),
        diagnoses=(
            Diagnosis("unnormalised axis",
                      "Right for a unit axis, wrong for a longer or shorter one: normalise the axis "
                      "first (v = axis / |axis|).", variant=_rodrigues_raw_axis),
            Diagnosis("transpose",
                      "This is the transpose: the rotation by -angle. Check the sign of the "
                      "sin(phi) v^ term and your hat matrix.",
                      variant=lambda a, t: ol.matrix_from_axis_angle(a, -t)),
            Diagnosis("degrees",
                      "Your function treats the angle as degrees; angles are in radians.",
                      variant=_deg(ol.matrix_from_axis_angle)),
            Diagnosis("half angle",
                      "You rotated by half the angle: phi / 2 belongs in the quaternion, not in "
                      "Rodrigues' formula.", variant=lambda a, t: ol.matrix_from_axis_angle(a, t / 2)),
        ),
        hints=("R = cos(phi) 1 + (1 - cos(phi)) v v^T + sin(phi) v^, with v a unit vector.",),
    ),
    Exercise(
        id="axis_angle.from_matrix", notebook="05-axis-angle", variable="axis_angle_of", points=2,
        kind="function",
        expects="a function axis_angle_of(R) returning (axis, angle): a unit axis and the angle",
        reference=ol.axis_angle_from_matrix, output="axis-angle", probes=_probes_axis_angle_of,
        diagnoses=(
            Diagnosis("nan at pi",
                      "Your function returns NaN (or inf) at angle pi: there R - R^T = 0, so "
                      "dividing by sin(phi) fails. At phi = pi, R + 1 = 2 v v^T: its largest "
                      "column is along the axis.", test=_nan_at_pi),
            Diagnosis("wrong at pi",
                      "Right for ordinary rotations, wrong at (or very near) angle pi: there "
                      "R - R^T is almost 0, so (R - R^T) / (2 sin phi) is rounding noise. Use the "
                      "symmetric part there: R + R^T - 2 cos(phi) 1 = 2 (1 - cos phi) v v^T.",
                      test=_wrong_only_near_pi),
            Diagnosis("unnormalised axis",
                      "Your axis is sin(phi) v, not a unit vector: divide by its length.",
                      variant=_naive_sin_axis),
            Diagnosis("degrees",
                      "Your angle is in degrees; the workbook works in radians.",
                      variant=lambda R: (lambda a, t: (a, np.degrees(t)))(*ol.axis_angle_from_matrix(R))),
            Diagnosis("transpose",
                      "This is the axis-angle of R^T, the inverse rotation: check the sign of "
                      "your (R - R^T) term.",
                      variant=lambda R: ol.axis_angle_from_matrix(R.T)),
        ),
        hints=("tr R = 1 + 2 cos(phi) and R - R^T = 2 sin(phi) v^.",
               "At phi = pi, R = 2 v v^T - 1: the largest column of R + 1 points along v."),
    ),
    Exercise(
        id="quaternion.multiply", notebook="06-unit-quaternions", variable="quat_mult", points=2,
        kind="function",
        expects="a function quat_mult(p, q) returning the Hamilton product p q, scalar first",
        reference=ol.quat_multiply, output="quaternion-exact", probes=_probes_quat_multiply,
        diagnoses=(
            Diagnosis("reversed order",
                      "You computed q p, not p q: the Hamilton product is not commutative "
                      "(the sign of the cross-product term decides).",
                      variant=lambda p, q: ol.quat_multiply(q, p)),
            Diagnosis("scalar-last",
                      "You read the quaternions scalar-last [x, y, z, w]; in this workbook they are "
                      "scalar-first [q0, q1, q2, q3] with q0 the real part.",
                      variant=_quat_multiply_xyzw),
            Diagnosis("elementwise product",
                      "This is the elementwise product of the arrays; the Hamilton product mixes "
                      "components: (p0 q0 - p.q, p0 q + q0 p + p x q).",
                      variant=lambda p, q: p * q),
        ),
        hints=("Expand (p0 + p1 i + p2 j + p3 k)(q0 + q1 i + q2 j + q3 k) with ij = k, jk = i, "
               "ki = j and ji = -k, ...",),
    ),
    Exercise(
        id="quaternion.from_axis_angle", notebook="06-unit-quaternions", variable="q_from_axis_angle",
        points=1, kind="function",
        expects="a function q_from_axis_angle(axis, angle) returning a unit quaternion, scalar first",
        reference=ol.quat_from_axis_angle, output="quaternion", probes=lambda: _probes_axis_angle("qaa"),
        diagnoses=(
            Diagnosis("full angle",
                      "You used the full angle: a quaternion holds the half angle, "
                      "q0 = cos(phi / 2) and [q1, q2, q3] = sin(phi / 2) v.", variant=_quat_full_angle),
            Diagnosis("unnormalised axis",
                      "Your quaternion is not a unit quaternion for an axis that is not of unit "
                      "length: normalise the axis first.", variant=_raw_axis_quat),
            Diagnosis("scalar-last",
                      "Your quaternion is scalar-last [x, y, z, w]; this workbook is scalar-first "
                      "[q0, q1, q2, q3].",
                      variant=lambda a, t: ol.quat_to_xyzw(ol.quat_from_axis_angle(a, t))),
            Diagnosis("degrees",
                      "Your function treats the angle as degrees; angles are in radians.",
                      variant=_deg(ol.quat_from_axis_angle)),
            Diagnosis("unnormalised quaternion",
                      "Your quaternion does not have norm 1.", test=_not_unit),
        ),
        hints=("The axis-angle slide: q0 = cos(phi/2), [q1 q2 q3] = sin(phi/2) v.",),
        notes_if_negated=("Your quaternion is the negative of the usual one: q and -q are the same "
                          "rotation (the double cover), so this is correct."),
    ),
    Exercise(
        id="quaternion.to_matrix", notebook="06-unit-quaternions", variable="R_q", points=2,
        kind="sympy",
        expects="a 3x3 sympy Matrix in q0, q1, q2, q3 (q0 the scalar part)",
        reference=lambda: _sym().quat_to_matrix(), symbols=("q0", "q1", "q2", "q3"),
        unit_quaternion=True,
        diagnoses=(
            Diagnosis("transpose",
                      "This is the transpose: the matrix of q* (the inverse rotation), which is what "
                      "q* p q gives. The rotation is p -> q p q*.",
                      variant=lambda: _sym().quat_to_matrix().T),
            Diagnosis("scalar-last",
                      "You used q3 as the scalar part (scalar-last). Here q = q0 + q1 i + q2 j + q3 k.",
                      variant=lambda: (lambda S: S.quat_to_matrix((S.q3, S.q0, S.q1, S.q2)))(_sym())),
        ),
        hints=("Multiply out q p q* with p = x i + y j + z k and read off the coefficients of x, y, z.",
               "orientlab.symbolic.quat_multiply does the Hamilton product of symbols."),
    ),
    Exercise(
        id="quaternion.rotate", notebook="06-unit-quaternions", variable="rotate_point", points=2,
        kind="function",
        expects="a function rotate_point(q, x) returning x rotated by the unit quaternion q (a 3-vector)",
        reference=ol.quat_rotate, output="vector", probes=_probes_quat_rotate,
        diagnoses=(
            Diagnosis("conjugate",
                      "You computed q* p q, which rotates the other way (by q*): the rotation of "
                      "x^b to x^a is p^a = q p^b q*.",
                      variant=lambda q, x: ol.quat_rotate(ol.quat_conjugate(q), x)),
            Diagnosis("scalar-last",
                      "You read q scalar-last [x, y, z, w]; in this workbook q0 (the first entry) is "
                      "the scalar.", variant=lambda q, x: ol.quat_rotate(ol.quat_from_xyzw(q), x)),
        ),
        hints=("Embed x as p = (0, x), compute q p q* with your quat_mult and return the vector part.",),
    ),
]

def _value_probe():
    return [Probe("your matrix", ())]


def _is_reflection(M):
    return np.abs(M.T @ M - np.eye(3)).max() <= 1e-9 and np.linalg.det(M) < 0


def _det_plus(outputs, probes, wrong):
    return ol.is_rotation_matrix(outputs[0])


_EXERCISES += [
    Exercise(
        id="intro.identity", notebook="00-how-this-workbook-works", variable="I", points=0,
        kind="value", expects="the 3x3 rotation matrix that rotates nothing (a numpy array)",
        reference=lambda: np.eye(3), output="matrix", probes=_value_probe,
        diagnoses=(Diagnosis("not orthonormal", "This matrix is not a rotation: R^T R must be 1.",
                             test=_not_orthonormal),),
        hints=("np.eye(3)",),
    ),
    Exercise(
        id="so3.reflection", notebook="01-orientation-and-so3", variable="F", points=1, kind="value",
        expects="a 3x3 orthonormal matrix with det = -1 (any one)",
        reference=lambda: np.diag([1.0, 1.0, -1.0]), output="matrix", probes=_value_probe,
        accept=_is_reflection,
        diagnoses=(
            Diagnosis("rotation", "This matrix is orthonormal with det = +1: a rotation, not a "
                      "reflection. Flip the sign of one column.", test=_det_plus),
            Diagnosis("not orthonormal", "This matrix is not orthonormal: R R^T is not the identity, "
                      "so its det says nothing about reflections yet.", test=_not_orthonormal),
        ),
        hints=("A mirror in the xy plane sends z to -z.",),
    ),
    Exercise(
        id="summary.inverse", notebook="07-comparison", variable="inverse", points=1,
        kind="function", expects="a function inverse(R_ab) returning R_ba (a 3x3 array)",
        reference=lambda R: R.T, output="matrix",
        probes=lambda: [Probe("a random rotation", (R,)) for R in _rotations("inverse", 5)],
        diagnoses=(
            Diagnosis("identity", "You returned R_ab itself; the inverse undoes it: R_ba R_ab = 1.",
                      variant=lambda R: R),
            Diagnosis("elementwise", "1 / R inverts every entry; the inverse of a rotation is its "
                      "transpose.", variant=lambda R: 1 / R),
        ),
        hints=("For an orthonormal matrix R^-1 = R^T.",),
    ),
]

#: id -> Exercise, read-only.
REGISTRY = MappingProxyType({e.id: e for e in _EXERCISES})
