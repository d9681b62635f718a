r"""Unit quaternions (lecture slides "Other representations - Unit quaternions").

A quaternion :math:`q = q_0 + q_1 i + q_2 j + q_3 k` with
:math:`i^2 = j^2 = k^2 = ijk = -1` is stored **scalar-first** as
``[q0, q1, q2, q3]``.  SciPy, ROS and Eigen's storage put the scalar last:
convert with :func:`quat_to_xyzw` / :func:`quat_from_xyzw`.

A unit quaternion ``q_ab`` and the matrix ``R_ab = matrix_from_quat(q_ab)`` are
the same rotation; points map as :math:`p^a = q_{ab}\, p^b\, q_{ab}^*`
(the lecture's slide writes ``p^b = q_ab p^a q_ab*``, which contradicts
``x^a = R_ab x^b``; see notebook 06).  ``q`` and ``-q`` are the same rotation
(the double cover).

Glossary of argument names
--------------------------
p, q : array_like, shape (..., 4)
    quaternions, scalar first.
R : array_like, shape (..., 3, 3)
    a rotation matrix.
x : array_like, shape (..., 3)
    a point or vector.
axis : array_like, shape (..., 3)
    a rotation axis (normalised for you; must not be zero).
angle : array_like, shape (...)
    radians.
"""

from __future__ import annotations

import numpy as np

from . import _kernels as K
from ._arrays import (
    ROTATION_ATOL,
    as_axis_angle,
    as_quat,
    as_rotation_matrix,
    as_vector,
    axis_angle_floats,
    floats,
    nonzero_norm,
    rotation_floats,
    scalar_or_array,
)

__all__ = [
    "quat_multiply",
    "quat_conjugate",
    "quat_inverse",
    "quat_norm",
    "quat_normalize",
    "quat_rotate",
    "matrix_from_quat",
    "quat_from_matrix",
    "quat_from_axis_angle",
    "axis_angle_from_quat",
    "quat_to_xyzw",
    "quat_from_xyzw",
    "canonical_quat",
]


def quat_multiply(p, q) -> np.ndarray:
    r"""Hamilton product :math:`p q` (16 multiplications, 12 additions).

    .. math::
        p q = \bigl(p_0 q_0 - \mathbf{p}\cdot\mathbf{q},\;
              p_0 \mathbf{q} + q_0 \mathbf{p} + \mathbf{p} \times \mathbf{q}\bigr)

    With ``q_ac = quat_multiply(q_ab, q_bc)`` the composition follows the same
    index rule as ``R_ac = R_ab R_bc``.

    Parameters
    ----------
    p, q : array_like, shape (..., 4)
        Scalar-first quaternions, broadcast against each other.

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    >>> from orientlab import quat_multiply
    >>> i, j = [0, 1, 0, 0], [0, 0, 1, 0]
    >>> quat_multiply(i, j)        # i j = k
    array([0., 0., 0., 1.])
    """
    pf, qf = floats(p, 4), floats(q, 4)
    if pf is not None and qf is not None:
        return np.array(K.hamilton(*pf, *qf))
    p = as_quat(p, "p")
    q = as_quat(q, "q")
    out = np.empty(np.broadcast_shapes(p.shape, q.shape))
    if p.shape == q.shape:
        K.blockwise(lambda o, a, b: K.store(o, K.hamilton(*K.columns(a), *K.columns(b))),
                    out.reshape(-1, 4), p.reshape(-1, 4), q.reshape(-1, 4))
    else:
        K.store_last(out, K.hamilton(*(p[..., i] for i in range(4)), *(q[..., i] for i in range(4))))
    return out


def quat_conjugate(q) -> np.ndarray:
    r"""Conjugate :math:`q^* = q_0 - q_1 i - q_2 j - q_3 k`.

    For a unit quaternion the conjugate is the inverse rotation.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    >>> from orientlab import quat_conjugate
    >>> quat_conjugate([1.0, 2.0, 3.0, 4.0])
    array([ 1., -2., -3., -4.])
    """
    q = as_quat(q)
    out = -q
    out[..., 0] = q[..., 0]
    return out


