"""The rule for scalar results (docs/developers.md, Conventions): one rotation in, a Python float out,
whatever container the rotation came in; a batch in, an ndarray of the batch's shape out."""

import numpy as np
import pytest

import orientlab as ol

R = ol.random_rotations(rng=3)
Q = ol.quat_from_matrix(R)
E = np.array([0.1, 0.2, 0.3])

SCALAR_RESULTS = [
    ("quat_norm", lambda q, R, e: ol.quat_norm(q)),
    ("angle_between", lambda q, R, e: ol.angle_between(R, R)),
    ("distance_to_gimbal_lock", lambda q, R, e: ol.distance_to_gimbal_lock(e, "ZYX")),
    ("axis_angle_from_quat", lambda q, R, e: ol.axis_angle_from_quat(q)[1]),
    ("axis_angle_from_matrix", lambda q, R, e: ol.axis_angle_from_matrix(R)[1]),
]


@pytest.mark.parametrize("name, f", SCALAR_RESULTS, ids=[n for n, _ in SCALAR_RESULTS])
@pytest.mark.parametrize("container", ["ndarray", "list"])
def test_one_rotation_gives_a_python_float(name, f, container):
    args = (Q, R, E) if container == "ndarray" else (Q.tolist(), R.tolist(), E.tolist())
    assert type(f(*args)) is float, name


@pytest.mark.parametrize("name, f", SCALAR_RESULTS, ids=[n for n, _ in SCALAR_RESULTS])
def test_a_batch_gives_an_array_of_its_shape(name, f):
    out = f(np.stack([Q] * 4).reshape(2, 2, 4), np.stack([R] * 4).reshape(2, 2, 3, 3),
            np.stack([E] * 4).reshape(2, 2, 3))
    assert isinstance(out, np.ndarray) and out.shape == (2, 2), name
