"""Input coercion and validation: the one place that turns bad input into a clear ValueError.

Every public function of orientlab passes its array arguments through one of the
``as_*`` helpers below.  They return a C-contiguous ``float64`` array of the
expected trailing shape and raise :class:`ValueError` naming the argument and the
problem (wrong shape, NaN or inf, a zero quaternion or axis, a matrix that is
not a rotation) instead of letting a NaN travel silently.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "as_array",
    "as_matrix",
    "as_vector",
    "as_quat",
    "as_angles",
    "as_rotation_matrix",
    "orthonormality_error",
    "det3",
    "nonzero_norm",
]

#: Default tolerance for accepting a matrix as a rotation (orthonormality and det).
ROTATION_ATOL = 1e-6

_KIND_SHAPE = {"matrix": "(..., 3, 3)", "vector": "(..., 3)", "quaternion": "(..., 4)"}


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


def det3(R: np.ndarray) -> np.ndarray:
    """Determinant of each 3x3 matrix by the rule of Sarrus (much faster than LU on batches)."""
    a, b, c = R[..., 0, 0], R[..., 0, 1], R[..., 0, 2]
    d, e, f = R[..., 1, 0], R[..., 1, 1], R[..., 1, 2]
    g, h, i = R[..., 2, 0], R[..., 2, 1], R[..., 2, 2]
    return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)


def orthonormality_error(R: np.ndarray) -> np.ndarray:
    """``max |R^T R - 1|`` over the entries, per matrix (shape ``(...)``)."""
    G = np.einsum("...ki,...kj->...ij", R, R)
    G[..., 0, 0] -= 1.0
    G[..., 1, 1] -= 1.0
    G[..., 2, 2] -= 1.0
    return np.abs(G).max(axis=(-2, -1))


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
    err = orthonormality_error(R)
    det = det3(R)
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
