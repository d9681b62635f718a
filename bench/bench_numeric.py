"""Time orientlab beside SciPy's Rotation and transforms3d, in one process; print ratios.

    make bench            # or: .venv/bin/python bench/bench_numeric.py [--n 1000000]

A ratio below 1.0 means orientlab is faster than the peer.  Batch timings take the best of
several repeats; single-rotation timings the best mean over repeated loops.
"""

from __future__ import annotations

import argparse
import sys
import timeit
import warnings

import numpy as np
import transforms3d as t3d
from scipy.spatial.transform import Rotation

import orientlab as ol


def best(fn, repeat=5, number=1):
    return min(timeit.repeat(fn, repeat=repeat, number=number)) / number


def fmt(t):
    return f"{t * 1e3:8.1f} ms" if t >= 1e-3 else f"{t * 1e6:8.2f} us"


def batch_rows(n):
    rng = np.random.default_rng(0)
    R = ol.random_rotations(n, rng=rng)
    q = ol.quat_from_matrix(R)
    q_xyzw = ol.quat_to_xyzw(q)
    p = q[::-1].copy()
    p_xyzw = ol.quat_to_xyzw(p)
    e = ol.euler_from_matrix(R, "ZYX")
    x = rng.standard_normal((n, 3))
    rot = Rotation.from_quat(q_xyzw)
    rot_p = Rotation.from_quat(p_xyzw)
    copy_out = np.empty((n, 3, 3))
    return [
        ("quat -> matrix", lambda: ol.matrix_from_quat(q),
         lambda: Rotation.from_quat(q_xyzw).as_matrix(), lambda: rot.as_matrix()),
        ("matrix -> quat", lambda: ol.quat_from_matrix(R),
         lambda: Rotation.from_matrix(R).as_quat(), None),
        ("euler ZYX -> matrix", lambda: ol.matrix_from_euler(e, "ZYX"),
         lambda: Rotation.from_euler("ZYX", e).as_matrix(), None),
        ("matrix -> euler ZYX", lambda: ol.euler_from_matrix(R, "ZYX"),
         lambda: Rotation.from_matrix(R).as_euler("ZYX"), lambda: rot.as_euler("ZYX")),
        ("compose two batches (quat)", lambda: ol.quat_multiply(p, q),
         lambda: (Rotation.from_quat(p_xyzw) * Rotation.from_quat(q_xyzw)).as_quat(),
         lambda: rot_p * rot),
        ("rotate points (quat)", lambda: ol.quat_rotate(q, x),
         lambda: Rotation.from_quat(q_xyzw).apply(x), lambda: rot.apply(x)),
        ("(copy of a 3x3 batch)", lambda: np.copyto(copy_out, R), None, None),
    ]


def single_rows():
    R = ol.random_rotations(rng=1)
    q = ol.quat_from_matrix(R)
    e = ol.euler_from_matrix(R, "xyz")
    axis, angle = ol.axis_angle_from_matrix(R)
    xyzw = ol.quat_to_xyzw(q)
    x = np.array([0.3, -1.0, 2.0])
    return [
        ("quat -> matrix", lambda: ol.matrix_from_quat(q), lambda: t3d.quaternions.quat2mat(q),
         lambda: Rotation.from_quat(xyzw).as_matrix()),
        ("matrix -> quat", lambda: ol.quat_from_matrix(R), lambda: t3d.quaternions.mat2quat(R),
         lambda: Rotation.from_matrix(R).as_quat()),
        ("euler xyz -> matrix", lambda: ol.matrix_from_euler(e, "xyz"),
         lambda: t3d.euler.euler2mat(*e, "sxyz"), lambda: Rotation.from_euler("xyz", e).as_matrix()),
        ("matrix -> euler xyz", lambda: ol.euler_from_matrix(R, "xyz"),
         lambda: t3d.euler.mat2euler(R, "sxyz"), lambda: Rotation.from_matrix(R).as_euler("xyz")),
        ("axis-angle -> matrix", lambda: ol.matrix_from_axis_angle(axis, angle),
         lambda: t3d.axangles.axangle2mat(axis, angle),
         lambda: Rotation.from_rotvec(axis * angle).as_matrix()),
        ("matrix -> axis-angle", lambda: ol.axis_angle_from_matrix(R),
         lambda: t3d.axangles.mat2axangle(R), lambda: Rotation.from_matrix(R).as_rotvec()),
        ("quat multiply", lambda: ol.quat_multiply(q, q), lambda: t3d.quaternions.qmult(q, q),
         lambda: (Rotation.from_quat(xyzw) * Rotation.from_quat(xyzw)).as_quat()),
        ("rotate a point", lambda: ol.quat_rotate(q, x), lambda: t3d.quaternions.rotate_vector(x, q),
         lambda: Rotation.from_quat(xyzw).apply(x)),
    ]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000, help="batch size (default 10^6)")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore", ol.GimbalLockWarning)
    import scipy

    print(f"numpy {np.__version__}, scipy {scipy.__version__}, transforms3d {t3d.__version__}, "
          f"python {sys.version.split()[0]}")
    print(f"\nBatches of {args.n:,} (best of 5)")
    print(f"| {'operation':28} | {'orientlab':>11} | {'SciPy':>11} | {'ratio':>6} |"
          f" {'SciPy, Rotation prebuilt':>24} | {'ratio':>6} |")
    print(f"|{'-' * 30}|{'-' * 13}|{'-' * 13}|{'-' * 8}|{'-' * 26}|{'-' * 8}|")
    for name, ours, scipy_full, scipy_pre in batch_rows(args.n):
        t = best(ours)
        cols = [fmt(t)]
        for peer in (scipy_full, scipy_pre):
            if peer is None:
                cols += ["", ""]
            else:
                tp = best(peer)
                cols += [fmt(tp), f"{t / tp:6.2f}"]
        print(f"| {name:28} | {cols[0]:>11} | {cols[1]:>11} | {cols[2]:>6} | {cols[3]:>24} | {cols[4]:>6} |")
    print("\nSingle rotations (best mean of 5 x 2000 calls)")
    print(f"| {'operation':28} | {'orientlab':>11} | {'transforms3d':>12} | {'ratio':>6} |"
          f" {'SciPy':>11} | {'ratio':>6} |")
    print(f"|{'-' * 30}|{'-' * 13}|{'-' * 14}|{'-' * 8}|{'-' * 13}|{'-' * 8}|")
    for name, ours, t3, sc in single_rows():
        t = best(ours, number=2000)
        tt = best(t3, number=2000)
        ts = best(sc, number=2000)
        print(f"| {name:28} | {fmt(t):>11} | {fmt(tt):>12} | {t / tt:6.2f} | {fmt(ts):>11} | {t / ts:6.2f} |")


if __name__ == "__main__":
    main()
