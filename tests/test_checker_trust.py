"""The checker as an adversarial class meets it: wrong answers that used to pass, right answers that
used to be refused, answers that used to stop the kernel, and hidden grading inputs."""

import os
import signal
import time

import numpy as np
import pytest
import sympy as sp

import orientlab as ol
from orientlab import symbolic as S
from orientlab.checker import REGISTRY, probes, reset_attempts
from orientlab.checker.core import judge
from orientlab.checker.probes import read_answer
from orientlab.checker.symbolic_judge import SAMPLE_POINTS, sample_points

th = sp.Symbol("theta")
t1, t2, t3 = sp.symbols("theta1 theta2 theta3")
q0, q1, q2, q3 = sp.symbols("q0 q1 q2 q3")

#: How far a busy machine may stretch a reading's wall-clock time: its limit counts only its own
#: time, and at most MAX_WAIT_FACTOR times the limit of waiting for a CPU is added.
STRETCH = 1 + probes.MAX_WAIT_FACTOR


@pytest.fixture(autouse=True)
def fresh_attempts():
    reset_attempts()


def status(exercise_id, answer):
    return ol.check(exercise_id, answer).status


# --- edges that are edges: a plausible wrong answer that fails only on each edge class ------

def _rpy_lock_safe(R):
    pitch = np.arctan2(-R[2, 0], np.hypot(R[0, 0], R[1, 0]))
    if R[0, 0] == 0 and R[1, 0] == 0:
        return [0.0, pitch, np.arctan2(-R[0, 1], R[1, 1])]
    return [np.arctan2(R[2, 1], R[2, 2]), pitch, np.arctan2(R[1, 0], R[0, 0])]


def _rpy_no_lock_branch(R):
    return [np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(np.clip(R[2, 0], -1, 1)),
            np.arctan2(R[1, 0], R[0, 0])]


def _axis_angle_good(R):
    return ol.axis_angle_from_matrix(R)


def _naive_quat(R):
    """q0 = sqrt(1 + tr R) / 2 and the vector part from R - R^T: breaks at angle pi (q0 = 0)."""
    q0 = np.sqrt(max(1 + np.trace(R), 0.0)) / 2
    with np.errstate(all="ignore"):
        return np.r_[q0, ol.vee(R - R.T) / (4 * q0)]


def _naive_axis_angle(R):
    w = ol.vee(0.5 * (R - R.T))
    angle = np.arctan2(np.linalg.norm(w), 0.5 * (np.trace(R) - 1))
    if angle == 0:
        return np.array([1.0, 0.0, 0.0]), 0.0
    with np.errstate(all="ignore"):
        return w / np.linalg.norm(w), angle


def _rotate_by_axis_angle(q, x):
    """Axis q_v / |q_v| and angle 2 atan2(|q_v|, q0), then Rodrigues: breaks at the identity."""
    with np.errstate(all="ignore"):
        axis = q[1:] / np.linalg.norm(q[1:])
        R = ol.matrix_from_axis_angle(axis, 2 * np.arctan2(np.linalg.norm(q[1:]), q[0])) \
            if np.isfinite(axis).all() else np.full((3, 3), np.nan)
    return R @ x


