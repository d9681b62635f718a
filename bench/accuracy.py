"""Worst round-trip error on the matrix, orientlab beside SciPy, on the hard cases.

    .venv/bin/python bench/accuracy.py

For each group of rotations (random; angle exactly pi; 1e-12 .. 1e-3 from pi and from 0;
every Euler sequence at gimbal lock and 1e-14 .. 1e-6 from it) it prints
max |R' - R| over matrix -> quaternion -> matrix, matrix -> axis-angle -> matrix and
matrix -> Euler (every sequence) -> matrix.
"""

import sys
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

import orientlab as ol

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from conftest import edge_rotations  # noqa: E402


def ours(R):
    errs = [np.abs(ol.matrix_from_quat(ol.quat_from_matrix(R)) - R).max(),
            np.abs(ol.matrix_from_axis_angle(*ol.axis_angle_from_matrix(R)) - R).max()]
    for seq in ol.EULER_SEQUENCES:
        errs.append(np.abs(ol.matrix_from_euler(ol.euler_from_matrix(R, seq), seq) - R).max())
    return max(errs)


def scipy(R):
    r = Rotation.from_matrix(R)
    errs = [np.abs(Rotation.from_quat(r.as_quat()).as_matrix() - R).max(),
            np.abs(Rotation.from_rotvec(r.as_rotvec()).as_matrix() - R).max()]
    for seq in ol.EULER_SEQUENCES:
        errs.append(np.abs(Rotation.from_euler(seq, r.as_euler(seq)).as_matrix() - R).max())
    return max(errs)


def main():
    warnings.simplefilter("ignore")
    rng = np.random.default_rng(5)
    groups = {"random (10^4)": ol.random_rotations(10_000, rng=rng)}
    raw = edge_rotations(rng, n=50)
    summary = {}
    for label, R in raw.items():
        key = f"gimbal lock, {label.split()[-1]} away" if " lock" in label else label
        summary.setdefault(key, []).append(R)
    groups.update({k: np.concatenate(v) for k, v in summary.items()})
    print(f"| {'rotations':34} | {'orientlab':>10} | {'SciPy':>10} |")
    print(f"|{'-' * 36}|{'-' * 12}|{'-' * 12}|")
    worst = 0.0
    for label, R in groups.items():
        e = ours(R)
        worst = max(worst, e)
        print(f"| {label:34} | {e:10.2e} | {scipy(R):10.2e} |")
    print(f"\nworst orientlab round-trip error: {worst:.2e}")


if __name__ == "__main__":
    main()
