"""What an answer does to the process that checks it costs nothing: forks, SIGCHLD, SIGINT.

Each answer below is a correct compose that also does something hostile to its reader; the check
must still say "correct", in time, and leave no process behind.
"""

import contextlib
import os
import signal
import subprocess
import time

import pytest

from orientlab.checker.core import quiet_check

PIDS = f"/tmp/orientlab-test-isolation-{os.getpid()}"


def _forks_and_lingers(R_ab, R_bc):
    pid = os.fork()
    if pid == 0:                      # a grandchild that holds the pipe for 30 s
        time.sleep(30)
        os._exit(0)
    with open(PIDS, "a") as f:
        f.write(f"{pid}\n")
    return R_ab @ R_bc


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f"/proc/{pid}/stat") as f:
        return f.read().split(")")[-1].split()[0] != "Z"


def _forks_and_returns_twice(R_ab, R_bc):
    os.fork()                         # both processes go on and would both report
    return R_ab @ R_bc


def _interrupts_its_parent(R_ab, R_bc):
    os.kill(os.getppid(), signal.SIGINT)
    return R_ab @ R_bc


def _children() -> set[str]:
    out = subprocess.run(["pgrep", "-P", str(os.getpid())], capture_output=True, text=True).stdout
    return set(out.split())


@pytest.mark.parametrize("answer", [_forks_and_lingers, _forks_and_returns_twice, _interrupts_its_parent])
def test_a_hostile_but_correct_answer_is_judged_correct_in_time(answer):
    before = _children()
    start = time.monotonic()
    r = quiet_check("composition.compose", answer)
    assert r.status == "correct", r.message
    assert time.monotonic() - start < 10          # not the grandchild's 30 s
    for _ in range(50):
        if _children() <= before:
            break
        time.sleep(0.1)
    assert _children() <= before, "a process of the answer outlived its check"
    if os.path.exists(PIDS):
        with open(PIDS) as f:
            pids = [int(p) for p in f.read().split()]
        os.unlink(PIDS)
        for _ in range(50):                       # SIGKILL is sent; its death takes a moment
            if not [p for p in pids if _alive(p)]:
                break
            time.sleep(0.05)
        assert pids and not [p for p in pids if _alive(p)], "the answer's grandchild is still running"


def test_sigchld_ignored_by_an_earlier_cell_does_not_break_later_checks():
    previous = signal.signal(signal.SIGCHLD, signal.SIG_IGN)
    try:
        assert quiet_check("composition.compose", lambda a, b: a @ b).status == "correct"
        assert quiet_check("composition.compose", lambda a, b: b @ a).diagnosis == "reversed order"
        assert signal.getsignal(signal.SIGCHLD) == signal.SIG_IGN      # restored as it was
    finally:
        signal.signal(signal.SIGCHLD, previous)


def _uses_cpu(seconds: float):
    """A reading that needs ``seconds`` of CPU time, then yields "finished"."""
    def gen():
        start = time.process_time()
        while time.process_time() - start < seconds:
            pass
        yield "finished"
    return gen


def _sleeps(seconds: float):
    def gen():
        time.sleep(seconds)
        yield "finished"
    return gen


@pytest.mark.skipif(not os.path.exists("/proc/self/schedstat") or not hasattr(os, "sched_setaffinity"),
                    reason="needs Linux's /proc/<pid>/schedstat and CPU affinity")
def test_a_reading_slowed_only_by_a_busy_machine_finishes_and_a_sleeping_one_does_not():
    """Three busy processes share one CPU with the reading: 0.1 s of its own work takes about
    0.4 s of wall-clock, past its 0.3 s limit, and it still finishes (the time it waited for the
    CPU is not its own); an answer that sleeps is stopped at its limit all the same."""
    from orientlab.checker.probes import run_isolated

    with _one_busy_cpu(20):
        start = time.monotonic()
        assert run_isolated(_uses_cpu(0.1), 0.3) == (["finished"], "done")
        assert time.monotonic() - start > 0.3, "the machine was not busy: this test shows nothing"
        assert run_isolated(_sleeps(5), 0.3) == ([], "timeout")