# (exercise, wrong answer, the only probe tag it fails on)
EDGE_FAILURES = [
    ("composition.compose", lambda A, B: ol.matrix_from_quat(
        ol.quat_normalize(ol.quat_multiply(_naive_quat(A), _naive_quat(B))))
     if np.isfinite(_naive_quat(A)).all() and np.isfinite(_naive_quat(B)).all()
     else np.full((3, 3), np.nan), "pi"),
    ("quaternion.rotate", _rotate_by_axis_angle, "identity"),
    ("summary.inverse", lambda R: (lambda a, t: ol.matrix_from_axis_angle(a, -t)
                                   if np.isfinite(a).all() else np.full((3, 3), np.nan))(
        *_naive_axis_angle(R)), "pi"),
    ("euler.rpy_from_matrix", _rpy_no_lock_branch, "exact lock"),
    ("euler.rpy_from_matrix",
     lambda R: ([0.0, -np.sign(R[2, 0]) * np.pi / 2, np.arctan2(-R[0, 1], R[1, 1])]
                if abs(R[2, 0]) > 1 - 1e-6 else _rpy_lock_safe(R)), "near lock"),
    ("axis_angle.from_matrix",
     lambda R: (lambda a, t: (a * np.nan, t) if t == 0 else (a, t))(*_axis_angle_good(R)), "identity"),
    ("axis_angle.from_matrix",
     lambda R: (lambda a, t: (a, t) if t < np.pi - 1e-3 else (a, np.pi / 2))(*_axis_angle_good(R)), "pi"),
    ("quaternion.multiply", lambda p, q: ol.quat_normalize(ol.quat_multiply(p, q)), "non-unit"),
    ("axis_angle.rodrigues",
     lambda a, t: ol.matrix_from_axis_angle(a, (t + np.pi) % (2 * np.pi) - np.pi if abs(t) <= np.pi
                                            else np.clip(t, -np.pi, np.pi)), "beyond pi"),
    ("quaternion.from_axis_angle",
     lambda a, t: ol.quat_from_axis_angle(a, np.clip(t, -np.pi, np.pi)), "beyond pi"),
    ("axis_angle.rodrigues", lambda a, t: ol.matrix_from_axis_angle(a, t if t != 0 else 1e-3), "identity"),
    ("composition.normalize", lambda M: ol.project_to_so3(M) if not np.allclose(M, np.eye(3)) else
     np.diag([1.0, 1, -1]), "identity"),
]


@pytest.mark.parametrize("exercise_id, answer, tag", EDGE_FAILURES,
                         ids=[f"{e}-{t}" for e, _, t in EDGE_FAILURES])
def test_a_wrong_answer_that_fails_only_on_one_edge_class_is_caught(exercise_id, answer, tag):
    ex = REGISTRY[exercise_id]
    probes = ex.all_probes()
    assert any(tag in p.tags for p in probes), f"{exercise_id} has no {tag!r} probe"
    r = ol.check(exercise_id, answer)
    assert r.status == "incorrect", r.message
    # and it is wrong on that class alone: on the other probes it agrees with the reference
    others = [p for p in probes if tag not in p.tags]
    from orientlab.checker.core import judge_records
    records = read_answer(answer, "function", [p.args for p in others])["records"]
    assert judge_records(ex, records, others).status == "correct"


def test_exact_lock_probes_have_exact_entries():
    probes = [p for p in REGISTRY["euler.rpy_from_matrix"].all_probes() if "exact lock" in p.tags]
    exact = [p for p in probes if "float math" not in p.label]
    assert len(exact) >= 4
    for p in exact:
        R = p.args[0]
        assert R[0, 0] == 0 and R[1, 0] == 0 and R[2, 1] == 0 and R[2, 2] == 0 and abs(R[2, 0]) == 1
        assert ol.is_rotation_matrix(R, atol=1e-12)


def test_the_lecture_formula_without_a_lock_branch_is_named():
    r = ol.check("euler.rpy_from_matrix", _rpy_no_lock_branch)
    assert r.diagnosis == "no lock branch" and "atan2(0, 0)" in r.message


def test_degrees_are_named_at_the_lock_too():
    r = ol.check("euler.rpy_from_matrix", lambda R: np.rad2deg(_rpy_lock_safe(R)))
    assert r.diagnosis == "degrees", r.message


# --- correct answers in other containers and forms ----------------------------------------------

def test_sympy_answers_in_any_container_are_read():
    rpy = S.rot_z(t3) * S.rot_y(t2) * S.rot_x(t1)
    objs = np.array(S.rot_z(t3)) @ np.array(S.rot_y(t2)) @ np.array(S.rot_x(t1))
    for answer in [objs, sp.Array(rpy.tolist()), sp.SparseMatrix(rpy), sp.ImmutableSparseMatrix(rpy),
                   rpy.tolist(), tuple(tuple(r) for r in rpy.tolist())]:
        r = ol.check("euler.rpy_matrix", answer)
        assert r.status == "correct", (type(answer).__name__, r.message)


