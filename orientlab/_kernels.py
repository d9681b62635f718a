r"""The formulas of orientlab, each written once, for one rotation or for a batch.

Every kernel takes its inputs component by component and a namespace ``m`` of elementary
functions: :data:`PY` (the ``math`` module's, on Python floats: one rotation costs a microsecond,
not numpy's per-call overhead) or :data:`NP` (numpy's, on 1-D arrays: one component of a whole
block of rotations).  It returns its outputs the same way, a tuple of floats or of arrays.  The
public functions in ``so3``, ``euler``, ``axis_angle`` and ``quaternion`` only check their inputs
(``_arrays``) and then call a kernel, on floats (:func:`matrix`, :func:`vector`) or on blocks of
rows (:func:`blockwise`, :func:`columns`).  ``tests/test_single_fast_path.py`` requires the two
to agree to the last bit.

Matrices are nine entries, row by row: ``r00, r01, r02, r10, ..., r22``.
"""

from __future__ import annotations

import math
from functools import reduce
from types import SimpleNamespace

import numpy as np

#: A norm below this counts as zero: dividing by it would overflow.
TINY = 1e-300

#: Rows per block in batch kernels: small enough that a block's temporaries stay in cache.
BLOCK = 8192


def _py_pick(first, second, third, rows):
    """The first of ``rows`` whose condition holds (the last if none does)."""
    return rows[0] if first else rows[1] if second else rows[2] if third else rows[3]


def _np_pick(first, second, third, rows):
    return tuple(np.where(first, a, np.where(second, b, np.where(third, c, d)))
                 for a, b, c, d in zip(*rows, strict=True))


def _py_first_nonzero_positive(q):
    """``q``, or ``-q`` where ``q0 = 0`` and the first non-zero component is negative."""
    if q[0] != 0:
        return q
    for c in q:
        if c != 0:
            return q if c > 0 else tuple(-e + 0.0 for e in q)
    return q


def _np_first_nonzero_positive(q):
    rows = np.flatnonzero(q[0] == 0)
    if rows.size:
        sub = np.stack([c[rows] for c in q], axis=-1)
        lead = np.take_along_axis(sub, np.argmax(sub != 0, axis=-1)[:, None], axis=-1)[:, 0]
        flip = rows[lead < 0]
        for c in q:
            c[flip] = -c[flip] + 0.0
    return q


#: Elementary functions on Python floats.
PY = SimpleNamespace(cos=math.cos, sin=math.sin, atan2=math.atan2, hypot=math.hypot, sqrt=math.sqrt,
                     abs=abs, max=max, where=lambda c, a, b: a if c else b, pick=_py_pick,
                     first_nonzero_positive=_py_first_nonzero_positive)
#: The same on numpy arrays, element-wise.
NP = SimpleNamespace(cos=np.cos, sin=np.sin, atan2=np.arctan2, hypot=np.hypot, sqrt=np.sqrt,
                     abs=np.abs, max=lambda *a: reduce(np.maximum, a), where=np.where, pick=_np_pick,
                     first_nonzero_positive=_np_first_nonzero_positive)


# --- running kernels ---------------------------------------------------------------------------


def blockwise(kernel, out: np.ndarray, *inputs: np.ndarray) -> np.ndarray:
    """Run ``kernel(out_block, *input_blocks)`` over blocks of :data:`BLOCK` rows.

    Splitting a batch of 10^6 rotations into blocks keeps every temporary of the kernel in cache,
    several times faster than whole-array expressions that stream each temporary through memory.
    """
    n = out.shape[0]
    for s in range(0, n, BLOCK):
        kernel(out[s:s + BLOCK], *(x[s:s + BLOCK] for x in inputs))
    return out


def columns(block: np.ndarray):
    """The components of a block of rows (shape (n, k)) as k strided 1-D views (measured: as
    fast as contiguous copies for these kernels, up to 2.5x faster for the Hamilton product)."""
    return tuple(block[:, i] for i in range(block.shape[1]))


def store(out: np.ndarray, parts) -> None:
    """Write a kernel's outputs (k arrays or floats of length n) into ``out`` of shape (n, k).

    Nine outputs (a matrix) go through one contiguous (9, n) buffer and a single transposing
    copy, about 5 % faster than nine strided writes; fewer are written directly.
    """
    if len(parts) < 9:
        store_last(out, parts)
        return
    e = np.empty((len(parts), out.shape[0]))
    for i, p in enumerate(parts):
        e[i] = p
    out[...] = e.T


def store_last(out: np.ndarray, parts) -> None:
    """Write a kernel's outputs along the last axis of ``out`` (inputs that broadcast)."""
    for i, p in enumerate(parts):
        out[..., i] = p


def matrix(entries) -> np.ndarray:
    """Nine float entries as a 3x3 array."""
    return np.array(entries).reshape(3, 3)


# --- rotation matrices (slides "Orientation", "Principal rotations") -----------------------------


def defects(a, b, c, d, e, f, g, h, i, m):
    """``(max |R^T R - 1|, det R)`` of the matrix with rows (a b c), (d e f), (g h i)."""
    g00 = a * a + d * d + g * g - 1.0
    g11 = b * b + e * e + h * h - 1.0
    g22 = c * c + f * f + i * i - 1.0
    g01 = a * b + d * e + g * h
    g02 = a * c + d * f + g * i
    g12 = b * c + e * f + h * i
    det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)
    return m.max(m.abs(g00), m.abs(g11), m.abs(g22), m.abs(g01), m.abs(g02), m.abs(g12)), det


