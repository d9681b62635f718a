r"""Axis-angle (lecture slides "Other representations - Axis angle").

Euler's rotation theorem: every rotation is a rotation by an angle
:math:`\phi` about an axis :math:`\mathbf{v}`.  The pair is not unique:
:math:`(\mathbf{v}, \phi) \sim (-\mathbf{v}, -\phi) \sim (\mathbf{v}, \phi + 2\pi)`,
and at :math:`\phi = 0` every axis describes the identity.

Glossary of argument names
--------------------------
axis : array_like, shape (..., 3)
    rotation axis; normalised for you, must not be zero.
angle : array_like, shape (...)
    radians.
R : array_like, shape (..., 3, 3)
    rotation matrix.
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels as K
from ._arrays import ROTATION_ATOL, as_axis_angle, axis_angle_floats, rotation_floats

__all__ = ["matrix_from_axis_angle", "axis_angle_from_matrix"]


def matrix_from_axis_angle(axis, angle) -> np.ndarray:
    r"""Rodrigues' formula (lecture slide "Axis angle").

    .. math::
        R = \cos\phi\, \mathbf{1} + (1 - \cos\phi)\, \mathbf{v}\mathbf{v}^T
            + \sin\phi\, \mathbf{v}^\wedge

    ``1 - cos(phi)`` is evaluated as ``2 sin^2(phi / 2)``, which keeps full
    relative accuracy for small angles.

    Parameters
    ----------
    axis : array_like, shape (..., 3)
        Non-zero; normalised for you.
    angle : array_like, shape (...)
        Radians, broadcast against ``axis[..., 0]``.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import matrix_from_axis_angle, rot_y
    >>> np.allclose(matrix_from_axis_angle([0, 1, 0], 0.7), rot_y(0.7))
    True
    """
    one = axis_angle_floats(axis, angle)
    if one is not None:
        return K.matrix(K.rodrigues(*one, K.PY))
    v, angle, shape = as_axis_angle(axis, angle)
    R = np.empty(shape + (3, 3))
    K.store_last(R.reshape(shape + (9,)), K.rodrigues(v[..., 0], v[..., 1], v[..., 2], angle, K.NP))
    return R


def axis_angle_from_matrix(R, atol: float = ROTATION_ATOL):
    r"""Axis and angle of a rotation matrix, the inverse of Rodrigues' formula.

    Computed through the quaternion (Markley's method, then
    :math:`\phi = 2\operatorname{atan2}(\|\mathbf{q}\|, q_0)`), which stays
    accurate at :math:`\phi = 0` and at exactly :math:`\phi = \pi`, where the
    textbook :math:`\arccos((\operatorname{tr}R - 1)/2)` and
    :math:`(R - R^T)^\vee / (2\sin\phi)` both lose all precision.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (checked: orthonormal within ``atol``, det = +1).
    atol : float
        Tolerance of the rotation check.

    Returns
    -------
    axis : ndarray, shape (..., 3)
        Unit axis; ``[1, 0, 0]`` for the identity.  At angle pi, ``axis`` and
        ``-axis`` are the same rotation; the first non-zero component is positive.
    angle : float or ndarray, shape (...)
        In [0, pi].

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import axis_angle_from_matrix, rot_z
    >>> axis, angle = axis_angle_from_matrix(rot_z(-0.5))
    >>> np.allclose(axis, [0, 0, -1]), round(float(angle), 12)
    (True, 0.5)
    """
    from .quaternion import axis_angle_from_quat, quat_from_matrix

    v = rotation_floats(R, "R", atol)
    if v is not None:
        w, x, y, z = K.markley(*v, K.PY)
        s = math.sqrt(x * x + y * y + z * z)
        if s == 0.0:
            return np.array([1.0, 0.0, 0.0]), 0.0
        return np.array([x / s, y / s, z / s]), 2.0 * math.atan2(s, w)
    return axis_angle_from_quat(quat_from_matrix(R, atol))
