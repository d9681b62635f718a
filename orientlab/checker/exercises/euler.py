"""Notebook 04 (Euler angles): the roll-pitch-yaw product and its inverse, gimbal lock included."""

from __future__ import annotations

import warnings

import numpy as np

from orientlab.euler import GimbalLockWarning, euler_from_matrix, matrix_from_rpy, rpy_from_matrix
from orientlab.so3 import angle_between

from ..tolerances import COMPUTED
from .base import (
    AWAY,
    DECADES,
    FIXED_AXES,
    NEAR_SINGULAR,
    RADIANS_AGAIN,
    ROLL_YAW_SWAPPED,
    SINES_SWAPPED,
    Diagnosis,
    Exercise,
    Probe,
    degrees_output,
    draw_rotation_where,
    in_degrees,
    jittered,
    nan_at,
    public_rng,
    reversed_order,
    rotations,
    tagged,
    wrong_at,
)


def _sym():
    from orientlab import symbolic as S
    return S


def exact_lock(sign: int, delta: float, exact_trig: tuple | None = None) -> np.ndarray:
    """R = Rz(yaw) Ry(sign pi/2) Rx(roll) with exact zeros and +-1 where the lock puts them.

    At pitch = +pi/2 only delta = roll - yaw is determined; at -pi/2 only delta = roll + yaw:
    R = [[0, s d, c d], [0, c d, -s d], [-1, 0, 0]] (pitch +pi/2), and
    R = [[0, -s d, -c d], [0, c d, -s d], [1, 0, 0]] (pitch -pi/2), c d = cos(delta).
    """
    c, s = exact_trig if exact_trig is not None else (np.cos(delta), np.sin(delta))
    if sign > 0:
        return np.array([[0.0, s, c], [0.0, c, -s], [-1.0, 0.0, 0.0]])
    return np.array([[0.0, -s, -c], [0.0, c, -s], [1.0, 0.0, 0.0]])


def _near_lock(sign: int, distance: float, roll: float, yaw: float) -> np.ndarray:
    return matrix_from_rpy(roll, sign * (np.pi / 2 - distance), yaw)


def _redraw_near_lock(distance):
    """A fresh rotation ``distance`` (jittered) from gimbal lock, either sign, any roll and yaw."""
    def redraw(rng):
        return (_near_lock(rng.choice([-1, 1]), jittered(rng, distance), *rng.uniform(-np.pi, np.pi, 2)),)
    return redraw


def _redraw_exact_lock(sign: int):
    """A fresh rotation exactly at gimbal lock on the side ``sign`` (pitch = sign 90 degrees)."""
    def redraw(rng):
        return (exact_lock(sign, rng.uniform(-np.pi, np.pi)),)
    return redraw


#: The tag of the probes exactly at gimbal lock on each side.
SIDE = {+1: "lock +90", -1: "lock -90"}


def _probes_rpy():
    """Random rotations; gimbal lock exactly (as float math and as a hand-written frame gives it);
    and pitch at every decade 10^-0.5 .. 1e-12 from +-90 degrees, where the textbook formulas lose
    precision and a snapping method switches to its lock branch."""
    plus, minus = tagged("exact lock", SIDE[+1]), tagged("exact lock", SIDE[-1])
    near = tagged("near lock", NEAR_SINGULAR)
    rng = public_rng("rpy-near-lock")
    probes = [Probe("a random rotation", (R,)) for R in rotations("rpy", 5)]
    probes += [
        Probe("the identity", (np.eye(3),), tagged("identity")),
        Probe("pitch = +90 degrees exactly (gimbal lock)", (exact_lock(+1, 0.8),), plus,
              _redraw_exact_lock(+1), "gimbal lock exactly, pitch +90 degrees"),
        Probe("pitch = -90 degrees exactly (gimbal lock)", (exact_lock(-1, -1.9),), minus,
              _redraw_exact_lock(-1), "gimbal lock exactly, pitch -90 degrees"),
        Probe("a hand-written frame at pitch = +90 degrees", (exact_lock(+1, 0.0, (1.0, 0.0)),), plus),
        Probe("a hand-written frame at pitch = -90 degrees", (exact_lock(-1, 0.0, (0.0, 1.0)),), minus),
        Probe("pitch = +90 degrees as float math gives it", (matrix_from_rpy(0.3, np.pi / 2, -0.5),),
              plus),
    ]
    for i, d in enumerate(DECADES):
        sign = 1 if i % 2 == 0 else -1
        probes.append(Probe(f"pitch {d:.0e} from {sign * 90:+d} degrees",
                            (_near_lock(sign, d, *rng.uniform(-np.pi, np.pi, 2)),), near,
                            _redraw_near_lock(d), f"pitch about {d:.0e} from +-90 degrees"))
    probes += [
        Probe("yaw near 180 degrees", (matrix_from_rpy(0.1, 0.2, np.pi - 1e-3),)),
        Probe("roll = 180 degrees exactly", (np.diag([1.0, -1.0, -1.0]),), tagged("pi", "exact")),
    ]
    return probes