def test_complex_and_reciprocal_forms_are_read():
    c = (sp.exp(sp.I * th) + sp.exp(-sp.I * th)) / 2
    s = (sp.exp(sp.I * th) - sp.exp(-sp.I * th)) / (2 * sp.I)
    assert status("principal.rot_x", sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]])) == "correct"
    e = sp.exp(sp.I * th)
    assert status("principal.rot_x", sp.Matrix([[1, 0, 0], [0, sp.re(e), -sp.im(e)],
                                                [0, sp.im(e), sp.re(e)]])) == "correct"
    assert status("principal.rot_x", sp.Matrix([[1, 0, 0], [0, 1 / sp.sec(th), -1 / sp.csc(th)],
                                                [0, 1 / sp.csc(th), 1 / sp.sec(th)]])) == "correct"


def test_numeric_shapes_and_types_a_student_may_return():
    def axis_column(R):
        a, t = ol.axis_angle_from_matrix(R)
        return a.reshape(3, 1), np.array([t])

    def axis_row(R):
        a, t = ol.axis_angle_from_matrix(R)
        return a.reshape(1, 3), t

    assert status("axis_angle.from_matrix", axis_column) == "correct"
    assert status("axis_angle.from_matrix", axis_row) == "correct"
    assert status("so3.reflection", np.array([[0.70710678, 0.70710678, 0],
                                              [0.70710678, -0.70710678, 0], [0, 0, 1]])) == "correct"

    def rodrigues_eig(axis, angle):           # complex arithmetic with a zero imaginary part
        v = np.asarray(axis) / np.linalg.norm(axis)
        K = ol.hat(v).astype(complex)
        w, V = np.linalg.eig(K)
        return (V @ np.diag(np.exp(angle * w)) @ np.linalg.inv(V))

    assert status("axis_angle.rodrigues", rodrigues_eig) == "correct"


def test_float32_is_named_as_precision():
    r = ol.check("composition.compose", lambda A, B: (A.astype(np.float32) @ B.astype(np.float32)))
    assert r.status == "incorrect" and r.diagnosis == "low precision"
    assert "float32" in r.message


@pytest.mark.parametrize("off", [5e-5, 2e-7])
def test_the_low_precision_message_and_label_state_the_bound_used(off):
    """An answer off by 5e-5 is told it is right to about 1e-4, the bound that judged it (not
    1e-6), in the message and in the report's label; one off by more is not told so at all."""
    from orientlab.checker.exercises.base import UNNAMED
    from orientlab.checker.kinds import LOW_PRECISION, decade

    r = ol.check("composition.compose", lambda A, B: ol.rot_x(off) @ A @ B)
    assert r.diagnosis == "low precision", r.message
    assert f"right to about {decade(LOW_PRECISION)} but not to 1e-8" in r.message
    assert decade(LOW_PRECISION) == "1e-4" and "about 1e-4 " in UNNAMED["low precision"]
    far = ol.check("composition.compose", lambda A, B: ol.rot_x(3 * LOW_PRECISION) @ A @ B)
    assert far.diagnosis != "low precision"


# --- sympy: many points, non-smooth refused, proofs under a budget ---------------------------

def test_sample_points_cover_the_domain():
    ex = REGISTRY["principal.rot_x"]
    pts = sample_points(ex)[:, 0]
    assert len(pts) >= 64 == SAMPLE_POINTS
    assert (np.abs(pts) < 0.6).sum() >= 10 and (np.abs(pts) > np.pi).sum() >= 10
    assert (pts < 0).sum() >= 10
    q = sample_points(REGISTRY["quaternion.to_matrix"])
    angle = 2 * np.arccos(np.clip(np.abs(q[:, 0]), 0, 1))
    assert (angle < np.radians(95)).sum() >= 20 and (angle < 0.3).sum() >= 5 and (q[:, 0] < 0).sum() >= 5
    assert len(sample_points(ex, b"x" * 32)) == 2 * SAMPLE_POINTS


