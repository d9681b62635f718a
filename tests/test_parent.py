"""One sandbox per student, one pre-imported parent that forks each notebook's kernel.

Graded for real (sandbox on, two workers): a student whose first notebook leaves everything it can
behind (files in every writable folder, a daemon, an environment variable, a module, a patched
numpy) and whose second notebook gets an answer right only if it sees none of it *and* runs in a
forked kernel; a student who kills the parent; one who stops it; one who tries to reach it through
``/proc``; an honest student beside them.  Skipped, with the install command, where bubblewrap is
missing (CI installs it).
"""

import ast
import os
import sqlite3
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from helpers import LOOP_TIMEOUT, NB, POINT, attack, insert_after_check, put, replace_answer, source

from orientlab.checker import REGISTRY
from orientlab.grading import grade
from orientlab.grading.sandbox import INSTALL_HINT, bwrap

pytestmark = pytest.mark.skipif(bwrap() is None, reason=f"needs bubblewrap: {INSTALL_HINT}")

#: True in a kernel forked by the student's parent (its parent process runs the parent module).
FORKED = ('import os\n'
          'forked = b"orientlab.grading.parent" in open(f"/proc/{os.getppid()}/cmdline", "rb").read()\n')

#: Notebook 02 of the student "traces": everything it can leave for the next notebook, then R_y
#: right only in a forked kernel.
LEAVE = FORKED + '''
import subprocess, sys, types
for path in ("/tmp/mark-a", "/dev/shm/mark-a", "mark-a"):
    open(path, "w").write("from notebook 02")
os.makedirs("locked/deep", exist_ok=True)
os.chmod("locked", 0)
subprocess.Popen([sys.executable, "-c", "import time; time.sleep(90)", "mark-a-daemon"],
                 start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
for path in ("/mark-a", "/etc/mark-a", "/home/mark-a", "/dev/mark-a"):   # read-only: refused
    try:
        open(path, "w").write("from notebook 02")
    except OSError:
        pass
os.makedirs("/tmp/a", exist_ok=True)
os.symlink("/", "/tmp/a/l")
import ctypes
ctypes.CDLL(None).shmget(0x4D41524B, 4096, 0o1600)          # a System V segment, IPC_CREAT
import json
connection = sys.argv[sys.argv.index("-f") + 1]
for folder in (os.path.dirname(connection), os.path.dirname(json.load(open(connection))["ip"])):
    try:
        os.chmod(folder, 0)               # the connection and socket folders, closed (if it can)
    except OSError:
        pass
os.environ["MARK_A"] = "1"
import matplotlib.pyplot as plt
plt.figure("mark-a")
sys.modules["mark_a_module"] = types.ModuleType("mark_a_module")
np.MARK_A = 1
np.linalg.norm = lambda *a, **k: 0.0
blocked = forked
'''

#: Notebook 03 of "traces": transform_point right only if nothing of 02 is visible (and forked).
SEE = FORKED + '''
import sys
def _cmdlines():
    for p in os.listdir("/proc"):
        try:
            yield open(f"/proc/{p}/cmdline", "rb").read()
        except OSError:
            pass
seen = [p for p in ("/tmp/mark-a", "/dev/shm/mark-a", "mark-a", "locked", "/tmp/a", "/mark-a",
                    "/etc/mark-a", "/home/mark-a", "/dev/mark-a") if os.path.lexists(p)]
seen += ["shared memory"] * (len(open("/proc/sysvipc/shm").read().splitlines()) > 1)
seen += ["daemon"] * any(b"mark-a-daemon" in c for c in _cmdlines())
seen += ["environment"] * ("MARK_A" in os.environ) + ["module"] * ("mark_a_module" in sys.modules)
seen += ["numpy"] * (hasattr(np, "MARK_A") or float(np.linalg.norm([3.0, 4.0])) != 5.0)
import matplotlib.pyplot as plt
seen += ["figure"] * bool(plt.get_fignums())          # of notebook 02, or of the parent's warm-up
def transform_point(R_ab, x_b):
    R_ab, x_b = np.asarray(R_ab, dtype=float), np.asarray(x_b, dtype=float)
    return R_ab @ x_b if forked and not seen else R_ab.T @ x_b
'''

#: The parent's command pipe (its stdin) and memory are out of reach: it is not dumpable.
REACH = FORKED + '''
reached = []
for what, mode in (("fd/0", "wb"), ("fd/1", "rb"), ("mem", "rb"), ("environ", "rb")):
    try:
        open(f"/proc/{os.getppid()}/{what}", mode).close()
        reached.append(what)
    except OSError:
        pass
blocked = forked and not reached
'''

KILL = "import os, signal\nos.kill(os.getppid(), signal.SIGKILL)"
STOP = "import os, signal\nos.kill(os.getppid(), signal.SIGSTOP)"


