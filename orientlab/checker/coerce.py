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

import math
import numbers

import numpy as np


class AnswerError(ValueError):
    """The answer cannot be read as the expected kind; the message says why."""


_MAX_ITEMS = 10_000
_MAX_NODES = 20_000


def _describe(obj) -> str:
    t = type(obj)
    return t.__name__ if t.__module__ == "builtins" else f"{t.__module__}.{t.__name__}"


def _plain_number(x) -> float | None:
    t = type(x)
    if t is float or t is int:
        return float(x)
    if t is bool or t is np.bool_:
        return None
    if t in (np.float64, np.float32, np.float16, np.int64, np.int32, np.int16, np.int8,
             np.uint64, np.uint32, np.uint16, np.uint8):
        return float(x)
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
        if base.dtype.kind in "iuf":
            budget[0] -= base.size
            return np.array(base, dtype=np.float64, copy=True).tolist()
        if base.dtype.kind == "O":
            return [to_nested(e, depth + 1, budget) for e in base.tolist()] if base.ndim else \
                to_nested(base.item(), depth + 1, budget)
        raise AnswerError(f"an array of dtype {base.dtype} cannot be read as numbers")
    if type(obj) in (list, tuple):
        if len(obj) > budget[0]:
            raise AnswerError(f"too large: a {type(obj).__name__} of {len(obj)} items")
        return [to_nested(e, depth + 1, budget) for e in obj]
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
        if a.size == math.prod(shape) and a.ndim != len(shape):
            a = a.reshape(shape)
        else:
            raise AnswerError(f"expected {what} of shape {shape}, got shape {a.shape}")
    return a


# --- sympy expressions as trees of plain data -------------------------------------------

def _allowed():
    import sympy as sp

    heads = {
        sp.Add: "Add", sp.Mul: "Mul", sp.Pow: "Pow",
        sp.sin: "sin", sp.cos: "cos", sp.tan: "tan", sp.asin: "asin", sp.acos: "acos",
        sp.atan: "atan", sp.atan2: "atan2", sp.exp: "exp", sp.log: "log", sp.Abs: "Abs",
        sp.sign: "sign",
    }
    return heads, {v: k for k, v in heads.items()}


_HEADS = None


def _heads():
    global _HEADS
    if _HEADS is None:
        _HEADS = _allowed()
    return _HEADS


def to_tree(expr):
    """A sympy expression or Matrix as a tree of tuples, lists, strings and ints.

    Nodes: ``["Symbol", name]``, ``["Integer", "123"]``, ``["Rational", p, q]``,
    ``["Float", "1.5"]``, ``["pi"]``, ``["E"]``, ``[head, child, ...]`` for
    Add, Mul, Pow, sin, cos, ... and ``["Matrix", rows, cols, entry, ...]``.  Only exact
    sympy types are read; anything else raises AnswerError.
    """
    import sympy as sp

    to_head, _ = _heads()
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
        if t in to_head:
            return [to_head[t], *[walk(a, depth + 1) for a in e.args]]
        if t in (sp.Matrix, sp.ImmutableMatrix, sp.MutableDenseMatrix, sp.ImmutableDenseMatrix):
            rows, cols = int(e.shape[0]), int(e.shape[1])
            if rows * cols > 100:
                raise AnswerError(f"a {rows}x{cols} matrix is too large")
            return ["Matrix", rows, cols, *[walk(x, depth + 1) for x in e]]
        if isinstance(e, sp.Basic):
            raise AnswerError(f"the expression contains {t.__name__}, which the checker does not read")
        v = _plain_number(e)
        if v is not None:
            return ["Float", repr(v)] if type(e) is not int else ["Integer", str(e)]
        raise AnswerError(f"got a {_describe(e)}, expected a sympy expression")

    return walk(expr, 0)


def from_tree(tree, symbols: dict | None = None):
    """Rebuild a sympy object from :func:`to_tree` output (pure data in, no eval).

    ``symbols`` maps names to the Symbol objects to use (so answers whose symbols have
    other assumptions match by name); other names become plain real symbols.
    """
    import sympy as sp

    _, from_head = _heads()
    symbols = symbols or {}

    def build(node, depth):
        if depth > 200 or type(node) is not list or not node or type(node[0]) is not str:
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
        if head == "Matrix":
            rows, cols = rest[0], rest[1]
            if type(rows) is not int or type(cols) is not int or not (0 < rows * cols <= 100) \
                    or len(rest) != 2 + rows * cols:
                raise AnswerError("malformed matrix tree")
            return sp.Matrix(rows, cols, [build(x, depth + 1) for x in rest[2:]])
        if head in from_head:
            return from_head[head](*[build(x, depth + 1) for x in rest])
        raise AnswerError(f"unknown node {head[:30]!r} in expression tree")

    return build(tree, 0)


def _string(rest, i) -> str:
    if len(rest) <= i or type(rest[i]) is not str or len(rest[i]) > 400:
        raise AnswerError("malformed expression tree")
    return rest[i]


def _int(rest, i) -> int:
    s = _string(rest, i)
    if not (s.lstrip("-").isdigit()):
        raise AnswerError("malformed integer in expression tree")
    return int(s)


def answer_tree(answer):
    """A sympy answer as a tree; a 3x3 nested list of expressions is read entry by entry.

    ``...`` gives ``"not-attempted"``.  Raises AnswerError.
    """
    if answer is Ellipsis:
        return "not-attempted"
    if isinstance(answer, (list, tuple)) and len(answer) == 3:
        import sympy as sp

        try:
            rows = [[from_tree(to_tree(x)) for x in row] for row in answer]
            return to_tree(sp.Matrix(rows))
        except (AnswerError, TypeError, ValueError):
            pass
    return to_tree(answer)