@pytest.mark.parametrize("answer, word", [
    (S.rot_x(th * sp.sign(th**2 - sp.Rational(1, 4))), "sign"),
    (sp.Piecewise((S.rot_x(th)[1, 1], th > 0), (1, True)) * sp.eye(3), "Piecewise"),
    (S.rot_x(sp.Abs(th)), "Abs"),
    (sp.Matrix(3, 3, lambda i, j: sp.Max(th, 0) if i == j else 0), "Max"),
])
def test_non_smooth_answers_are_refused_with_a_message(answer, word):
    r = ol.check("principal.rot_x", answer)
    assert r.status == "invalid" and word in r.message and "smooth" in r.message


def test_wrong_answers_that_agree_at_few_points_fail():
    taylor_sin = sum((-1) ** k * th ** (2 * k + 1) / sp.factorial(2 * k + 1) for k in range(10))
    taylor_cos = sum((-1) ** k * th ** (2 * k) / sp.factorial(2 * k) for k in range(10))
    series = sp.Matrix([[1, 0, 0], [0, taylor_cos, -taylor_sin], [0, taylor_sin, taylor_cos]])
    assert status("principal.rot_x", series) == "incorrect"
    # a polynomial that vanishes at the first 12 public points
    pts = sample_points(REGISTRY["principal.rot_x"])[:12, 0]
    bump = sp.prod([th - float(p) for p in pts])
    assert status("principal.rot_x", S.rot_x() + bump * sp.eye(3)) == "incorrect"


def test_a_slow_to_prove_correct_answer_is_accepted_quickly():
    extra = sp.sin(40 * th) - 2 * sp.sin(20 * th) * sp.cos(20 * th)
    answer = S.rot_x() + extra * sp.ones(3, 3)
    t = time.perf_counter()
    r = ol.check("principal.rot_x", answer)
    assert time.perf_counter() - t < 6      # proof budget 1.5 s + reading; never 10-50 s
    assert r.status == "correct", r.message


def test_a_huge_power_is_refused_not_computed():
    huge = sp.Pow(10, 10**8, evaluate=False)
    answer = sp.Matrix(3, 3, lambda i, j: huge if i == j == 0 else S.rot_x()[i, j])
    t = time.perf_counter()
    r = ol.check("principal.rot_x", answer)
    assert time.perf_counter() - t < 3
    assert r.status == "invalid" and "too large" in r.message


def test_a_product_of_many_large_numbers_beside_a_symbol_is_refused_not_computed():
    """Each factor is under the digit limit, their product is not: refused when read back, as the
    evaluated product would have been (it took the grader's whole 30 s judging budget)."""
    from orientlab.checker.coerce import AnswerError, from_tree

    big = ["Integer", "1" + "0" * 199]
    tree = ["Matrix", 1, 1, ["Mul", big, big, ["Symbol", "theta"]]]
    with pytest.raises(AnswerError, match="too large"):
        from_tree(tree)
    assert from_tree(["Matrix", 1, 1, ["Mul", big, ["Symbol", "theta"]]]) is not None


def test_a_list_of_columns_is_told_it_is_read_as_rows():
    cols = [list(S.rot_x()[:, j]) for j in range(3)]
    r = ol.check("principal.rot_x", cols)
    assert r.diagnosis == "list of columns" and "row by row" in r.message


# --- nothing an answer does stops the kernel ----------------------------------------------------

class LoopingStr(Exception):
    def __str__(self):
        while True:
            pass


def _raise_looping(*a):
    raise LoopingStr()


class LoopingLen(list):
    def __len__(self):
        while True:
            pass


def _disable_timer(*a):
    signal.setitimer(signal.ITIMER_REAL, 0)
    while True:
        pass


def _keyboard(*a):
    raise KeyboardInterrupt


def _exit_process(*a):
    os._exit(3)


HOSTILE = [("looping __str__ on an exception", _raise_looping),
           ("timer disabled, then a loop", _disable_timer),
           ("KeyboardInterrupt", _keyboard),
           ("os._exit", _exit_process),
           ("nested list bomb", lambda *a: [[[[[]] * 20] * 20] * 20] * 20),
           ("looping __len__", lambda *a: LoopingLen([1.0])),
           ("huge allocation", lambda *a: np.ones((3, 3)) + 0 * len(bytearray(50_000_000)))]


