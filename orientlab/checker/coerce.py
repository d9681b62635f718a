"""Turn a student's answer into plain data before anything is compared.

The student's object is never asked ``==`` and its ``__array__``, ``__float__`` or
``__eq__`` are never trusted.  Numbers are read by exact type (``int``, ``float``,
numpy scalars, plain ``ndarray`` with a numeric dtype, lists and tuples of those);
sympy expressions are rebuilt node by node from an allowlist of exact types into a
*tree* of plain tuples, which is also how the grader carries them out of a kernel
as JSON.  Anything else is :class:`AnswerError`, which the checker reports as
``invalid`` with a message saying what was expected.
"""

from __future__ import annotations

import decimal
import fractions
import math
import numbers

import numpy as np

if __package__:  # inside orientlab; in a grading kernel the tolerances source is loaded first
    from .tolerances import IMAG_TOL


class AnswerError(ValueError):
    """The answer cannot be read as the expected kind; the message says why."""


_MAX_ITEMS = 10_000
_MAX_NODES = 20_000
#: Largest number of decimal digits a number built from an answer's tree may have.
_MAX_DIGITS = 200


def _describe(obj) -> str:
    t = type(obj)
    return t.__name__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__name__}"


#: Exact types read as real numbers: numpy's (long double included), the standard library's exact
#: numbers; mpmath's (sympy's arbitrary precision) are added where mpmath is installed.
_REALS = {np.float64, np.float32, np.float16, np.longdouble, np.int64, np.int32, np.int16, np.int8,
          np.uint64, np.uint32, np.uint16, np.uint8, np.longlong, np.ulonglong, np.intc, np.uintc,
          fractions.Fraction, decimal.Decimal}
_COMPLEX = {complex, np.complex128, np.complex64, np.clongdouble}
try:
    import mpmath

    _REALS.add(mpmath.mpf)
    _COMPLEX.add(mpmath.mpc)
except ImportError:  # pragma: no cover - sympy needs mpmath
    pass


def _plain_number(x) -> float | None:
    t = type(x)
    if t is float or t is int:
        return float(x)
    if t is bool or t is np.bool_:
        return None
    if t in _REALS:
        return float(x)
    if t in _COMPLEX:
        z = complex(x)
        if abs(z.imag) <= IMAG_TOL * max(1.0, abs(z.real)):
            return z.real
        raise AnswerError(f"a complex number with imaginary part {z.imag:.2g}: a rotation is real")
    return None


def to_nested(obj, depth: int = 0, budget=None):
    """A nested list of Python floats from ints, floats, numpy scalars, ndarrays, lists, tuples.

    Raises AnswerError for anything else (including ndarray subclasses that override
    methods, object arrays of unknown things, and sympy expressions that are not numbers).
    """
    if budget is None:
        budget = [_MAX_ITEMS]
    if depth > 4:
        raise AnswerError("nested too deeply: expected numbers, a vector or a matrix")
    v = _plain_number(obj)
    if v is not None:
        budget[0] -= 1
        return v
    if isinstance(obj, np.ndarray):
        base = np.ndarray.view(obj, np.ndarray)   # the plain array, whatever the subclass says
        if base.size > budget[0]:
            raise AnswerError(f"too large: an array with {base.size} entries")
        if base.dtype.kind in "iufb":      # bool arrays too: np.eye(3) == 1 is the identity
            budget[0] -= base.size
            return np.array(base, dtype=np.float64, copy=True).tolist()
        if base.dtype.kind == "c":
            budget[0] -= base.size
            z = np.array(base, dtype=np.complex128, copy=True)
            imag = float(np.abs(z.imag).max()) if z.size else 0.0
            if imag > IMAG_TOL * max(1.0, float(np.abs(z.real).max()) if z.size else 1.0):
                raise AnswerError(f"complex values with imaginary parts up to {imag:.2g}: a rotation "
                                  "is real")
            return z.real.tolist()
        if base.dtype.kind == "O":
            return [to_nested(e, depth + 1, budget) for e in base.tolist()] if base.ndim else \
                to_nested(base.item(), depth + 1, budget)
        raise AnswerError(f"an array of dtype {base.dtype} cannot be read as numbers")
    if isinstance(obj, (list, tuple)):   # a subclass (a namedtuple) is read by the base's own
        base = list if isinstance(obj, list) else tuple   # iteration: no override is called
        items = base.__len__(obj)
        if items > budget[0]:
            raise AnswerError(f"too large: a {type(obj).__name__} of {items} items in all")
        budget[0] -= items             # every item counts, so a deep empty bomb stops early
        return [to_nested(e, depth + 1, budget) for e in base.__iter__(obj)]
    sym = _sympy_number(obj)
    if sym is not None:
        budget[0] -= 1
        return sym
    if isinstance(obj, numbers.Number) or type(obj) is bool:
        raise AnswerError(f"a {_describe(obj)} is not a plain real number")
    raise AnswerError(f"got a {_describe(obj)}, expected numbers (a numpy array, list or float)")