def _draw_rpy(rng):
    """A random rotation with pitch at least AWAY from +-90 degrees (nearer is the near-lock
    classes, redrawn from their public probes)."""
    return (draw_rotation_where(rng, lambda R: np.sqrt(1 - min(1.0, R[2, 0] ** 2)) > np.sin(AWAY)),)


def _rpy(R):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GimbalLockWarning)
        r, p, y = rpy_from_matrix(R)
    return np.array([r, p, y])


def _only_at(tag):
    """Wrong at a probe tagged ``tag`` and right at every other exact-lock probe."""
    def test(outputs, probes, wrong):
        at = [w for w, p in zip(wrong, probes, strict=True) if "exact lock" in p.tags]
        side = [w for w, p in zip(wrong, probes, strict=True) if tag in p.tags]
        return any(side) and sum(at) == sum(side)
    return test


def _one_side_wrong(sign: int) -> Diagnosis:
    """The lock branch right on one side of gimbal lock, wrong on the other (a formula taken from
    the matrix at pitch = +90 degrees only, or -90 only)."""
    there, other = f"{sign * 90:+d}", f"{-sign * 90:+d}"
    combo, matrix = (("roll + yaw", "[[0, -sin(r + y), -cos(r + y)], [0, cos(r + y), -sin(r + y)], "
                      "[1, 0, 0]]") if sign < 0 else
                     ("roll - yaw", "[[0, sin(r - y), cos(r - y)], [0, cos(r - y), -sin(r - y)], "
                      "[-1, 0, 0]]"))
    return Diagnosis(
        f"lock branch wrong at {sign * 90}",          # a key has no "+": it joins two keys
        f"Your lock branch is right at pitch = {other} degrees and wrong at {there}: on that side "
        f"only {combo} is determined, and R = {matrix}. Take yaw from entries whose meaning is the "
        "same on both sides (with roll = 0, yaw = atan2(-r12, r22)), or branch on the sign of r31.",
        test=_only_at(SIDE[sign]), where=tagged(SIDE[sign]),
        hint=f"Write R = Rz(y) Ry({there} degrees) Rx(r) out by hand: which entries hold the angle?",
        stronger_hint="r12 and r22 mean the same on both sides of the lock; r13 and r23 change sign "
                      "with the side. With roll = 0, yaw = atan2(-r12, r22) at +90 and at -90 "
                      "degrees.",
        label=f"lock branch wrong at pitch {there} degrees")


def _yaw_sign_at_lock(outputs, probes, wrong):
    """Some output at an exact-lock probe is wrong, and every wrong output at or next to the lock
    (where a lock branch is taken) is right with its roll and yaw negated, the pitch unchanged:
    the one combination the lock leaves, roll - yaw or roll + yaw, has the wrong sign
    (yaw = atan2(r12, r22) for atan2(-r12, r22) in the lock branch, say)."""
    at = [(o, p) for o, p, w in zip(outputs, probes, wrong, strict=True)
          if w and p.tags & {"exact lock", "near lock"}]
    return any("exact lock" in p.tags for _, p in at) and all(
        np.isfinite(o).all() and angle_between(matrix_from_rpy(-o[0], o[1], -o[2]),
                                                  p.args[0]) <= (p.tol or COMPUTED)
        for o, p in at)


LOCK_YAW_SIGN = Diagnosis(
    "lock yaw sign",
    "Right away from gimbal lock, wrong exactly at it: your pitch is right there, but the roll and "
    "yaw your lock branch returns are those of R with their signs changed (negate both and they "
    "rebuild R). At the lock only roll - yaw (pitch +90 degrees) or roll + yaw (-90 degrees) is "
    "determined, and your lock branch gets it with the wrong sign.",
    test=_yaw_sign_at_lock, where=tagged("exact lock", "near lock"),
    hint="With roll = 0, write out r12 and r22 of Rz(yaw) Ry(±90 degrees): which sign does sin(yaw) "
         "have there, and which does your atan2 assume?",
    stronger_hint="With roll = 0 at the lock, r12 = -sin(yaw) and r22 = cos(yaw) on both sides: "
                  "yaw = atan2(-r12, r22). Change the sign of the first argument of the atan2 in your "
                  "lock branch.",
    label="yaw sign wrong in the lock branch")


