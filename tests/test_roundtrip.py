"""Accuracy: a round trip through every pair of representations reproduces the matrix to 1e-12."""

import warnings

import numpy as np
import pytest
from conftest import edge_rotations

import orientlab as ol


def _euler(seq):
    return (lambda R: ol.euler_from_matrix(R, seq), lambda e: ol.matrix_from_euler(e, seq))


REPRESENTATIONS = {
    "matrix": (lambda R: R, lambda R: R),
    "quaternion": (ol.quat_from_matrix, ol.matrix_from_quat),
    "axis-angle": (ol.axis_angle_from_matrix, lambda aa: ol.matrix_from_axis_angle(*aa)),
    "rpy": (ol.rpy_from_matrix, lambda rpy: ol.matrix_from_rpy(*rpy)),
    **{f"euler {s}": _euler(s) for s in ol.EULER_SEQUENCES},
}
TOL = 1e-12


@pytest.fixture(scope="module")
def rotations():
    rng = np.random.default_rng(5)
    groups = edge_rotations(rng)
    groups["random"] = ol.random_rotations(500, rng=rng)
    return groups


@pytest.mark.parametrize("first", list(REPRESENTATIONS))
def test_every_pair_round_trip(first, rotations):
    to_a, from_a = REPRESENTATIONS[first]
    worst = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ol.GimbalLockWarning)
        for label, R in rotations.items():
            Ra = from_a(to_a(R))
            for second, (to_b, from_b) in REPRESENTATIONS.items():
                err = np.abs(from_b(to_b(Ra)) - R).max()
                if err > TOL:
                    worst[(label, second)] = err
    assert not worst, f"round trips worse than {TOL:g}: {dict(list(worst.items())[:10])}"


def test_quaternion_axis_angle_direct(rotations):
    for label, R in rotations.items():
        q = ol.quat_from_matrix(R)
        axis, angle = ol.axis_angle_from_quat(q)
        q2 = ol.quat_from_axis_angle(axis, angle)
        assert np.abs(ol.matrix_from_quat(q2) - R).max() <= TOL, label
        sign_free = np.minimum(np.abs(q2 - q).max(-1), np.abs(q2 + q).max(-1))
        assert sign_free.max() <= TOL, label
