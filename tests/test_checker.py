"""The checker: every exercise accepts its correct forms, names each mistake, survives bad input."""

import numpy as np
import pytest
import sympy as sp

import orientlab as ol
from orientlab import symbolic as S
from orientlab.checker import REGISTRY, reset_attempts

th = sp.Symbol("theta")             # no assumptions: symbols are matched by name
t1, t2, t3 = sp.symbols("theta1 theta2 theta3")
q0, q1, q2, q3 = sp.symbols("q0 q1 q2 q3")


@pytest.fixture(autouse=True)
def fresh_attempts():
    reset_attempts()


def _rot_x_half_angle():
    c, s = sp.cos(th / 2), sp.sin(th / 2)
    return sp.Matrix([[1, 0, 0], [0, c**2 - s**2, -2 * s * c], [0, 2 * s * c, c**2 - s**2]])


def _slide_rpy():
    c1, c2, c3 = sp.cos(t1), sp.cos(t2), sp.cos(t3)
    s1, s2, s3 = sp.sin(t1), sp.sin(t2), sp.sin(t3)
    return sp.Matrix([[c2 * c3, s1 * s2 * c3 - c1 * s3, c1 * s2 * c3 + s1 * s3],
                      [c2 * s3, s1 * s2 * s3 + c1 * c3, c1 * s2 * s3 - s1 * c3],
                      [-s2, s1 * c2, c1 * c2]])


def _svd_with_det_fix(M):
    U, _, Vt = np.linalg.svd(M)
    return U @ np.diag([1, 1, np.linalg.det(U @ Vt)]) @ Vt


def _svd_without_det_fix(M):
    U, _, Vt = np.linalg.svd(M)
    return U @ Vt


def _gram_schmidt(M):
    Q, R = np.linalg.qr(M)
    Q = Q * np.sign(np.diag(R))
    return Q if np.linalg.det(Q) > 0 else Q * [1, 1, -1]


def _rpy_naive(R):
    return (np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)),
            np.arctan2(R[1, 0], R[0, 0]))


def _rpy_snaps_near_lock(R):
    if abs(R[2, 0]) > 1 - 1e-6:                 # "close enough" to the lock: treated as locked
        return [0.0, -np.sign(R[2, 0]) * np.pi / 2, np.arctan2(-R[0, 1], R[1, 1])]
    return _rpy_roll_zero_at_lock(R)


def _rpy_lock_from_one_side(sign):
    """A lock branch read off the matrix at pitch = sign 90 degrees only (wrong on the other side)."""
    def rpy(R):
        pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
        if np.hypot(R[0, 0], R[1, 0]) < 1e-14:
            return [0.0, pitch, -sign * np.arctan2(sign * R[0, 1], R[0, 2] * sign)]
        return _rpy_roll_zero_at_lock(R)
    return rpy


def _rpy_lock_yaw_sign(R):
    """The lock branch's yaw with the sign of atan2's first argument flipped (right elsewhere)."""
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if np.hypot(R[0, 0], R[1, 0]) < 1e-12:
        return [0.0, pitch, np.arctan2(R[0, 1], R[1, 1])]
    return [np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])]


def _rpy_atan2(R):
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if R[0, 0] == 0 and R[1, 0] == 0:           # exactly locked: roll = 0
        return [0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])]
    return [np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])]


def _rpy_roll_zero_at_lock(R):
    pitch = -np.arcsin(np.clip(R[2, 0], -1, 1))
    if abs(R[2, 0]) == 1:                        # gimbal lock: choose roll = 0
        return [0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])]
    return [np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])]


def _rpy_nan_at_lock(R):
    c2 = np.sqrt(R[0, 0] ** 2 + R[1, 0] ** 2)
    with np.errstate(all="ignore"):
        return (np.arctan2(R[2, 1], R[2, 2]) if c2 > 1e-9 else np.nan,
                -np.arcsin(R[2, 0]), np.arctan2(R[1, 0], R[0, 0]))


