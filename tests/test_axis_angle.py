import numpy as np

import orientlab as ol


def test_rodrigues_matches_principal_rotations():
    for axis, rot in (([1, 0, 0], ol.rot_x), ([0, 1, 0], ol.rot_y), ([0, 0, 1], ol.rot_z)):
        for t in (-2.0, 0.0, 0.3, np.pi):
            assert np.allclose(ol.matrix_from_axis_angle(axis, t), rot(t), atol=1e-15)


def test_rodrigues_is_exponential_of_hat(rng):
    from scipy.linalg import expm

    v = rng.standard_normal(3)
    v /= np.linalg.norm(v)
    phi = 1.3
    assert np.allclose(ol.matrix_from_axis_angle(v, phi), expm(phi * ol.hat(v)), atol=1e-14)


def test_axis_is_normalised_and_broadcast(rng):
    R = ol.matrix_from_axis_angle([0, 0, 5.0], [0.1, 0.2, 0.3])
    assert R.shape == (3, 3, 3)
    assert np.allclose(R[2], ol.rot_z(0.3))


def test_recover_axis_and_angle_at_pi_and_zero(rng):
    for _ in range(20):
        v = rng.standard_normal(3)
        v /= np.linalg.norm(v)
        axis, angle = ol.axis_angle_from_matrix(ol.matrix_from_axis_angle(v, np.pi))
        assert np.isclose(angle, np.pi, atol=1e-15)
        assert np.allclose(np.abs(axis @ v), 1.0, atol=1e-15)
    axis, angle = ol.axis_angle_from_matrix(np.eye(3))
    assert angle == 0 and np.array_equal(axis, [1, 0, 0])
    axis, angle = ol.axis_angle_from_matrix(ol.rot_y(1e-12))
    assert np.isclose(angle, 1e-12, rtol=1e-6) and np.allclose(axis, [0, 1, 0])


def test_angle_range(rng):
    _, angle = ol.axis_angle_from_matrix(ol.random_rotations(1000, rng=rng))
    assert ((angle >= 0) & (angle <= np.pi)).all()