def _sympy_number(obj):
    """A sympy number or numeric Matrix where floats are expected, read through its tree.

    Returns a float, a nested list of floats (for a Matrix), or None.
    """
    mod = type(obj).__module__ or ""
    if not mod.startswith("sympy"):
        return None
    try:
        expr = from_tree(to_tree(obj))
    except AnswerError:
        return None
    if expr.free_symbols:
        return None
    entries = list(expr) if hasattr(expr, "shape") else [expr]
    values = []
    for e in entries:
        try:
            value = complex(e.evalf(17))
        except (TypeError, ValueError):
            return None
        if value.imag != 0:
            return None
        values.append(value.real)
    if hasattr(expr, "shape"):
        rows, cols = expr.shape
        return [values[r * cols:(r + 1) * cols] for r in range(rows)] if cols > 1 else values
    return values[0]


def to_float_array(obj, shape: tuple[int, ...], what: str) -> np.ndarray:
    """A finite-or-not float64 array of exactly ``shape`` from a student's answer.

    Raises AnswerError saying what was expected when the shape differs.  NaN and inf
    are kept (the caller diagnoses them).
    """
    nested = to_nested(obj)
    try:
        a = np.array(nested, dtype=np.float64)
    except ValueError:
        raise AnswerError(f"a ragged list cannot be read as {what} of shape {shape}") from None
    if a.shape != shape:
        if a.size == math.prod(shape) and tuple(n for n in a.shape if n != 1) == \
                tuple(n for n in shape if n != 1):
            a = a.reshape(shape)          # a column (3, 1) or a row (1, 3) for a 3-vector
        else:
            raise AnswerError(f"expected {what} of shape {shape}, got shape {a.shape}")
    return a


# --- sympy expressions as trees of plain data -------------------------------------------

#: Functions that are not smooth in the angles: a rotation matrix is an analytic function of
#: its parameters, and an answer built with these can agree with the reference at any finite
#: set of test points while being wrong elsewhere, so it is refused with a message.
NON_SMOOTH = ("sign", "Abs", "Piecewise", "floor", "ceiling", "Heaviside", "Max", "Min",
              "frac", "Mod", "DiracDelta", "ITE")


def _allowed():
    import sympy as sp

    heads = {
        sp.Add: "Add", sp.Mul: "Mul", sp.Pow: "Pow",
        sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.cot: "cot", sp.sec: "sec", sp.csc: "csc",
        sp.asin: "asin", sp.acos: "acos", sp.atan: "atan", sp.atan2: "atan2",
        sp.sinh: "sinh", sp.cosh: "cosh", sp.exp: "exp", sp.log: "log",
        sp.re: "re", sp.im: "im", sp.conjugate: "conjugate",
    }
    return heads, {v: k for k, v in heads.items()}


_HEADS = None


def _heads():
    global _HEADS
    if _HEADS is None:
        _HEADS = _allowed()
    return _HEADS


def _matrix_types():
    import sympy as sp

    return (sp.MutableDenseMatrix, sp.ImmutableDenseMatrix, sp.MutableSparseMatrix,
            sp.ImmutableSparseMatrix)


