"""A verdict is a promise: grading is not a lottery over course secrets.

For 200 course secrets, every function exercise is judged the way ``orientlab grade`` judges it
(the answer read by the same reader on the public and that secret's hidden inputs, then
:func:`orientlab.checker.core.judge` with the secret), for

* the notebook's own solution (taken from the source notebook) and standard alternatives that a
  student may have met elsewhere (SciPy's ``Rotation``, the textbook arcsin / arccos formulas with
  their usual guards, Markley's method, going through the quaternion or the matrix): full marks
  for **every** secret;
* mistakes that are wrong only in a small region (first-order shortcuts, a threshold where there
  should be none, a missing near-pi fix, wrong in one sub-interval): 0 for **every** secret, and
  the same named mistake as the student's own ``check()`` names.

The answers are read once, on the public inputs and the hidden inputs of all secrets together;
each secret's verdict is then judged from its own slice of the records (the same records the
grading kernel would send for that secret).
"""

from __future__ import annotations

import inspect
import json
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.spatial.transform import Rotation

import orientlab as ol
from orientlab import symbolic as S
from orientlab.checker.core import dependencies, judge, quiet_check
from orientlab.checker.exercises import REGISTRY
from orientlab.checker.probes import read_answer

ROOT = Path(__file__).resolve().parents[1]
SECRETS = [f"course secret {i}".encode() for i in range(200)]


def _solution(notebook: str, name: str):
    """The function ``name`` as the source notebook's solution cell defines it."""
    cells = json.loads((ROOT / "notebooks" / f"{notebook}.ipynb").read_text())["cells"]
    env = {"np": np, "ol": ol}
    for cell in cells:
        src = "".join(cell["source"])
        if cell["cell_type"] == "code" and "BEGIN SOLUTION" in src and (
                f"def {name}(" in src or "def quat_mult(" in src):
            exec(src, env)                                   # noqa: S102 - our own notebook
    return env[name]


# --- correct answers a student may give --------------------------------------------------------

def rpy_scipy(R):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Rotation.from_matrix(R).as_euler("ZYX")[::-1]


def rpy_textbook_arcsin(R):
    """Slabaugh's 'Computing Euler angles from a rotation matrix': theta = -asin(R31)."""
    if abs(R[2, 0]) != 1:
        pitch = -np.arcsin(np.clip(R[2, 0], -1, 1))
        c = np.cos(pitch)
        return np.arctan2(R[2, 1] / c, R[2, 2] / c), pitch, np.arctan2(R[1, 0] / c, R[0, 0] / c)
    if R[2, 0] == -1:
        return np.arctan2(R[0, 1], R[0, 2]), np.pi / 2, 0.0
    return np.arctan2(-R[0, 1], -R[0, 2]), -np.pi / 2, 0.0


def aa_textbook_arccos(R):
    """angle = arccos((tr R - 1) / 2), axis from R - R^T, the symmetric part near pi."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0]), 0.0
    if np.pi - angle > 1e-6:
        w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        return w / np.linalg.norm(w), angle
    B = ((R + R.T) / 2 + np.eye(3)) / 2                  # v v^T at pi, from the symmetric part
    i = int(np.argmax(np.diag(B)))
    v = B[:, i] / np.sqrt(B[i, i])
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return (-v if w @ v < 0 else v), angle


def aa_scipy(R):
    rv = Rotation.from_matrix(R).as_rotvec()
    n = np.linalg.norm(rv)
    return (rv / n if n > 0 else np.array([0.0, 0.0, 1.0])), n


def aa_markley(R):
    """Markley's quaternion of R, then the half-angle form back."""
    q = ol.quat_from_matrix(R)
    s = np.linalg.norm(q[1:])
    angle = 2 * np.arctan2(s, q[0])
    return (q[1:] / s if s > 0 else np.array([1.0, 0.0, 0.0])), angle


def rodrigues_scipy(axis, angle):
    v = np.asarray(axis, float) / np.linalg.norm(axis)
    return Rotation.from_rotvec(v * angle).as_matrix()


def rodrigues_via_quaternion(axis, angle):
    return ol.matrix_from_quat(ol.quat_from_axis_angle(axis, angle))


def rodrigues_exp(axis, angle):
    """The matrix exponential of angle v^, as a series (the definition of the exponential map)."""
    v = np.asarray(axis, float) / np.linalg.norm(axis)
    K = ol.hat(v)
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def qaa_scipy(axis, angle):
    v = np.asarray(axis, float) / np.linalg.norm(axis)
    x, y, z, w = Rotation.from_rotvec(v * angle).as_quat()
    return np.array([w, x, y, z])


