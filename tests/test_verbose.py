"""``orientlab grade -v``: the grading loggers on standard error, and the standard error of a
kernel that failed; without ``-v`` the grader says what it always said."""

import csv
import logging

import pytest
from helpers import CELL_TIMEOUT, NB, insert_after_check, put, source

from orientlab.grading import cli, logs
from orientlab.grading.sandbox import INSTALL_HINT, bwrap
from orientlab.grading.secret import load_or_create

#: What the failing kernel writes to its standard error.
SAID = "orientlab-kernel-said-7c1e"


def test_verbose_sets_the_grading_loggers_level_and_quiet_takes_it_back(capsys):
    log = logging.getLogger("orientlab.grading.kernel")
    try:
        logs.configure(1)
        assert log.isEnabledFor(logging.INFO) and not log.isEnabledFor(logging.DEBUG)
        with logs.grading("ann", NB):
            log.info("hello")
        logs.configure(2)
        assert log.isEnabledFor(logging.DEBUG)
        log.debug("more")
    finally:
        logs.configure(0)
    log.info("not said")
    assert not log.isEnabledFor(logging.INFO)
    assert capsys.readouterr().err.splitlines() == [f"orientlab grade: ann, {NB}: hello",
                                                    "orientlab grade: more"]


def _grade(tmp_path, subs, name, flags, capsys):
    assert cli.main(["grade", str(subs), "--db", str(tmp_path / f"{name}.sqlite"), "--csv",
                     str(tmp_path / f"{name}.csv"), "--feedback", str(tmp_path / f"feedback-{name}"),
                     "--secret", str(tmp_path / "course.secret"), "--notebooks", NB,
                     "--cell-timeout", str(CELL_TIMEOUT), *flags]) == 0
    err = capsys.readouterr().err
    rows = list(csv.DictReader((tmp_path / f"{name}.csv").open()))
    return [line for line in err.splitlines() if not line.startswith("[")], rows   # not the progress bar


@pytest.mark.kernel
@pytest.mark.skipif(bwrap() is None, reason=f"needs bubblewrap: {INSTALL_HINT}")
def test_with_v_a_failing_kernels_standard_error_is_said_and_without_it_nothing_changes(tmp_path, capsys):
    subs = tmp_path / "subs"
    put(subs, "ann", NB, insert_after_check(source(NB), "R_x",
                                            f"import os, time\nos.write(2, b'{SAID}\\n')\n"
                                            "time.sleep(1)\nos._exit(3)"))   # once ipykernel passed it on
    load_or_create(str(tmp_path / "course.secret"))          # both runs say the same about it
    quiet, quiet_rows = _grade(tmp_path, subs, "quiet", [], capsys)
    loud, loud_rows = _grade(tmp_path, subs, "loud", ["-v"], capsys)
    said = [line for line in loud if SAID in line]
    assert said and all(line.startswith(f"orientlab grade: ann, {NB}: the kernel stopped (kernel died in "
                                        "cell") for line in said), loud
    assert any("exit status 3" in line for line in said), said
    assert not any(SAID in line for line in quiet), quiet
    assert set(quiet) < set(loud) and not any("stopped" in line for line in quiet), quiet
    assert [r["principal.rot_x"] for r in quiet_rows] == [r["principal.rot_x"] for r in loud_rows] == ["1"]
    assert quiet_rows[0]["notes"] == loud_rows[0]["notes"] and "kernel died" in quiet_rows[0]["notes"]


@pytest.mark.kernel
def test_with_v_the_standard_error_of_a_kernel_started_on_its_own_is_said_too(tmp_path, capsys):
    """Without a sandbox (and so without a parent) the kernel is started on its own: with ``-v``
    the end of what it wrote to its standard error is said when its run stopped; without, not."""
    subs = tmp_path / "subs"
    put(subs, "ann", NB, insert_after_check(source(NB), "R_x",
                                            f"import os, time\nos.write(2, b'{SAID}\\n')\n"
                                            "time.sleep(1)\nos._exit(3)"))
    load_or_create(str(tmp_path / "course.secret"))
    quiet, _ = _grade(tmp_path, subs, "quiet", ["--no-sandbox"], capsys)
    loud, loud_rows = _grade(tmp_path, subs, "loud", ["--no-sandbox", "-v"], capsys)
    said = [line for line in loud if SAID in line]
    assert said and all(line.startswith(f"orientlab grade: ann, {NB}: the kernel stopped (kernel died in "
                                        "cell") and "its standard error:" in line for line in said), loud
    assert not any(SAID in line for line in quiet), quiet
    assert [r["principal.rot_x"] for r in loud_rows] == ["1"]