def _euler_xyz(R):
    """The angles of R = Rx(a) Ry(b) Rz(c), returned as if they were (roll, pitch, yaw)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", GimbalLockWarning)
        return euler_from_matrix(R, "XYZ")


def _swap(o, *args):
    return o[::-1].copy()


EXERCISES = [
    Exercise(
        id="euler.rpy_matrix", notebook="04-euler-angles", variable="R_rpy", points=2, kind="sympy",
        expects="a 3x3 sympy Matrix in θ1, θ2, θ3 (S.theta1, S.theta2, S.theta3): Rz(θ3) Ry(θ2) Rx(θ1)",
        reference=lambda: _sym().rpy_matrix(), symbols=("theta1", "theta2", "theta3"),
        section="The roll-pitch-yaw matrix", reference_calls=("S.rpy_matrix",),
        diagnoses=(
            reversed_order("The product is in the reversed order, Rx(θ1) Ry(θ2) Rz(θ3). "
                           "That is the same rotations about the fixed axes instead of the moving "
                           "ones (intrinsic vs extrinsic). The lecture's sequence is "
                           "Rz(θ3) Ry(θ2) Rx(θ1).",
                           variant=lambda: (lambda S: S.rot_x(S.theta1) * S.rot_y(S.theta2)
                                            * S.rot_z(S.theta3))(_sym()),
                           hint="The rightmost factor acts first on a point: roll, then pitch, then yaw.",
                           stronger_hint="The lecture's sequence: R = Rz(θ3) Ry(θ2) Rx(θ1), with Rz on "
                                         "the left and Rx on the right of your product.",
                           label=FIXED_AXES),
            Diagnosis("swapped angles",
                      "Roll and yaw are swapped: θ1 (roll) belongs to Rx and θ3 (yaw) to Rz.",
                      variant=lambda: (lambda S: S.rot_z(S.theta1) * S.rot_y(S.theta2)
                                       * S.rot_x(S.theta3))(_sym()),
                      hint="θ1 = roll about x, θ2 = pitch about y, θ3 = yaw about z.",
                      stronger_hint="Give S.theta1 to the rotation about x and S.theta3 to the rotation "
                                    "about z; the order of the factors stays Rz Ry Rx.",
                      label=ROLL_YAW_SWAPPED),
            Diagnosis("transpose",
                      "This is the transpose (inverse) of the roll-pitch-yaw matrix: the product "
                      "of the three transposed factors in the reversed order.",
                      variant=lambda: _sym().rpy_matrix().T,
                      hint="Each factor rotates by +θi, and the product itself is not transposed.",
                      stronger_hint="Build Rz(θ3) * Ry(θ2) * Rx(θ1) with no .T anywhere: "
                                    "(Rz Ry Rx)^T = Rx^T Ry^T Rz^T is the inverse rotation.",
                      label="the inverse matrix (R^T of roll-pitch-yaw)"),
            Diagnosis("degrees",
                      "This is the roll-pitch-yaw matrix of θ1, θ2, θ3 read as degrees: they are "
                      "radians already (sympy's sin and cos take radians), so use S.rot_x(S.theta1) "
                      "etc. with no pi/180 (sp.rad) inside.",
                      variant=lambda: in_degrees(_sym().rpy_matrix(), ("theta1", "theta2", "theta3")),
                      label=RADIANS_AGAIN, hint="S.theta1, S.theta2 and S.theta3 are in radians.",
                      stronger_hint="Remove every pi/180 and sp.rad(...): pass S.theta1, S.theta2 and "
                                    "S.theta3 to the rotations as they are."),
            Diagnosis("transposed factors",
                      "Each of your principal rotations is transposed (the rotation by -θ): check "
                      "the signs of the sines in R_x, R_y and R_z first.",
                      variant=lambda: (lambda S: S.rot_z(S.theta3).T * S.rot_y(S.theta2).T
                                       * S.rot_x(S.theta1).T)(_sym()),
                      hint="Check your R_x, R_y and R_z against notebook 02.", label=SINES_SWAPPED,
                      stronger_hint="In R_x the entry (3, 2) is +sin θ (e_y tips towards e_z), in R_y "
                                    "the entry (1, 3), in R_z the entry (2, 1): fix the signs of the "
                                    "sines in each factor, or use S.rot_x, S.rot_y and S.rot_z."),
        ),
        hints=("Multiply the three principal rotations; sympy does the algebra.",
               "The rightmost factor acts first on a point: roll, then pitch, then yaw."),
    ),
    Exercise(
        id="euler.rpy_from_matrix", notebook="04-euler-angles", variable="rpy_from_R", points=2,
        reference_calls=("ol.rpy_from_matrix", "ol.euler_from_matrix"),
        kind="function",
        expects="a function rpy_from_R(R) returning (roll, pitch, yaw) in radians",
        reference=_rpy, output="rpy", probes=_probes_rpy, draw=_draw_rpy,
        section="Back from the matrix: gimbal lock",
        diagnoses=(
            Diagnosis("nan at gimbal lock",
                      "Your function returns NaN at (or next to) gimbal lock (pitch = ±90 degrees). "
                      "There roll and yaw are not unique; any pair with the right combination is "
                      "correct, so set one of them (e.g. roll = 0) and solve for the other with atan2.",
                      test=nan_at("exact lock", "near lock"), where=tagged("exact lock", "near lock"),
                      hint="At gimbal lock r11 = r21 = r32 = r33 = 0: atan2(0, 0) tells you nothing.",
                      stronger_hint="Before the general formulas, test cos(pitch) = hypot(r11, r21) "
                                    "against a tiny number (1e-12); there return roll = 0 and "
                                    "yaw = atan2(-r12, r22).",
                      label="returns NaN at gimbal lock"),
            Diagnosis("swapped angles",
                      "You returned (yaw, pitch, roll); the order asked for is (roll, pitch, yaw).",
                      repair=_swap, hint="Return roll first: (θ1, θ2, θ3).", label=ROLL_YAW_SWAPPED,
                      stronger_hint="Your return line gives (yaw, pitch, roll): swap its first and last "
                                    "values, return roll, pitch, yaw."),
            degrees_output(),
            Diagnosis("transpose",
                      "These are the angles of R^T (the inverse rotation): check which entries "
                      "hold -sin(pitch), and the signs in your atan2 calls.",
                      variant=lambda R: _rpy(R.T),
                      hint="r31 = -sin(θ2), r32 = sin(θ1) cos(θ2), r21 = cos(θ2) sin(θ3).",
                      stronger_hint="roll = atan2(r32, r33) and yaw = atan2(r21, r11) (R[2, 1], R[2, 2], "
                                    "R[1, 0], R[0, 0]): you read the mirrored entries (r23, r12, ...) "
                                    "or the opposite sign of r31.",
                      label="the angles of the inverse rotation (R^T)"),
            Diagnosis("intrinsic vs extrinsic",
                      "You decomposed R as Rx(roll) Ry(pitch) Rz(yaw), the other order (the same "
                      "rotations about the fixed axes instead of the moving ones). Roll-pitch-yaw "
                      "is R = Rz(yaw) Ry(pitch) Rx(roll): r31 = -sin(pitch).",
                      variant=_euler_xyz, hint="In Rz Ry Rx the entry r31 is -sin(θ2).",
                      stronger_hint="For R = Rz(yaw) Ry(pitch) Rx(roll): pitch from r31 = -sin(pitch), "
                                    "roll from r32 and r33, yaw from r21 and r11 (not the XYZ "
                                    "sequence's r13, r23 and r12).",
                      label=FIXED_AXES),
            LOCK_YAW_SIGN,
            *[_one_side_wrong(sign) for sign in (-1, +1)],
            Diagnosis("no lock branch",
                      "Right away from gimbal lock, wrong exactly at it (pitch = ±90 degrees with "
                      "exact zeros, as a hand-written frame has): there r32 = r33 = 0 and "
                      "r11 = r21 = 0, so atan2(r32, r33) and atan2(r21, r11) are atan2(0, 0) = 0 "
                      "and the matrix you return is not R. At the lock set roll = 0 and take yaw "
                      "from the entries that still hold it (r12, r22).",
                      test=wrong_at("exact lock"), where=tagged("exact lock"),
                      hint="At gimbal lock r11 = r21 = r32 = r33 = 0 exactly, and atan2(0, 0) = 0: "
                           "that roll and yaw do not rebuild R. The lock needs a branch of its own.",
                      stronger_hint="Branch on hypot(r11, r21) < 1e-12 (cos(pitch) = 0): there return "
                                    "roll = 0 and yaw = atan2(-r12, r22), right at +90 and at -90 "
                                    "degrees.",
                      label="no special case exactly at gimbal lock"),
            Diagnosis("snaps near lock",
                      "Right at gimbal lock and away from it, wrong close to it (pitch near, not at, "
                      "±90 degrees): your function treats a rotation near the lock as locked, "
                      "and the matrix of the angles you return is not R. Only take the lock branch "
                      "when cos(pitch) is exactly 0 (or use atan2 throughout).",
                      test=wrong_at("near lock"), where=tagged("near lock"),
                      hint="Pitch from atan2(-r31, sqrt(r11^2 + r21^2)) is accurate next to the lock.",
                      stronger_hint="Make the threshold of your lock branch tiny (cos(pitch) < 1e-12, "
                                    "not 1e-6 or more): next to the lock the general atan2 formulas "
                                    "are still accurate.",
                      label="treats near gimbal lock as locked"),
        ),
        hints=("r31 = -sin(θ2); use atan2 on pairs of entries for θ1 and θ3.",
               "At gimbal lock r31 = ∓1 and only θ1 - θ3 (or θ1 + θ3) is determined."),
    ),
]