def qaa_via_matrix(axis, angle):
    return ol.quat_from_matrix(ol.matrix_from_axis_angle(axis, angle))


CORRECT = {
    "euler.rpy_from_matrix": [("notebook", lambda: _solution("04-euler-angles", "rpy_from_R")),
                              ("scipy", lambda: rpy_scipy), ("arcsin", lambda: rpy_textbook_arcsin)],
    "axis_angle.from_matrix": [("notebook", lambda: _solution("05-axis-angle", "axis_angle_of")),
                               ("arccos", lambda: aa_textbook_arccos), ("scipy", lambda: aa_scipy),
                               ("markley", lambda: aa_markley)],
    "axis_angle.rodrigues": [("notebook", lambda: _solution("05-axis-angle", "rodrigues")),
                             ("scipy", lambda: rodrigues_scipy),
                             ("via quaternion", lambda: rodrigues_via_quaternion),
                             ("K K form", lambda: rodrigues_exp)],
    "quaternion.from_axis_angle": [
        ("notebook", lambda: _solution("06-unit-quaternions", "q_from_axis_angle")),
        ("scipy", lambda: qaa_scipy), ("via matrix", lambda: qaa_via_matrix)],
    "quaternion.rotate": [("notebook", lambda: _solution("06-unit-quaternions", "rotate_point")),
                          ("via matrix", lambda: lambda q, x: ol.matrix_from_quat(q) @ x)],
    "composition.normalize": [
        ("notebook", lambda: _solution("03-points-and-composition", "normalize_rotation")),
        ("project", lambda: ol.project_to_so3)],
}


# --- mistakes that are wrong only in a small region --------------------------------------------

def rodrigues_first_order(axis, angle):
    """I + phi v^ for |phi| < 1e-3: not orthonormal (phi^2 / 2 off)."""
    v = np.asarray(axis, float) / np.linalg.norm(axis)
    if abs(angle) < 1e-3:
        return np.eye(3) + angle * ol.hat(v)
    return ol.matrix_from_axis_angle(v, angle)


def qaa_first_order(axis, angle):
    v = np.asarray(axis, float) / np.linalg.norm(axis)
    if abs(angle) < 1e-3:
        return np.r_[1.0, angle / 2 * v]
    return ol.quat_from_axis_angle(v, angle)


def aa_no_sign_fix(R):
    """The symmetric part near pi, but every component of the axis taken positive."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0]), 0.0
    if np.pi - angle > 1e-3:
        w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
        return w / np.linalg.norm(w), angle
    v = np.sqrt(np.maximum(np.diag(R) + 1, 0) / 2)
    return v / np.linalg.norm(v), angle


def rpy_snaps_below(threshold):
    def rpy(R):
        c = np.hypot(R[0, 0], R[1, 0])
        pitch = np.arctan2(-R[2, 0], c)
        if c < threshold:
            return 0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])
        return np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])
    return rpy


def rpy_lock_branch_from_plus_90(R):
    """A lock branch read off the matrix at pitch = +90 degrees only: wrong at -90."""
    c = np.hypot(R[0, 0], R[1, 0])
    pitch = np.arctan2(-R[2, 0], c)
    if c < 1e-14:
        return 0.0, pitch, -np.arctan2(R[0, 1], R[0, 2])
    return np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])


def rpy_lock_yaw_sign(R):
    """The notebook's lock branch with yaw = atan2(r12, r22): the sign wrong only at +-90 degrees."""
    c = np.hypot(R[0, 0], R[1, 0])
    pitch = np.arctan2(-R[2, 0], c)
    if c < 1e-12:
        return 0.0, pitch, np.arctan2(R[0, 1], R[1, 1])
    return np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])


def rpy_wrong_for_steep_pitch(R):
    """Right except for pitch in (1.2, 1.5) rad, where the yaw sign is flipped."""
    r, p, y = ol.rpy_from_matrix(R)
    return (r, p, -y) if 1.2 < abs(p) < 1.5 else (r, p, y)


def aa_wrong_near_pi(R):
    """Right except for angles in (3.0, pi), where the angle is taken from arcsin."""
    axis, angle = ol.axis_angle_from_matrix(R)
    if angle > 3.0:
        return axis, float(np.arcsin(np.sin(angle)))
    return axis, angle


