"""Judging answers: equivalence that knows rotations, and diagnoses that name the mistake.

Two halves, so the grader can run the untrusted one in a student's kernel:

* :func:`run_probes` calls a function answer on the exercise's inputs and returns
  its outputs as plain data (nested lists of floats, or an error record);
* :func:`judge_outputs` and :func:`judge_tree` compare plain data with the
  reference in the checker's own process and diagnose what is wrong.

:func:`check` does both in the student's process.
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np

import orientlab as ol

from .coerce import AnswerError, answer_tree, from_tree, to_float_array, to_nested
from .exercises import REGISTRY, Exercise
from .probes import run_probes
from .result import Result

_SHAPES = {"matrix": ((3, 3), "a 3x3 matrix"), "vector": ((3,), "a 3-vector"),
           "quaternion": ((4,), "a quaternion [q0, q1, q2, q3]"),
           "quaternion-exact": ((4,), "a quaternion [q0, q1, q2, q3]"),
           "rpy": ((3,), "three angles (roll, pitch, yaw)"),
           "axis-angle": ((4,), "a pair (axis, angle)")}

_attempts: dict[str, int] = {}


def reset_attempts() -> None:
    """Forget how often each exercise was tried (hints start again from the first)."""
    _attempts.clear()


def _exercise(exercise_id) -> Exercise:
    if type(exercise_id) is not str or exercise_id not in REGISTRY:
        known = ", ".join(REGISTRY)
        raise ValueError(f"Unknown exercise id {exercise_id!r}; the exercises are: {known}")
    return REGISTRY[exercise_id]


# --- comparing ------------------------------------------------------------------------

_TOL = 1e-8


def _same(kind: str, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether output ``a`` is the reference ``b`` (rotation-aware)."""
    if not np.isfinite(a).all():
        return False
    if kind == "matrix":
        if ol.is_rotation_matrix(b) and ol.is_rotation_matrix(a, atol=1e-7):
            return float(ol.angle_between(ol.project_to_so3(a), b)) <= _TOL
        return np.abs(a - b).max() <= _TOL * max(1.0, np.abs(b).max())
    if kind == "quaternion":
        return min(np.abs(a - b).max(), np.abs(a + b).max()) <= _TOL
    if kind == "rpy":
        A = ol.matrix_from_rpy(*a)
        B = ol.matrix_from_rpy(*b)
        return float(ol.angle_between(A, B)) <= _TOL
    if kind == "axis-angle":   # (v, phi) ~ (-v, -phi) ~ (v, phi + 2 pi): compare the rotations
        axis, angle = a[:3], a[3]
        if abs(np.linalg.norm(axis) - 1.0) > 1e-6:
            return False
        A = ol.matrix_from_axis_angle(axis, angle)
        return float(ol.angle_between(A, ol.matrix_from_axis_angle(b[:3], b[3]))) <= _TOL
    return np.abs(a - b).max() <= _TOL * max(1.0, np.abs(b).max())


def _flatten_axis_angle(value):
    """``[[v1, v2, v3], phi]`` (an (axis, angle) pair as plain data) -> ``[v1, v2, v3, phi]``."""
    if type(value) is list and len(value) == 2 and type(value[0]) is list and type(value[1]) is float:
        return [*value[0], value[1]]
    return value


def _reference_outputs(ex: Exercise, probes) -> list:
    shape = _SHAPES[ex.output][0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ol.GimbalLockWarning)
        return [np.asarray(_plain(ex.reference(*p.args)), dtype=float).reshape(shape) for p in probes]


def _plain(value):
    """A reference output as one flat array (an (axis, angle) pair becomes four numbers)."""
    if isinstance(value, tuple) and len(value) == 2 and np.ndim(value[0]) == 1:
        return np.r_[value[0], value[1]]
    return value


def _variant_outputs(diag, probes):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ol.GimbalLockWarning)
            return [np.asarray(_plain(diag.variant(*p.args)), dtype=float) for p in probes]
    except Exception:  # noqa: BLE001 - a variant undefined at an edge input
        return None


