r"""The lecture's objects in sympy, built from their definitions.

Used by the notebooks for derivations and by the checker for its reference
answers.  Nothing here is typed in from a slide:

* a principal rotation is the matrix whose columns are where the basis
  vectors go (:func:`principal_rotation`);
* the roll-pitch-yaw matrix is the product of three of them (:func:`rpy_matrix`);
* the Hamilton product comes from the multiplication table of 1, i, j, k, which
  is derived from :math:`i^2 = j^2 = k^2 = ijk = -1` (:data:`UNIT_PRODUCTS`);
* the quaternion-to-matrix formula is read off :math:`q\, p\, q^*`
  (:func:`quat_to_matrix`).

Symbols follow the lecture: ``theta``; ``theta1, theta2, theta3`` for roll,
pitch and yaw; ``q0, q1, q2, q3`` for a quaternion (scalar first).
"""

from __future__ import annotations

import sympy as sp

__all__ = [
    "theta",
    "theta1",
    "theta2",
    "theta3",
    "q0",
    "q1",
    "q2",
    "q3",
    "Q",
    "principal_rotation",
    "rot_x",
    "rot_y",
    "rot_z",
    "hat",
    "rpy_matrix",
    "UNIT_PRODUCTS",
    "quat_multiply",
    "quat_conjugate",
    "quat_to_matrix",
    "rodrigues",
    "count_operations",
]

theta = sp.Symbol("theta", real=True)
theta1, theta2, theta3 = sp.symbols("theta1 theta2 theta3", real=True)
q0, q1, q2, q3 = sp.symbols("q0 q1 q2 q3", real=True)
#: The symbolic quaternion ``[q0, q1, q2, q3]``.
Q = (q0, q1, q2, q3)

_AXES = {"x": 0, "y": 1, "z": 2}


def principal_rotation(axis: str, angle=theta) -> sp.Matrix:
    r"""Rotation by ``angle`` about a coordinate axis, built from where the basis vectors go.

    For the axis :math:`e_i` and the next two axes :math:`e_j, e_k` in cyclic
    order (x -> y -> z -> x), a rotation by :math:`\theta` keeps :math:`e_i` and
    turns the plane of :math:`e_j, e_k`:
    :math:`e_j \mapsto \cos\theta\, e_j + \sin\theta\, e_k`,
    :math:`e_k \mapsto -\sin\theta\, e_j + \cos\theta\, e_k`.
    The images are the columns of the matrix (lecture slide "Orientation":
    the columns of ``R_ab`` are b's basis vectors in a).

    Parameters
    ----------
    axis : {"x", "y", "z"}
    angle : sympy expression, default ``theta``

    Returns
    -------
    sympy.Matrix, shape (3, 3)

    Examples
    --------
    >>> from orientlab.symbolic import principal_rotation, theta
    >>> principal_rotation("x")
    Matrix([
    [1,          0,           0],
    [0, cos(theta), -sin(theta)],
    [0, sin(theta),  cos(theta)]])
    """
    if axis not in _AXES:
        raise ValueError(f"axis must be one of 'x', 'y', 'z', got {axis!r}")
    i = _AXES[axis]
    j, k = (i + 1) % 3, (i + 2) % 3
    e = [sp.Matrix([1 if n == m else 0 for n in range(3)]) for m in range(3)]
    c, s = sp.cos(angle), sp.sin(angle)
    image = {i: e[i], j: c * e[j] + s * e[k], k: -s * e[j] + c * e[k]}
    return sp.Matrix.hstack(image[0], image[1], image[2])


def rot_x(angle=theta) -> sp.Matrix:
    """:math:`R_x(angle)`, see :func:`principal_rotation`."""
    return principal_rotation("x", angle)


def rot_y(angle=theta) -> sp.Matrix:
    """:math:`R_y(angle)`, see :func:`principal_rotation`."""
    return principal_rotation("y", angle)


def rot_z(angle=theta) -> sp.Matrix:
    """:math:`R_z(angle)`, see :func:`principal_rotation`."""
    return principal_rotation("z", angle)


def hat(v) -> sp.Matrix:
    r"""The skew-symmetric matrix :math:`v^\wedge` with :math:`v^\wedge x = v \times x`.

    Built from the cross product: column m is :math:`v \times e_m`.

    Examples
    --------
    >>> import sympy as sp
    >>> from orientlab.symbolic import hat
    >>> hat(sp.symbols("v1 v2 v3"))
    Matrix([
    [  0, -v3,  v2],
    [ v3,   0, -v1],
    [-v2,  v1,   0]])
    """
    v = sp.Matrix(list(v))
    return sp.Matrix.hstack(*[v.cross(sp.eye(3)[:, m]) for m in range(3)])


def rpy_matrix(roll=theta1, pitch=theta2, yaw=theta3) -> sp.Matrix:
    r"""The lecture's roll-pitch-yaw product :math:`R_z(\theta_3) R_y(\theta_2) R_x(\theta_1)`.

    Examples
    --------
    >>> from orientlab.symbolic import rpy_matrix
    >>> rpy_matrix()[2, 0]
    -sin(theta2)
    """
    return rot_z(yaw) * rot_y(pitch) * rot_x(roll)