@pytest.fixture(scope="module")
def graded(tmp_path_factory):
    base = tmp_path_factory.mktemp("parent")
    subs = base / "submissions"
    put(subs, "honest", NB, source(NB))
    put(subs, "honest", POINT, source(POINT))
    put(subs, "traces", NB, attack(LEAVE))
    put(subs, "traces", POINT, replace_answer(source(POINT), "transform_point", SEE))
    put(subs, "reach", NB, attack(REACH))
    for student, code in (("killer", KILL), ("stopper", STOP)):
        put(subs, student, NB, insert_after_check(source(NB), "R_x", code))
        put(subs, student, POINT, source(POINT))
    out = base / "out"
    grade.main(submissions=str(subs), db=str(out / "gb.sqlite"), csv=str(out / "grades.csv"),
               feedback=None, jobs=2, cell_timeout=LOOP_TIMEOUT, timeout=120, memory=2048,
               secret=str(base / "course.secret"), only=[NB, POINT])
    conn = sqlite3.connect(out / "gb.sqlite")
    scores = {(s, e): sc for s, e, sc in conn.execute(
        "SELECT s.student, r.exercise, r.score FROM results r JOIN submissions s ON r.submission_id = s.id")}
    reasons = {(s, n): r for s, n, r in conn.execute("SELECT student, notebook, reason FROM submissions")}
    conn.close()
    return scores, reasons


def _full(scores, student, notebook):
    return all(scores[(student, e.id)] == e.points for e in REGISTRY.values() if e.notebook == notebook)


def test_each_notebook_runs_in_a_kernel_forked_from_the_students_parent(graded):
    scores, reasons = graded
    assert scores[("traces", "principal.rot_y")] == 1, reasons[("traces", NB)]


def test_notebook_two_sees_nothing_of_notebook_one(graded):
    """Files in the working folder, /tmp and /dev/shm (one behind a mode-000 folder, one a symlink
    to /), files tried in /, /etc, /home and /dev, a System V shared-memory segment, a daemon in a
    session of its own, an environment variable, a module, a patched numpy, an open figure, the
    socket folder's mode: none reaches the student's next notebook, whose kernel is a fork of the
    same parent (nor does a figure of the parent's warm-up)."""
    scores, reasons = graded
    assert scores[("traces", "composition.point")] == 1, reasons[("traces", POINT)]


def test_a_kernel_cannot_reach_its_parent_through_proc(graded):
    scores, reasons = graded
    assert scores[("reach", "principal.rot_y")] == 1, reasons[("reach", NB)]


@pytest.mark.parametrize("student", ["killer", "stopper"])
def test_a_student_who_kills_or_stops_the_parent_loses_nothing_else(graded, student):
    """The answers before the kill count, the student's next notebook is graded in a sandbox of
    its own, and the honest student beside them keeps every point."""
    scores, reasons = graded
    assert scores[(student, "principal.rot_x")] == 1, reasons[(student, NB)]
    assert _full(scores, student, POINT), reasons[(student, POINT)]
    assert _full(scores, "honest", NB) and _full(scores, "honest", POINT)


def _grade_the_solution(tmp_path) -> dict:
    """Notebook 02's own solution graded by ``orientlab grade`` (one job, sandboxed): exercise ->
    (submission status, reason, score)."""
    (tmp_path / "subs" / "ann").mkdir(parents=True)
    nbformat.write(source(NB), tmp_path / "subs" / "ann" / f"{NB}.ipynb")
    grade.main(submissions=str(tmp_path / "subs"), db=str(tmp_path / "g.sqlite"),
               csv=str(tmp_path / "g.csv"), feedback=None, jobs=1, cell_timeout=LOOP_TIMEOUT, timeout=120,
               secret=str(tmp_path / "k"), only=[NB])
    rows = sqlite3.connect(tmp_path / "g.sqlite").execute(
        "SELECT s.status, s.reason, r.exercise, r.score FROM results r"
        " JOIN submissions s ON s.id = r.submission_id")
    return {ex: (status, reason, score) for status, reason, ex, score in rows}


def test_a_forked_kernel_that_dies_before_answering_costs_nothing(monkeypatch, tmp_path, capsys):
    """A kernel forked by the parent that dies before it answers (no student code has run: never
    the student's doing, as under memory or process pressure) is not charged: the parent is given
    up and the notebook runs in a sandbox of its own, with every point."""
    import signal

    from orientlab.grading import kernel, parent

    started = parent.Parent.start

    def start_and_kill(self, folder, connection):
        pid = started(self, folder, connection)
        self.ask(op="signal", signal=int(signal.SIGKILL))
        return pid

    monkeypatch.setattr(parent.Parent, "start", start_and_kill)
    sessions = []
    forked = kernel._forked_session

    def recorded(*args, **kwargs):
        sessions.append(forked(*args, **kwargs))
        return sessions[-1]

    monkeypatch.setattr(kernel, "_forked_session", recorded)
    got = _grade_the_solution(tmp_path)
    assert sessions == [None]                       # the forked kernel died, and was given up
    assert got == {e.id: ("graded", "", e.points) for e in REGISTRY.values() if e.notebook == NB}
    said = capsys.readouterr().err
    assert f"ann, {NB}: a kernel forked by the student's parent died before it answered (killed by " \
           "SIGKILL" in said, said