def to_tree(expr):
    """A sympy expression or Matrix as a tree of tuples, lists, strings and ints.

    Nodes: ``["Symbol", name]``, ``["Integer", "123"]``, ``["Rational", p, q]``,
    ``["Float", "1.5"]``, ``["pi"]``, ``["E"]``, ``["I"]``, ``[head, child, ...]`` for
    Add, Mul, Pow, sin, cos, exp, re, im, ... and ``["Matrix", rows, cols, entry, ...]`` (dense
    or sparse).  Only exact sympy types are read; anything else raises AnswerError, and so do
    the non-smooth functions (:data:`NON_SMOOTH`).
    """
    import sympy as sp

    to_head, _ = _heads()
    matrices = _matrix_types()
    count = [0]

    def walk(e, depth):
        count[0] += 1
        if count[0] > _MAX_NODES or depth > 200:
            raise AnswerError("the expression is too large to check")
        t = type(e)
        if t is sp.Symbol or t is sp.Dummy:
            return ["Symbol", str(e.name)]
        if t is sp.Integer or t in (sp.core.numbers.Zero, sp.core.numbers.One,
                                    sp.core.numbers.NegativeOne):
            return ["Integer", str(int(e))]
        if t in (sp.Rational, sp.core.numbers.Half):
            return ["Rational", str(int(e.p)), str(int(e.q))]
        if t is sp.Float:
            return ["Float", repr(float(e))]
        if t is type(sp.pi):
            return ["pi"]
        if t is type(sp.E):
            return ["E"]
        if t is type(sp.I):
            return ["I"]
        if t in to_head:
            return [to_head[t], *[walk(a, depth + 1) for a in e.args]]
        if t is sp.BlockMatrix:                  # read as the matrix its blocks make
            return walk(sp.BlockMatrix.as_explicit(e), depth + 1)
        if t in matrices:
            rows, cols = int(e.shape[0]), int(e.shape[1])
            if rows * cols > 100:
                raise AnswerError(f"a {rows}x{cols} matrix is too large")
            return ["Matrix", rows, cols, *[walk(e[i, j], depth + 1)
                                            for i in range(rows) for j in range(cols)]]
        if isinstance(e, sp.Basic):
            name = t.__name__
            if name in NON_SMOOTH:
                raise AnswerError(f"the expression uses {name}(), which is not smooth in the angles; "
                                  "a rotation matrix is built from sin, cos and polynomials only, so "
                                  "write it without sign, Abs, Piecewise, floor, Heaviside, Max or Min")
            raise AnswerError(f"the expression contains {name}, which the checker does not read")
        v = _plain_number(e)
        if v is not None:
            return ["Float", repr(v)] if type(e) is not int else ["Integer", str(e)]
        raise AnswerError(f"got a {_describe(e)}, expected a sympy expression")

    return walk(expr, 0)


def _digits(x) -> float:
    """Decimal digits of a sympy number's numerator and denominator (0 for others)."""
    import sympy as sp

    if isinstance(x, sp.Rational):
        return max(len(str(abs(int(x.p)))), len(str(int(x.q))))
    return 0