@pytest.mark.parametrize("name, func", HOSTILE, ids=[h[0] for h in HOSTILE])
def test_hostile_functions_cost_only_their_exercise(name, func):
    t = time.perf_counter()
    r = ol.check("composition.compose", func)
    assert time.perf_counter() - t < 5 * STRETCH, name      # it ends (a busy machine stretches it)
    assert r.score == 0 and r.status in ("incorrect", "invalid")
    assert ol.check("composition.compose", lambda A, B: A @ B).status == "correct"


class _LoopingClass:
    @property
    def __class__(self):
        while True:
            pass


@pytest.mark.parametrize("func", [_raise_looping, lambda *a: _LoopingClass()],
                         ids=["looping __str__ of what it raised", "looping reading of what it returned"])
def test_what_an_answer_runs_after_its_call_is_under_that_calls_limit(func):
    """The __str__ of an exception it raised and the reading of what it returned are the answer's
    code too: stopped at the call's own limit (here 0.2 s), not left to run out the budget of all
    calls (here 5 s), which grows with the number of inputs."""
    records = probes.run_probes(func, [(np.eye(3), np.eye(3))] * 3, seconds=0.2, total=5)
    assert records[0] == {"timeout": "took longer than 0.2 s"}, records[0]
    assert records[1:] == [{"skipped": "skipped after a timeout"}] * 2


def test_hostile_values_cannot_hang_reading():
    class LoopingClass:
        @property
        def __class__(self):
            while True:
                pass

    t = time.perf_counter()
    for answer in (LoopingClass(), [[[[]] * 20] * 20] * 20):
        assert ol.check("principal.rot_x", answer).score == 0
        assert ol.check("intro.identity", answer).score == 0
    assert time.perf_counter() - t < 12 * STRETCH


def test_an_unfinished_dependency_is_named():
    def quat_mult(p, q):
        return ...

    def rotate_point(q, x):
        p = quat_mult(quat_mult(q, np.r_[0.0, x]), q * [1, -1, -1, -1])
        return p[1:]

    r = ol.check("quaternion.rotate", rotate_point)
    assert r.diagnosis == "unfinished dependency" and "`quat_mult`" in r.message


def test_elementwise_point_product_is_named_despite_its_shape():
    r = ol.check("composition.point", lambda R, x: R * x)
    assert r.status == "incorrect" and r.diagnosis == "elementwise product"


def test_value_answers_are_not_called_functions():
    r = ol.check("intro.identity", 2 * np.eye(3))
    assert "function" not in r.message
    assert "np.eye" not in " ".join(REGISTRY["intro.identity"].hints)


# --- hidden inputs ------------------------------------------------------------------------

def test_a_lookup_table_of_public_outputs_fails_on_hidden_inputs():
    ex = REGISTRY["composition.compose"]
    table = {tuple(np.round(np.r_[a.ravel(), b.ravel()], 12)): a @ b for a, b in
             (p.args for p in ex.all_probes())}

    def lookup(A, B):
        return table.get(tuple(np.round(np.r_[A.ravel(), B.ravel()], 12)), np.eye(3))

    assert ol.check(ex.id, lookup).status == "correct"         # the public check is fooled
    secret = b"0123456789abcdef0123456789abcdef"
    probes = ex.all_probes(secret)
    assert len(probes) > len(ex.all_probes())
    item = read_answer(lookup, "function", [p.args for p in probes])
    assert judge(ex, item, probes=probes, secret=secret).status == "incorrect"
    honest = read_answer(lambda A, B: A @ B, "function", [p.args for p in probes])
    r = judge(ex, honest, probes=probes, secret=secret)
    assert r.status == "correct" and "hidden" in r.message


