r"""Euler angles in all 24 conventions, roll-pitch-yaw and gimbal lock.

Lecture slides "Other representations - Euler angles": any orientation is a
product of three principal rotations, e.g. the roll-pitch-yaw sequence
:math:`R = R_z(\theta_3) R_y(\theta_2) R_x(\theta_1)`; to read Euler angles
you must know the sequence they came from.

The sequence ``seq`` is three axis letters, and **its letter case matters**
(the convention of SciPy's ``Rotation``):

* upper case, e.g. ``"ZYX"``, is **intrinsic**: the axes move with the body.
  ``matrix_from_euler([a, b, c], "ZYX") = Rz(a) @ Ry(b) @ Rx(c)``.
* lower case, e.g. ``"xyz"``, is **extrinsic**: the axes stay fixed in the world.
  ``matrix_from_euler([a, b, c], "xyz") = Rz(c) @ Ry(b) @ Rx(a)``.

So intrinsic ``"ZYX"`` with ``(yaw, pitch, roll)`` and extrinsic ``"xyz"`` with
``(roll, pitch, yaw)`` are the same rotation.  A mixed-case ``seq`` is an error.
There are 12 axis sequences (6 Tait-Bryan such as ``ZYX``, 6 proper Euler such
as ``ZXZ``), each intrinsic or extrinsic: 24 conventions.

Every sequence is singular somewhere (gimbal lock): Tait-Bryan sequences when
the middle angle is :math:`\pm\pi/2`, proper Euler sequences when it is 0 or
:math:`\pi`.  There the first and third angles are not unique (only their sum
or difference is); :func:`euler_from_matrix` still returns a valid solution
that reproduces the matrix to rounding, and warns with :class:`GimbalLockWarning`.

Glossary of argument names
--------------------------
angles : array_like, shape (..., 3)
    in the order of ``seq``, radians unless ``degrees=True``.
seq : str
    three axis letters, all upper case (intrinsic) or all lower case (extrinsic).
R : array_like, shape (..., 3, 3)
    rotation matrix.
roll, pitch, yaw : array_like, shape (...)
    the lecture's ``theta1, theta2, theta3``.
"""

from __future__ import annotations

import math
import warnings
from functools import cache

import numpy as np

from ._arrays import (
    ROTATION_ATOL,
    as_angles,
    as_array,
    as_rotation_matrix,
    floats,
    rotation_floats,
    scalar_or_array,
)
from ._kernels import NP, PY, blockwise, columns, matrix, store

__all__ = [
    "GimbalLockWarning",
    "EULER_SEQUENCES",
    "GIMBAL_LOCK_TOL",
    "matrix_from_euler",
    "euler_from_matrix",
    "matrix_from_rpy",
    "rpy_from_matrix",
    "distance_to_gimbal_lock",
]

_AXIS_SEQS = [a + b + c for a in "XYZ" for b in "XYZ" for c in "XYZ" if a != b and b != c]
#: The 24 valid values of ``seq``: 12 intrinsic (upper case), 12 extrinsic (lower case).
EULER_SEQUENCES = tuple(_AXIS_SEQS + [s.lower() for s in _AXIS_SEQS])

#: :func:`euler_from_matrix` warns when the middle angle is closer than this
#: (radians) to its singular value.
GIMBAL_LOCK_TOL = 1e-7


class GimbalLockWarning(UserWarning):
    """The middle Euler angle is at (or within ``GIMBAL_LOCK_TOL`` of) its singular value.

    The first and third angles are then not unique.  Silence it with
    ``warnings.simplefilter("ignore", orientlab.GimbalLockWarning)``.
    """


@cache
def _parse_seq(seq):
    """Return (intrinsic axes i, j, k, extrinsic?) for a sequence, or raise ValueError."""
    valid = ", ".join(EULER_SEQUENCES)
    if not isinstance(seq, str) or len(seq) != 3 or seq.upper() not in _AXIS_SEQS:
        extra = ""
        if isinstance(seq, str) and len(seq) == 3 and seq[0].upper() == seq[1].upper():
            extra = " (two consecutive rotations about the same axis are one rotation)"
        raise ValueError(f"Unknown Euler sequence seq={seq!r}{extra}; expected one of: {valid}")
    if not (seq.isupper() or seq.islower()):
        raise ValueError(
            f"Mixed-case Euler sequence seq={seq!r}: use all upper case for intrinsic "
            "rotations (axes move with the body, e.g. 'ZYX') or all lower case for "
            "extrinsic rotations (fixed axes, e.g. 'xyz')"
        )
    extrinsic = seq.islower()
    axes = tuple("xyz".index(ch) for ch in seq.lower())
    if extrinsic:
        axes = axes[::-1]
    return axes, extrinsic