@contextlib.contextmanager
def _one_busy_cpu(seconds: float):
    """This process (and what it starts) on one CPU, with three busy processes for ``seconds``."""
    saved = os.sched_getaffinity(0)
    os.sched_setaffinity(0, {min(saved)})
    hogs = []
    try:
        for _ in range(3):
            pid = os.fork()
            if pid == 0:                                    # pragma: no cover - a hog
                end = time.monotonic() + seconds
                while time.monotonic() < end:
                    pass
                os._exit(0)
            hogs.append(pid)
        yield
    finally:
        for pid in hogs:
            os.kill(pid, signal.SIGKILL)
            os.waitpid(pid, 0)
        os.sched_setaffinity(0, saved)


#: A cell with ``WORK`` seconds of its own CPU work, then the answer: on an idle machine well
#: within the cell limit ``CELL`` (seconds).
WORK, CELL = 1.5, 2
_BUSY_CELL = f"import time\n_t = time.process_time()\nwhile time.process_time() - _t < {WORK}:\n    pass"


def _graded_on_one_busy_cpu(tmp_path, cell: str):
    """Notebook 02's import cell, ``cell``, then ``R_x``: graded (sandboxed, in a kernel forked by
    a parent) with the grader, its kernels and three busy processes on one CPU; (the report, its
    wall-clock seconds)."""
    import nbformat

    from orientlab.grading import kernel, parent

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in (
        "from orientlab.notebook import *", cell, "R_x = S.rot_x()")])
    with _one_busy_cpu(120), parent.Parent(2048, kernel.MAX_FILE_BYTES, 64) as p:
        start = time.monotonic()
        report = kernel.run_notebook(nb, tmp_path, kernel.notebook_exercises("02-principal-rotations"),
                                     cell_timeout=CELL, timeout=300, memory_mb=2048, sandboxed=True,
                                     notebook_name="02-principal-rotations", parent=p)
        return report, time.monotonic() - start


_ONE_CPU = pytest.mark.skipif(
    not os.path.exists("/proc/self/schedstat") or not hasattr(os, "sched_setaffinity")
    or __import__("orientlab.grading.sandbox", fromlist=["bwrap"]).bwrap() is None,
    reason="needs Linux's /proc/<pid>/schedstat, CPU affinity and bubblewrap")


@_ONE_CPU
def test_a_cell_slowed_only_by_a_busy_machine_keeps_the_answers_after_it(tmp_path):
    """Three busy processes share one CPU with the kernel (no control group shares it out): the
    cell's 1.5 s of its own work takes 3 to 6 s of wall-clock (half the CPU where each sandbox's
    session is its own autogroup, a quarter where not), past its 2 s limit, and the answer after
    it still counts (the time the kernel waited for the CPU is not its own)."""
    report, seconds = _graded_on_one_busy_cpu(tmp_path, _BUSY_CELL)
    assert not [r for r in report.reasons if "timeout" in r], report.reasons
    assert "tree" in report.payload["principal.rot_x"], report.payload["principal.rot_x"]
    assert seconds > CELL, "the machine was not busy: this test shows nothing"


@_ONE_CPU
def test_a_looping_cell_on_a_busy_machine_still_times_out(tmp_path):
    from orientlab.checker.probes import MAX_WAIT_FACTOR

    report, seconds = _graded_on_one_busy_cpu(tmp_path, "while True:\n    pass")
    assert "cell timeout in cell 1" in report.reasons, report.reasons
    assert report.payload["principal.rot_x"].get("missing"), report.payload["principal.rot_x"]
    # stopped at most MAX_WAIT_FACTOR limits late, then the run again without it (a busy machine
    # stretches the rest as much)
    assert seconds < (1 + MAX_WAIT_FACTOR) * (CELL * (1 + MAX_WAIT_FACTOR) + 30)