def _hint(ex: Exercise, attempt: int) -> str:
    if attempt < 2 or not ex.hints:
        return ""
    return "Hint: " + ex.hints[min(attempt - 2, len(ex.hints) - 1)]


def _result(ex, status, message, diagnosis=None, notes=(), attempt=0) -> Result:
    score = float(ex.points) if status == "correct" else 0.0
    notes = tuple(notes)
    if status == "incorrect":
        hint = _hint(ex, attempt)
        if hint:
            notes = notes + (hint,)
    return Result(ex.id, status, score, float(ex.points), message, diagnosis, notes)


def judge_outputs(ex: Exercise, records: list, attempt: int = 0) -> Result:
    """Judge a function answer from the plain-data records :func:`run_probes` returned."""
    probes = ex.probes()
    if len(records) != len(probes) or not all(type(r) is dict for r in records):
        return _result(ex, "invalid", "The answer's outputs could not be read.")
    shape, what = _SHAPES[ex.output]
    if any(r.get("not_attempted") for r in records):
        return _result(ex, "not-attempted",
                       f"Not attempted yet: write {ex.expects} in place of `...`.")
    outputs = []
    for r, p in zip(records, probes, strict=True):
        if "error" in r:
            text = str(r["error"])[:300]
            if text.startswith("timeout"):
                return _result(ex, "incorrect",
                               f"Your function did not finish for {p.label} ({text}).",
                               "timeout", attempt=attempt)
            return _result(ex, "incorrect", f"Your function raised {text} for {p.label}.",
                           "exception", attempt=attempt)
        if "invalid" in r:
            return _result(ex, "invalid", f"For {p.label} your function returned something "
                           f"that is not {what}: {r['invalid']}.")
        value = r.get("ok")
        if ex.output == "axis-angle":
            value = _flatten_axis_angle(value)
        try:
            outputs.append(to_float_array(value, shape, what))
        except AnswerError as exc:
            extra = ""
            if ex.output == "vector" and "(4,)" in str(exc):
                extra = " Return the vector part of q p q* (three numbers), not the whole quaternion."
            return _result(ex, "invalid", f"For {p.label} your function returned the wrong "
                           f"kind of value: {exc}.{extra}")
    refs = _reference_outputs(ex, probes)
    if ex.accept is not None:
        same = [bool(np.isfinite(o).all()) and bool(ex.accept(o)) for o in outputs]
    else:
        same = [_same(ex.output, o, ref) for o, ref in zip(outputs, refs, strict=True)]
    if all(same):
        notes = []
        if ex.output == "quaternion" and ex.notes_if_negated and any(
                np.abs(o - ref).max() > _TOL for o, ref in zip(outputs, refs, strict=True)):
            notes.append(ex.notes_if_negated)
        text = "Correct." if ex.kind == "value" else (
            f"Correct on all {len(probes)} test inputs, including the edge cases.")
        return _result(ex, "correct", text, notes=notes)
    diagnosis = _diagnose_outputs(ex, outputs, probes, refs, [not x for x in same])
    if diagnosis is not None:
        return _result(ex, "incorrect", diagnosis.message, diagnosis.key, attempt=attempt)
    nan = [p.label for o, p in zip(outputs, probes, strict=True) if not np.isfinite(o).all()]
    if nan:
        return _result(ex, "incorrect", f"Your function returned NaN or inf for {nan[0]}.",
                       "nan", attempt=attempt)
    wrong = [p.label for s, p in zip(same, probes, strict=True) if not s]
    return _result(ex, "incorrect",
                   f"Wrong for {len(wrong)} of {len(probes)} test inputs, for example {wrong[0]}; "
                   f"right for {len(probes) - len(wrong)}.", "unknown", attempt=attempt)


def _diagnose_outputs(ex, outputs, probes, refs, wrong):
    for diag in ex.diagnoses:
        if diag.test is not None:
            try:
                if diag.test(outputs, probes, wrong):
                    return diag
            except Exception:  # noqa: BLE001
                continue
            continue
        variants = _variant_outputs(diag, probes)
        if variants is None:
            continue
        informative = [not _same(ex.output, v.reshape(r.shape), r) for v, r in
                       zip(variants, refs, strict=True)]
        if not any(informative):
            continue
        if all(_same(ex.output, o, v.reshape(o.shape)) or np.allclose(o, v.reshape(o.shape), atol=1e-9)
               for o, v in zip(outputs, variants, strict=True)):
            return diag
    return None