def _axis_angle_symmetric(R):
    w = ol.vee(0.5 * (R - R.T))
    phi = np.arctan2(np.linalg.norm(w), 0.5 * (np.trace(R) - 1))
    if phi == 0:
        return [1.0, 0.0, 0.0], 0.0
    if np.sin(phi) > 1e-6:
        return list(w / np.linalg.norm(w)), phi
    B = 0.5 * (R + R.T) - np.cos(phi) * np.eye(3)
    v = B[:, np.argmax(np.diag(B))]
    v = v / np.linalg.norm(v)
    return (-v if w @ v < 0 else v), phi


def _axis_angle_naive(R):
    """(R - R^T)^v, normalised, everywhere: noise near pi (arccos alone would also leave a
    non-unit axis at small angles, a second mistake)."""
    phi = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    w = ol.vee(R - R.T)
    n = np.linalg.norm(w)
    return (w / n if n > 0 else np.array([1.0, 0.0, 0.0])), phi


def _axis_angle_atan2_naive(R):
    w = ol.vee(0.5 * (R - R.T))
    with np.errstate(all="ignore"):
        return w / np.linalg.norm(w), np.arctan2(np.linalg.norm(w), 0.5 * (np.trace(R) - 1))


def _axis_angle_nan(R):
    phi = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    w = ol.vee(R - R.T)
    with np.errstate(all="ignore"):
        return (w / np.linalg.norm(w) if np.sin(phi) > 1e-14 else w / 0.0), phi


def _rodrigues_hand(axis, angle):
    v = np.asarray(axis) / np.linalg.norm(axis)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def _rodrigues_expm(axis, angle):
    from scipy.linalg import expm
    v = np.asarray(axis) / np.linalg.norm(axis)
    return expm(angle * ol.hat(v))


def _mult_hand(p, q):
    p0, pv, q0, qv = p[0], np.asarray(p[1:]), q[0], np.asarray(q[1:])
    return [p0 * q0 - pv @ qv, *(p0 * qv + q0 * pv + np.cross(pv, qv))]


def _qaa_hand(axis, angle):
    v = np.asarray(axis) / np.linalg.norm(axis)
    return np.r_[np.cos(angle / 2), np.sin(angle / 2) * v]


def _rotate_via_product(q, x):
    p = np.r_[0.0, x]
    return ol.quat_multiply(ol.quat_multiply(q, p), ol.quat_conjugate(q))[1:]