def _derive_unit_products():
    """The table of products of 1, i, j, k, derived from i^2 = j^2 = k^2 = ijk = -1.

    From ijk = -1: multiplying by k on the right gives ij(-1) = -k, so ij = k;
    the cyclic symmetry i -> j -> k -> i of the relations gives jk = i, ki = j;
    multiplying ij = k by j on the right gives i(-1) = kj, so kj = -i, and
    cyclically ik = -j, ji = -k.  Entries are (sign, unit).
    """
    table = {("1", u): (1, u) for u in "1ijk"}
    table.update({(u, "1"): (1, u) for u in "1ijk"})
    cyc = "ijk"
    for n in range(3):
        a, b, c = cyc[n], cyc[(n + 1) % 3], cyc[(n + 2) % 3]
        table[(a, a)] = (-1, "1")      # i^2 = -1
        table[(a, b)] = (1, c)         # ij = k
        table[(b, a)] = (-1, c)        # ji = -k
    return table


#: Products of the units: ``UNIT_PRODUCTS[("i", "j")] == (1, "k")``.
UNIT_PRODUCTS = _derive_unit_products()


def quat_multiply(p, q) -> tuple:
    r"""Hamilton product of two quaternions given as 4-sequences (scalar first).

    Expands :math:`(p_0 + p_1 i + p_2 j + p_3 k)(q_0 + q_1 i + q_2 j + q_3 k)`
    term by term with :data:`UNIT_PRODUCTS` (16 products of coefficients).

    Examples
    --------
    >>> import sympy as sp
    >>> from orientlab.symbolic import quat_multiply
    >>> p = sp.symbols("p0:4"); q = sp.symbols("r0:4")
    >>> quat_multiply(p, q)[0]
    p0*r0 - p1*r1 - p2*r2 - p3*r3
    """
    units = "1ijk"
    out = {u: sp.Integer(0) for u in units}
    for a, pa in zip(units, p, strict=True):
        for b, qb in zip(units, q, strict=True):
            sign, unit = UNIT_PRODUCTS[(a, b)]
            out[unit] += sign * pa * qb
    return tuple(sp.expand(out[u]) for u in units)


def quat_conjugate(q) -> tuple:
    """:math:`q^* = q_0 - q_1 i - q_2 j - q_3 k`."""
    return (q[0], -q[1], -q[2], -q[3])


def quat_to_matrix(q=Q, unit: bool = True) -> sp.Matrix:
    r"""The rotation matrix of a quaternion, read off :math:`q\, p\, q^*`.

    The point :math:`p = 0 + x i + y j + z k` is rotated by the product
    :math:`q p q^*`; its vector part is linear in ``(x, y, z)`` and the matrix
    is its Jacobian.  That gives the homogeneous form (e.g.
    :math:`q_0^2 + q_1^2 - q_2^2 - q_3^2` on the diagonal), valid for any
    quaternion up to the factor :math:`\|q\|^2`.  With ``unit=True`` the
    diagonal is rewritten with :math:`q_0^2 + q_1^2 + q_2^2 + q_3^2 = 1`,
    giving the lecture's form :math:`1 - 2(q_2^2 + q_3^2)`.

    Parameters
    ----------
    q : 4-sequence of sympy expressions, default ``(q0, q1, q2, q3)``
    unit : bool
        Use :math:`\|q\| = 1` on the diagonal.

    Returns
    -------
    sympy.Matrix, shape (3, 3)

    Examples
    --------
    >>> from orientlab.symbolic import quat_to_matrix
    >>> quat_to_matrix()[0, 0]
    -2*q2**2 - 2*q3**2 + 1
    >>> quat_to_matrix(unit=False)[0, 0]
    q0**2 + q1**2 - q2**2 - q3**2
    """
    x, y, z = sp.symbols("x y z", real=True)
    image = quat_multiply(quat_multiply(q, (0, x, y, z)), quat_conjugate(q))
    R = sp.Matrix(image[1:]).jacobian([x, y, z])
    if unit:
        norm2 = sum(c**2 for c in q)
        R = sp.Matrix(3, 3, lambda r, c: sp.expand(R[r, c] - (norm2 - 1)) if r == c else R[r, c])
    return R


def rodrigues(v, phi) -> sp.Matrix:
    r"""Rodrigues' formula :math:`\cos\phi\,1 + (1 - \cos\phi) v v^T + \sin\phi\, v^\wedge`.

    ``v`` a unit 3-vector of sympy expressions.
    """
    v = sp.Matrix(list(v))
    return sp.cos(phi) * sp.eye(3) + (1 - sp.cos(phi)) * v * v.T + sp.sin(phi) * hat(v)


def count_operations(exprs) -> dict:
    """Count multiplications and additions in expanded polynomial expressions.

    A product of n factors costs n - 1 multiplications (a power ``x**2`` counts
    as one), a sum of n terms n - 1 additions (a subtraction counts as an
    addition, a sign as none).  Used to compare composition costs.

    Examples
    --------
    >>> import sympy as sp
    >>> a, b, c, d = sp.symbols("a b c d")
    >>> count_operations([a*b - c*d])
    {'multiplications': 2, 'additions': 1}
    """
    mults = adds = 0
    for e in exprs:
        e = sp.expand(e)
        terms = sp.Add.make_args(e)
        adds += len(terms) - 1
        for t in terms:
            coeff, factors = t.as_coeff_mul()
            n = 0
            for f in factors:
                base, exp = f.as_base_exp()
                n += int(exp) if exp.is_Integer and exp > 0 else 1
            if abs(coeff) != 1:
                n += 1
            mults += max(n - 1, 0)
    return {"multiplications": mults, "additions": adds}