# --- sympy answers --------------------------------------------------------------------

def _symbols(ex):
    from orientlab import symbolic as S
    return {name: getattr(S, name) for name in ex.symbols}


def _sample_points(ex, n=12):
    rng = np.random.default_rng(12345)
    if ex.unit_quaternion:
        q = rng.standard_normal((n, 4))
        return q / np.linalg.norm(q, axis=1, keepdims=True)
    return rng.uniform(-math.pi, math.pi, (n, len(ex.symbols)))


def _evaluate(M, symbols, points):
    """Numeric values of a sympy Matrix at points; None where it cannot be evaluated."""
    import sympy as sp

    f = sp.lambdify(symbols, M, modules="numpy")
    vals = []
    with np.errstate(all="ignore"):
        for pt in points:
            try:
                v = np.array(f(*pt), dtype=complex)
            except Exception:  # noqa: BLE001 - e.g. division by zero in the answer
                return None
            if np.abs(v.imag).max() > 1e-12:
                return None
            vals.append(v.real)
    return np.array(vals)


def judge_tree(ex: Exercise, tree, attempt: int = 0) -> Result:
    """Judge a sympy answer given as a tree of plain data (see coerce.to_tree)."""
    import sympy as sp

    if tree == "not-attempted":
        return _result(ex, "not-attempted", f"Not attempted yet: assign {ex.expects} to "
                       f"`{ex.variable}` in place of `...`.")
    syms = _symbols(ex)
    try:
        M = from_tree(tree, syms)
    except AnswerError as exc:
        return _result(ex, "invalid", f"Expected {ex.expects}: {exc}.")
    except (TypeError, ValueError, RecursionError):
        return _result(ex, "invalid", f"Expected {ex.expects}; the expression could not be read.")
    if not isinstance(M, sp.MatrixBase):
        return _result(ex, "invalid", f"Expected {ex.expects}, got a single expression.")
    if M.shape != (3, 3):
        return _result(ex, "invalid", f"Expected {ex.expects}, got a {M.shape[0]}x{M.shape[1]} matrix.")
    unknown = sorted(str(s) for s in M.free_symbols if str(s) not in syms)
    if unknown:
        msg = f"Your matrix uses {', '.join(unknown)}; expected only {', '.join(ex.symbols)}."
        if ex.unit_quaternion and "q4" in unknown:
            msg += (" The lecture's slide numbers the components q1..q4 with q1 the scalar; in this "
                    "workbook q = q0 + q1 i + q2 j + q3 k, so the scalar is q0.")
        return _result(ex, "invalid", msg)
    order = [syms[n] for n in ex.symbols]
    points = _sample_points(ex)
    ref = ex.reference()
    ref_vals = _evaluate(ref, order, points)
    vals = _evaluate(M, order, points)
    if vals is not None and np.abs(vals - ref_vals).max() <= 1e-9:
        return _prove(ex, M, ref, order)
    for diag in ex.diagnoses:
        v = _evaluate(diag.variant(), order, points)
        if vals is not None and v is not None and np.abs(vals - v).max() <= 1e-9:
            return _result(ex, "incorrect", diag.message, diag.key, attempt=attempt)
    if vals is None:
        return _result(ex, "incorrect", "Your matrix cannot be evaluated at some angles "
                       "(a division by zero or a complex value).", "unknown", attempt=attempt)
    bad = np.abs(vals - ref_vals).max(axis=0) > 1e-9
    det = np.linalg.det(vals)
    gram = np.einsum("nki,nkj->nij", vals, vals) - np.eye(3)
    entries = ", ".join(f"({r + 1}, {c + 1})" for r, c in zip(*np.nonzero(bad), strict=True))
    msg = f"Not yet: the entries {entries} are wrong." if bad.sum() > 1 else \
        f"Not yet: entry {entries} is wrong."
    if np.abs(gram).max() > 1e-9:
        msg += " Your matrix is not orthonormal for every angle, so it is not a rotation."
    elif (det < 0).any():
        msg += " Its determinant is -1: it is a reflection, not a rotation."
    return _result(ex, "incorrect", msg, "unknown", attempt=attempt)