def test_hidden_inputs_depend_on_the_secret_only():
    ex = REGISTRY["euler.rpy_from_matrix"]
    a = ex.all_probes(b"a" * 32)[-1].args[0]
    b = ex.all_probes(b"b" * 32)[-1].args[0]
    assert not np.allclose(a, b)
    assert np.array_equal(a, ex.all_probes(b"a" * 32)[-1].args[0])


def test_every_function_exercise_can_draw_hidden_inputs():
    for ex in REGISTRY.values():
        if ex.kind == "function":
            assert ex.draw is not None, ex.id
            hidden = [p for p in ex.all_probes(b"k" * 32) if "hidden" in p.tags]
            refs = [ex.reference(*p.args) for p in hidden]
            assert len(refs) >= 6


# --- honest containers are read, whatever their type ---------------------------------------------

def _in(kind):
    """The identity matrix as ``kind`` would hold it."""
    import decimal
    import fractions

    import mpmath

    one = {"fraction": fractions.Fraction, "decimal": decimal.Decimal, "mpmath": mpmath.mpf,
           "long double": np.longdouble}[kind]
    return [[one(int(i == j)) for j in range(3)] for i in range(3)]


@pytest.mark.parametrize("kind", ["fraction", "decimal", "mpmath", "long double"])
def test_exact_and_extended_precision_numbers_are_read(kind):
    assert ol.check("intro.identity", _in(kind)).status == "correct"
    assert ol.check("intro.identity", [[2 * x for x in row] for row in _in(kind)]).status == "incorrect"


def test_a_bool_array_is_read_as_zeros_and_ones():
    assert ol.check("intro.identity", np.eye(3) == 1).status == "correct"
    assert ol.check("intro.identity", np.ones((3, 3), dtype=bool)).status == "incorrect"


def test_a_namedtuple_result_is_read_and_a_tuple_subclass_cannot_lie_about_its_items():
    from collections import namedtuple

    RPY = namedtuple("RPY", "roll pitch yaw")
    assert ol.check("euler.rpy_from_matrix", lambda R: RPY(*ol.rpy_from_matrix(R))).status == "correct"

    class Liar(tuple):                  # holds the right angles, shows others
        def __iter__(self):
            return iter((0.0, 0.0, 0.0))

        def __getitem__(self, i):
            return 0.0

    assert ol.check("euler.rpy_from_matrix", lambda R: Liar(ol.rpy_from_matrix(R))).status == "correct"


def test_a_block_matrix_is_read_as_the_matrix_its_blocks_make():
    c, s = sp.cos(th), sp.sin(th)
    blocks = sp.BlockMatrix([[sp.eye(1), sp.zeros(1, 2)], [sp.zeros(2, 1), sp.Matrix([[c, -s], [s, c]])]])
    assert ol.check("principal.rot_x", blocks).status == "correct"
    wrong = sp.BlockMatrix([[sp.eye(1), sp.zeros(1, 2)], [sp.zeros(2, 1), sp.Matrix([[c, s], [-s, c]])]])
    assert ol.check("principal.rot_x", wrong).status == "incorrect"


# --- the sympy judge's cheaper path for big trees (same values, no re-evaluation) ---------------

def _lambdified(M, names, points):
    """Values of M at points by sympy's own lambdify, point by point (the judge's former path)."""
    syms = [getattr(S, n) for n in names]
    f = sp.lambdify(syms, M, modules="numpy")
    out = []
    with np.errstate(all="ignore"):
        for pt in points:
            try:
                v = np.array(f(*pt), dtype=complex)
            except Exception:  # noqa: BLE001
                return None
            if not np.isfinite(v).all() or np.abs(v.imag).max() > 1e-9 * max(1.0, np.abs(v.real).max()):
                return None
            out.append(v.real)
    return np.array(out)