@cache
def _frame(i: int, j: int):
    """Signed permutation taking axis i to x and axis j to y with det +1.

    Row u of P is ``sign[u] * e_{perm[u]}``, so ``P R_i(a) P^T = R_x(a)``,
    ``P R_j(b) P^T = R_y(b)`` and, for the third axis k, ``P R_k(c) P^T = R_z(sign[2] c)``.
    Returns ``(entries, gather, flip_c)``: ``entries[3 u + v] = (3 perm[u] + perm[v], negate)``
    says where entry (u, v) of ``M = P R P^T`` sits in R, and whether its sign flips;
    ``gather[k] = (3 u + v, negate)`` is the same map read from R's side (R's k-th entry).
    """
    k = 3 - i - j
    perm = (i, j, k)
    even = perm in ((0, 1, 2), (1, 2, 0), (2, 0, 1))
    sign = (1, 1, 1 if even else -1)
    entries = tuple((3 * perm[u] + perm[v], sign[u] * sign[v] < 0) for u in range(3) for v in range(3))
    gather = tuple(sorted(((dest, n, negate) for n, (dest, negate) in enumerate(entries))))
    return entries, tuple((n, negate) for _, n, negate in gather), not even


@cache
def _permuter(table: tuple):
    """A function taking nine entries to ``(±e[src] for src, negate in table)``, built once per
    signed permutation: a tuple display is about twice as fast as a loop over the table, and the
    same code serves floats and arrays."""
    body = ", ".join(f"{'-' if negate else ''}e[{src}]" for src, negate in table)
    return eval(f"lambda e: ({body},)")  # noqa: S307 - built from the fixed table above, no input


_HALF_PI = 0.5 * math.pi


def _wrap(a):
    """Map -pi to pi so angles lie in (-pi, pi] (floats or arrays)."""
    return a + (2.0 * math.pi) * (a <= -math.pi)


def _xyz_matrix(a, b, c, m=NP):
    """Rx(a) Ry(b) Rz(c) as its nine entries, row by row."""
    ca, sa, cb, sb, cc, sc = m.cos(a), m.sin(a), m.cos(b), m.sin(b), m.cos(c), m.sin(c)
    sasb, casb = sa * sb, ca * sb
    return (cb * cc, -cb * sc, sb,
            ca * sc + sasb * cc, ca * cc - sasb * sc, -sa * cb,
            sa * sc - casb * cc, sa * cc + casb * sc, ca * cb)


def _xyx_matrix(a, b, c, m=NP):
    """Rx(a) Ry(b) Rx(c) as its nine entries, row by row."""
    ca, sa, cb, sb, cc, sc = m.cos(a), m.sin(a), m.cos(b), m.sin(b), m.cos(c), m.sin(c)
    sacb, cacb = sa * cb, ca * cb
    return (cb, sb * sc, sb * cc,
            sa * sb, ca * cc - sacb * sc, -ca * sc - sacb * cc,
            -ca * sb, sa * cc + cacb * sc, -sa * sc + cacb * cc)


def matrix_from_euler(angles, seq: str, degrees: bool = False) -> np.ndarray:
    r"""Rotation matrix from Euler angles in any of the 24 conventions.

    .. math::
        \texttt{"IJK"}: R = R_I(\alpha) R_J(\beta) R_K(\gamma), \qquad
        \texttt{"ijk"}: R = R_k(\gamma) R_j(\beta) R_i(\alpha)

    Upper case ``seq`` is intrinsic (axes move with the body), lower case is
    extrinsic (fixed axes); angles are given in the order of ``seq``.  The
    lecture's roll-pitch-yaw product :math:`R_z(\theta_3) R_y(\theta_2) R_x(\theta_1)`
    is ``matrix_from_euler([theta3, theta2, theta1], "ZYX")`` or equally
    ``matrix_from_euler([theta1, theta2, theta3], "xyz")``.

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        In the order of ``seq``.
    seq : str
        One of :data:`EULER_SEQUENCES`.
    degrees : bool
        Angles in degrees instead of radians.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import matrix_from_euler, rot_x, rot_y, rot_z
    >>> a, b, c = 0.1, 0.2, 0.3
    >>> np.allclose(matrix_from_euler([a, b, c], "ZYX"), rot_z(a) @ rot_y(b) @ rot_x(c))
    True
    >>> np.allclose(matrix_from_euler([a, b, c], "zyx"), rot_x(c) @ rot_y(b) @ rot_z(a))
    True
    """
    (i, j, k), extrinsic = _parse_seq(seq)
    v = floats(angles, 3)
    if v is not None:
        if degrees:
            v = [math.radians(t) for t in v]
        return matrix(_euler_matrix_entries(i, j, k, extrinsic, *v, m=PY))
    ang = as_array(angles, "angles", (3,), "triple of Euler angles")
    if degrees:
        ang = np.deg2rad(ang)
    R = np.empty(ang.shape[:-1] + (3, 3))

    def block(out, ang):
        store(out, _euler_matrix_entries(i, j, k, extrinsic, *columns(ang), m=NP))

    blockwise(block, R.reshape(-1, 9), ang.reshape(-1, 3))
    return R