def principal(axis: int, c, s):
    r"""The principal rotation about ``axis`` (0, 1, 2 = x, y, z) with ``c = cos t, s = sin t``.

    .. math::
        R_x = \begin{bmatrix}1&0&0\\0&c&-s\\0&s&c\end{bmatrix},\;
        R_y = \begin{bmatrix}c&0&s\\0&1&0\\-s&0&c\end{bmatrix},\;
        R_z = \begin{bmatrix}c&-s&0\\s&c&0\\0&0&1\end{bmatrix}
    """
    if axis == 0:
        return (1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
    if axis == 1:
        return (c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
    return (c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)


# --- axis-angle (slide "Axis angle") -----------------------------------------------------------


def rodrigues(x, y, z, angle, m):
    r"""Rodrigues' formula for a unit axis (x, y, z):
    :math:`R = \cos\phi\,\mathbf{1} + (1 - \cos\phi)\,\mathbf{v}\mathbf{v}^T + \sin\phi\,\mathbf{v}^\wedge`,
    with ``1 - cos(phi)`` as ``2 sin^2(phi / 2)`` (full relative accuracy for small angles)."""
    c, s = m.cos(angle), m.sin(angle)
    h = m.sin(0.5 * angle)
    k = 2.0 * h * h
    kx, ky = k * x, k * y
    kxy, kxz, kyz = kx * y, kx * z, ky * z
    sx, sy, sz = s * x, s * y, s * z
    return (c + kx * x, kxy - sz, kxz + sy,
            kxy + sz, c + ky * y, kyz - sx,
            kxz - sy, kyz + sx, c + k * z * z)


# --- quaternions (slides "Unit quaternions") ---------------------------------------------------


def hamilton(p0, p1, p2, p3, q0, q1, q2, q3):
    r"""The Hamilton product :math:`p q = (p_0 q_0 - \mathbf{p}\cdot\mathbf{q},\;
    p_0 \mathbf{q} + q_0 \mathbf{p} + \mathbf{p} \times \mathbf{q})`."""
    return (p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0)


def rotate(w, v0, v1, v2, x0, x1, x2, n2):
    r"""The vector part of :math:`q\,p\,q^*/|q|^2` for q = (w, v) with :math:`|q|^2 = n_2` and
    p = (0, x), as ``x + w t + v x t`` with ``t = (2 / n2) v x x`` (for a unit q, 15
    multiplications instead of two Hamilton products; a non-unit q rotates as q / |q|)."""
    k = 2.0 / n2
    t0 = k * (v1 * x2 - v2 * x1)
    t1 = k * (v2 * x0 - v0 * x2)
    t2 = k * (v0 * x1 - v1 * x0)
    return (x0 + w * t0 + (v1 * t2 - v2 * t1),
            x1 + w * t1 + (v2 * t0 - v0 * t2),
            x2 + w * t2 + (v0 * t1 - v1 * t0))


def quat_matrix(w, x, y, z, n2):
    r"""The rotation matrix of q = (w, x, y, z) with :math:`|q|^2 = n_2` (slide "matrix of a unit
    quaternion", indices from 0): :math:`r_{00} = 1 - 2(q_2^2 + q_3^2)/n_2`,
    :math:`r_{01} = 2(q_1 q_2 - q_0 q_3)/n_2`, ... (a non-unit q is treated as q / |q|)."""
    s = 2.0 / n2
    x2, y2, z2 = x * s, y * s, z * s
    xx, yy, zz = x * x2, y * y2, z * z2
    xy, xz, yz = x * y2, x * z2, y * z2
    wx, wy, wz = w * x2, w * y2, w * z2
    return (1.0 - (yy + zz), xy - wz, xz + wy,
            xy + wz, 1.0 - (xx + zz), yz - wx,
            xz - wy, yz + wx, 1.0 - (xx + yy))


def quat_from_axis_angle(x, y, z, angle, m):
    r""":math:`q = (\cos\frac{\phi}{2},\; \sin\frac{\phi}{2}\,\mathbf{v})` for a unit axis v = (x, y, z)."""
    s = m.sin(0.5 * angle)
    return m.cos(0.5 * angle), s * x, s * y, s * z


def markley(r00, r01, r02, r10, r11, r12, r20, r21, r22, m):
    """Unit quaternion of a rotation matrix, sign ``q0 >= 0`` (Markley 2008).

    The four rows of ``4 q q^T`` are each proportional to q; the one with the largest diagonal
    entry is used, so no component comes from the square root of a small number.  Accurate to
    rounding for every rotation, angle pi included.  At ``q0 = 0`` (angle pi) the first non-zero
    component is made positive.
    """
    d0 = r00 + r11 + r22
    a, b, c = r21 - r12, r02 - r20, r10 - r01
    e, f, g = r01 + r10, r02 + r20, r12 + r21
    cand = ((1.0 + d0, a, b, c),
            (a, 1.0 + r00 - r11 - r22, e, f),
            (b, e, 1.0 - r00 + r11 - r22, g),
            (c, f, g, 1.0 - r00 - r11 + r22))
    d = [cand[k][k] for k in range(4)]
    w, x, y, z = m.pick(d[0] >= m.max(d[1], d[2], d[3]), d[1] >= m.max(d[2], d[3]), d[2] >= d[3], cand)
    n = m.sqrt(w * w + x * x + y * y + z * z)
    n = m.where(w < 0, -n, n)
    return m.first_nonzero_positive((w / n + 0.0, x / n + 0.0, y / n + 0.0, z / n + 0.0))
