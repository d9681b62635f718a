"""Grading with bubblewrap 0.6.1, the version on Gradescope's Ubuntu 22.04 image.

It has no ``--size`` (0.7.0) and no ``--disable-userns`` (0.8.0). The sandbox must use neither
there, the probe must try exactly what a kernel's sandbox gets (so it can never pass while every
kernel then fails to start), and a perfect submission must get every point. Built from
tests/vendor/ with meson and ninja (conftest.py's ``old_bwrap``); skipped, saying how to install
them, where they are missing. tests/test_gradescope.py runs the whole bundle under it.
"""

import shutil
import subprocess
from pathlib import Path

import nbformat
import pytest
from conftest import BUILD_TOOLS
from helpers import CELL_TIMEOUT, NB, attack, source

from orientlab.checker import REGISTRY
from orientlab.grading import grade, sandbox
from orientlab.grading.kernel import notebook_exercises, run_notebook

pytestmark = pytest.mark.skipif(sandbox.bwrap() is None or not shutil.which("meson")
                                or not shutil.which("ninja"),
                                reason=f"needs bubblewrap, meson and ninja: {BUILD_TOOLS}")


def test_the_old_bubblewrap_lacks_the_new_options_and_the_sandbox_knows(old_bwrap, monkeypatch):
    refused = subprocess.run([old_bwrap, "--size", "1000", "--tmpfs", "/tmp", "--ro-bind", "/", "/",
                              "true"], capture_output=True, text=True)
    assert refused.returncode != 0                        # what made every kernel fail to start
    monkeypatch.setenv("ORIENTLAB_BWRAP", old_bwrap)
    assert sandbox.bwrap() == old_bwrap
    assert sandbox.options(old_bwrap) == frozenset()
    assert sandbox.options(shutil.which("bwrap") or old_bwrap) <= set(sandbox.OPTIONAL)
    assert sandbox.sandbox_problem() is None
    argv = sandbox.sandbox_argv(["python", "-m", "ipykernel_launcher", "-f", "k.json"],
                                scratch=Path("/tmp"), sockets=Path("/tmp"), memory_mb=512)
    assert "--size" not in argv and "--disable-userns" not in argv
    assert len(sandbox.missing_options()) == 2


def test_a_perfect_submission_gets_every_point_under_the_old_bubblewrap(old_bwrap, monkeypatch, tmp_path,
                                                                        capsys):
    monkeypatch.setenv("ORIENTLAB_BWRAP", old_bwrap)
    name = "02-principal-rotations"
    exercises = notebook_exercises(name)
    report = run_notebook(source(name), tmp_path, exercises, cell_timeout=CELL_TIMEOUT, timeout=120,
                          memory_mb=2048, sandboxed=True, notebook_name=name)
    assert not report.reasons, report.reasons
    subs = tmp_path / "subs" / "ann"
    subs.mkdir(parents=True)
    nbformat.write(source(name), subs / f"{name}.ipynb")
    summary = grade.main(submissions=str(tmp_path / "subs"), db=str(tmp_path / "g.sqlite"),
                         csv=str(tmp_path / "g.csv"), feedback=None, jobs=1, cell_timeout=CELL_TIMEOUT,
                         timeout=120, secret=str(tmp_path / "course.secret"), only=[name])
    assert summary["problems"] == 0
    rows = (tmp_path / "g.csv").read_text().splitlines()
    header, ann = rows[0].split(","), rows[1].split(",")
    for ex in exercises:
        assert float(ann[header.index(ex.id)]) == REGISTRY[ex.id].points, (ex.id, rows)
    assert "older than the sandbox prefers" in capsys.readouterr().err


def test_under_the_old_bubblewrap_a_kernel_writes_nothing_to_the_graders_disk(old_bwrap, monkeypatch,
                                                                              tmp_path):
    """No ``--size`` there: the socket tmpfs is private but not size-limited (README); the folder of
    the connection file, on the grader's disk, is read-only all the same."""
    from orientlab.grading.options import RunOptions

    monkeypatch.setenv("ORIENTLAB_BWRAP", old_bwrap)
    fill = ("import os\nfrom ipykernel import get_connection_file\ntry:\n"
            "    open(os.path.join(os.path.dirname(get_connection_file()), 'fill'), 'wb').write(b'x')\n"
            "    blocked = False\nexcept OSError:\n    blocked = True")
    path = tmp_path / f"{NB}.ipynb"
    nbformat.write(attack(fill), path)
    rec = grade.grade_notebook("s", NB, str(path), "x", RunOptions(CELL_TIMEOUT, 120, 2048, True, b"k" * 32),
                               path.read_bytes())
    assert rec["status"] == "graded", rec["reason"]
    assert {r["exercise_id"]: r["score"] for r in rec["results"]}["principal.rot_y"] == 1, rec
