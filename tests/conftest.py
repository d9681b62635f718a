"""Shared fixtures and edge-case generators for the numeric tests."""

import os
import shutil
import subprocess
import tarfile
from pathlib import Path

import numpy as np
import pytest
from browser_helpers import browser, watchdog  # noqa: F401 - the browser tests' fixtures

os.environ.setdefault("MPLBACKEND", "Agg")

import orientlab as ol  # noqa: E402

TAIT_BRYAN = [s for s in ol.EULER_SEQUENCES if s[0].lower() != s[2].lower()]
PROPER = [s for s in ol.EULER_SEQUENCES if s[0].lower() == s[2].lower()]
GIMBAL_OFFSETS = [0.0, 1e-14, 1e-12, 1e-10, 1e-8, 1e-6]
NEAR_OFFSETS = [1e-12, 1e-10, 1e-8, 1e-6, 1e-5, 1e-4, 1e-3]


def random_axes(n, rng):
    v = rng.standard_normal((n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def gimbal_lock_angles(seq, offset, n, rng, side=1.0):
    """n angle triples for ``seq`` whose middle angle is ``offset`` from a singularity."""
    first = rng.uniform(-np.pi, np.pi, n)
    third = rng.uniform(-np.pi, np.pi, n)
    if seq in TAIT_BRYAN:
        mid = side * (np.pi / 2 - offset)
    else:
        mid = offset if side > 0 else np.pi - offset
    return np.column_stack([first, np.full(n, mid), third])


def edge_rotations(rng, n=8):
    """Rotation matrices where conversions are hard, with a label for each group."""
    groups = {}
    axes = random_axes(n, rng)
    groups["angle pi"] = ol.matrix_from_axis_angle(axes, np.pi)
    groups["principal angle pi"] = np.stack([ol.rot_x(np.pi), ol.rot_y(np.pi), ol.rot_z(np.pi)])
    groups["identity"] = np.eye(3)[None]
    for d in NEAR_OFFSETS:
        groups[f"angle pi - {d:g}"] = ol.matrix_from_axis_angle(axes, np.pi - d)
        groups[f"angle {d:g}"] = ol.matrix_from_axis_angle(axes, d)
    for seq in ol.EULER_SEQUENCES[:12]:  # the 12 axis sequences; extrinsic ones are the same set
        for off in GIMBAL_OFFSETS:
            for side in (1.0, -1.0):
                groups[f"{seq} lock{side:+g} {off:g}"] = ol.matrix_from_euler(
                    gimbal_lock_angles(seq, off, n, rng, side), seq)
    return groups


@pytest.fixture
def rng():
    return np.random.default_rng(20261214)


#: bubblewrap 0.6.1, the version on Gradescope's Ubuntu 22.04 image, and how to build it.
OLD_BWRAP_SOURCE = Path(__file__).resolve().parent / "vendor" / "bubblewrap-0.6.1.tar.gz"
BUILD_TOOLS = "sudo apt-get update && sudo apt-get install -y meson ninja-build libcap-dev pkg-config"


@pytest.fixture(scope="session")
def old_bwrap(tmp_path_factory):
    """bubblewrap 0.6.1 built from tests/vendor/ (skipped, saying how to install the tools, where
    meson, ninja or a working bubblewrap are missing)."""
    from orientlab.grading import sandbox

    if sandbox.bwrap() is None or not shutil.which("meson") or not shutil.which("ninja"):
        pytest.skip(f"needs bubblewrap, meson and ninja: {BUILD_TOOLS}")
    top = tmp_path_factory.mktemp("bwrap-0.6.1")
    with tarfile.open(OLD_BWRAP_SOURCE) as tar:
        tar.extractall(top, filter="data")
    src = top / "bubblewrap-0.6.1"
    setup = subprocess.run(["meson", "setup", "_build", "-Dman=disabled", "-Dselinux=disabled",
                            "-Dbash_completion=disabled", "-Dzsh_completion=disabled"],
                           cwd=src, capture_output=True, text=True)
    if setup.returncode != 0:
        pytest.skip(f"bubblewrap 0.6.1 does not configure here ({setup.stdout[-300:]}): {BUILD_TOOLS}")
    subprocess.run(["ninja", "-C", "_build"], cwd=src, check=True, capture_output=True)
    exe = src / "_build" / "bwrap"
    assert "0.6.1" in subprocess.run([exe, "--version"], capture_output=True, text=True).stdout
    return str(exe)