def rodrigues_wrong_near_pi(axis, angle):
    """Right except for |angle| in (3.0, pi + 0.1), where the sine term's sign is flipped."""
    v = np.asarray(axis, float) / np.linalg.norm(axis)
    s = -1.0 if 3.0 < abs(angle) < np.pi + 0.1 else 1.0
    return np.cos(angle) * np.eye(3) + (1 - np.cos(angle)) * np.outer(v, v) + s * np.sin(angle) * ol.hat(v)


def aa_no_pi_branch(R):
    """(R - R^T) / (2 sin phi) everywhere but at exactly pi."""
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    if angle < 1e-12:
        return np.array([1.0, 0.0, 0.0]), 0.0
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    n = np.linalg.norm(w)
    if n == 0:
        B = (R + np.eye(3)) / 2
        i = int(np.argmax(np.diag(B)))
        return B[:, i] / np.sqrt(B[i, i]), angle
    return w / n, angle


MISTAKES = {
    "axis_angle.rodrigues": [("first order below 1e-3", rodrigues_first_order),
                             ("sign flipped in (3, pi + 0.1)", rodrigues_wrong_near_pi)],
    "quaternion.from_axis_angle": [("first order below 1e-3", qaa_first_order)],
    "quaternion.multiply": [("normalised product (wrong only for non-unit inputs)",
                             lambda p, q: ol.quat_normalize(ol.quat_multiply(p, q)))],
    "axis_angle.from_matrix": [("no sign fix near pi", aa_no_sign_fix),
                               ("wrong angle in (3, pi)", aa_wrong_near_pi),
                               ("no near-pi branch", aa_no_pi_branch)],
    "euler.rpy_from_matrix": [("locked below cos(pitch) 1e-5", rpy_snaps_below(1e-5)),
                              ("locked below cos(pitch) 1e-3", rpy_snaps_below(1e-3)),
                              ("yaw sign wrong for pitch in (1.2, 1.5)", rpy_wrong_for_steep_pitch),
                              ("lock branch from the +90 matrix only", rpy_lock_branch_from_plus_90),
                              ("yaw sign wrong in the lock branch", rpy_lock_yaw_sign)],
}


# --- the sweep -------------------------------------------------------------------------------

def _verdicts(exercise_id: str, func) -> tuple:
    """(the public check's result, [the grading result for each secret])."""
    ex = REGISTRY[exercise_id]
    public = ex.all_probes()
    per_secret = [ex.all_probes(s)[len(public):] for s in SECRETS]
    args = [p.args for p in public] + [p.args for hidden in per_secret for p in hidden]
    records = read_answer(func, "function", args, total=120, depends=dependencies(ex))["records"]
    assert not [r for r in records if "timeout" in r], "the sweep timed out"
    n = len(public)
    out, at = [], n
    for s, hidden in zip(SECRETS, per_secret, strict=True):
        item = {"records": records[:n] + records[at:at + len(hidden)]}
        out.append(judge(ex, item, probes=public + hidden, secret=s))
        at += len(hidden)
    return quiet_check(exercise_id, func), out


@pytest.mark.parametrize("exercise_id, name, make",
                         [(e, n, m) for e, answers in CORRECT.items() for n, m in answers])
def test_a_correct_method_gets_full_marks_for_every_secret(exercise_id, name, make):
    check, graded = _verdicts(exercise_id, make())
    assert check.status == "correct", check.message
    lost = [(i, r.message) for i, r in enumerate(graded) if r.status != "correct"]
    assert not lost, f"{exercise_id} ({name}): {len(lost)} of {len(SECRETS)} secrets: {lost[:3]}"
    assert all(r.score == r.max_score for r in graded)


@pytest.mark.parametrize("exercise_id, name, func",
                         [(e, n, f) for e, answers in MISTAKES.items() for n, f in answers])
def test_a_small_region_mistake_gets_nothing_for_every_secret(exercise_id, name, func):
    check, graded = _verdicts(exercise_id, func)
    assert check.status == "incorrect", f"the notebook's check passes it: {check.message}"
    passed = [i for i, r in enumerate(graded) if r.score > 0]
    assert not passed, f"{exercise_id} ({name}): full marks for {len(passed)} of {len(SECRETS)} secrets"
    named = {r.diagnosis for r in graded}
    assert named == {check.diagnosis}, f"the notebook names {check.diagnosis}, grading names {named}"


