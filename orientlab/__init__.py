"""orientlab: orientation in 3D, the numeric library and the checker of the workbook.

Conventions (the same throughout the package and the notebooks):

* radians everywhere; ``degrees=True`` where angles go in or out;
* ``R_ab`` is the orientation of frame b relative to frame a and maps
  points ``x^a = R_ab x^b``; compositions chain as ``R_ac = R_ab R_bc``;
* quaternions are scalar-first ``[q0, q1, q2, q3]`` (``q0 + q1 i + q2 j + q3 k``),
  Hamilton product; ``quat_to_xyzw`` / ``quat_from_xyzw`` for scalar-last;
* Euler sequences: upper case intrinsic (``"ZYX"``), lower case extrinsic (``"xyz"``).

Arrays broadcast over leading dimensions.  ``import orientlab`` loads numpy
only; sympy (``orientlab.symbolic``) and matplotlib (``orientlab.plot``) are
imported when first used.
"""

from .axis_angle import axis_angle_from_matrix, matrix_from_axis_angle
from .checker import Result, check, exercises
from .euler import (
    EULER_SEQUENCES,
    GIMBAL_LOCK_TOL,
    GimbalLockWarning,
    distance_to_gimbal_lock,
    euler_from_matrix,
    matrix_from_euler,
    matrix_from_rpy,
    rpy_from_matrix,
)
from .quaternion import (
    axis_angle_from_quat,
    canonical_quat,
    matrix_from_quat,
    quat_conjugate,
    quat_from_axis_angle,
    quat_from_matrix,
    quat_from_xyzw,
    quat_inverse,
    quat_multiply,
    quat_norm,
    quat_normalize,
    quat_rotate,
    quat_to_xyzw,
)
from .so3 import (
    angle_between,
    hat,
    is_rotation_matrix,
    project_to_so3,
    random_rotations,
    rot_x,
    rot_y,
    rot_z,
    vee,
)

__version__ = "0.1.0"

__all__ = [
    "EULER_SEQUENCES",
    "Result",
    "check",
    "exercises",
    "GIMBAL_LOCK_TOL",
    "GimbalLockWarning",
    "angle_between",
    "axis_angle_from_matrix",
    "axis_angle_from_quat",
    "canonical_quat",
    "distance_to_gimbal_lock",
    "euler_from_matrix",
    "hat",
    "is_rotation_matrix",
    "matrix_from_axis_angle",
    "matrix_from_euler",
    "matrix_from_quat",
    "matrix_from_rpy",
    "project_to_so3",
    "quat_conjugate",
    "quat_from_axis_angle",
    "quat_from_matrix",
    "quat_from_xyzw",
    "quat_inverse",
    "quat_multiply",
    "quat_norm",
    "quat_normalize",
    "quat_rotate",
    "quat_to_xyzw",
    "random_rotations",
    "rot_x",
    "rot_y",
    "rot_z",
    "rpy_from_matrix",
    "vee",
]
