import warnings

import numpy as np
import pytest
from conftest import GIMBAL_OFFSETS, PROPER, TAIT_BRYAN, gimbal_lock_angles

import orientlab as ol


def test_24_conventions():
    assert len(ol.EULER_SEQUENCES) == 24 == len(set(ol.EULER_SEQUENCES))
    assert len(TAIT_BRYAN) == 12 and len(PROPER) == 12


@pytest.mark.parametrize("seq", ol.EULER_SEQUENCES)
def test_matrix_from_euler_is_product_of_principal_rotations(seq, rng):
    a, b, c = rng.uniform(-3, 3, 3)
    rot = {"x": ol.rot_x, "y": ol.rot_y, "z": ol.rot_z}
    r = [rot[ch.lower()] for ch in seq]
    if seq.isupper():
        expected = r[0](a) @ r[1](b) @ r[2](c)
    else:
        expected = r[2](c) @ r[1](b) @ r[0](a)
    assert np.allclose(ol.matrix_from_euler([a, b, c], seq), expected, atol=1e-15)


@pytest.mark.parametrize("seq", ol.EULER_SEQUENCES)
def test_euler_ranges_and_recovery(seq, rng):
    R = ol.random_rotations(2000, rng=rng)
    ang = ol.euler_from_matrix(R, seq)
    assert np.abs(ol.matrix_from_euler(ang, seq) - R).max() <= 1e-13
    assert ((ang[:, [0, 2]] > -np.pi) & (ang[:, [0, 2]] <= np.pi)).all()
    if seq in TAIT_BRYAN:
        assert (np.abs(ang[:, 1]) <= np.pi / 2).all()
    else:
        assert ((ang[:, 1] >= 0) & (ang[:, 1] <= np.pi)).all()


@pytest.mark.parametrize("seq", ol.EULER_SEQUENCES)
@pytest.mark.parametrize("offset", GIMBAL_OFFSETS)
def test_gimbal_lock_reproduces_matrix(seq, offset, rng):
    for side in (1.0, -1.0):
        R = ol.matrix_from_euler(gimbal_lock_angles(seq, offset, 200, rng, side), seq)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ol.GimbalLockWarning)
            ang = ol.euler_from_matrix(R, seq)
        assert np.isfinite(ang).all()
        assert np.abs(ol.matrix_from_euler(ang, seq) - R).max() <= 1e-12


def test_gimbal_lock_warns_with_own_class_and_can_be_filtered():
    R = ol.matrix_from_rpy(0.3, np.pi / 2, 0.2)
    with pytest.warns(ol.GimbalLockWarning, match="not unique"):
        roll, pitch, yaw = ol.rpy_from_matrix(R)
    assert np.allclose(ol.matrix_from_rpy(roll, pitch, yaw), R, atol=1e-15)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warnings.simplefilter("ignore", ol.GimbalLockWarning)
        ol.euler_from_matrix(R, "ZYX")
        ol.euler_from_matrix(ol.rot_x(0.1), "ZYX")   # far from lock: no warning at all


def test_no_warning_away_from_lock():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ol.euler_from_matrix(ol.matrix_from_rpy(0.1, np.pi / 2 - 1e-6, 0.2), "xyz")


def test_gimbal_lock_rpy_only_difference_survives():
    # at pitch = +pi/2 the matrix depends only on roll - yaw
    R1 = ol.matrix_from_rpy(0.5, np.pi / 2, 0.2)
    R2 = ol.matrix_from_rpy(0.9, np.pi / 2, 0.6)
    assert np.allclose(R1, R2, atol=1e-15)


def test_rpy_helpers_match_lecture_product(rng):
    r, p, y = rng.uniform(-1, 1, (3, 10))
    R = ol.matrix_from_rpy(r, p, y)
    assert np.allclose(R, ol.rot_z(y) @ ol.rot_y(p) @ ol.rot_x(r))
    assert np.allclose(R, ol.matrix_from_euler(np.stack([y, p, r], -1), "ZYX"))
    roll, pitch, yaw = ol.rpy_from_matrix(R)
    assert np.allclose([roll, pitch, yaw], [r, p, y])


def test_degrees():
    R = ol.matrix_from_rpy(10, 20, 30, degrees=True)
    assert np.allclose(R, ol.matrix_from_rpy(*np.deg2rad([10, 20, 30])))
    assert np.allclose(ol.rpy_from_matrix(R, degrees=True), [10, 20, 30])
    assert np.allclose(ol.euler_from_matrix(R, "ZYX", degrees=True), [30, 20, 10])


def test_ned_heading_east_is_90_degrees():
    # NED: x north, y east, z down; heading = yaw; the body x axis points along the heading
    R = ol.matrix_from_rpy(0, 0, 90, degrees=True)
    assert np.allclose(R[:, 0], [0, 1, 0])      # nose points east
    assert np.isclose(ol.rpy_from_matrix(R, degrees=True)[2], 90)


def test_distance_to_gimbal_lock():
    assert ol.distance_to_gimbal_lock([0, np.pi / 2, 0], "ZYX") == 0
    assert np.isclose(ol.distance_to_gimbal_lock([0, -np.pi / 2 + 0.1, 0], "xyz"), 0.1)
    assert np.isclose(ol.distance_to_gimbal_lock([0, 0.3, 0], "ZXZ"), 0.3)
    assert np.isclose(ol.distance_to_gimbal_lock([0, np.pi - 0.2, 0], "zxz"), 0.2)
    assert np.isclose(ol.distance_to_gimbal_lock([0, 80, 0], "ZYX", degrees=True), 10)
    d = ol.distance_to_gimbal_lock(np.zeros((5, 3)), "ZYX")
    assert d.shape == (5,) and np.allclose(d, np.pi / 2)


@pytest.mark.parametrize("bad", ["ZYZY", "XXY", "zYx", "abc", 3, "", None])
def test_unknown_sequence_lists_valid_ones(bad):
    with pytest.raises(ValueError, match="seq") as exc:
        ol.matrix_from_euler([0, 0, 0], bad)
    if bad != "zYx":
        assert "ZYX" in str(exc.value) and "xyz" in str(exc.value)


def test_mixed_case_is_explained():
    with pytest.raises(ValueError, match="intrinsic.*extrinsic"):
        ol.euler_from_matrix(np.eye(3), "Zyx")