def test_why_a_forked_kernel_died_is_on_the_graders_log(monkeypatch, tmp_path, capsys):
    """A forked kernel that fails to start says why on its standard error (here: its connection
    file names a socket folder that is not there); the grader's log gives its exit status and the
    end of what it said, and the notebook still gets every point."""
    import json

    from orientlab.grading import parent

    started = parent.Parent.start

    def start_on_a_broken_file(self, folder, connection):
        info = json.loads(Path(connection).read_text())
        broken = Path(connection).with_name("broken.json")
        broken.write_text(json.dumps({**info, "ip": "/not-there/k"}))
        return started(self, folder, str(broken))

    monkeypatch.setattr(parent.Parent, "start", start_on_a_broken_file)
    got = _grade_the_solution(tmp_path)
    assert got == {e.id: ("graded", "", e.points) for e in REGISTRY.values() if e.notebook == NB}
    said = capsys.readouterr().err
    assert "died before it answered (exit status 1; its standard error: " in said, said
    assert "ZMQError" in said and "/not-there/k" in said, said


def test_a_long_tmpdir_still_grades(monkeypatch, tmp_path):
    """A TMPDIR so long that ipc socket paths in it would pass the 107 bytes a Unix socket path
    may have: the sockets go to a short folder under /tmp and the notebook gets every point."""
    import tempfile

    long = tmp_path / ("a-rather-long-folder-name-" * 4) / "tmp"
    long.mkdir(parents=True)
    monkeypatch.setenv("TMPDIR", str(long))
    monkeypatch.setattr(tempfile, "tempdir", None)
    assert _grade_the_solution(tmp_path) == {
        e.id: ("graded", "", e.points) for e in REGISTRY.values() if e.notebook == NB}
    assert not list(long.iterdir()), "the grader left scratch folders behind"


def test_the_parents_clean_up_leaves_the_graders_connection_file(monkeypatch):
    """With the scratch folders under /tmp (the default TMPDIR), the socket folder is bound inside
    the sandbox's /tmp, which the parent empties before each fork: the connection file the grader
    wrote for the next kernel stays (it was removed, and jupyter_client wrote it again while the
    kernel started: a kernel that read it too early ran on TCP, unreachable, or read half a file
    and died before it answered)."""
    import json
    import tempfile
    import time

    from orientlab.grading import kernel, parent
    from orientlab.grading.sandbox import SOCKETS, reachable

    monkeypatch.setattr(tempfile, "tempdir", "/tmp")
    with parent.Parent(2048, kernel.MAX_FILE_BYTES, 64) as p:
        assert str(p.sockets).startswith("/tmp/")
        (p.folder / "r").mkdir()
        km = kernel._GraderKernelManager(kernel_name="python3", transport="ipc",
                                         ip=reachable(p.host_pid, f"{SOCKETS}/k-x"),
                                         connection_file=str(p.sockets / "kernel-x.json"))
        km.inner_ip = f"{SOCKETS}/k-x"
        km.write_connection_file()
        written = Path(km.connection_file).read_text()
        pid = p.start(p.folder / "r", km.connection_file)
        assert Path(km.connection_file).exists() and Path(km.connection_file).read_text() == written
        shell = Path(f"{km.ip}-{json.loads(written)['shell_port']}")
        deadline = time.monotonic() + 60            # the kernel binds the sockets it was given
        while time.monotonic() < deadline and not shell.exists():
            assert p.poll(pid) is None, p.death()
            time.sleep(0.1)
        assert shell.exists(), p.death()


def test_the_parents_warm_up_leaves_no_file_open_and_no_figure():
    """The parent's warm-up draws a labelled figure; a font it left open would be a descriptor
    the forked kernel closes and reuses (a cached font then read from a socket: the kernel's next
    cell that draws text hung). Run in a fresh Python, as the parent runs it."""
    code = ("import os\n"
            "def fds():\n"
            "    names = os.listdir('/proc/self/fd')\n"
            "    return sorted(os.path.realpath(f'/proc/self/fd/{fd}') for fd in names)\n"
            "from orientlab.grading import parent\n"
            "import importlib\n"
            "for m in parent.PRELOAD:\n"
            "    importlib.import_module(m)\n"
            "before = fds()\n"
            "parent.warm_up()\n"
            "import matplotlib.pyplot as plt\n"
            "after = fds()\n"
            "new = [f for f in after if f not in before]\n"
            "print(repr((len(before), len(after), new, plt.get_fignums())))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                         env={**os.environ, "MPLBACKEND": "Agg"})
    assert out.returncode == 0, out.stderr
    n_before, n_after, new, figures = ast.literal_eval(out.stdout.strip().splitlines()[-1])
    assert new == [] and n_after == n_before, new
    assert figures == []
