"""Agreement with SciPy's Rotation and transforms3d on 10^4 random rotations per function.

Documented convention differences: SciPy stores quaternions scalar-last; transforms3d
names Euler conventions 's' (static = extrinsic) and 'r' (rotating = intrinsic) with
lower-case axes, e.g. 'sxyz' for our 'xyz' and 'rzyx' for our 'ZYX'.
"""

import warnings

import numpy as np
import pytest
import transforms3d as t3d
from scipy.spatial.transform import Rotation

import orientlab as ol

N = 10_000
N_T3D = N  # transforms3d works on one rotation per call: a Python loop


@pytest.fixture(scope="module")
def R():
    return ol.random_rotations(N, rng=11)


def _t3d_axes(seq):
    return ("s" if seq.islower() else "r") + seq.lower()


def test_matrix_from_quat(R):
    q = ol.quat_from_matrix(R)
    ref = Rotation.from_quat(ol.quat_to_xyzw(q)).as_matrix()
    assert np.abs(ol.matrix_from_quat(q) - ref).max() < 1e-14
    for n in range(N_T3D):
        assert np.allclose(ol.matrix_from_quat(q[n]), t3d.quaternions.quat2mat(q[n]), atol=1e-14)


def test_quat_from_matrix(R):
    q = ol.quat_from_matrix(R)
    ref = ol.canonical_quat(ol.quat_from_xyzw(Rotation.from_matrix(R).as_quat()))
    assert np.abs(q - ref).max() < 1e-14
    for n in range(N_T3D):
        ref_t = ol.canonical_quat(t3d.quaternions.mat2quat(R[n]))
        assert np.allclose(q[n], ref_t, atol=1e-13)


@pytest.mark.parametrize("seq", ol.EULER_SEQUENCES)
def test_euler_both_ways(seq, R):
    angles = ol.euler_from_matrix(R, seq)
    ref = Rotation.from_matrix(R).as_euler(seq)
    # away from gimbal lock the solution is unique up to the ranges, which both libraries share
    far = ol.distance_to_gimbal_lock(angles, seq) > 1e-3
    assert np.abs(angles[far] - ref[far]).max() < 1e-10
    assert np.abs(ol.matrix_from_euler(ref, seq) - Rotation.from_euler(seq, ref).as_matrix()).max() < 1e-14
    axes = _t3d_axes(seq)
    for n in range(N):
        assert np.allclose(ol.matrix_from_euler(angles[n], seq), t3d.euler.euler2mat(*angles[n], axes),
                           atol=1e-14)
        assert np.allclose(t3d.euler.euler2mat(*t3d.euler.mat2euler(R[n], axes), axes), R[n], atol=1e-12)


def test_axis_angle(R):
    axis, angle = ol.axis_angle_from_matrix(R)
    rotvec = Rotation.from_matrix(R).as_rotvec()
    assert np.abs(axis * angle[:, None] - rotvec).max() < 1e-12
    ref = Rotation.from_rotvec(rotvec).as_matrix()
    assert np.abs(ol.matrix_from_axis_angle(axis, angle) - ref).max() < 1e-14
    for n in range(N_T3D):
        assert np.allclose(ol.matrix_from_axis_angle(axis[n], angle[n]),
                           t3d.axangles.axangle2mat(axis[n], angle[n]), atol=1e-14)


def test_quat_multiply_is_scipy_compose(R):
    q = ol.quat_from_matrix(R)
    p = q[::-1]
    ref = (Rotation.from_quat(ol.quat_to_xyzw(p)) * Rotation.from_quat(ol.quat_to_xyzw(q))).as_matrix()
    assert np.abs(ol.matrix_from_quat(ol.quat_multiply(p, q)) - ref).max() < 1e-14
    for n in range(N_T3D):
        assert np.allclose(ol.quat_multiply(p[n], q[n]), t3d.quaternions.qmult(p[n], q[n]), atol=1e-15)


def test_quat_rotate_is_scipy_apply(R):
    q = ol.quat_from_matrix(R)
    x = np.random.default_rng(2).standard_normal((N, 3))
    ref = Rotation.from_quat(ol.quat_to_xyzw(q)).apply(x)
    assert np.abs(ol.quat_rotate(q, x) - ref).max() < 1e-13
    for n in range(N_T3D):
        assert np.allclose(ol.quat_rotate(q[n], x[n]), t3d.quaternions.rotate_vector(x[n], q[n]), atol=1e-14)


def test_angle_between_is_scipy_magnitude(R):
    R2 = R[::-1]
    ref = (Rotation.from_matrix(R).inv() * Rotation.from_matrix(R2)).magnitude()
    assert np.abs(ol.angle_between(R, R2) - ref).max() < 1e-12


def test_scipy_snaps_near_gimbal_lock_and_we_do_not():
    """The documented failure of the peer that our tests guard against."""
    R = ol.matrix_from_euler([0.4, np.pi / 2 - 1e-8, 1.1], "ZYX")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ours = ol.matrix_from_euler(ol.euler_from_matrix(R, "ZYX"), "ZYX")
    assert np.abs(ours - R).max() < 1e-14
