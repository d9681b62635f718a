import numpy as np

import orientlab as ol

I, J, K, ONE = (np.eye(4)[n] for n in (1, 2, 3, 0))


def test_units_obey_hamilton_rules():
    m = ol.quat_multiply
    for u in (I, J, K):
        assert np.array_equal(m(u, u), -ONE)
    assert np.array_equal(m(m(I, J), K), -ONE)
    assert np.array_equal(m(I, J), K) and np.array_equal(m(J, I), -K)
    assert np.array_equal(m(J, K), I) and np.array_equal(m(K, I), J)


def test_conjugate_norm_inverse(rng):
    q = rng.standard_normal((10, 4))
    assert np.allclose(ol.quat_norm(q), np.linalg.norm(q, axis=1))
    assert np.allclose(ol.quat_multiply(q, ol.quat_conjugate(q))[:, 0], ol.quat_norm(q) ** 2)
    assert np.allclose(ol.quat_multiply(q, ol.quat_inverse(q)), ONE)
    u = ol.quat_normalize(q)
    assert np.allclose(ol.quat_norm(u), 1)
    assert np.allclose(ol.quat_inverse(u), ol.quat_conjugate(u))


def test_rotate_is_q_p_qstar(rng):
    q = ol.quat_normalize(rng.standard_normal((20, 4)))
    x = rng.standard_normal((20, 3))
    p = np.concatenate([np.zeros((20, 1)), x], axis=1)
    qpq = ol.quat_multiply(ol.quat_multiply(q, p), ol.quat_conjugate(q))
    assert np.allclose(qpq[:, 0], 0)
    assert np.allclose(ol.quat_rotate(q, x), qpq[:, 1:])
    # broadcasting one quaternion over many points
    assert ol.quat_rotate(q[0], x).shape == (20, 3)


def test_matrix_from_quat_formula_and_normalisation(rng):
    q = ol.quat_normalize(rng.standard_normal(4))
    q0, q1, q2, q3 = q
    expected = [
        [1 - 2 * (q2**2 + q3**2), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
        [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1**2 + q3**2), 2 * (q2 * q3 - q0 * q1)],
        [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1**2 + q2**2)],
    ]
    assert np.allclose(ol.matrix_from_quat(q), expected)
    assert np.allclose(ol.matrix_from_quat(3.5 * q), expected)


def test_quat_from_matrix_canonical_sign(rng):
    q = ol.quat_from_matrix(ol.random_rotations(500, rng=rng))
    assert (q[:, 0] >= 0).all()
    assert np.allclose(np.linalg.norm(q, axis=1), 1)
    # angle pi: q0 = 0 and the first non-zero component is positive
    R = np.array([[0.0, -1, 0], [-1, 0, 0], [0, 0, -1]])   # pi about (1, -1, 0) / sqrt(2)
    qpi = ol.quat_from_matrix(R)
    assert np.allclose(qpi, [0, np.sqrt(0.5), -np.sqrt(0.5), 0]) and qpi[0] == 0



def test_axis_angle_link(rng):
    axis = rng.standard_normal(3)
    axis /= np.linalg.norm(axis)
    q = ol.quat_from_axis_angle(axis, 0.8)
    assert np.allclose(q, [np.cos(0.4), *(np.sin(0.4) * axis)])
    a2, phi = ol.axis_angle_from_quat(q)
    assert np.allclose(a2, axis) and np.isclose(phi, 0.8)
    a3, phi3 = ol.axis_angle_from_quat(-q)          # the double cover
    assert np.allclose(a3, axis) and np.isclose(phi3, 0.8)
    _, phi0 = ol.axis_angle_from_quat(ONE)
    assert phi0 == 0


def test_double_cover(rng):
    q = rng.standard_normal((5, 4))
    assert np.allclose(ol.matrix_from_quat(q), ol.matrix_from_quat(-q))


def test_xyzw_reordering():
    q = np.array([0.5, 0.1, 0.2, 0.3])
    assert np.array_equal(ol.quat_to_xyzw(q), [0.1, 0.2, 0.3, 0.5])
    assert np.array_equal(ol.quat_from_xyzw(ol.quat_to_xyzw(q)), q)


def test_composition_matches_matrices(rng):
    p, q = ol.quat_normalize(rng.standard_normal((2, 30, 4)))
    Rp, Rq = ol.matrix_from_quat(p), ol.matrix_from_quat(q)
    assert np.allclose(ol.matrix_from_quat(ol.quat_multiply(p, q)), Rp @ Rq)


def test_canonical_quat_no_negative_zero():
    out = ol.canonical_quat([0.0, 0.0, -1.0, 0.0])
    assert not np.signbit(out).any()