def _euler_matrix_entries(i, j, k, extrinsic, a, b, c, m=NP):
    """The nine entries (row by row) of R for intrinsic axes (i, j, k) and angles a, b, c."""
    if extrinsic:
        a, c = c, a
    _, gather, flip_c = _frame(i, j)
    M = _xyx_matrix(a, b, c, m) if i == k else _xyz_matrix(a, b, -c if flip_c else c, m)
    return _permuter(gather)(M)


def euler_from_matrix(R, seq: str, degrees: bool = False, atol: float = ROTATION_ATOL):
    r"""Euler angles of a rotation matrix in any of the 24 conventions.

    The inverse of :func:`matrix_from_euler`.  After a signed permutation of
    the axes every sequence becomes ``XYZ`` or ``XYX``; then the first angle is
    read off the matrix and the third is computed from the matrix with the
    first rotation removed, so the result reproduces ``R`` to rounding even
    at and arbitrarily near gimbal lock (no snapping to a singular solution).

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices (checked: orthonormal within ``atol``, det = +1).
    seq : str
        One of :data:`EULER_SEQUENCES`: upper case intrinsic, lower case extrinsic.
    degrees : bool
        Return degrees instead of radians.
    atol : float
        Tolerance of the rotation check.

    Returns
    -------
    angles : ndarray, shape (..., 3)
        In the order of ``seq``.  First and third angles in (-pi, pi]; the middle
        angle in [-pi/2, pi/2] for Tait-Bryan sequences (``ZYX``, ``xyz``, ...)
        and in [0, pi] for proper Euler sequences (``ZXZ``, ``yzy``, ...).

    Warns
    -----
    GimbalLockWarning
        When the middle angle is within :data:`GIMBAL_LOCK_TOL` of its singular
        value; the returned angles are then one of infinitely many solutions.

    Notes
    -----
    Tait-Bryan ``XYZ`` (:math:`R = R_x(a) R_y(b) R_z(c)`):
    :math:`a = \operatorname{atan2}(-r_{12}, r_{22})`,
    :math:`b = \operatorname{atan2}(r_{02}, \sqrt{r_{00}^2 + r_{01}^2})`,
    :math:`c = \operatorname{atan2}(\cos a\, r_{10} + \sin a\, r_{20},
    \cos a\, r_{11} + \sin a\, r_{21})`.  At gimbal lock :math:`a` is
    arbitrary and :math:`c` absorbs it.

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import euler_from_matrix, matrix_from_euler
    >>> R = matrix_from_euler([10, 20, 30], "ZYX", degrees=True)
    >>> np.round(euler_from_matrix(R, "ZYX", degrees=True), 9)
    array([10., 20., 30.])
    >>> np.round(euler_from_matrix(R, "xyz", degrees=True), 9)
    array([30., 20., 10.])
    """
    angles = _decompose(R, seq, atol, f"sequence {seq!r}")
    return np.rad2deg(angles) if degrees else angles


def _decompose(R, seq, atol, label):
    """Euler angles (radians) of validated ``R``; warns GimbalLockWarning naming ``label``."""
    (i, j, k), extrinsic = _parse_seq(seq)
    v = rotation_floats(R, "R", atol)
    if v is not None:
        a, b, c, dist = _decompose_entries(i, j, k, v, PY)
        locked = dist < GIMBAL_LOCK_TOL
        out = np.array([c, b, a] if extrinsic else [a, b, c])
    else:
        R = as_rotation_matrix(R, "R", atol)
        out = np.empty(R.shape[:-2] + (3,))
        flags = []

        def block(o, r):
            a, b, c, dist = _decompose_entries(i, j, k, columns(r), NP)
            store(o, (c, b, a) if extrinsic else (a, b, c))
            flags.append(bool((dist < GIMBAL_LOCK_TOL).any()))

        blockwise(block, out.reshape(-1, 3), R.reshape(-1, 9))
        locked = any(flags)
    if locked:
        warnings.warn(
            GimbalLockWarning(
                f"gimbal lock in {label}: the middle angle is within "
                f"{GIMBAL_LOCK_TOL:g} rad of its singular value, so the first and third "
                "angles are not unique; returning one valid solution"
            ),
            stacklevel=3,
        )
    return out


