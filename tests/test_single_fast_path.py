"""One rotation takes a pure-Python fast path; it must agree with the batch path exactly."""

import warnings

import numpy as np
import pytest

import orientlab as ol


def _axis_angle_row(R):
    axis, angle = ol.axis_angle_from_matrix(R)
    return np.concatenate([axis, np.asarray(angle)[..., None]], axis=-1)


def _cases(rng):
    R = ol.random_rotations(rng=rng)
    q = ol.quat_from_matrix(R)
    x = rng.standard_normal(3)
    axis, angle = ol.axis_angle_from_matrix(R)
    return [
        ("matrix_from_quat", lambda a: ol.matrix_from_quat(a), [q]),
        ("quat_from_matrix", lambda a: ol.quat_from_matrix(a), [R]),
        ("quat_multiply", lambda a, b: ol.quat_multiply(a, b), [q, q[::-1].copy()]),
        ("quat_rotate", lambda a, b: ol.quat_rotate(a, b), [2 * q, x]),
        ("matrix_from_axis_angle", lambda a: ol.matrix_from_axis_angle(a, float(angle)), [3 * axis]),
        ("quat_from_axis_angle", lambda a: ol.quat_from_axis_angle(a, float(angle)), [3 * axis]),
        ("axis_angle_from_matrix", _axis_angle_row, [R]),
        *[(f"matrix_from_euler {s}", lambda a, s=s: ol.matrix_from_euler(a, s), [x])
          for s in ol.EULER_SEQUENCES],
        *[(f"euler_from_matrix {s}", lambda a, s=s: ol.euler_from_matrix(a, s), [R])
          for s in ol.EULER_SEQUENCES],
    ]


@pytest.mark.parametrize("seed", range(5))
def test_single_equals_batch_of_one(seed):
    rng = np.random.default_rng(seed)
    for name, f, args in _cases(rng):
        single = f(*args)
        batch = f(*(a[None] for a in args))[0]
        assert np.allclose(single, batch, atol=1e-15, rtol=0), name
        as_lists = f(*(a.tolist() for a in args))
        assert np.allclose(as_lists, single, atol=1e-15, rtol=0), name


@pytest.mark.parametrize("t", [0.0, 0.7, -3.0, np.pi, np.float64(1.2), 2])
def test_principal_rotation_of_one_angle_equals_batch(t):
    for f in (ol.rot_x, ol.rot_y, ol.rot_z):
        assert np.allclose(f(t), f(np.array([t], dtype=float))[0], atol=1e-16, rtol=0)


def test_single_fast_path_at_gimbal_lock_and_pi():
    R = ol.matrix_from_rpy(0.2, np.pi / 2, -0.4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ol.GimbalLockWarning)
        single = ol.euler_from_matrix(R, "ZYX")
        batch = ol.euler_from_matrix(R[None], "ZYX")[0]
    assert np.allclose(single, batch, atol=1e-15)
    with pytest.warns(ol.GimbalLockWarning):
        ol.euler_from_matrix(R, "ZYX")
    Rpi = np.array([[0.0, -1, 0], [-1, 0, 0], [0, 0, -1]])
    assert np.array_equal(ol.quat_from_matrix(Rpi), ol.quat_from_matrix(Rpi[None])[0])


def test_single_bad_input_still_rejected():
    with pytest.raises(ValueError, match="reflection"):
        ol.euler_from_matrix(np.diag([1.0, 1.0, -1.0]), "ZYX")
    with pytest.raises(ValueError, match="NaN"):
        ol.matrix_from_quat([1.0, np.nan, 0.0, 0.0])
    with pytest.raises(ValueError, match="zero quaternion"):
        ol.quat_rotate([0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="zero length"):
        ol.matrix_from_axis_angle([0.0, 0.0, 0.0], 1.0)


def test_single_float32_takes_the_fast_path_with_the_batch_result():
    """A float32 quaternion, vector or matrix is read as the float64 values it holds: the fast
    path's Python floats, the same result as the batch path (which reads it as float64)."""
    from orientlab._arrays import floats, matrix_floats

    rng = np.random.default_rng(7)
    for name, f, args in _cases(rng):
        low = [a.astype(np.float32) for a in args]
        single = f(*low)
        batch = f(*(a.astype(np.float64)[None] for a in low))[0]
        assert np.asarray(single).dtype == np.float64, name
        assert np.allclose(single, batch, atol=1e-15, rtol=0), name
    q = rng.standard_normal(4).astype(np.float32)
    assert floats(q, 4) == q.astype(np.float64).tolist()
    R = ol.random_rotations(rng=rng).astype(np.float32)
    assert matrix_floats(R) == R.astype(np.float64).ravel().tolist()