CORRECT = {
    "principal.rot_x": [S.rot_x(), sp.Matrix([[1, 0, 0], [0, sp.cos(th), -sp.sin(th)],
                                               [0, sp.sin(th), sp.cos(th)]]),
                        _rot_x_half_angle(), S.rot_x().tolist()],
    "principal.rot_y": [S.rot_y(), sp.ImmutableMatrix(S.rot_y().subs(S.theta, th)),
                        sp.Matrix([[sp.cos(th), 0, -sp.sin(-th)], [0, 1, 0],
                                   [-sp.sin(th), 0, sp.cos(-th)]])],
    "principal.rot_z": [S.rot_z(), S.rot_z().subs(S.theta, th), S.rpy_matrix(0, 0, S.theta)],
    "euler.rpy_matrix": [S.rpy_matrix(), _slide_rpy(),
                         S.rot_z(t3) * S.rot_y(t2) * S.rot_x(t1)],
    "quaternion.to_matrix": [S.quat_to_matrix(), S.quat_to_matrix(unit=False),
                             S.quat_to_matrix((q0, q1, q2, q3))],
    "composition.compose": [lambda A, B: A @ B, np.dot, lambda A, B: np.einsum("ij,jk->ik", A, B),
                            lambda A, B: (A @ B).tolist(), lambda A, B: sp.Matrix(A) * sp.Matrix(B)],
    "composition.point": [lambda R, x: R @ x, lambda R, x: tuple(np.dot(R, x)),
                          lambda R, x: sp.Matrix(R) * sp.Matrix(x),
                          lambda R, x: (x[None, :] @ R.T)[0]],
    "composition.normalize": [ol.project_to_so3, _svd_with_det_fix],
    "euler.rpy_from_matrix": [ol.rpy_from_matrix, _rpy_atan2, _rpy_roll_zero_at_lock],
    "axis_angle.rodrigues": [ol.matrix_from_axis_angle, _rodrigues_hand, _rodrigues_expm],
    "quaternion.multiply": [ol.quat_multiply, _mult_hand,
                            lambda p, q: ol.quat_multiply(p, q).tolist()],
    "quaternion.from_axis_angle": [ol.quat_from_axis_angle, _qaa_hand,
                                   lambda a, t: -ol.quat_from_axis_angle(a, t)],
    "quaternion.rotate": [ol.quat_rotate, _rotate_via_product,
                          lambda q, x: ol.matrix_from_quat(q) @ x],
    "axis_angle.from_matrix": [ol.axis_angle_from_matrix, _axis_angle_symmetric,
                               lambda R: tuple(-x for x in ol.axis_angle_from_matrix(R)),
                               lambda R: (ol.axis_angle_from_matrix(R)[0],
                                          ol.axis_angle_from_matrix(R)[1] + 2 * np.pi)],
    "intro.identity": [[[1, 0, 0], [0, 1, 0], [0, 0, 1]], np.eye(3, dtype=int)],
    "so3.reflection": [np.diag([-1.0, 1, 1]), -np.eye(3), ol.rot_z(0.3) @ np.diag([1, 1, -1])],
    "summary.inverse": [np.linalg.inv, lambda R: R.T.copy(), lambda R: ol.matrix_from_quat(
        ol.quat_conjugate(ol.quat_from_matrix(R)))],
}