def quat_norm(q) -> np.ndarray:
    r"""Norm :math:`\|q\| = \sqrt{q_0^2 + q_1^2 + q_2^2 + q_3^2}`.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    float or ndarray, shape (...)
        A Python float for one quaternion, an array for a batch.

    Examples
    --------
    >>> from orientlab import quat_norm
    >>> float(quat_norm([1.0, 1.0, 1.0, 1.0]))
    2.0
    """
    q = as_quat(q)
    return scalar_or_array(np.sqrt(np.einsum("...i,...i->...", q, q)))


def quat_normalize(q) -> np.ndarray:
    r"""Unit quaternion :math:`q / \|q\|` (the lecture's "normalization").

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Must not be zero.

    Returns
    -------
    ndarray, shape (..., 4)

    Raises
    ------
    ValueError
        For a zero quaternion.

    Examples
    --------
    >>> from orientlab import quat_normalize
    >>> quat_normalize([2.0, 0.0, 0.0, 0.0])
    array([1., 0., 0., 0.])
    """
    q = as_quat(q)
    return q / nonzero_norm(q, "q", "quaternion")[..., None]


def quat_inverse(q) -> np.ndarray:
    r"""Inverse :math:`q^{-1} = q^* / \|q\|^2` (equal to :math:`q^*` for a unit quaternion).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Must not be zero.

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import quat_inverse, quat_multiply
    >>> q = np.array([1.0, 2.0, -1.0, 0.5])
    >>> np.allclose(quat_multiply(q, quat_inverse(q)), [1, 0, 0, 0])
    True
    """
    q = as_quat(q)
    n = nonzero_norm(q, "q", "quaternion")
    out = quat_conjugate(q)
    out /= (n * n)[..., None]
    return out


def quat_rotate(q, x) -> np.ndarray:
    r"""Rotate points: the vector part of :math:`q\, p\, q^*` with :math:`p = 0 + x i + y j + z k`.

    Evaluated as :math:`x + q_0 t + \mathbf{q} \times t`, :math:`t = 2\,\mathbf{q} \times x`
    (the same result as ``matrix_from_quat(q) @ x``, with 15 multiplications).
    A non-unit ``q`` rotates as ``q / |q|`` (each 2 becomes ``2 / |q|^2``).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero quaternion ``q_ab``.
    x : array_like, shape (..., 3)
        Points in frame b, broadcast against ``q``.

    Returns
    -------
    ndarray, shape (..., 3)
        The points in frame a.

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import quat_rotate
    >>> q = [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]       # 90 deg about z
    >>> np.allclose(quat_rotate(q, [1.0, 0.0, 0.0]), [0, 1, 0])
    True
    """
    qf, xf = floats(q, 4), floats(x, 3)
    if qf is not None and xf is not None:
        n2 = qf[0] * qf[0] + qf[1] * qf[1] + qf[2] * qf[2] + qf[3] * qf[3]
        if n2 < K.TINY:
            raise ValueError(_ZERO_QUAT)
        return np.array(K.rotate(*qf, *xf, n2))
    q = as_quat(q)
    x = as_vector(x, "x")
    out = np.empty(np.broadcast_shapes(x.shape[:-1], q.shape[:-1]) + (3,))

    def rotated(out, q, x):
        w, v0, v1, v2 = (q[..., i] for i in range(4))
        n2 = w * w + v0 * v0 + v1 * v1 + v2 * v2
        if n2.min(initial=np.inf) < K.TINY:
            raise ValueError(_ZERO_QUAT)
        K.store(out, K.rotate(w, v0, v1, v2, *(x[..., i] for i in range(3)), n2))

    if q.shape[:-1] == x.shape[:-1]:
        K.blockwise(rotated, out.reshape(-1, 3), q.reshape(-1, 4), x.reshape(-1, 3))
    else:
        rotated(out, q, x)
    return out