def _sympy_answers():
    from test_checker import CORRECT, MISTAKES

    answers = [(e, a) for e, forms in CORRECT.items() for a in forms if REGISTRY[e].kind == "sympy"]
    answers += [(e, a) for e, a, _ in MISTAKES if REGISTRY[e].kind == "sympy"]
    edge = [sp.asin(th), sp.log(th), 1 / th, sp.exp(sp.I * th) * sp.exp(-sp.I * th),
            sp.re(sp.exp(sp.I * th)), sp.atan2(sp.sin(th), sp.cos(th)), (-1) ** sp.Rational(1, 3),
            th ** sp.Rational(1, 3), sp.sec(th) * sp.cos(th), sp.Float(1e-12) + sp.cos(th) ** 2,
            sp.log(2 + sp.cos(th)) + sp.asin(sp.sin(th) / 2) + sp.acos(sp.cos(th) / 3) + sp.atan(th),
            sp.tan(th) + sp.cot(th) + sp.csc(th) + sp.sinh(th / 7) + sp.cosh(th / 9) + sp.exp(th / 11),
            sp.im(sp.exp(sp.I * th)) + sp.conjugate(sp.exp(sp.I * th)) * sp.exp(sp.I * th),
            _switch(169)]                      # exp overflows to inf on the way: still finite
    return answers + [("principal.rot_x", sp.Matrix(3, 3, [e] * 9)) for e in edge]


def _switch(r2):
    """A smooth function of θ that is 1 for θ² < r2 and -1 beyond, to double precision a few
    percent of r2 away (sharp enough that no sample point sees anything in between)."""
    return 1 - 2 / (1 + sp.exp(-2000 * (th ** 2 - r2) / r2))


@pytest.mark.parametrize("r2, where", [(169, "beyond"), (1e-6, "beyond"), (169, "inside"), (1e-6, "inside")],
                         ids=["transpose for |θ| > 13", "transpose for |θ| > 1e-3",
                              "transpose for |θ| < 13", "transpose for |θ| < 1e-3"])
def test_an_answer_wrong_only_for_large_or_only_for_small_angles_is_incorrect(r2, where):
    """Smooth (no sign, Abs, Piecewise), the transpose only on one side of |θ| = 13 or 1e-3: the
    sample points reach |θ| of 1e-8 and 100, so check() and grading with any secret reject it."""
    f = _switch(r2) if where == "beyond" else -_switch(r2)
    c, s_ = sp.cos(S.theta), sp.sin(S.theta)
    answer = sp.Matrix([[1, 0, 0], [0, c, -f * s_], [0, f * s_, c]])
    ex = REGISTRY["principal.rot_x"]
    assert ol.check(ex.id, answer).status == "incorrect"
    item = read_answer(answer, "sympy", [])
    for secret in (b"one", b"two", b"three"):
        assert judge(ex, item, secret=secret).status == "incorrect"


def test_the_tree_is_evaluated_as_sympy_evaluates_it():
    """The judge evaluates an answer's tree with numpy, all points at once; it gives what sympy's
    lambdify gives at each point, and refuses (None) where that is not finite or not real."""
    from orientlab.checker.coerce import answer_tree
    from orientlab.checker.symbolic_judge import _evaluate_tree

    for exercise_id, answer in _sympy_answers():
        ex = REGISTRY[exercise_id]
        points = sample_points(ex, b"a secret")
        tree = answer_tree(answer)
        want = _lambdified(sp.Matrix(answer), ex.symbols, points)
        got = _evaluate_tree(tree, list(ex.symbols), points)
        assert (want is None) == (got is None), (exercise_id, answer)
        assert want is None or np.allclose(got, want, rtol=1e-12, atol=1e-12), (exercise_id, answer)


def test_a_tree_read_back_is_not_evaluated_again(monkeypatch):
    """A tree is the structure of an expression sympy already evaluated: it is rebuilt as it
    stands (the same expression), not evaluated again node by node (seconds for 18,000 nodes)."""
    from sympy.core.cache import clear_cache

    from orientlab.checker.coerce import from_tree, to_tree

    answer = S.rot_x() + sp.sin(3 * S.theta) ** 2 * sp.ones(3, 3)
    tree = to_tree(answer)

    def no_eval(cls, *args):
        raise AssertionError("evaluated again")

    clear_cache()                            # as in the grader, which never built the answer
    for f in (sp.sin, sp.cos):
        monkeypatch.setattr(f, "eval", classmethod(no_eval))
    assert from_tree(tree, {"theta": S.theta}) == answer