def _prove(ex, M, ref, order):
    import sympy as sp

    diff = M - ref
    if ex.unit_quaternion:
        norm = sum(s**2 for s in order) - 1
        proved = True
        for e in diff:
            e = sp.expand(e)
            if e == 0:
                continue
            try:
                _, rem = sp.reduced(e, [norm], *order)
            except (sp.PolynomialError, sp.polys.polyerrors.PolificationFailed, TypeError):
                proved = False
                break
            if sp.expand(rem) != 0:
                proved = False
                break
    else:
        proved = all(sp.simplify(sp.expand_trig(e)) == 0 for e in diff)
    notes = () if proved else ("Equal at 12 random points; sympy could not simplify the "
                               "difference to 0, so the form is unusual but the values agree.",)
    extra = " (using q0^2 + q1^2 + q2^2 + q3^2 = 1)" if ex.unit_quaternion and proved else ""
    return _result(ex, "correct", f"Correct: your matrix equals the reference{extra}.", notes=notes)


# --- the student's entry point --------------------------------------------------------

def check(exercise_id: str, answer) -> Result:
    """Check a student's answer to one exercise.

    Parameters
    ----------
    exercise_id : str
        One of the ids listed by :func:`orientlab.exercises`, e.g. ``"principal.rot_x"``.
    answer : object
        The answer variable (a sympy Matrix, a function, ...), passed explicitly.

    Returns
    -------
    Result
        ``status`` correct / incorrect / not-attempted / invalid, ``score``,
        ``max_score`` and a ``message`` naming the mistake.  Never raises because of
        the answer; an unknown ``exercise_id`` is a ValueError listing the valid ids.

    Notes
    -----
    For CI only: with the environment variable ``ORIENTLAB_EXPECT`` set to a status
    (``correct`` for the source notebooks, ``not-attempted`` for the release), a check
    whose status differs raises AssertionError, so nbval fails the notebook.

    Examples
    --------
    >>> import orientlab
    >>> orientlab.check("principal.rot_x", ...).status
    'not-attempted'
    """
    ex = _exercise(exercise_id)
    attempt = _attempts.get(ex.id, 0) + 1
    try:
        result = _check(ex, answer, attempt)
    except Exception as exc:  # noqa: BLE001 - the contract: never raise because of an answer
        result = _result(ex, "invalid", f"The answer could not be checked ({type(exc).__name__}); "
                         f"expected {ex.expects}.")
    if result.status == "incorrect":
        _attempts[ex.id] = attempt
    expected = os.environ.get("ORIENTLAB_EXPECT")
    if expected and result.status != expected:
        raise AssertionError(f"ORIENTLAB_EXPECT={expected}: {ex.id} is {result.status}: "
                             f"{result.message}")
    return result


def _check(ex: Exercise, answer, attempt: int) -> Result:
    if ex.kind == "sympy":
        try:
            tree = answer_tree(answer)
        except AnswerError as exc:
            return _result(ex, "invalid", f"Expected {ex.expects}: {exc}.")
        return judge_tree(ex, tree, attempt)
    if answer is Ellipsis:
        return _result(ex, "not-attempted", f"Not attempted yet: define {ex.expects}.")
    if ex.kind == "value":
        try:
            records = [{"ok": to_nested(answer)}]
        except AnswerError as exc:
            return _result(ex, "invalid", f"Expected {ex.expects}: {exc}.")
        return judge_outputs(ex, records, attempt)
    if not callable(answer):
        return _result(ex, "invalid", f"Expected {ex.expects}; got a {type(answer).__name__}, "
                       "which cannot be called.")
    records = run_probes(answer, [p.args for p in ex.probes()])
    return judge_outputs(ex, records, attempt)


def exercises() -> list[dict]:
    """The registry: one dict per exercise with id, notebook, variable, points, kind, expects."""
    return [ex.summary() for ex in REGISTRY.values()]
