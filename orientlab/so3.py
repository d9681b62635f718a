r"""Rotation matrices and the group SO(3).

Lecture slides "Orientation" and "Principal rotations":
:math:`SO(3) = \{R \in \mathbb{R}^{3\times 3} \mid R R^T = 1, \det R = 1\}`.

Glossary of argument names
--------------------------
R, M : array_like, shape (..., 3, 3)
    ``R`` a rotation matrix, ``M`` any 3x3 matrix.
v, x : array_like, shape (..., 3)
    a vector.
t, angle : array_like, shape (...)
    an angle in radians.

Conventions: a rotation matrix ``R_ab`` is the orientation of frame b relative
to frame a; its columns are b's basis vectors written in a, and it maps points
``x^a = R_ab x^b``.
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels as K
from ._arrays import (
    ROTATION_ATOL,
    as_angles,
    as_matrix,
    as_rotation_matrix,
    as_vector,
    defects,
    scalar_or_array,
)

__all__ = [
    "rot_x",
    "rot_y",
    "rot_z",
    "hat",
    "vee",
    "is_rotation_matrix",
    "project_to_so3",
    "angle_between",
    "random_rotations",
]


def _principal(t, axis: int, name: str) -> np.ndarray:
    """Check, then the kernel: one angle on floats, a batch on arrays."""
    if isinstance(t, (float, int)) and not isinstance(t, bool) and math.isfinite(t):
        return K.matrix(K.principal(axis, math.cos(t), math.sin(t)))
    t = as_angles(t, name)
    R = np.empty(t.shape + (3, 3))
    K.store_last(R.reshape(t.shape + (9,)), K.principal(axis, np.cos(t), np.sin(t)))
    return R


def rot_x(t) -> np.ndarray:
    r"""Principal rotation about the x axis (lecture slide "Principal rotations").

    .. math::
        R_x(\theta) = \begin{bmatrix} 1 & 0 & 0 \\ 0 & \cos\theta & -\sin\theta \\
                      0 & \sin\theta & \cos\theta \end{bmatrix}

    Parameters
    ----------
    t : array_like, shape (...)
        Angle in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import rot_x
    >>> np.allclose(rot_x(np.pi / 2) @ [0, 1, 0], [0, 0, 1])
    True
    >>> rot_x([0.1, 0.2]).shape
    (2, 3, 3)
    """
    return _principal(t, 0, "t")


def rot_y(t) -> np.ndarray:
    r"""Principal rotation about the y axis (lecture slide "Principal rotations").

    .. math::
        R_y(\theta) = \begin{bmatrix} \cos\theta & 0 & \sin\theta \\ 0 & 1 & 0 \\
                      -\sin\theta & 0 & \cos\theta \end{bmatrix}

    Parameters
    ----------
    t : array_like, shape (...)
        Angle in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import rot_y
    >>> np.allclose(rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0])
    True
    """
    return _principal(t, 1, "t")


def rot_z(t) -> np.ndarray:
    r"""Principal rotation about the z axis (lecture slide "Principal rotations").

    .. math::
        R_z(\theta) = \begin{bmatrix} \cos\theta & -\sin\theta & 0 \\
                      \sin\theta & \cos\theta & 0 \\ 0 & 0 & 1 \end{bmatrix}

    Parameters
    ----------
    t : array_like, shape (...)
        Angle in radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import rot_z
    >>> np.allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0])
    True
    """
    return _principal(t, 2, "t")


def hat(v) -> np.ndarray:
    r"""Skew-symmetric matrix of a vector, :math:`v^\wedge` (lecture slide "Axis angle").

    .. math::
        v^\wedge = \begin{bmatrix} 0 & -v_3 & v_2 \\ v_3 & 0 & -v_1 \\ -v_2 & v_1 & 0
                   \end{bmatrix}, \qquad v^\wedge x = v \times x

    Parameters
    ----------
    v : array_like, shape (..., 3)

    Returns
    -------
    S : ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import hat
    >>> v, x = np.array([1.0, 2.0, 3.0]), np.array([-1.0, 0.5, 2.0])
    >>> np.allclose(hat(v) @ x, np.cross(v, x))
    True
    """
    v = as_vector(v, "v")
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1] = -v[..., 2]
    S[..., 0, 2] = v[..., 1]
    S[..., 1, 0] = v[..., 2]
    S[..., 1, 2] = -v[..., 0]
    S[..., 2, 0] = -v[..., 1]
    S[..., 2, 1] = v[..., 0]
    return S


def vee(S, atol: float = 1e-9) -> np.ndarray:
    r"""The vector of a skew-symmetric matrix, the inverse of :func:`hat`.

    Parameters
    ----------
    S : array_like, shape (..., 3, 3)
        Skew-symmetric: :math:`S^T = -S` within ``atol``.
    atol : float
        Tolerance on ``max |S + S^T|``.

    Returns
    -------
    v : ndarray, shape (..., 3)
        ``[S[2, 1], S[0, 2], S[1, 0]]``

    Raises
    ------
    ValueError
        If ``S`` is not skew-symmetric.

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import hat, vee
    >>> vee(hat([1.0, 2.0, 3.0]))
    array([1., 2., 3.])
    """
    S = as_matrix(S, "S")
    asym = np.abs(S + np.swapaxes(S, -1, -2)).max() if S.size else 0.0
    if asym > atol:
        raise ValueError(
            f"S is not skew-symmetric: max |S + S^T| = {asym:.3g} > atol = {atol:g}; "
            "vee expects a matrix of the form hat(v)"
        )
    return np.stack([S[..., 2, 1], S[..., 0, 2], S[..., 1, 0]], axis=-1)


def is_rotation_matrix(R, atol: float = ROTATION_ATOL):
    r"""Whether ``R`` is in SO(3): :math:`R^T R = 1` within ``atol`` and :math:`\det R = +1`.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
    atol : float
        Tolerance on every entry of :math:`R^T R - 1` and on :math:`\det R - 1`.

    Returns
    -------
    bool or ndarray of bool, shape (...)
        False for a reflection (det = -1) and for NaN or inf entries.

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import is_rotation_matrix, rot_z
    >>> bool(is_rotation_matrix(rot_z(0.3)))
    True
    >>> bool(is_rotation_matrix(np.diag([1.0, 1.0, -1.0])))   # a reflection
    False
    """
    try:
        M = np.asarray(R, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"R must be a numeric 3x3 matrix of shape (..., 3, 3) ({exc})") from None
    if M.ndim < 2 or M.shape[-2:] != (3, 3):
        raise ValueError(f"Expected R to be a 3x3 matrix of shape (..., 3, 3), got shape {M.shape}")
    finite = np.isfinite(M).all(axis=(-2, -1))
    M = np.where(finite[..., None, None], M, 0.0)
    err, det = defects(M)
    ok = (err <= atol) & (np.abs(det - 1.0) <= atol) & finite
    return bool(ok) if ok.ndim == 0 else ok


def project_to_so3(M) -> np.ndarray:
    r"""The rotation nearest to ``M`` in the Frobenius norm (lecture slide "Composition").

    .. math::
        M = U S V^T \;\Rightarrow\; R = U \,\mathrm{diag}(1, 1, \det(U V^T))\, V^T

    The lecture's ``U V^T`` alone is orthogonal but has det = -1 whenever ``M``
    is closer to a reflection; the det correction keeps the result in SO(3).

    Parameters
    ----------
    M : array_like, shape (..., 3, 3)
        Any finite matrix, e.g. a long product of rotations that drifted.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        A rotation matrix (det = +1).

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import project_to_so3, is_rotation_matrix
    >>> M = np.diag([1.0, 1.0, -1.0])          # plain U V^T would return this reflection
    >>> R = project_to_so3(M)
    >>> bool(is_rotation_matrix(R)), round(float(np.linalg.det(R)), 12)
    (True, 1.0)
    """
    M = as_matrix(M, "M")
    U, _, Vt = np.linalg.svd(M)
    d = np.sign(np.linalg.det(U) * np.linalg.det(Vt))
    d = np.where(d == 0, 1.0, d)
    U = U.copy()
    U[..., :, 2] *= d[..., None]
    return U @ Vt


def angle_between(R1, R2) -> np.ndarray:
    r"""Geodesic distance between two rotations: the angle of :math:`R_1^T R_2`.

    .. math::
        \theta = \operatorname{atan2}\!\left(\tfrac12\|(A - A^T)^\vee\|,\;
                 \tfrac12(\operatorname{tr} A - 1)\right), \quad A = R_1^T R_2

    The atan2 form is accurate near 0 and near pi, where ``arccos`` is not.

    Parameters
    ----------
    R1, R2 : array_like, shape (..., 3, 3)
        Rotation matrices (validated), broadcast against each other.

    Returns
    -------
    angle : float or ndarray, shape (...)
        In radians, in [0, pi].

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import angle_between, rot_x
    >>> round(float(angle_between(rot_x(0.1), rot_x(0.4))), 12)
    0.3
    """
    R1 = as_rotation_matrix(R1, "R1")
    R2 = as_rotation_matrix(R2, "R2")
    A = np.matmul(np.swapaxes(R1, -1, -2), R2)
    w = np.stack([A[..., 2, 1] - A[..., 1, 2], A[..., 0, 2] - A[..., 2, 0],
                  A[..., 1, 0] - A[..., 0, 1]], axis=-1)
    s = 0.5 * np.linalg.norm(w, axis=-1)
    c = 0.5 * (A[..., 0, 0] + A[..., 1, 1] + A[..., 2, 2] - 1.0)
    return scalar_or_array(np.arctan2(s, c))


def random_rotations(n=None, rng=None) -> np.ndarray:
    """Rotation matrices drawn uniformly (Haar measure) from SO(3).

    A normalised 4D standard normal vector is a uniform unit quaternion
    (Shoemake 1992); its matrix is a uniform rotation.

    Parameters
    ----------
    n : int or tuple of int, optional
        How many; ``None`` returns a single matrix of shape (3, 3).
    rng : numpy.random.Generator or int, optional
        Random generator or seed.

    Returns
    -------
    R : ndarray, shape (3, 3) or (n, 3, 3)

    Examples
    --------
    >>> from orientlab import random_rotations, is_rotation_matrix
    >>> R = random_rotations(5, rng=0)
    >>> R.shape, bool(is_rotation_matrix(R).all())
    ((5, 3, 3), True)
    """
    from .quaternion import matrix_from_quat

    rng = np.random.default_rng(rng)
    if n is not None:
        shape = (n,) if np.isscalar(n) else tuple(n)
        if any(int(k) != k or k < 0 for k in shape):
            raise ValueError(f"n must be a non-negative integer or a tuple of them, got {n!r}")
    else:
        shape = ()
    return matrix_from_quat(rng.standard_normal(shape + (4,)))