def _decompose_entries(i, j, k, r, m):
    """(a, b, c, distance to lock) for intrinsic axes (i, j, k) from the 9 entries r of R."""
    entries, _, flip_c = _frame(i, j)
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = _permuter(entries)(r)
    if i == k:
        b = m.atan2(m.hypot(m01, m02), m00)
        a = m.atan2(m10, -m20)
        ca, sa = m.cos(a), m.sin(a)
        c = m.atan2(-(ca * m12 + sa * m22), ca * m11 + sa * m21)
        dist = _HALF_PI - abs(b - _HALF_PI)
    else:
        a = m.atan2(-m12, m22)
        b = m.atan2(m02, m.hypot(m00, m01))
        ca, sa = m.cos(a), m.sin(a)
        c = m.atan2(ca * m10 + sa * m20, ca * m11 + sa * m21)
        if flip_c:
            c = -c
        dist = _HALF_PI - abs(b)
    return _wrap(a), b, _wrap(c), dist


def matrix_from_rpy(roll, pitch, yaw, degrees: bool = False) -> np.ndarray:
    r"""The lecture's roll-pitch-yaw matrix :math:`R_z(\theta_3) R_y(\theta_2) R_x(\theta_1)`.

    With a North-East-Down world frame, ``yaw`` is the heading (north 0,
    east pi/2).  Singular at ``pitch = +-pi/2``.

    Parameters
    ----------
    roll, pitch, yaw : array_like, shape (...)
        :math:`\theta_1, \theta_2, \theta_3`, broadcast together.
    degrees : bool
        Angles in degrees.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import matrix_from_rpy, rot_x, rot_y, rot_z
    >>> np.allclose(matrix_from_rpy(0.1, 0.2, 0.3), rot_z(0.3) @ rot_y(0.2) @ rot_x(0.1))
    True
    """
    roll = as_angles(roll, "roll")
    pitch = as_angles(pitch, "pitch")
    yaw = as_angles(yaw, "yaw")
    angles = np.stack(np.broadcast_arrays(roll, pitch, yaw), axis=-1)
    return matrix_from_euler(angles, "xyz", degrees=degrees)


def rpy_from_matrix(R, degrees: bool = False, atol: float = ROTATION_ATOL):
    r"""Roll, pitch and yaw of a rotation matrix, :math:`R = R_z(yaw) R_y(pitch) R_x(roll)`.

    Parameters
    ----------
    R : array_like, shape (..., 3, 3)
        Rotation matrices.
    degrees : bool
        Return degrees.
    atol : float
        Tolerance of the rotation check.

    Returns
    -------
    roll, pitch, yaw : ndarray, shape (...)
        roll and yaw in (-pi, pi], pitch in [-pi/2, pi/2].

    Warns
    -----
    GimbalLockWarning
        Near ``pitch = +-pi/2``, where only ``roll - yaw`` (pitch up) or
        ``roll + yaw`` (pitch down) is determined.

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import matrix_from_rpy, rpy_from_matrix
    >>> roll, pitch, yaw = rpy_from_matrix(matrix_from_rpy(0.1, -0.2, 2.5))
    >>> [round(float(x), 12) for x in (roll, pitch, yaw)]
    [0.1, -0.2, 2.5]
    """
    ang = _decompose(R, "xyz", atol, "roll-pitch-yaw (pitch = +-pi/2)")
    if degrees:
        ang = np.rad2deg(ang)
    return ang[..., 0], ang[..., 1], ang[..., 2]


def distance_to_gimbal_lock(angles, seq: str, degrees: bool = False) -> np.ndarray:
    r"""How far the middle angle is from the singularity of ``seq``.

    Tait-Bryan sequences are singular at a middle angle of :math:`\pm\pi/2`,
    proper Euler sequences at 0 and :math:`\pi` (all modulo :math:`2\pi`).

    Parameters
    ----------
    angles : array_like, shape (..., 3)
        In the order of ``seq``.
    seq : str
        One of :data:`EULER_SEQUENCES`.
    degrees : bool
        Angles in and distance out in degrees.

    Returns
    -------
    float or ndarray, shape (...)
        A Python float for one triple of angles, an array for a batch.
        Distance in radians (degrees if ``degrees``), in [0, pi/2].

    Examples
    --------
    >>> import numpy as np
    >>> from orientlab import distance_to_gimbal_lock
    >>> float(distance_to_gimbal_lock([0.3, np.pi / 2, 0.1], "ZYX"))
    0.0
    >>> round(float(distance_to_gimbal_lock([0, 80, 0], "ZYX", degrees=True)), 9)
    10.0
    """
    (i, _, k), _ = _parse_seq(seq)
    ang = as_array(angles, "angles", (3,), "triple of Euler angles")
    half = 90.0 if degrees else 0.5 * np.pi
    b = ang[..., 1]
    if i != k:
        b = b - half
    d = np.mod(np.abs(b), 2.0 * half)
    return scalar_or_array(np.minimum(d, 2.0 * half - d))