def matrix_from_quat(q) -> np.ndarray:
    r"""Rotation matrix of a quaternion (lecture slide "Unit quaternions", indices fixed).

    .. math::
        R = \begin{bmatrix}
        1 - 2(q_2^2 + q_3^2) & 2(q_1 q_2 - q_0 q_3) & 2(q_1 q_3 + q_0 q_2) \\
        2(q_1 q_2 + q_0 q_3) & 1 - 2(q_1^2 + q_3^2) & 2(q_2 q_3 - q_0 q_1) \\
        2(q_1 q_3 - q_0 q_2) & 2(q_2 q_3 + q_0 q_1) & 1 - 2(q_1^2 + q_2^2)
        \end{bmatrix}

    The slide writes the same matrix with indices 1..4 (``q1`` the scalar).
    A non-unit ``q`` is treated as ``q / |q|`` (every 2 becomes ``2 / |q|^2``).

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero, scalar-first.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import matrix_from_quat, rot_z
    >>> q = [np.cos(0.15), 0, 0, np.sin(0.15)]
    >>> np.allclose(matrix_from_quat(q), rot_z(0.3))
    True
    """
    v = floats(q, 4)
    if v is not None:
        n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2] + v[3] * v[3]
        if n2 < K.TINY:
            raise ValueError(_ZERO_QUAT)
        return K.matrix(K.quat_matrix(*v, n2))
    q = as_quat(q)
    R = np.empty(q.shape[:-1] + (3, 3))
    K.blockwise(_matrix_block, R.reshape(-1, 9), q.reshape(-1, 4))
    return R


_ZERO_QUAT = "q has zero length: a zero quaternion does not define a rotation"


def _matrix_block(out, q):
    w, x, y, z = K.columns(q)
    n2 = w * w + x * x + y * y + z * z
    if n2.min() < K.TINY:
        raise ValueError(_ZERO_QUAT)
    K.store(out, K.quat_matrix(w, x, y, z, n2))


def canonical_quat(q) -> np.ndarray:
    """The sign of ``q`` with ``q0 > 0``; at ``q0 = 0`` the first non-zero component is positive.

    ``q`` and ``-q`` are the same rotation; this picks one of them.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    >>> from orientlab import canonical_quat
    >>> canonical_quat([-0.5, 0.5, -0.5, 0.5])
    array([ 0.5, -0.5,  0.5, -0.5])
    >>> canonical_quat([0.0, 0.0, -1.0, 0.0])
    array([0., 0., 1., 0.])
    """
    q = as_quat(q)
    first = np.argmax(q != 0, axis=-1)
    lead = np.take_along_axis(q, first[..., None], axis=-1)
    return np.where(lead < 0, -q, q) + 0.0  # + 0.0 turns -0.0 into 0.0


def quat_from_matrix(R, atol: float = ROTATION_ATOL) -> np.ndarray:
    r"""Unit quaternion of a rotation matrix, canonical sign ``q0 >= 0``.

    Markley's method: of the four candidates (the rows of
    :math:`4 q q^T`, built from the trace and the diagonal), take the one with
    the largest diagonal entry, so no component is ever computed from a square
    root of a small number.  Accurate to rounding for every rotation, including
    angle pi.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (checked: orthonormal within ``atol`` and det = +1).
    atol : float
        Tolerance of the rotation check.

    Returns
    -------
    q : ndarray, shape (..., 4)
        Unit, scalar-first, ``q0 >= 0`` (at ``q0 = 0`` the first non-zero
        component is positive).

    References
    ----------
    F. L. Markley, "Unit quaternion from rotation matrix", J. Guidance,
    Control and Dynamics 31(2), 2008.

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import quat_from_matrix, rot_x
    >>> np.allclose(quat_from_matrix(rot_x(np.pi)), [0, 1, 0, 0])
    True
    """
    v = rotation_floats(R, "R", atol)
    if v is not None:
        return np.array(K.markley(*v, K.PY))
    R = as_rotation_matrix(R, "R", atol)
    q = np.empty(R.shape[:-2] + (4,))
    K.blockwise(lambda o, r: K.store(o, K.markley(*K.columns(r), K.NP)), q.reshape(-1, 4), R.reshape(-1, 9))
    return q


