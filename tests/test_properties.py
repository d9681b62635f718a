"""Property tests: group axioms and the links between representations."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import orientlab as ol

finite = st.floats(-1.0, 1.0, allow_nan=False, width=64)
raw_quat = arrays(np.float64, 4, elements=finite).filter(lambda q: np.linalg.norm(q) > 1e-3)
unit_quat = raw_quat.map(lambda q: q / np.linalg.norm(q))
rotation = unit_quat.map(ol.matrix_from_quat)
vector = arrays(np.float64, 3, elements=st.floats(-100, 100, allow_nan=False))
def _invertible(M):
    with np.errstate(divide="ignore", invalid="ignore"):   # LU of a singular draw warns
        return abs(np.linalg.det(M)) > 1e-6


matrix = arrays(np.float64, (3, 3), elements=st.floats(-10, 10, allow_nan=False)).filter(_invertible)

settings.register_profile("ci", max_examples=200, deadline=None)
settings.load_profile("ci")


@given(rotation, rotation, rotation)
def test_matrix_group_axioms(A, B, C):
    assert ol.is_rotation_matrix(A @ B, atol=1e-12)                     # closure
    assert np.allclose(A @ np.eye(3), A) and np.allclose(np.eye(3) @ A, A)  # identity
    assert ol.is_rotation_matrix(A.T) and np.allclose(A @ A.T, np.eye(3), atol=1e-14)  # inverse
    assert np.allclose(A @ (B @ C), (A @ B) @ C, atol=1e-14)              # associativity


@given(unit_quat, unit_quat, unit_quat)
def test_quaternion_group_axioms(p, q, r):
    m = ol.quat_multiply
    assert np.isclose(ol.quat_norm(m(p, q)), 1.0)                         # closure
    one = np.array([1.0, 0, 0, 0])
    assert np.allclose(m(p, one), p) and np.allclose(m(one, p), p)       # identity
    assert np.allclose(m(p, ol.quat_inverse(p)), one, atol=1e-15)         # inverse
    assert np.allclose(m(p, m(q, r)), m(m(p, q), r), atol=1e-15)          # associativity


@given(unit_quat, unit_quat)
def test_matrix_of_product_is_product_of_matrices(p, q):
    R = ol.matrix_from_quat
    assert np.allclose(R(ol.quat_multiply(p, q)), R(p) @ R(q), atol=1e-14)


@given(raw_quat)
def test_minus_q_is_the_same_rotation(q):
    assert np.allclose(ol.matrix_from_quat(-q), ol.matrix_from_quat(q), atol=1e-15)


@given(raw_quat, vector)
def test_quat_rotate_is_matrix_times_vector(q, x):
    assert np.allclose(ol.quat_rotate(q, x), ol.matrix_from_quat(q) @ x, atol=1e-12)


@given(matrix)
def test_project_to_so3_idempotent_and_proper(M):
    P = ol.project_to_so3(M)
    assert ol.is_rotation_matrix(P, atol=1e-12)
    assert np.allclose(ol.project_to_so3(P), P, atol=1e-12)


@given(rotation)
def test_project_to_so3_fixes_det_for_reflections(R):
    M = R @ np.diag([1.0, 1.0, -1.0]) * 1.3       # plain U V^T of M has det -1
    U, _, Vt = np.linalg.svd(M)
    assert np.linalg.det(U @ Vt) < 0
    P = ol.project_to_so3(M)
    assert np.isclose(np.linalg.det(P), 1.0) and ol.is_rotation_matrix(P, atol=1e-12)


@given(rotation)
def test_matrix_quaternion_round_trip(R):
    q = ol.quat_from_matrix(R)
    assert q[0] >= 0
    assert np.abs(ol.matrix_from_quat(q) - R).max() <= 1e-14


@given(st.sampled_from(ol.EULER_SEQUENCES),
       arrays(np.float64, 3, elements=st.floats(-4.0, 4.0, allow_nan=False)),
       st.sampled_from([0.0, 1e-14, 1e-10, 1e-6, None]))
def test_euler_round_trip_any_angles(seq, angles, lock_offset):
    """Any angles, optionally with the middle one pushed to (or near) its singular value."""
    import warnings

    if lock_offset is not None:
        tait_bryan = seq[0].lower() != seq[2].lower()
        angles = angles.copy()
        angles[1] = (np.pi / 2 - lock_offset) if tait_bryan else lock_offset
    R = ol.matrix_from_euler(angles, seq)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ol.GimbalLockWarning)
        back = ol.euler_from_matrix(R, seq)
    assert np.abs(ol.matrix_from_euler(back, seq) - R).max() <= 1e-12