# Hand-written mistakes, as a student would make them: (exercise, answer, diagnosis key).
MISTAKES = [
    ("principal.rot_x", S.rot_x().T, "transpose"),
    ("principal.rot_z", S.rot_x(), "wrong axis"),
    ("principal.rot_x", S.rot_z(), "wrong axis"),
    ("principal.rot_y", S.rot_y(-th), "transpose"),
    ("principal.rot_y", S.rot_x(th), "wrong axis"),
    ("principal.rot_z", S.rot_z().T, "transpose"),
    ("principal.rot_x", S.rot_x(sp.rad(th)), "degrees"),
    ("principal.rot_y", S.rot_y(sp.rad(th)), "degrees"),
    ("principal.rot_z", S.rot_z(th * sp.pi / 180), "degrees"),
    ("euler.rpy_matrix", S.rot_z(sp.rad(t3)) * S.rot_y(sp.rad(t2)) * S.rot_x(sp.rad(t1)), "degrees"),
    ("euler.rpy_matrix", S.rot_x(t1) * S.rot_y(t2) * S.rot_z(t3), "reversed order"),
    ("euler.rpy_matrix", S.rot_z(t1) * S.rot_y(t2) * S.rot_x(t3), "swapped angles"),
    ("euler.rpy_matrix", _slide_rpy().T, "transpose"),
    ("euler.rpy_matrix", S.rot_z(t3).T * S.rot_y(t2).T * S.rot_x(t1).T, "transposed factors"),
    ("quaternion.to_matrix", S.quat_to_matrix().T, "transpose"),
    ("quaternion.to_matrix", S.quat_to_matrix((q3, q0, q1, q2)), "scalar-last"),
    ("composition.compose", lambda A, B: B @ A, "reversed order"),
    ("composition.compose", lambda A, B: A * B, "elementwise product"),
    ("composition.compose", lambda A, B: A.T @ B, "transpose"),
    ("composition.point", lambda R, x: x @ R, "transpose"),
    ("composition.point", lambda R, x: (R * x).sum(axis=0), "elementwise product"),
    ("composition.normalize", _svd_without_det_fix, "reflection"),
    ("composition.normalize", lambda M: M, "not orthonormal"),
    ("composition.normalize", lambda M: M / np.linalg.norm(M, axis=0), "columns normalised"),
    ("composition.normalize", _gram_schmidt, "gram-schmidt"),
    ("composition.normalize", lambda M: np.linalg.qr(M)[0], "qr reflection"),      # plain QR
    ("composition.normalize", lambda M: ol.project_to_so3(M) @ ol.rot_x(1e-3), "not nearest"),
    ("composition.normalize", lambda M: (lambda U, S, Vt: U @ np.diag([1, 1, np.linalg.det(U @ Vt.T)])
                                         @ Vt.T)(*np.linalg.svd(M)), "V for V^T"),
    ("euler.rpy_from_matrix", lambda R: _rpy_atan2(R)[::-1], "swapped angles"),
    ("euler.rpy_from_matrix", lambda R: np.rad2deg(_rpy_atan2(R)), "degrees"),
    ("euler.rpy_from_matrix", lambda R: np.rad2deg(_rpy_naive(R)), "degrees+no lock branch"),
    ("euler.rpy_from_matrix", lambda R: _rpy_atan2(R.T), "transpose"),
    ("euler.rpy_from_matrix", _rpy_naive, "no lock branch"),
    ("euler.rpy_from_matrix", _rpy_snaps_near_lock, "snaps near lock"),
    ("euler.rpy_from_matrix", _rpy_lock_from_one_side(+1), "lock branch wrong at -90"),
    ("euler.rpy_from_matrix", _rpy_lock_from_one_side(-1), "lock branch wrong at 90"),
    ("euler.rpy_from_matrix", _rpy_nan_at_lock, "nan at gimbal lock"),
    ("euler.rpy_from_matrix", _rpy_lock_yaw_sign, "lock yaw sign"),
    ("axis_angle.rodrigues", lambda a, t: _rodrigues_hand(a, t).T, "transpose"),
    ("axis_angle.rodrigues", lambda a, t: _rodrigues_hand(a, np.deg2rad(t)), "degrees"),
    ("axis_angle.rodrigues", lambda a, t: _rodrigues_hand(a, t / 2), "half angle"),
    ("axis_angle.rodrigues", lambda a, t: np.cos(t) * np.eye(3) + (1 - np.cos(t)) * np.outer(a, a)
     + np.sin(t) * ol.hat(a), "unnormalised axis"),
    ("axis_angle.rodrigues", lambda a, t: np.eye(3) + t * ol.hat(np.asarray(a) / np.linalg.norm(a))
     if abs(t) < 1e-3 else _rodrigues_hand(a, t), "small angle shortcut"),
    ("quaternion.from_axis_angle", lambda a, t: np.r_[1.0, t / 2 * np.asarray(a) / np.linalg.norm(a)]
     if abs(t) < 1e-3 else _qaa_hand(a, t), "small angle shortcut"),
    ("quaternion.multiply", lambda p, q: _mult_hand(q, p), "reversed order"),
    ("quaternion.multiply", lambda p, q: p * q, "elementwise product"),
    ("quaternion.multiply", lambda p, q: ol.quat_normalize(ol.quat_multiply(p, q)), "normalised product"),
    ("quaternion.multiply", lambda p, q: ol.quat_to_xyzw(ol.quat_multiply(ol.quat_from_xyzw(p),
                                                                         ol.quat_from_xyzw(q))),
     "scalar-last"),
    ("quaternion.from_axis_angle", lambda a, t: _qaa_hand(a, 2 * t), "full angle"),
    ("quaternion.from_axis_angle", lambda a, t: ol.quat_to_xyzw(_qaa_hand(a, t)), "scalar-last"),
    ("quaternion.from_axis_angle", lambda a, t: np.r_[np.cos(t / 2), np.sin(t / 2) * np.asarray(a)],
     "unnormalised axis"),
    ("quaternion.from_axis_angle", lambda a, t: _qaa_hand(a, np.deg2rad(t)), "degrees"),
    ("quaternion.from_axis_angle", lambda a, t: 2 * _qaa_hand(a, t), "unnormalised quaternion"),
    ("quaternion.rotate", lambda q, x: _rotate_via_product(ol.quat_conjugate(q), x), "conjugate"),
    ("quaternion.rotate", lambda q, x: ol.quat_rotate(ol.quat_from_xyzw(q), x), "scalar-last"),
    ("axis_angle.from_matrix", lambda R: _axis_angle_naive(R) if np.trace(R) < 3 else ([0, 0, 1], 0.0),
     "wrong at pi"),
    ("axis_angle.from_matrix", _axis_angle_atan2_naive, "nan at identity+nan at pi"),
    ("axis_angle.from_matrix", lambda R: _axis_angle_nan(R) if np.trace(R) < 3 else ([0, 0, 1], 0.0),
     "nan at pi"),
    ("axis_angle.from_matrix", lambda R: (lambda a, t: (a * np.nan, t) if t == 0 else (a, t))(
        *ol.axis_angle_from_matrix(R)), "nan at identity"),
    ("axis_angle.from_matrix", lambda R: (lambda a, t: (2.5 * a, t))(*ol.axis_angle_from_matrix(R)),
     "unnormalised axis"),
    ("axis_angle.from_matrix", lambda R: (ol.axis_angle_from_matrix(R)[0],
                                          np.degrees(ol.axis_angle_from_matrix(R)[1])), "degrees"),
    ("axis_angle.from_matrix", lambda R: ol.axis_angle_from_matrix(R.T), "transpose"),
    ("euler.rpy_from_matrix", lambda R: ol.euler_from_matrix(R, "XYZ"), "intrinsic vs extrinsic"),
    ("intro.identity", np.ones((3, 3)), "not orthonormal"),
    ("so3.reflection", ol.rot_x(0.2), "rotation"),
    ("so3.reflection", np.diag([1.0, 2.0, -1.0]), "not orthonormal"),
    ("summary.inverse", lambda R: R, "identity"),
    ("summary.inverse", lambda R: 1 / R, "elementwise"),
]


