"""Bad input is a ValueError that names the argument and the problem, never a silent NaN."""

import numpy as np
import pytest

import orientlab as ol


@pytest.mark.parametrize("func, arg, message", [
    (ol.matrix_from_quat, np.eye(3), r"q to be a quaternion .* shape \(\.\.\., 4\), got shape \(3, 3\)"),
    (ol.quat_from_matrix, np.eye(4), r"R to be a 3x3 matrix of shape \(\.\.\., 3, 3\), got shape \(4, 4\)"),
    (ol.hat, [1, 2], r"v to be a 3-vector of shape \(\.\.\., 3\), got shape \(2,\)"),
    (ol.rot_x, "abc", r"t must be a numeric angle"),
    (ol.quat_normalize, [[1, 2], [3, 4]], r"shape \(\.\.\., 4\), got shape \(2, 2\)"),
])
def test_wrong_shape_or_type(func, arg, message):
    with pytest.raises(ValueError, match=message):
        func(arg)


@pytest.mark.parametrize("value, word", [(np.nan, "NaN"), (np.inf, "inf")])
def test_nan_and_inf(value, word):
    q = np.array([1.0, 0, 0, value])
    with pytest.raises(ValueError, match=f"q contains {word}"):
        ol.matrix_from_quat(q)
    R = np.eye(3)
    R[1, 1] = value
    with pytest.raises(ValueError, match=f"R contains {word}"):
        ol.euler_from_matrix(R, "ZYX")
    with pytest.raises(ValueError, match=f"angles contains {word}"):
        ol.matrix_from_euler([0, value, 0], "ZYX")


@pytest.mark.parametrize("func", [ol.matrix_from_quat, ol.quat_normalize, ol.quat_inverse,
                                  ol.axis_angle_from_quat, lambda q: ol.quat_rotate(q, [1, 0, 0])])
def test_zero_quaternion(func):
    with pytest.raises(ValueError, match="zero quaternion"):
        func([0.0, 0.0, 0.0, 0.0])


@pytest.mark.parametrize("func", [ol.matrix_from_axis_angle, ol.quat_from_axis_angle])
def test_zero_axis(func):
    with pytest.raises(ValueError, match="axis has zero length"):
        func([0.0, 0.0, 0.0], 1.0)


@pytest.mark.parametrize("func", [ol.quat_from_matrix, ol.axis_angle_from_matrix, ol.rpy_from_matrix,
                                  lambda R: ol.euler_from_matrix(R, "zxz"),
                                  lambda R: ol.angle_between(np.eye(3), R)])
def test_reflection_is_named(func):
    with pytest.raises(ValueError, match=r"det\(R.?\) = -1: this is a reflection, not a rotation"):
        func(np.diag([1.0, -1.0, 1.0]))


def test_not_orthonormal_says_by_how_much():
    M = np.eye(3)
    M[0, 1] = 0.01
    with pytest.raises(ValueError, match=r"not orthonormal, max \|R\^T R - 1\| = 0\.01 > atol"):
        ol.quat_from_matrix(M)
    # within tolerance it is accepted
    M[0, 1] = 1e-9
    assert np.isfinite(ol.quat_from_matrix(M)).all()


def test_batch_error_says_which_matrix():
    R = np.stack([np.eye(3), np.eye(3), np.diag([1.0, 1.0, -1.0])])
    with pytest.raises(ValueError, match=r"\(matrix \(2,\)\)"):
        ol.quat_from_matrix(R)


def test_unknown_euler_sequence_lists_valid():
    with pytest.raises(ValueError, match=r"Unknown Euler sequence seq='ZZY'.*two consecutive.*XYZ"):
        ol.matrix_from_euler([0, 0, 0], "ZZY")


@pytest.mark.parametrize("t", [float("nan"), float("inf"), np.nan])
def test_single_angle_nan_is_rejected(t):
    with pytest.raises(ValueError, match="t contains"):
        ol.rot_y(t)
    with pytest.raises(ValueError, match="angle contains"):
        ol.quat_from_axis_angle([0.0, 0.0, 1.0], t)
