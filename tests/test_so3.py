import numpy as np
import pytest

import orientlab as ol


def test_principal_rotations_match_lecture_matrices():
    t = 0.7
    c, s = np.cos(t), np.sin(t)
    assert np.array_equal(ol.rot_x(t), [[1, 0, 0], [0, c, -s], [0, s, c]])
    assert np.array_equal(ol.rot_y(t), [[c, 0, s], [0, 1, 0], [-s, 0, c]])
    assert np.array_equal(ol.rot_z(t), [[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_principal_rotations_vectorise():
    t = np.linspace(-3, 3, 12).reshape(3, 4)
    R = ol.rot_y(t)
    assert R.shape == (3, 4, 3, 3)
    assert np.allclose(R[1, 2], ol.rot_y(t[1, 2]))


def test_hat_is_cross_product_and_vee_inverts(rng):
    v, x = rng.standard_normal((2, 50, 3))
    assert np.allclose(np.einsum("nij,nj->ni", ol.hat(v), x), np.cross(v, x))
    assert np.allclose(ol.vee(ol.hat(v)), v)


def test_vee_rejects_non_skew():
    with pytest.raises(ValueError, match="not skew-symmetric"):
        ol.vee(np.eye(3))


def test_is_rotation_matrix(rng):
    R = ol.random_rotations(20, rng=rng)
    assert ol.is_rotation_matrix(R).all()
    assert not ol.is_rotation_matrix(np.diag([1.0, 1.0, -1.0]))
    assert not ol.is_rotation_matrix(2 * np.eye(3))
    assert not ol.is_rotation_matrix(np.full((3, 3), np.nan))
    assert ol.is_rotation_matrix(np.eye(3) + 1e-8)
    assert not ol.is_rotation_matrix(np.eye(3) + 1e-8, atol=1e-10)
    mixed = np.stack([np.eye(3), -np.eye(3)])
    assert ol.is_rotation_matrix(mixed).tolist() == [True, False]


def test_project_to_so3_fixes_reflection_that_plain_uv_keeps():
    M = np.diag([1.0, 2.0, -0.5])
    U, _, Vt = np.linalg.svd(M)
    assert np.linalg.det(U @ Vt) < 0          # the lecture's U V^T is a reflection here
    R = ol.project_to_so3(M)
    assert ol.is_rotation_matrix(R)
    assert np.isclose(np.linalg.det(R), 1.0)


def test_project_to_so3_is_nearest_rotation(rng):
    R = ol.random_rotations(30, rng=rng)
    M = R + 1e-3 * rng.standard_normal(R.shape)
    P = ol.project_to_so3(M)
    assert ol.is_rotation_matrix(P, atol=1e-12).all()
    # nearer to M than the rotation M was made from
    assert (np.linalg.norm(P - M, axis=(1, 2)) <= np.linalg.norm(R - M, axis=(1, 2)) + 1e-15).all()
    assert np.allclose(ol.project_to_so3(R), R, atol=1e-14)


def test_angle_between(rng):
    axes = rng.standard_normal((40, 3))
    angles = rng.uniform(0, np.pi, 40)
    R1 = ol.random_rotations(40, rng=rng)
    R2 = R1 @ ol.matrix_from_axis_angle(axes, angles)
    assert np.allclose(ol.angle_between(R1, R2), angles, atol=1e-13)
    assert np.allclose(ol.angle_between(R1, R1), 0.0, atol=1e-15)
    # accurate at exactly pi and very near 0
    assert abs(ol.angle_between(np.eye(3), ol.rot_x(np.pi)) - np.pi) < 1e-15
    assert abs(ol.angle_between(np.eye(3), ol.rot_z(1e-12)) - 1e-12) < 1e-24


def test_random_rotations_shapes_and_seed():
    assert ol.random_rotations().shape == (3, 3)
    assert ol.random_rotations((2, 5)).shape == (2, 5, 3, 3)
    assert np.array_equal(ol.random_rotations(4, rng=7), ol.random_rotations(4, rng=7))
    with pytest.raises(ValueError, match="non-negative integer"):
        ol.random_rotations(-1)


def test_random_rotations_are_haar_uniform():
    from scipy import stats

    R = ol.random_rotations(20000, rng=3)
    assert ol.is_rotation_matrix(R).all()
    angle = ol.angle_between(np.eye(3), R)
    # Haar measure: the rotation angle has CDF (t - sin t) / pi
    assert stats.kstest(angle, lambda t: (t - np.sin(t)) / np.pi).pvalue > 1e-3
    # and the image of a fixed vector is uniform on the sphere: each coordinate uniform on [-1, 1]
    z = R[:, :, 2]
    for i in range(3):
        assert stats.kstest(z[:, i], stats.uniform(-1, 2).cdf).pvalue > 1e-3