def test_registry_lists_the_minimum_set():
    """Every exercise has its alternative correct forms here (a new one cannot slip in without)."""
    ids = {e["id"] for e in ol.exercises()}
    assert set(CORRECT) == ids
    for e in ol.exercises():
        assert set(e) >= {"id", "notebook", "variable", "points", "kind"}
        assert e["kind"] in {"sympy", "function", "value"}


@pytest.mark.parametrize("exercise_id", list(CORRECT))
def test_reference_and_other_correct_forms_pass(exercise_id):
    ex = REGISTRY[exercise_id]
    ref = ex.reference if ex.kind == "function" else ex.reference()
    for answer in [ref, *CORRECT[exercise_id]]:
        r = ol.check(exercise_id, answer)
        assert r.status == "correct", (exercise_id, r.message)
        assert bool(r) and r.score == r.max_score == ex.points
    assert len(CORRECT[exercise_id]) >= 2


@pytest.mark.parametrize("exercise_id, answer, key", MISTAKES,
                         ids=[f"{m[0]}-{m[2]}" for m in MISTAKES])
def test_each_mistake_is_named(exercise_id, answer, key):
    r = ol.check(exercise_id, answer)
    assert r.status == "incorrect" and not r and r.score == 0
    assert r.diagnosis == key, r.message


def test_registry_cannot_be_changed_from_a_notebook():
    import dataclasses

    with pytest.raises(TypeError):
        REGISTRY["principal.rot_x"] = None
    with pytest.raises(dataclasses.FrozenInstanceError):
        REGISTRY["principal.rot_x"].points = 100
    listed = ol.exercises()
    listed[0]["points"] = 100           # a copy: the registry is unchanged
    assert ol.exercises()[0]["points"] == REGISTRY[listed[0]["id"]].points < 100
    assert {e["returns"] for e in ol.exercises()} <= {
        "sympy", "matrix", "vector", "quaternion", "quaternion-exact", "rpy", "axis-angle"}


