"""What an answer may be, and when two answers are the same: one place for shapes and tolerances.

An exercise's answer is one of three kinds (``Exercise.kind``; the objects that read, judge and
name each are :mod:`orientlab.checker.answers`):

* ``"sympy"``: a 3x3 symbolic matrix, judged by :mod:`orientlab.checker.symbolic_judge`;
* ``"value"``: numbers typed or computed in a cell (e.g. a reflection matrix);
* ``"function"``: a function the checker calls on its test inputs.

Values and function results are read as one of the *outputs* below, each owning its shape,
its reading (what a student may return), its equivalence and its tolerance.  docs/checker.md's
"Answer kinds and tolerances" table is this module in words.

========== =============== ============================================= ===========
output     shape           same when                                     tolerance
========== =============== ============================================= ===========
matrix     (3, 3)          rotations: geodesic angle; others: entries    1e-8 rad
vector     (3,)            entries (relative to the largest)             1e-8
quaternion (4,)            q or -q (the double cover)                    1e-8
quat-exact (4,)            entries (a product is not sign-free)          1e-8
rpy        (3,)            the matrices Rz(y) Ry(p) Rx(r) (lock-safe)    1e-8 rad
axis-angle (axis, angle)   unit axis; the matrices (v, phi) ~ (-v, -phi) 1e-8 rad
========== =============== ============================================= ===========

Typed values (``"value"``) use 1e-6: eight digits typed by hand are right.  Function results at
inputs near a singularity of the map (probes tagged "near singular") use :data:`CONDITIONED`,
1e-6: the most a correct double-precision method may lose there, with a margin.  Every tolerance
is named once, in :mod:`orientlab.checker.tolerances`.  A 3-vector may come
as shape (3,), (3, 1) or (1, 3); an angle as a float or a one-element array; complex arrays with
a zero imaginary part are read as real.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from orientlab.axis_angle import matrix_from_axis_angle
from orientlab.euler import matrix_from_rpy

from .coerce import AnswerError, to_float_array
from .tolerances import COMPUTED, CONDITIONED, LOW_PRECISION, ORTHONORMAL, TYPED, UNIT

__all__ = ["COMPUTED", "CONDITIONED", "LOW_PRECISION", "OUTPUTS", "TYPED", "Output", "decade",
           "output_of", "plain"]


def decade(x: float) -> str:
    """A tolerance as the messages write it: 1e-4, 1e-08 -> 1e-8."""
    mantissa, exponent = f"{x:.0e}".split("e")
    return f"{mantissa}e{int(exponent)}"


@dataclass(frozen=True)
class Output:
    """One kind of numeric result: its name, shape, description, tolerance, and the noun a
    message calls it by ("your quaternion")."""

    name: str
    shape: tuple
    what: str
    tol: float = COMPUTED
    noun: str = "result"

    def read(self, nested) -> np.ndarray:
        """A float array of ``shape`` from plain data; AnswerError says what was expected."""
        return to_float_array(nested, self.shape, self.what)

    def same(self, a: np.ndarray, b: np.ndarray, tol: float | None = None) -> bool:
        """Whether ``a`` is the reference ``b``, within ``tol`` (default: this output's)."""
        tol = self.tol if tol is None else tol
        if not np.isfinite(a).all():
            return False
        return float(np.abs(a - b).max()) <= tol * max(1.0, float(np.abs(b).max()))

    def with_tol(self, tol: float) -> Output:
        return replace(self, tol=tol)


def _rotation_defect(m: np.ndarray) -> float:
    """max |m^T m - 1| for a 3x3 matrix with det > 0, else inf (the test of is_rotation_matrix,
    without its input checks: it runs for every output judged)."""
    if np.linalg.det(m) <= 0:
        return np.inf
    return float(np.abs(m.T @ m - _EYE).max())


def _geodesic(a: np.ndarray, b: np.ndarray) -> float:
    """The angle of a^T b, by atan2 (accurate near 0 and near pi): angle_between's formula."""
    d = a.T @ b
    s = 0.5 * np.sqrt((d[2, 1] - d[1, 2]) ** 2 + (d[0, 2] - d[2, 0]) ** 2 + (d[1, 0] - d[0, 1]) ** 2)
    return float(np.arctan2(s, 0.5 * (np.trace(d) - 1.0)))


_EYE = np.eye(3)


@dataclass(frozen=True)
class MatrixOutput(Output):
    def same(self, a, b, tol=None):
        """Rotations by the geodesic angle from the nearest rotation to ``a`` (U V^T), when ``a``
        is orthonormal to within 2 tol; other matrices entry by entry (a matrix that is not
        orthonormal, like the first-order I + phi v^, is not forgiven by the projection)."""
        tol = self.tol if tol is None else tol
        if not np.isfinite(a).all():
            return False
        if _rotation_defect(b) <= ORTHONORMAL and _rotation_defect(a) <= 2 * tol:
            U, _, Vt = np.linalg.svd(a)
            return _geodesic(U @ Vt, b) <= tol
        return super().same(a, b, tol)


@dataclass(frozen=True)
class QuaternionOutput(Output):
    def same(self, a, b, tol=None):
        return super().same(a, b, tol) or super().same(-a, b, tol)


@dataclass(frozen=True)
class RpyOutput(Output):
    def same(self, a, b, tol=None):
        tol = self.tol if tol is None else tol
        if not np.isfinite(a).all() or np.abs(a).max() > 1e6:
            return False
        return _geodesic(matrix_from_rpy(*a), matrix_from_rpy(*b)) <= tol


@dataclass(frozen=True)
class AxisAngleOutput(Output):
    """An (axis, angle) pair, read as four numbers ``[v1, v2, v3, phi]``."""

    def read(self, nested):
        if type(nested) is list and len(nested) == 2:
            axis = np.array(_flat(nested[0]), dtype=float)
            angle = np.array(_flat(nested[1]), dtype=float)
            if axis.size == 3 and angle.size == 1:
                return np.r_[axis, angle]
            raise AnswerError(f"expected {self.what}: an axis of 3 numbers and one angle, got "
                              f"{axis.size} and {angle.size} numbers")
        flat = _flat(nested)
        if len(flat) == 4:
            return np.array(flat, dtype=float)
        raise AnswerError(f"expected {self.what}, for example `return axis, angle`")

    def same(self, a, b, tol=None):
        tol = self.tol if tol is None else tol
        if not np.isfinite(a).all() or abs(float(np.linalg.norm(a[:3])) - 1.0) > UNIT \
                or abs(a[3]) > 1e6:
            return False
        A = matrix_from_axis_angle(a[:3], a[3])
        return _geodesic(A, matrix_from_axis_angle(b[:3], b[3])) <= tol


def _flat(nested) -> list:
    if type(nested) is list:
        return [x for item in nested for x in _flat(item)]
    if type(nested) is float:
        return [nested]
    raise AnswerError("expected numbers")


OUTPUTS = {
    "matrix": MatrixOutput("matrix", (3, 3), "a 3x3 matrix", noun="matrix"),
    "vector": Output("vector", (3,), "a 3-vector", noun="vector"),
    "quaternion": QuaternionOutput("quaternion", (4,), "a quaternion [q0, q1, q2, q3]",
                                   noun="quaternion"),
    "quaternion-exact": Output("quaternion-exact", (4,), "a quaternion [q0, q1, q2, q3]",
                               noun="quaternion"),
    "rpy": RpyOutput("rpy", (3,), "three angles (roll, pitch, yaw)", noun="roll-pitch-yaw triple"),
    "axis-angle": AxisAngleOutput("axis-angle", (4,), "a pair (axis, angle)", noun="axis-angle pair"),
}


def output_of(ex) -> Output:
    """The output kind of an exercise, with the tolerance its kind of answer is judged to (the
    typed-value tolerance for ``"value"`` answers)."""
    return ex.answer_kind.output(ex)


def plain(value) -> np.ndarray:
    """A reference output as one flat float array (an (axis, angle) pair becomes four numbers)."""
    if isinstance(value, tuple) and len(value) == 2 and np.ndim(value[0]) == 1:
        return np.r_[np.asarray(value[0], float), float(value[1])]
    return np.asarray(value, dtype=float)
