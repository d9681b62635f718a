"""Input coercion and validation: the one place that turns bad input into a clear ValueError.

Every public function of orientlab passes its array arguments through one of the
``as_*`` helpers below.  They return a C-contiguous ``float64`` array of the
expected trailing shape and raise :class:`ValueError` naming the argument and the
problem (wrong shape, NaN or inf, a zero quaternion or axis, a matrix that is
not a rotation) instead of letting a NaN travel silently.  ``floats``,
``matrix_floats`` and ``rotation_floats`` recognise one finite rotation, which then
takes the kernels' Python-float path (:mod:`orientlab._kernels`).
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels as K

__all__ = [
    "as_array",
    "as_matrix",
    "as_vector",
    "as_quat",
    "as_angles",
    "as_rotation_matrix",
    "defects",
    "floats",
    "matrix_floats",
    "rotation_floats",
    "nonzero_norm",
    "scalar_or_array",
    "axis_angle_floats",
    "as_axis_angle",
]

#: Default tolerance for accepting a matrix as a rotation (orthonormality and det).
ROTATION_ATOL = 1e-6


def _shape_text(tail: tuple[int, ...]) -> str:
    return "(..., " + ", ".join(str(n) for n in tail) + ")" if tail else "(...)"


def as_array(x, name: str, tail: tuple[int, ...] = (), what: str = "array") -> np.ndarray:
    """Return ``x`` as a finite float64 array whose last dimensions are ``tail``.

    Raises
    ------
    ValueError
        If ``x`` is not numeric, has the wrong trailing shape, or holds NaN / inf.
    """
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"{name} must be a numeric {what} of shape {_shape_text(tail)}; "
            f"could not read a {type(x).__name__} as numbers ({exc})"
        ) from None
    if tail and (a.ndim < len(tail) or a.shape[a.ndim - len(tail):] != tail):
        raise ValueError(
            f"Expected {name} to be a {what} of shape {_shape_text(tail)}, got shape {a.shape}"
        )
    if not np.isfinite(a).all():
        bad = "NaN" if np.isnan(a).any() else "inf"
        raise ValueError(f"{name} contains {bad}; every entry of the {what} must be finite")
    return a


def as_matrix(R, name: str = "R") -> np.ndarray:
    """A finite float array of shape ``(..., 3, 3)``."""
    return as_array(R, name, (3, 3), "3x3 matrix")


def as_vector(v, name: str = "x") -> np.ndarray:
    """A finite float array of shape ``(..., 3)``."""
    return as_array(v, name, (3,), "3-vector")


def as_quat(q, name: str = "q") -> np.ndarray:
    """A finite float array of shape ``(..., 4)`` (scalar-first quaternion)."""
    return as_array(q, name, (4,), "quaternion [q0, q1, q2, q3]")


def as_angles(a, name: str = "angle") -> np.ndarray:
    """A finite float array of any shape (angles in radians)."""
    return as_array(a, name, (), "angle")


#: The dtypes of a single ndarray that the fast path reads as Python floats: every value of
#: them is a float64 exactly, as the array path (``np.asarray(x, dtype=np.float64)``) reads it.
FAST_DTYPES = (np.dtype(np.float64), np.dtype(np.float32))


def floats(x, n: int):
    """The ``n`` entries of a single finite vector as Python floats, or None.

    The fast path for one rotation (the student's common case): ``x`` a float
    ndarray (:data:`FAST_DTYPES`) of shape ``(n,)`` or a list / tuple of ``n`` numbers.
    Anything else, including NaN or inf, returns None and takes the validating array path.
    """
    if type(x) is np.ndarray:
        if x.shape != (n,) or x.dtype not in FAST_DTYPES:
            return None
        v = x.tolist()
    elif type(x) in (list, tuple) and len(x) == n:
        try:
            v = [float(e) for e in x]
        except (TypeError, ValueError):
            return None
    else:
        return None
    t = sum(v)
    return v if t - t == 0.0 else None


def matrix_floats(R):
    """The 9 entries (row by row) of a single finite 3x3 float ndarray (:data:`FAST_DTYPES`), or
    None."""
    if type(R) is not np.ndarray or R.shape != (3, 3) or R.dtype not in FAST_DTYPES:
        return None
    v = R.ravel().tolist()
    t = sum(v)
    return v if t - t == 0.0 else None


def rotation_floats(R, name: str = "R", atol: float = ROTATION_ATOL):
    """The 9 floats of a single valid rotation matrix, or None (take the array path).

    Raises the same ValueError as :func:`as_rotation_matrix` for a single bad matrix.
    """
    v = matrix_floats(R)
    if v is not None:
        err, det = K.defects(*v, K.PY)
        if err > atol or det < 0:
            as_rotation_matrix(R, name, atol)
    return v


def axis_angle_floats(axis, angle):
    """``(x, y, z, angle)`` as Python floats with the axis normalised, for one finite non-zero
    axis and one finite angle (the fast path); None otherwise."""
    v = floats(axis, 3)
    if v is None or not isinstance(angle, (float, int)) or isinstance(angle, bool) \
            or not math.isfinite(angle):
        return None
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    return None if n < K.TINY else (v[0] / n, v[1] / n, v[2] / n, float(angle))


def as_axis_angle(axis, angle):
    """Unit axes of shape (..., 3) and angles, checked, with their broadcast shape."""
    axis = as_vector(axis, "axis")
    angle = as_angles(angle, "angle")
    v = axis / nonzero_norm(axis, "axis", "axis")[..., None]
    return v, angle, np.broadcast_shapes(v.shape[:-1], angle.shape)


def scalar_or_array(x):
    """A result of one rotation as a Python ``float``, of a batch as the ndarray.

    orientlab's rule for scalar results (angles, norms, distances): one rotation in, a plain
    float out (what ``math`` and a student's own code return); a batch in, an array out.
    """
    return float(x) if np.ndim(x) == 0 else x


def nonzero_norm(a: np.ndarray, name: str, what: str) -> np.ndarray:
    """Euclidean norm over the last axis; ValueError if any norm is zero.

    A norm below ``_kernels.TINY`` counts as zero: dividing by it would overflow.
    """
    n = np.sqrt(np.einsum("...i,...i->...", a, a))
    if (n < K.TINY).any():
        raise ValueError(
            f"{name} has zero length: a zero {what} does not define a rotation"
        )
    return n


def _defects_block(out, R):
    err, det = K.defects(*K.columns(R.reshape(-1, 9)), K.NP)
    out[:, 0] = err
    out[:, 1] = det


def defects(R: np.ndarray):
    """``(max |R^T R - 1|, det R)`` per matrix of a float array of shape ``(..., 3, 3)``."""
    flat = R.reshape(-1, 3, 3)
    out = K.blockwise(_defects_block, np.empty((flat.shape[0], 2)), flat)
    return out[:, 0].reshape(R.shape[:-2]), out[:, 1].reshape(R.shape[:-2])


def _index(flat: int, shape: tuple[int, ...]) -> tuple[int, ...]:
    """The multi-index of a flat position, as plain ints (for messages)."""
    return tuple(int(i) for i in np.unravel_index(flat, shape))


def as_rotation_matrix(R, name: str = "R", atol: float = ROTATION_ATOL) -> np.ndarray:
    """A float array of shape ``(..., 3, 3)`` whose matrices are rotations within ``atol``.

    Raises
    ------
    ValueError
        If a matrix is a reflection (det = -1) or is not orthonormal; the
        message says which and by how much.
    """
    R = as_matrix(R, name)
    err, det = defects(R)
    worst = int(np.argmax(err)) if err.ndim else 0
    where = "" if err.ndim == 0 else f" (matrix {_index(worst, err.shape)})"
    e = float(err.reshape(-1)[worst])
    if e > atol:
        d = float(det.reshape(-1)[worst])
        raise ValueError(
            f"{name} is not a rotation matrix{where}: it is not orthonormal, "
            f"max |R^T R - 1| = {e:.3g} > atol = {atol:g} (det = {d:.6g}); "
            "orientlab.project_to_so3 returns the nearest rotation"
        )
    reflected = det < 0
    if reflected.any():
        idx = np.argmax(reflected.reshape(-1))
        where = "" if det.ndim == 0 else f" (matrix {_index(idx, det.shape)})"
        raise ValueError(
            f"{name} is not a rotation matrix{where}: det({name}) = "
            f"{float(det.reshape(-1)[idx]):.6g}: this is a reflection, not a rotation "
            "(a rotation has det = +1)"
        )
    return R