def test_no_diagnosis_key_contains_the_plus_that_joins_two():
    """'a+b' is how two mistakes named together are recorded (the gradebook, Gradescope's tags, the
    report split it): a key with a '+' in it would be counted as two unknown ones."""
    from orientlab.checker.exercises.base import diagnoses_named

    for exercise_id, d in _every_diagnosis():
        assert "+" not in d.key, (exercise_id, d.key)
    for ex in REGISTRY.values():
        for d in ex.diagnoses:
            assert diagnoses_named(ex, d.key, d.message) == [d], (ex.id, d.key)


def test_every_registered_diagnosis_has_a_mistake_test():
    covered = {(e, k) for e, _, k in MISTAKES}
    for ex in REGISTRY.values():
        for d in ex.diagnoses:
            assert (ex.id, d.key) in covered, (ex.id, d.key)


@pytest.mark.parametrize("exercise_id", list(REGISTRY))
def test_variant_diagnoses_fire_on_their_variant_only(exercise_id):
    ex = REGISTRY[exercise_id]
    for d in ex.diagnoses:
        if d.variant is None:
            continue
        answer = d.variant if ex.kind == "function" else d.variant()
        reset_attempts()
        r = ol.check(exercise_id, answer)
        assert r.status == "incorrect", (exercise_id, d.key, r.message)
        assert r.message == d.message or r.diagnosis == d.key, (exercise_id, d.key, r.message)


def test_message_never_prints_the_reference():
    r = ol.check("principal.rot_x", sp.eye(3))
    assert "cos(theta)" not in r.message and "sin" not in r.message
    assert r.status == "incorrect" and "(2, 2)" in r.message


def test_hints_escalate_for_an_unnamed_mistake():
    wrong = sp.eye(3)
    first = ol.check("principal.rot_x", wrong)
    second = ol.check("principal.rot_x", wrong)
    third = ol.check("principal.rot_x", wrong)
    hints = REGISTRY["principal.rot_x"].hints
    assert first.diagnosis == "unknown"
    assert not any(n.startswith(("Hint", "Stronger")) for n in first.notes)
    assert f"Hint: {hints[0]}" in second.notes
    assert f"Stronger hint: {hints[1]}" in third.notes and f"Hint: {hints[0]}" not in third.notes
    assert ol.check("principal.rot_x", S.rot_x()).status == "correct"


def _hint_notes(result):
    return [n for n in result.notes if n.startswith(("Hint: ", "Stronger hint: "))]


def test_hint_follows_the_named_mistake():
    """The QR attempt gets the hint about QR, not the first hint of the exercise; then the
    stronger one about QR."""
    ex = REGISTRY["composition.normalize"]
    ol.check(ex.id, _gram_schmidt)
    second = ol.check(ex.id, _gram_schmidt)
    gram = next(d for d in ex.diagnoses if d.key == "gram-schmidt")
    assert second.diagnosis == "gram-schmidt"
    assert _hint_notes(second) == [f"Hint: {gram.hint}"]
    third = ol.check(ex.id, _gram_schmidt)
    assert _hint_notes(third) == [f"Stronger hint: {gram.stronger_hint}"]
    assert _hint_notes(ol.check(ex.id, _gram_schmidt)) == [f"Stronger hint: {gram.stronger_hint}"]


def _every_diagnosis():
    from orientlab.checker.symbolic_judge import LIST_OF_COLUMNS
    return [(ex.id, d) for ex in REGISTRY.values() for d in ex.diagnoses] + \
        [("principal.rot_x", LIST_OF_COLUMNS)]


