"""The sympy derivations agree with the numeric functions (lambdify and compare)."""

import numpy as np
import pytest
import sympy as sp

import orientlab as ol
from orientlab import symbolic as S


@pytest.mark.parametrize("axis, numeric", [("x", ol.rot_x), ("y", ol.rot_y), ("z", ol.rot_z)])
def test_principal_rotations(axis, numeric):
    R = S.principal_rotation(axis)
    f = sp.lambdify(S.theta, R, "numpy")
    for t in (-2.0, 0.4, 3.0):
        assert np.allclose(f(t), numeric(t))
    assert sp.simplify(R * R.T - sp.eye(3)) == sp.zeros(3)
    assert sp.simplify(R.det()) == 1


def test_principal_rotation_rejects_unknown_axis():
    with pytest.raises(ValueError, match="axis must be one of"):
        S.principal_rotation("w")


def test_rpy_matrix_matches_slide_and_numeric():
    R = S.rpy_matrix()
    c1, c2, c3 = (sp.cos(t) for t in (S.theta1, S.theta2, S.theta3))
    s1, s2, s3 = (sp.sin(t) for t in (S.theta1, S.theta2, S.theta3))
    slide = sp.Matrix([
        [c2 * c3, s1 * s2 * c3 - c1 * s3, c1 * s2 * c3 + s1 * s3],
        [c2 * s3, s1 * s2 * s3 + c1 * c3, c1 * s2 * s3 - s1 * c3],
        [-s2, s1 * c2, c1 * c2],
    ])
    assert sp.expand(R - slide) == sp.zeros(3)
    f = sp.lambdify((S.theta1, S.theta2, S.theta3), R, "numpy")
    assert np.allclose(f(0.1, 0.2, 0.3), ol.matrix_from_rpy(0.1, 0.2, 0.3))


def test_unit_table_satisfies_defining_relations():
    def mul(a, b):
        sa, ua = a
        sb, ub = b
        s, u = S.UNIT_PRODUCTS[(ua, ub)]
        return sa * sb * s, u

    minus_one = (-1, "1")
    for u in "ijk":
        assert mul((1, u), (1, u)) == minus_one
    assert mul(mul((1, "i"), (1, "j")), (1, "k")) == minus_one
    # associativity of the whole table
    for a in "1ijk":
        for b in "1ijk":
            for c in "1ijk":
                assert mul(mul((1, a), (1, b)), (1, c)) == mul((1, a), mul((1, b), (1, c)))


def test_symbolic_hamilton_product_matches_numeric(rng):
    p = sp.symbols("p0:4", real=True)
    q = sp.symbols("r0:4", real=True)
    f = sp.lambdify(p + q, S.quat_multiply(p, q), "numpy")
    a, b = rng.standard_normal((2, 4))
    assert np.allclose(f(*a, *b), ol.quat_multiply(a, b))


def test_hamilton_product_costs_16_mults_12_adds():
    p = sp.symbols("p0:4", real=True)
    q = sp.symbols("r0:4", real=True)
    assert S.count_operations(S.quat_multiply(p, q)) == {"multiplications": 16, "additions": 12}
    A = sp.Matrix(3, 3, sp.symbols("a0:9"))
    B = sp.Matrix(3, 3, sp.symbols("b0:9"))
    assert S.count_operations(list(A * B)) == {"multiplications": 27, "additions": 18}


@pytest.mark.parametrize("unit", [True, False])
def test_quat_to_matrix_matches_numeric(unit, rng):
    R = S.quat_to_matrix(unit=unit)
    f = sp.lambdify(S.Q, R, "numpy")
    q = ol.quat_normalize(rng.standard_normal(4))
    assert np.allclose(f(*q), ol.matrix_from_quat(q))


def test_two_forms_of_quat_matrix_agree_on_unit_sphere():
    diff = S.quat_to_matrix(unit=True) - S.quat_to_matrix(unit=False)
    on_sphere = diff.subs(S.q0**2, 1 - S.q1**2 - S.q2**2 - S.q3**2)
    assert sp.expand(on_sphere) == sp.zeros(3)


def test_rodrigues_matches_numeric(rng):
    v = ol.quat_normalize(np.r_[0.0, rng.standard_normal(3)])[1:]
    R = S.rodrigues(sp.Matrix(v), sp.Float(0.9))
    assert np.allclose(np.array(R, dtype=float), ol.matrix_from_axis_angle(v, 0.9))