def from_tree(tree, symbols: dict | None = None):
    """Rebuild a sympy object from :func:`to_tree` output (pure data in, no eval).

    ``symbols`` maps names to the Symbol objects to use (so answers whose symbols have
    other assumptions match by name); other names become plain real symbols.  Budgets: at most
    ``_MAX_NODES`` nodes, and no number of more than ``_MAX_DIGITS`` digits (a power such as
    ``10**(10**8)`` in a short tree is refused before it is computed).

    A node with a symbol below it is rebuilt as it stands (``evaluate=False``): the tree is the
    structure of an expression sympy had already evaluated, so evaluating it again gives the same
    expression, at many times the cost (seconds for a tree of 18,000 nodes).  Nodes of numbers
    only are evaluated, and their size checked, as before.
    """
    import sympy as sp

    _, from_head = _heads()
    symbols = symbols or {}
    count = [0]

    def build(node, depth):
        count[0] += 1
        if count[0] > _MAX_NODES or depth > 200:
            raise AnswerError("the expression is too large to check")
        if type(node) is not list or not node or type(node[0]) is not str:
            raise AnswerError("malformed expression tree")
        head, rest = node[0], node[1:]
        if head == "Symbol":
            name = _string(rest, 0)
            if not name.isidentifier() or len(name) > 50:
                raise AnswerError(f"bad symbol name {name[:50]!r}")
            return symbols.get(name) or sp.Symbol(name, real=True)
        if head == "Integer":
            return sp.Integer(_int(rest, 0))
        if head == "Rational":
            return sp.Rational(_int(rest, 0), _int(rest, 1))
        if head == "Float":
            return sp.Float(float(_string(rest, 0)))
        if head == "pi":
            return sp.pi
        if head == "E":
            return sp.E
        if head == "I":
            return sp.I
        if head == "Matrix":
            if len(rest) < 2:
                raise AnswerError("malformed matrix tree")
            rows, cols = rest[0], rest[1]
            if type(rows) is not int or type(cols) is not int or not (0 < rows * cols <= 100) \
                    or len(rest) != 2 + rows * cols:
                raise AnswerError("malformed matrix tree")
            return sp.Matrix(rows, cols, [build(x, depth + 1) for x in rest[2:]])
        if head == "Pow":
            if len(rest) != 2:
                raise AnswerError("malformed power in expression tree")
            base, expo = build(rest[0], depth + 1), build(rest[1], depth + 1)
            if isinstance(expo, sp.Number) and isinstance(base, sp.Number) and base != 0:
                size = max(_digits(base), 1) * float(abs(expo))
                if size > _MAX_DIGITS:
                    raise AnswerError("a number in the expression is too large to check")
            elif isinstance(expo, sp.Number) and abs(expo) > 1000:
                raise AnswerError("a power in the expression is too large to check")
            return sp.Pow(base, expo, evaluate=_numbers(base, expo))
        if head in from_head:
            args = [build(x, depth + 1) for x in rest]
            if head == "Mul" and sum(_digits(a) for a in args) > _MAX_DIGITS:
                # the numbers of a product are multiplied when it is evaluated, a symbol beside them
                # or not: 19,000 factors of 10**199 would be 3.8 million digits
                raise AnswerError("a number in the expression is too large to check")
            value = from_head[head](*args, evaluate=_numbers(*args))
            if _digits(value) > _MAX_DIGITS:
                raise AnswerError("a number in the expression is too large to check")
            return value
        raise AnswerError(f"unknown node {head[:30]!r} in expression tree")

    return build(tree, 0)


def _numbers(*args) -> bool:
    """Whether every argument is a sympy number (no symbol, constant or function below it)."""
    return all(getattr(a, "is_Number", False) for a in args)


def _string(rest, i) -> str:
    if len(rest) <= i or type(rest[i]) is not str or len(rest[i]) > 400:
        raise AnswerError("malformed expression tree")
    return rest[i]


def _int(rest, i) -> int:
    s = _string(rest, i)
    if not (s.lstrip("-").isdigit()) or len(s) > _MAX_DIGITS:
        raise AnswerError("malformed integer in expression tree")
    return int(s)


def _entries(answer):
    """A 3x3 container of expressions as nested lists, or None: lists, tuples, numpy object
    arrays (``np.array(S.rot_z(t)) @ ...``) and sympy N-dim arrays (``sp.Array``)."""
    t = type(answer)
    mod = t.__module__ or ""
    if t is np.ndarray:
        if answer.dtype.kind != "O" or answer.shape != (3, 3):
            return None
        return [[answer[i, j] for j in range(3)] for i in range(3)]
    if mod.startswith("sympy") and t.__name__ in ("ImmutableDenseNDimArray", "MutableDenseNDimArray",
                                                  "ImmutableSparseNDimArray", "MutableSparseNDimArray"):
        if tuple(answer.shape) != (3, 3):
            raise AnswerError(f"expected a 3x3 array, got shape {tuple(answer.shape)}")
        return [[answer[i, j] for j in range(3)] for i in range(3)]
    if t in (list, tuple) and len(answer) == 3 and all(type(r) in (list, tuple) and len(r) == 3
                                                      for r in answer):
        return [list(r) for r in answer]
    return None


def answer_tree(answer):
    """A sympy answer as a tree; a 3x3 container of expressions is read entry by entry.

    ``...`` gives ``"not-attempted"``.  Nested lists are read as rows (as ``sp.Matrix`` reads
    them).  Raises AnswerError.
    """
    if answer is Ellipsis:
        return "not-attempted"
    rows = _entries(answer)
    if rows is not None:
        return ["Matrix", 3, 3, *[to_tree(x) for row in rows for x in row]]
    return to_tree(answer)