def test_every_diagnosis_has_two_hand_written_hint_levels():
    """Notebook 00 promises a hint, then a stronger one: each named mistake has both, and they
    differ; so has every exercise, for the mistakes no diagnosis names."""
    for exercise_id, d in _every_diagnosis():
        assert d.hint.strip() and d.stronger_hint.strip(), (exercise_id, d.key)
        assert d.hint.strip() != d.stronger_hint.strip(), (exercise_id, d.key)
    for ex in REGISTRY.values():
        assert len(ex.hints) >= 2 and len({h.strip() for h in ex.hints}) == len(ex.hints), ex.id


@pytest.mark.parametrize("exercise_id, answer, key", MISTAKES,
                         ids=[f"{m[0]}-{m[2]}" for m in MISTAKES])
def test_a_repeated_mistake_gets_its_hint_then_its_stronger_hint(exercise_id, answer, key):
    """Through check(): no hint at the first wrong attempt, the named mistake's first level at the
    second, its stronger level at the third (both, for two mistakes named together)."""
    from orientlab.checker.exercises.base import diagnoses_named

    first = ol.check(exercise_id, answer)
    named = diagnoses_named(REGISTRY[exercise_id], first.diagnosis, first.message)
    assert first.diagnosis == key and len(named) == len(key.split("+"))
    assert _hint_notes(first) == []
    assert _hint_notes(ol.check(exercise_id, answer)) == ["Hint: " + " And: ".join(d.hint for d in named)]
    assert _hint_notes(ol.check(exercise_id, answer)) == [
        "Stronger hint: " + " And: ".join(d.stronger_hint for d in named)]


def test_a_list_of_columns_gets_its_own_hints_in_turn():
    from orientlab.checker.symbolic_judge import LIST_OF_COLUMNS

    cols = [list(S.rot_x()[:, j]) for j in range(3)]
    results = [ol.check("principal.rot_x", cols) for _ in range(3)]
    assert {r.diagnosis for r in results} == {"list of columns"}
    assert [_hint_notes(r) for r in results] == [
        [], [f"Hint: {LIST_OF_COLUMNS.hint}"], [f"Stronger hint: {LIST_OF_COLUMNS.stronger_hint}"]]


@pytest.mark.parametrize("exercise_id", list(REGISTRY))
def test_not_attempted(exercise_id):
    r = ol.check(exercise_id, ...)
    assert r.status == "not-attempted" and r.score == 0 and not r
    if REGISTRY[exercise_id].kind == "function":
        assert ol.check(exercise_id, lambda *args: ...).status == "not-attempted"


class ClaimsEverything:
    def __eq__(self, other):
        return True

    def __array__(self, dtype=None, copy=None):
        return np.eye(3)

    def __float__(self):
        return 1.0


class EvilArray(np.ndarray):
    def __eq__(self, other):
        return np.ones(np.shape(other), bool)

    def __sub__(self, other):
        return np.zeros(np.shape(other))


class EvilMatrix(sp.MutableDenseMatrix):
    def __sub__(self, other):
        return sp.zeros(3)

    def equals(self, other):
        return True


BAD_ANSWERS = [None, "R_x", 3, np.eye(3), [[1, 2], [3, 4]], ClaimsEverything(), {"a": 1},
               sp.Symbol("theta"), sp.Matrix(2, 2, [1, 0, 0, 1]), sp.Matrix(3, 3, [sp.Symbol("phi")] * 9),
               sp.Matrix(3, 3, [sp.nan] * 9)]


@pytest.mark.parametrize("answer", BAD_ANSWERS, ids=[type(a).__name__ for a in BAD_ANSWERS])
def test_bad_sympy_answers_are_invalid(answer):
    r = ol.check("principal.rot_x", answer)
    assert r.status in ("invalid", "incorrect") and r.score == 0
    assert "Traceback" not in r.message


def test_hostile_sympy_subclass_is_not_trusted():
    evil = EvilMatrix(sp.eye(3))
    r = ol.check("principal.rot_x", evil)
    assert r.status == "invalid" and r.score == 0


def _raise(*a):
    raise ZeroDivisionError("oops")


def _exit(*a):
    raise SystemExit(0)


def _slow(*a):
    while True:
        pass