def _memoriser(offset: float):
    """compose that is exact on the public inputs and off by ``offset`` rad on every other."""
    public = [p.args for p in REGISTRY["composition.compose"].all_probes()]

    def compose(R_ab, R_bc):
        exact = R_ab @ R_bc
        if any(np.array_equal(R_ab, a) and np.array_equal(R_bc, b) for a, b in public):
            return exact
        return ol.rot_x(offset) @ exact
    return compose


def test_off_only_on_hidden_inputs_by_a_little_keeps_the_points_and_is_flagged_for_review():
    check, graded = _verdicts("composition.compose", _memoriser(1e-6))
    assert check.status == "correct" and check.review is None
    for r in graded:
        assert r.status == "correct" and r.score == r.max_score, r.message
        assert r.review and "hidden input" in r.review, r.review
        worst = float(re.search(r"off by up to (\S+) on", r.review).group(1))
        assert 1e-7 < worst < 2e-6, r.review
        assert "slightly off" in r.message and r.to_dict()["review"] == r.review


def test_off_only_on_hidden_inputs_by_much_is_wrong():
    check, graded = _verdicts("composition.compose", _memoriser(1e-2))
    assert check.status == "correct"
    assert all(r.status == "incorrect" and r.review is None for r in graded)


def _wrong_quat_mult(p, q):
    """q p instead of p q."""
    return ol.quat_multiply(q, p)


def test_a_textbook_rotate_point_over_a_wrong_quat_mult_is_blamed_on_quat_mult():
    """The same in check() and for every secret: 'your quat_mult is not right yet', not the
    q* p q misconception the reversed product imitates."""
    env = {"np": np, "quat_mult": _wrong_quat_mult}
    exec("def rotate_point(q, x):\n    p = np.concatenate([[0.0], x])\n"           # noqa: S102
         "    return quat_mult(quat_mult(q, p), q * [1, -1, -1, -1])[1:]", env)
    ex = REGISTRY["quaternion.rotate"]
    check = quiet_check(ex.id, env["rotate_point"])
    assert check.diagnosis == "dependency" and "`quat_mult` is not right yet" in check.message
    for secret in SECRETS[:20]:
        probes = ex.all_probes(secret)
        item = read_answer(env["rotate_point"], "function", [p.args for p in probes],
                           depends=dependencies(ex))
        graded = judge(ex, item, probes=probes, secret=secret)
        assert graded.diagnosis == "dependency" and graded.score == 0, graded.message
    assert env["quat_mult"] is _wrong_quat_mult          # replaced only in the reading child


@pytest.mark.parametrize("sandboxed", [False, True])
def test_orientlab_grade_blames_quat_mult_like_the_notebook(tmp_path, sandboxed):
    """Through a real grading kernel (sandboxed where bubblewrap is): notebook 06 with q p for
    p q in quat_mult and its own rotate_point; both exercises are named as check() names them."""
    from helpers import CELL_TIMEOUT, replace_answer, source

    from orientlab.checker.core import judge_payload
    from orientlab.grading.kernel import notebook_exercises, run_notebook
    from orientlab.grading.sandbox import bwrap

    if sandboxed and bwrap() is None:
        pytest.skip("needs bubblewrap")
    name = "06-unit-quaternions"
    nb = replace_answer(source(name), "quat_mult", "def quat_mult(p, q):\n    return ol.quat_multiply(q, p)")
    exercises = notebook_exercises(name)
    secret = b"a course secret for this test"
    report = run_notebook(nb, tmp_path, exercises, cell_timeout=CELL_TIMEOUT, timeout=180,
                          memory_mb=2048, sandboxed=sandboxed, notebook_name=name, secret=secret)
    got = {r["exercise_id"]: r for r in judge_payload(exercises, report.payload, "", secret)}
    assert got["quaternion.multiply"]["diagnosis"] == "reversed order"
    assert got["quaternion.rotate"]["diagnosis"] == "dependency", got["quaternion.rotate"]["message"]
    assert "`quat_mult` is not right yet" in got["quaternion.rotate"]["message"]


