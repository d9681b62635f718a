"""Judging a sympy answer: numeric agreement at many points first, then a proof under a budget.

An answer is a 3x3 matrix in the exercise's symbols.  It is evaluated at
:data:`SAMPLE_POINTS` points spread over the whole domain (small angles, angles beyond ±π,
quaternions near the identity and near 180 degrees; the grader adds as many more drawn from
the course secret).  Agreement everywhere is then proved with sympy (``simplify`` of the
difference, or a reduction modulo q0² + q1² + q2² + q3² = 1), in a child process with a time
limit of :data:`PROOF_SECONDS`.  An answer that agrees at every point but that sympy cannot
prove equal in time is accepted with a note; one whose difference sympy proves is not zero
(a nonzero number, or nonzero by its assumptions) is incorrect, however close the numbers.
The non-smooth functions (sign, Abs, Piecewise, ...) that could make a wrong matrix agree at
finitely many points are refused when the answer is read (:data:`orientlab.checker.coerce.NON_SMOOTH`).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .coerce import AnswerError, from_tree, to_tree
from .exercises.base import Diagnosis, public_rng, secret_rng
from .probes import run_isolated
from .result import result
from .tolerances import IMAG_TOL, SAMPLE_TOL

#: Points every sympy answer is evaluated at (and as many hidden ones when grading).
SAMPLE_POINTS = 64
#: Seconds a proof may take before the numeric agreement alone decides.
PROOF_SECONDS = 1.5



#: A sympy answer given as a nested list of its columns: the transpose, but a different slip from
#: transposing the rotation (a misreading of how sp.Matrix reads a list), named apart.
LIST_OF_COLUMNS = Diagnosis(
    key="list of columns",
    message=("Your nested list is read row by row (as sp.Matrix reads it), and each inner list you "
             "wrote is a column: the matrix you gave is the transpose. Write the rows, or build it "
             "with sp.Matrix.hstack(col1, col2, col3)."),
    hint="sp.Matrix([[a, b, c], ...]) takes rows: the first inner list is the first row.",
    stronger_hint="Write each inner list as a row (what you wrote as columns, turned), or build the "
                  "matrix with sp.Matrix.hstack(col1, col2, col3).",
    label="inner lists written as columns (sp.Matrix reads rows)")

def _shown(name: str) -> str:
    """A symbol's name as the notebooks write it: theta1 -> θ1, q0 stays q0."""
    return name.replace("theta", "θ")


def _symbols(ex):
    from orientlab import symbolic as S
    return {name: getattr(S, name) for name in ex.symbols}


def _angles(rng, n):
    """n angles: a third uniform in [-π, π], a third small (1e-8 .. 0.6), a third beyond ±π
    (π .. 100, log-uniform), so an answer wrong only for small or only for large angles shows."""
    k = n // 3
    sign = rng.choice([-1.0, 1.0], n)
    uniform = rng.uniform(-math.pi, math.pi, n - 2 * k)
    small = 10.0 ** rng.uniform(-8, math.log10(0.6), k)
    beyond = 10.0 ** rng.uniform(math.log10(math.pi), 2, k)
    return rng.permutation(np.r_[uniform, sign[:k] * small, sign[k:2 * k] * beyond])