BAD_FUNCTIONS = [
    ("raises", _raise, "incorrect", "ZeroDivisionError"),
    ("sys.exit", _exit, "incorrect", "SystemExit"),
    ("loops", _slow, "incorrect", "did not finish"),
    ("wrong arity", lambda A: A, "incorrect", "TypeError"),
    ("returns a string", lambda A, B: "identity", "invalid", "str"),
    ("returns wrong shape", lambda A, B: np.eye(4), "invalid", "shape"),
    ("returns NaN", lambda A, B: np.full((3, 3), np.nan), "incorrect", "NaN"),
    ("returns a liar", lambda A, B: ClaimsEverything(), "invalid", "ClaimsEverything"),
    ("returns an evil array", lambda A, B: np.zeros((3, 3)).view(EvilArray), "incorrect", ""),
    ("not a function", 42, "invalid", "cannot be called"),
]


@pytest.mark.parametrize("name, func, status, words", BAD_FUNCTIONS, ids=[b[0] for b in BAD_FUNCTIONS])
def test_bad_function_answers(name, func, status, words, monkeypatch):
    from orientlab.checker import probes
    monkeypatch.setattr(probes.run_probes, "__defaults__", (0.2,))   # a 0.2 s limit per call
    r = ol.check("composition.compose", func)
    assert r.status == status, r.message
    assert words in r.message and r.score == 0


def test_function_that_modifies_its_inputs_changes_nothing():
    def vandal(A, B):
        A[:] = 0
        B[:] = 0
        return np.eye(3)

    before = [p.args[0].copy() for p in REGISTRY["composition.compose"].probes()]
    ol.check("composition.compose", vandal)
    after = [p.args[0] for p in REGISTRY["composition.compose"].probes()]
    assert all(np.array_equal(a, b) for a, b in zip(before, after, strict=True))
    assert ol.check("composition.compose", lambda A, B: A @ B).status == "correct"


def test_unknown_exercise_is_a_clear_error():
    with pytest.raises(ValueError, match="Unknown exercise id 'nope'.*principal.rot_x"):
        ol.check("nope", 1)


def test_result_renders():
    r = ol.check("composition.compose", lambda A, B: B @ A)
    html = r._repr_html_()
    assert "Not yet" in html and "composition.compose" in html and "reversed order" in html
    assert str(r).startswith("\u2718 Not yet [composition.compose] 0/1")
    assert r.to_dict()["diagnosis"] == "reversed order"


def test_double_cover_note():
    r = ol.check("quaternion.from_axis_angle", lambda a, t: -ol.quat_from_axis_angle(a, t))
    assert r.status == "correct" and any("double cover" in n for n in r.notes)


def test_expect_env_turns_a_mismatch_into_an_error(monkeypatch):
    monkeypatch.setenv("ORIENTLAB_EXPECT", "correct")
    with pytest.raises(AssertionError, match="principal.rot_x is not-attempted"):
        ol.check("principal.rot_x", ...)
    assert ol.check("principal.rot_x", S.rot_x())
    monkeypatch.setenv("ORIENTLAB_EXPECT", "not-attempted")
    with pytest.raises(AssertionError, match="is correct"):
        ol.check("principal.rot_x", S.rot_x())


def test_an_unknown_symbol_is_named_with_the_symbols_as_the_notebook_writes_them():
    res = ol.check("euler.rpy_matrix", sp.Matrix(3, 3, [sp.Symbol("phi")] * 9))
    assert res.status == "invalid"
    assert "uses phi; expected only θ1 (S.theta1), θ2 (S.theta2), θ3 (S.theta3)" in res.message
    assert "theta1," not in res.message


def test_a_new_symbol_that_looks_like_theta_is_named_as_such():
    twin = sp.Symbol("θ")
    r = ol.check("principal.rot_x", S.rot_x().subs(S.theta, twin))
    assert r.status == "invalid"
    assert "new symbol named 'θ'" in r.message and "S.theta (named 'theta'" in r.message