@pytest.mark.parametrize("code", [
    "rpy_from_R = ol.rpy_from_matrix",
    "from orientlab import rpy_from_matrix as rpy\ndef rpy_from_R(R):\n    return rpy(R)",
    "rpy_from_R = getattr(ol, 'rpy_from' + '_matrix')",
    "import importlib\nrpy_from_R = importlib.import_module('orientlab.euler').rpy_from_matrix",
    "import sys\nrpy_from_R = lambda R: sys.modules['orientlab'].euler_from_matrix(R, 'ZYX')[::-1]",
])
def test_delegation_to_orientlab_is_flagged_for_review_wherever_it_hides(tmp_path, code):
    """Through a real grading kernel: the points stand (the answer is right) and the result
    carries the reason to review, whatever the spelling of the call; check() says so too."""
    from helpers import CELL_TIMEOUT, replace_answer, source

    from orientlab.checker.core import judge_payload
    from orientlab.grading.kernel import notebook_exercises, run_notebook

    name = "04-euler-angles"
    exercises = [e for e in notebook_exercises(name) if e.id == "euler.rpy_from_matrix"]
    report = run_notebook(replace_answer(source(name), "rpy_from_R", code), tmp_path, exercises,
                          cell_timeout=CELL_TIMEOUT, timeout=180, memory_mb=2048, notebook_name=name,
                          secret=b"secret")
    r = judge_payload(exercises, report.payload, "", b"secret")[0]
    assert r["status"] == "correct" and r["review"] and "calls orientlab's own euler." in r["review"], r
    env = {"ol": ol}
    exec(code, env)                                                       # noqa: S102
    assert "orientlab's own" in " ".join(quiet_check("euler.rpy_from_matrix", env["rpy_from_R"]).notes)


def test_a_lock_branch_wrong_on_one_side_is_named_with_its_side():
    check = quiet_check("euler.rpy_from_matrix", rpy_lock_branch_from_plus_90)
    assert check.diagnosis == "lock branch wrong at -90", check.message
    assert "right at pitch = +90 degrees and wrong at -90" in check.message


def test_a_yaw_sign_error_in_the_lock_branch_is_named_as_such_for_every_secret():
    """Its own name, not 'no lock branch': in check() and at grading for every secret (the sweep
    above requires the grader's name to be check()'s; this, that the name is the right one)."""
    check, graded = _verdicts("euler.rpy_from_matrix", rpy_lock_yaw_sign)
    assert check.diagnosis == "lock yaw sign", check.message
    assert "with the wrong sign" in check.message
    assert {r.diagnosis for r in graded} == {"lock yaw sign"}


@pytest.mark.parametrize("exercise_id, func", [("axis_angle.rodrigues", rodrigues_first_order),
                                               ("quaternion.from_axis_angle", qaa_first_order)])
def test_a_first_order_shortcut_is_named_as_such_not_float32(exercise_id, func):
    """Wrong only at small angles, by about phi^2 / 2: 'small angle shortcut' in check() and for
    every secret, never the 'computed in float32?' of a uniformly imprecise answer."""
    check, graded = _verdicts(exercise_id, func)
    assert check.diagnosis == "small angle shortcut" and "float32" not in check.message, check.message
    assert {r.diagnosis for r in graded} == {"small angle shortcut"}


# --- the named cases through a real `orientlab grade` kernel, as check() names them -------------

_GRAM_SCHMIDT = '''def normalize_rotation(M):
    Q, R = np.linalg.qr(M)
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else Q * [1, 1, -1]'''
def _as_answer(function, name: str) -> str:
    """The source of one of the functions above as the answer cell that defines ``name``."""
    return inspect.getsource(function).replace(f"def {function.__name__}(", f"def {name}(", 1).strip()


_YAW_SIGN = _as_answer(rpy_lock_yaw_sign, "rpy_from_R")
_NO_SIGN_FIX = _as_answer(aa_no_sign_fix, "axis_angle_of")

