"""Input coercion and validation: the one place that turns bad input into a clear ValueError.

Every public function of orientlab passes its array arguments through one of the
``as_*`` helpers below.  They return a C-contiguous ``float64`` array of the
expected trailing shape and raise :class:`ValueError` naming the argument and the
problem (wrong shape, NaN or inf, a zero quaternion or axis, a matrix that is
not a rotation) instead of letting a NaN travel silently.
"""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np

__all__ = [
    "as_array",
    "as_matrix",
    "as_vector",
    "as_quat",
    "as_angles",
    "as_rotation_matrix",
    "defects",
    "rotation_defects",
    "floats",
    "matrix_floats",
    "rotation_floats",
    "blockwise",
    "nonzero_norm",
]

#: Default tolerance for accepting a matrix as a rotation (orthonormality and det).
ROTATION_ATOL = 1e-6

#: Rows per block in batch kernels: small enough that a block's temporaries stay in cache.
BLOCK = 8192

#: The elementary functions, for kernels written once for numpy arrays (NP) and Python floats (PY).
NP = SimpleNamespace(cos=np.cos, sin=np.sin, atan2=np.arctan2, hypot=np.hypot)
PY = SimpleNamespace(cos=math.cos, sin=math.sin, atan2=math.atan2, hypot=math.hypot)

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


def floats(x, n: int):
    """The ``n`` entries of a single finite vector as Python floats, or None.

    The fast path for one rotation (the student's common case): ``x`` a float
    ndarray of shape ``(n,)`` or a list / tuple of ``n`` numbers.  Anything else,
    including NaN or inf, returns None and takes the validating array path.
    """
    if type(x) is np.ndarray:
        if x.shape != (n,) or x.dtype != np.float64:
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
    """The 9 entries (row by row) of a single finite 3x3 float ndarray, or None."""
    if type(R) is not np.ndarray or R.shape != (3, 3) or R.dtype != np.float64:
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
        err, det = rotation_defects(*v)
        if err > atol or det < 0:
            as_rotation_matrix(R, name, atol)
    return v


def blockwise(kernel, out: np.ndarray, *inputs: np.ndarray) -> np.ndarray:
    """Run ``kernel(out_block, *input_blocks)`` over blocks of rows of 2-D+ arrays.

    Splitting a batch of 10^6 rotations into blocks of :data:`BLOCK` keeps every
    temporary of the kernel in cache, which is several times faster than whole-array
    numpy expressions that stream each temporary through memory.
    """
    n = out.shape[0]
    for s in range(0, n, BLOCK):
        kernel(out[s:s + BLOCK], *(x[s:s + BLOCK] for x in inputs))
    return out


def nonzero_norm(a: np.ndarray, name: str, what: str) -> np.ndarray:
    """Euclidean norm over the last axis; ValueError if any norm is zero.

    A norm below 1e-300 counts as zero: dividing by it would overflow.
    """
    n = np.sqrt(np.einsum("...i,...i->...", a, a))
    if (n < 1e-300).any():
        raise ValueError(
            f"{name} has zero length: a zero {what} does not define a rotation"
        )
    return n


def rotation_defects(a, b, c, d, e, f, g, h, i):
    """``(max |R^T R - 1|, det R)`` of the matrix with rows (a b c), (d e f), (g h i).

    Works on Python floats and, entry-wise, on numpy arrays.
    """
    g00 = a * a + d * d + g * g - 1.0
    g11 = b * b + e * e + h * h - 1.0
    g22 = c * c + f * f + i * i - 1.0
    g01 = a * b + d * e + g * h
    g02 = a * c + d * f + g * i
    g12 = b * c + e * f + h * i
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    if isinstance(a, np.ndarray):
        err = np.maximum.reduce([np.abs(x) for x in (g00, g11, g22, g01, g02, g12)])
    else:
        err = max(abs(g00), abs(g11), abs(g22), abs(g01), abs(g02), abs(g12))
    return err, det


def _defects_block(out, R):
    err, det = rotation_defects(*np.ascontiguousarray(R.reshape(-1, 9).T))
    out[:, 0] = err
    out[:, 1] = det


def defects(R: np.ndarray):
    """``(max |R^T R - 1|, det R)`` per matrix of a float array of shape ``(..., 3, 3)``."""
    flat = R.reshape(-1, 3, 3)
    out = blockwise(_defects_block, np.empty((flat.shape[0], 2)), flat)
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