def _quaternions(rng, n):
    """n unit quaternions: random, near the identity, under 95 degrees, near 180, q0 < 0."""
    axes = rng.standard_normal((n, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    k = n // 5
    angle = np.r_[rng.uniform(0, 2 * math.pi, n - 4 * k),
                  10.0 ** rng.uniform(-3, -0.3, k),                 # near the identity
                  rng.uniform(0, math.radians(95), k),
                  math.pi - 10.0 ** rng.uniform(-3, -0.5, k),       # near 180 degrees
                  rng.uniform(0, 2 * math.pi, k)]
    q = np.c_[np.cos(angle / 2), np.sin(angle / 2)[:, None] * axes]
    q[-k:] *= -1.0 if q[-k:, 0].mean() > 0 else 1.0                 # some with q0 < 0
    return q


def sample_points(ex, secret: bytes | None = None) -> np.ndarray:
    """The points a sympy answer is evaluated at: the public ones, plus hidden ones from ``secret``."""
    rngs = [public_rng("points:" + ex.id)]
    if secret:
        rngs.append(secret_rng(secret, "points:" + ex.id))
    blocks = []
    for rng in rngs:
        if ex.unit_quaternion:
            blocks.append(_quaternions(rng, SAMPLE_POINTS))
        else:
            blocks.append(np.stack([_angles(rng, SAMPLE_POINTS) for _ in ex.symbols], axis=1))
    return np.concatenate(blocks)


#: The functions of an answer's tree as numpy evaluates them (what sympy's lambdify prints).
_NUMPY = {"sin": np.sin, "cos": np.cos, "tan": np.tan, "cot": lambda x: 1 / np.tan(x),
          "sec": lambda x: 1 / np.cos(x), "csc": lambda x: 1 / np.sin(x), "asin": np.arcsin,
          "acos": np.arccos, "atan": np.arctan, "atan2": np.arctan2, "sinh": np.sinh, "cosh": np.cosh,
          "exp": np.exp, "log": np.log, "re": np.real, "im": np.imag, "conjugate": np.conjugate}
_CONSTANTS = {"pi": math.pi, "E": math.e, "I": 1j}


def _tree_values(node, env):
    """The values of a tree (coerce.to_tree) at all points at once, with the arithmetic sympy's
    lambdify gives it: numbers as Python numbers, each symbol a float array of its values at the
    points (``env``), numpy's functions; real unless the tree has I in it."""
    head, rest = node[0], node[1:]
    if head == "Symbol":
        return env[rest[0]]
    if head == "Integer":
        return int(rest[0])
    if head == "Rational":
        return int(rest[0]) / int(rest[1])
    if head == "Float":
        return float(rest[0])
    if head in _CONSTANTS:
        return _CONSTANTS[head]
    args = [_tree_values(a, env) for a in rest]
    if head == "Add":
        return functools.reduce(lambda a, b: a + b, args)
    if head == "Mul":
        return functools.reduce(lambda a, b: a * b, args)
    if head == "Pow":
        return args[0] ** args[1]
    return _NUMPY[head](*args)


def _evaluate_tree(tree, names, points):
    """Numeric values of a 3x3 matrix tree at points, shape (n, 3, 3), evaluated from the tree
    itself, all points at once (no sympy: an answer of 18,000 nodes in milliseconds); None where
    it cannot be evaluated or is not real there (relative IMAG_TOL)."""
    if type(tree) is not list or tree[:3] != ["Matrix", 3, 3] or len(tree) != 12:
        return None
    points = np.asarray(points, float)
    env = {name: points[:, i].copy() for i, name in enumerate(names)}
    n = len(points)
    with np.errstate(all="ignore"):
        try:
            entries = [np.broadcast_to(np.asarray(_tree_values(e, env), complex), (n,)) for e in tree[3:]]
        except (KeyError, TypeError, ValueError, ArithmeticError):
            return None
        v = np.stack(entries, axis=1).reshape(n, 3, 3)
        if not np.isfinite(v).all():
            return None
        scale = np.maximum(1.0, np.abs(v.real).max(axis=(1, 2)))[:, None, None]
        if (np.abs(v.imag) > IMAG_TOL * scale).any():
            return None
    return v.real.copy()


def _evaluate(M, symbols, points):
    """Numeric values of a sympy Matrix at points (see :func:`_evaluate_tree`)."""
    try:
        tree = to_tree(M)
    except AnswerError:
        return None
    return _evaluate_tree(tree, [str(s) for s in symbols], points)


@functools.lru_cache(maxsize=64)
def _reference_values(ex_id: str, secret: bytes | None):
    from .exercises import REGISTRY

    ex = REGISTRY[ex_id]
    syms = _symbols(ex)
    order = [syms[n] for n in ex.symbols]
    points = sample_points(ex, secret)
    values = {"reference": _evaluate(ex.reference(), order, points)}
    for i, d in enumerate(ex.diagnoses):
        values[i] = _evaluate(d.variant(), order, points)
    return points, values


def _close(a, b) -> bool:
    return a is not None and b is not None and bool(
        (np.abs(a - b) <= SAMPLE_TOL * np.maximum(1.0, np.abs(b))).all())


def _nonzero(e) -> bool:
    """Whether sympy proves the (simplified) expression ``e`` is not zero: a nonzero number, or
    nonzero by sympy's assumptions. Not being simplified to 0 is no proof."""
    return bool(e.is_zero is False or (e.is_number and e.evalf() != 0))


def _proof(ex, M, ref, order):
    """Yield True if sympy proves M == ref, [row, column] of an entry it proves differs, or
    nothing (no verdict); run in a child under a time limit."""
    import sympy as sp

    diff = M - ref
    proved = True
    for i, e in enumerate(diff):
        if ex.unit_quaternion:
            e = sp.expand(e)
            if e != 0:
                e = sp.expand(sp.reduced(e, [sum(s**2 for s in order) - 1], *order)[1])
        else:
            odd = (sp.exp, sp.re, sp.im, sp.sec, sp.csc, sp.cot, sp.conjugate, sp.sinh, sp.cosh)
            if e.has(sp.I, *odd):
                e = sp.expand_complex(e.rewrite(sp.cos))
            e = sp.simplify(sp.expand_trig(e))
        if e != 0:
            if _nonzero(e):
                yield [i // 3, i % 3]
                return
            proved = False
    if proved:
        yield True


def prove(ex, M, ref, order) -> bool | tuple | None:
    """True (proved equal), (row, column) of an entry proved different, or None (no verdict:
    not proved either way, or not in time)."""
    got, _ = run_isolated(lambda: _proof(ex, M, ref, order), PROOF_SECONDS)
    if got and got[0] is True:
        return True
    if got and type(got[0]) is list and len(got[0]) == 2:
        return tuple(int(x) for x in got[0])
    return None


def judge_tree(ex, tree, attempt=0, from_list=False, secret=None):
    """Judge a sympy answer given as a tree of plain data (see coerce.to_tree)."""
    import sympy as sp

    syms = _symbols(ex)
    try:
        M = from_tree(tree, syms)
    except AnswerError as exc:
        return result(ex, "invalid", f"Expected {ex.expects}: {exc}.")
    except (TypeError, ValueError, RecursionError, ZeroDivisionError, OverflowError):
        return result(ex, "invalid", f"Expected {ex.expects}; the expression could not be read.")
    if not isinstance(M, sp.MatrixBase):
        return result(ex, "invalid", f"Expected {ex.expects}, got a single expression.")
    if M.shape != (3, 3):
        return result(ex, "invalid", f"Expected {ex.expects}, got a {M.shape[0]}x{M.shape[1]} matrix.")
    unknown = sorted(str(s) for s in M.free_symbols if str(s) not in syms)
    if unknown:
        allowed = ", ".join(f"{_shown(n)} (S.{n})" for n in ex.symbols)
        msg = f"Your matrix uses {', '.join(unknown)}; expected only {allowed}."
        shown_as = {_shown(a): a for a in ex.symbols}
        twin = next((n for n in unknown if n in shown_as), None)
        if twin:                # sp.Symbol("θ") prints as θ, and so does S.theta, named "theta"
            real = shown_as[twin]
            msg = (f"Your matrix uses a new symbol named {twin!r}: it looks like {_shown(real)} but "
                   f"is not the exercise's S.{real} (named {real!r}, shown as {_shown(real)}). Use "
                   f"S.{real} from orientlab.symbolic instead of sp.Symbol(...).")
        if ex.unit_quaternion and "q4" in unknown:
            msg += (" The lecture's slide numbers the components q1..q4 with q1 the scalar; in this "
                    "workbook q = q0 + q1 i + q2 j + q3 k, so the scalar is q0.")
        return result(ex, "invalid", msg)
    order = [syms[n] for n in ex.symbols]
    points, known = _reference_values(ex.id, secret)
    ref_vals = known["reference"]
    vals = _evaluate_tree(tree, list(ex.symbols), points)
    if _close(vals, ref_vals):
        proved = prove(ex, M, ex.reference(), order)
        if type(proved) is tuple:          # a disproof is final, however close the numbers
            r, c = proved
            return result(ex, "incorrect", f"Not yet: entry ({r + 1}, {c + 1}) is provably not the "
                          f"reference's, although the two agree to {SAMPLE_TOL:g} at {len(points)} "
                          "points: a tiny constant or term is added somewhere.", "unknown",
                          attempt=attempt)
        extra = " (using q0² + q1² + q2² + q3² = 1)" if ex.unit_quaternion and proved else ""
        notes = () if proved else (
            f"Equal to the reference at {len(points)} points spread over all angles, not proved: "
            f"sympy could not prove the difference 0 (or not within {PROOF_SECONDS:g} s), so the "
            "form is unusual but the values agree.",)
        return result(ex, "correct", f"Your matrix equals the reference{extra}.", notes=notes)
    for i, diag in enumerate(ex.diagnoses):
        if _close(vals, known[i]):
            if diag.key == "transpose" and from_list:
                diag = LIST_OF_COLUMNS
            return result(ex, "incorrect", diag.message, diag.key, attempt=attempt, diag=diag)
    if vals is None:
        return result(ex, "incorrect", "Your matrix cannot be evaluated at some angles "
                      "(a division by zero, or a value that is not real).", "unknown", attempt=attempt)
    bad = (np.abs(vals - ref_vals) > SAMPLE_TOL * np.maximum(1.0, np.abs(ref_vals))).any(axis=0)
    det = np.linalg.det(vals)
    gram = np.einsum("nki,nkj->nij", vals, vals) - np.eye(3)
    entries = ", ".join(f"({r + 1}, {c + 1})" for r, c in zip(*np.nonzero(bad), strict=True))
    msg = f"Not yet: the entries {entries} are wrong." if bad.sum() > 1 else \
        f"Not yet: entry {entries} is wrong."
    if np.abs(gram).max() > SAMPLE_TOL:
        msg += " Your matrix is not orthonormal for every angle, so it is not a rotation."
    elif (det < 0).any():
        msg += " Its determinant is -1: it is a reflection, not a rotation."
    return result(ex, "incorrect", msg, "unknown", attempt=attempt)