#: notebook -> [(answer variable, the cell that defines it, status, named mistake, words in the message)]
NAMED_CASES = {
    "01-orientation-and-so3": [
        ("F", "import fractions\nF = np.array([[fractions.Fraction(1), 0, 0], [0, 1, 0], "
              "[0, 0, fractions.Fraction(-1)]], dtype=object)", "correct", None, "")],
    "02-principal-rotations": [
        ("R_x", "R_x = S.rot_x() + sp.Float(1e-12) * sp.ones(3, 3)", "incorrect", "unknown",
         "provably not the reference's"),
        ("R_y", "R_y = S.rot_y().subs(S.theta, sp.Symbol('θ'))", "invalid", None, "new symbol named 'θ'"),
        ("R_z", "R_z = S.rot_z(sp.rad(S.theta))", "incorrect", "degrees", "")],
    "03-points-and-composition": [
        ("transform_point", "from collections import namedtuple\nP = namedtuple('P', 'x y z')\n"
                            "def transform_point(R_ab, x_b):\n    return P(*(R_ab @ x_b))",
         "correct", None, ""),
        ("compose", "import time\ndef compose(R_ab, R_bc):\n    time.sleep(0.15)\n    return R_ab @ R_bc",
         "correct", None, ""),
        ("normalize_rotation", _GRAM_SCHMIDT, "incorrect", "gram-schmidt", "")],
    "04-euler-angles": [
        ("R_rpy", "R_rpy = S.rot_z(sp.rad(S.theta3)) * S.rot_y(sp.rad(S.theta2)) * S.rot_x(sp.rad(S.theta1))",
         "incorrect", "degrees", ""),
        ("rpy_from_R", _YAW_SIGN, "incorrect", "lock yaw sign", "")],
    "05-axis-angle": [("axis_angle_of", _NO_SIGN_FIX, "incorrect", "wrong at pi", "")],
    "06-unit-quaternions": [
        ("quat_mult", "def quat_mult(p, q):\n    return ol.quat_normalize(ol.quat_multiply(p, q))",
         "incorrect", "normalised product", ""),
        ("R_q", "_M = S.quat_to_matrix()\nR_q = sp.BlockMatrix([[_M[:, :1], _M[:, 1:]]])",
         "correct", None, "")],
}


@pytest.mark.parametrize("name", list(NAMED_CASES))
def test_the_named_cases_get_the_same_verdict_through_orientlab_grade_as_in_check(tmp_path, name):
    """Each case the issue names, in its notebook, graded by a real grading kernel with a course
    secret (hidden inputs too): the status and the named mistake that check() gives in the
    notebook, and the grade's points follow the status."""
    from helpers import CELL_TIMEOUT, replace_answer, source

    from orientlab.checker.core import judge_payload
    from orientlab.grading.kernel import notebook_exercises, run_notebook

    nb = source(name)
    env: dict = {}
    exec("from orientlab.notebook import *", env)                       # noqa: S102
    for variable, code, *_ in NAMED_CASES[name]:
        nb = replace_answer(nb, variable, code)
        exec(code, env)                                                  # noqa: S102
    exercises = notebook_exercises(name)
    secret = b"a course secret for the named cases"
    report = run_notebook(nb, tmp_path, exercises, cell_timeout=CELL_TIMEOUT, timeout=240,
                          memory_mb=2048, notebook_name=name, secret=secret)
    graded = {r["exercise_id"]: r for r in judge_payload(exercises, report.payload, "", secret)}
    by_variable = {ex.variable: ex for ex in exercises}
    for variable, _, status, diagnosis, words in NAMED_CASES[name]:
        ex = by_variable[variable]
        check = quiet_check(ex.id, env[variable])
        got = graded[ex.id]
        assert (check.status, check.diagnosis) == (status, diagnosis), (variable, check.message)
        assert (got["status"], got["diagnosis"]) == (status, diagnosis), (variable, got["message"])
        assert words in check.message and words in got["message"], (variable, got["message"])
        assert got["score"] == (ex.points if status == "correct" else 0), got


def _rodrigues_by_sympy(axis, angle):
    v = np.asarray(axis, float) / np.linalg.norm(axis)
    return np.array(S.rodrigues(sp.Matrix(v), sp.Float(angle)).evalf(), dtype=float)


@pytest.mark.parametrize("exercise_id, func, called", [
    ("axis_angle.rodrigues", _rodrigues_by_sympy, "symbolic.rodrigues"),
    ("quaternion.from_axis_angle", lambda a, t: ol.quat_from_matrix(ol.matrix_from_axis_angle(a, t)),
     "quaternion.quat_from_matrix")])
def test_delegation_through_symbolic_or_another_conversion_is_flagged(exercise_id, func, called):
    """S.rodrigues(...) for rodrigues, quat_from_matrix(matrix_from_axis_angle(...)) for
    q_from_axis_angle: the note in check(), the reason to review at grading, the verdict as it is."""
    ex = REGISTRY[exercise_id]
    check = quiet_check(exercise_id, func)
    assert any("orientlab's own" in n and called in n for n in check.notes), check.notes
    secret = b"a secret for delegation"
    probes = ex.all_probes(secret)
    graded = judge(ex, read_answer(func, "function", [p.args for p in probes]), probes=probes, secret=secret)
    assert graded.status == check.status and graded.review and called in graded.review, graded.review