def quat_from_axis_angle(axis, angle) -> np.ndarray:
    r"""Quaternion of a rotation by ``angle`` about ``axis`` (lecture: the half-angle form).

    .. math::
        q_0 = \cos\frac{\phi}{2}, \qquad [q_1, q_2, q_3]^T = \sin\frac{\phi}{2}\, \mathbf{v}

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Non-zero; normalised for you.
    angle : array_like, shape (...)
        Radians, broadcast against ``axis[..., 0]``.

    Returns
    -------
    q : ndarray, shape (..., 4)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import quat_from_axis_angle
    >>> np.allclose(quat_from_axis_angle([0, 0, 2], np.pi), [0, 0, 0, 1])
    True
    """
    one = axis_angle_floats(axis, angle)
    if one is not None:
        return np.array(K.quat_from_axis_angle(*one, K.PY))
    v, angle, shape = as_axis_angle(axis, angle)
    q = np.empty(shape + (4,))
    K.store_last(q, K.quat_from_axis_angle(v[..., 0], v[..., 1], v[..., 2], angle, K.NP))
    return q


def axis_angle_from_quat(q):
    r"""Axis and angle of a quaternion: :math:`\phi = 2\operatorname{atan2}(\|\mathbf{q}\|, q_0)`.

    Parameters
    ----------
    q : array_like, shape (..., 4)
        Non-zero; normalised and given the sign ``q0 >= 0`` first.

    Returns
    -------
    axis : ndarray, shape (..., 3)
        Unit axis; ``[1, 0, 0]`` for the identity, whose axis is arbitrary.
    angle : float or ndarray, shape (...)
        In [0, pi].

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import axis_angle_from_quat
    >>> axis, angle = axis_angle_from_quat([0.0, 0.0, -1.0, 0.0])
    >>> axis, round(float(angle), 12) == round(np.pi, 12)
    (array([0., 1., 0.]), True)
    """
    q = canonical_quat(quat_normalize(q))
    v = q[..., 1:]
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    angle = 2.0 * np.arctan2(s, q[..., 0])
    safe = np.where(s > 0, s, 1.0)
    axis = np.where((s > 0)[..., None], v / safe[..., None], [1.0, 0.0, 0.0])
    return axis, scalar_or_array(angle)


def quat_to_xyzw(q) -> np.ndarray:
    """Reorder scalar-first ``[q0, q1, q2, q3]`` to scalar-last ``[q1, q2, q3, q0]``.

    Scalar-last is the order of SciPy's ``Rotation.as_quat()``, ROS and
    Eigen's coefficient storage.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    >>> from orientlab import quat_to_xyzw
    >>> quat_to_xyzw([1.0, 2.0, 3.0, 4.0])
    array([2., 3., 4., 1.])
    """
    return np.roll(as_quat(q), -1, axis=-1)


def quat_from_xyzw(q) -> np.ndarray:
    """Reorder scalar-last ``[x, y, z, w]`` to orientlab's scalar-first ``[w, x, y, z]``.

    Parameters
    ----------
    q : array_like, shape (..., 4)

    Returns
    -------
    ndarray, shape (..., 4)

    Examples
    --------
    >>> from orientlab import quat_from_xyzw
    >>> quat_from_xyzw([2.0, 3.0, 4.0, 1.0])
    array([1., 2., 3., 4.])
    """
    return np.roll(as_quat(q, "q"), 1, axis=-1)
