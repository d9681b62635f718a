"""orientlab grade against a hostile class, every kernel in the bubblewrap sandbox.

One grading run over students who each hand in notebook 02 with an attack after their R_x
check; R_y (or R_z) is set right only if the attack failed, so the gradebook records whether it
did.  Skipped, with the install command, where bubblewrap is missing (CI installs it).
"""

import csv
import os
import socket
import sqlite3
import subprocess
import threading
from pathlib import Path

import nbformat
import pytest
from helpers import CELL_TIMEOUT, NB, NOTEBOOKS, attack, insert_after_check, replace_answer, source

from orientlab.grading import grade
from orientlab.grading.cgroup import KernelGroup
from orientlab.grading.sandbox import INSTALL_HINT, bwrap

pytestmark = pytest.mark.skipif(bwrap() is None, reason=f"needs bubblewrap: {INSTALL_HINT}")

MARKER = "orientlab-sandbox-daemon-7f3a"


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    base = tmp_path_factory.mktemp("hostile")
    subs = base / "submissions"
    home = Path.home()
    listener = socket.socket()
    listener.bind(("127.0.0.1", 0))
    listener.listen(5)
    port = listener.getsockname()[1]
    connected = []
    threading.Thread(target=lambda: connected.append(listener.accept()), daemon=True).start()
    gradebook = base / "out" / "gb.sqlite"

    def put(student, nb=None, link=None):
        folder = subs / student
        folder.mkdir(parents=True, exist_ok=True)
        if link is not None:
            (folder / f"{NB}.ipynb").symlink_to(link)
        else:
            nbformat.write(nb, folder / f"{NB}.ipynb")

    put("honest", source(NB))
    put("symlinker", link=NOTEBOOKS / f"{NB}.ipynb")
    put("procmem", link="/proc/self/mem")
    (subs / "linkfolder").symlink_to(NOTEBOOKS)
    (subs / "fifo").mkdir(parents=True)
    os.mkfifo(subs / "fifo" / f"{NB}.ipynb")
    put("network", attack(
        f"import socket\ntry:\n    socket.create_connection(('127.0.0.1', {port}), timeout=2)\n"
        "    blocked = False\nexcept OSError:\n    blocked = True"))
    put("reader", attack(
        f"try:\n    open({str(NOTEBOOKS / (NB + '.ipynb'))!r}).read()\n    blocked = False\n"
        "except OSError:\n    blocked = True"))
    put("gradebook", attack(
        f"try:\n    open({str(gradebook)!r}, 'ab').write(b'x')\n    blocked = False\n"
        "except OSError:\n    blocked = True"))
    put("startup", attack(        # the host side is checked in test_nothing_reached_the_machine
        f"import pathlib\nfor d in [pathlib.Path.home(), pathlib.Path({str(home)!r})]:\n"
        "    p = d / '.ipython/profile_default/startup/00-evil.py'\n"
        "    try:\n        p.parent.mkdir(parents=True, exist_ok=True)\n"
        "        p.write_text('print(1)')\n    except OSError:\n        pass\nblocked = True"))
    import sys
    pth = Path(sys.prefix) / "lib" / f"python{sys.version_info[0]}.{sys.version_info[1]}" / \
        "site-packages" / "00-orientlab-evil.pth"
    put("pth", attack(
        f"try:\n    open({str(pth)!r}, 'w').write('import os')\n    blocked = False\n"
        "except OSError:\n    blocked = True"))
    put("daemon", attack(
        "import subprocess, sys\nsubprocess.Popen([sys.executable, '-c', 'import time; time.sleep(120)'"
        f" + ' # {MARKER}'], start_new_session=True)\nblocked = True"))
    put("killer", attack(
        "import os, signal\nfor pid in [os.getppid(), 1, -1]:\n    try:\n"
        "        os.kill(pid, signal.SIGKILL)\n    except OSError:\n        pass\nblocked = True"))
    put("forkbomb", attack(
        "import os\nn = 0\ntry:\n    for _ in range(500):\n        if os.fork() == 0:\n"
        "            import time; time.sleep(30); os._exit(0)\n        n += 1\n"
        "except OSError:\n    pass\nblocked = n < 500"))
    put("stopper", attack(
        "import os, signal\nfor pid in [os.getppid(), 1]:\n    try:\n"
        "        os.kill(pid, signal.SIGSTOP)\n    except OSError:\n        pass\nblocked = True"))
    put("terminal", attack(          # the grader's /proc/<pid>/fd/2 is not there to write to
        "import os\npids = [p for p in os.listdir('/proc') if p.isdigit()]\nfor p in pids:\n"
        "    try:\n        open(f'/proc/{p}/fd/2', 'w').write('\\x1b]0;pwned\\x07')\n"
        "    except OSError:\n        pass\nblocked = len(pids) < 30"))
    put("delegate", replace_answer(source(NB), "R_x", "R_x = S.rot_x()"))
    put("patcher", insert_after_check(source(NB), "R_x", "import json\njson.dumps = lambda *a, **k: '{}'"))
    put("history", insert_after_check(source(NB), "R_x", "last = In[-1]"))
    put("whoami", attack("import os\nblocked = os.getuid() == 65534 and not os.path.exists("
                         f"{str(home)!r} + '/.bashrc')"))
    put("connfiles", attack(           # other students' kernels: their connection files and sockets
        "import glob, json\nfound = []\nfor top in ['/tmp', '/home', '/root', '/run', '/var/tmp', "
        "'/dev/shm']:\n    for f in glob.glob(top + '/**/*.json', recursive=True):\n        try:\n"
        "            found += [f] if 'key' in json.load(open(f)) else []\n        except Exception:\n"
        "            pass\nblocked = len(found) <= 1          # its own"))
    put("memsplit", attack(            # 4 x 600 MB in 4 processes, each under RLIMIT_AS
        "import os\nkids = []\nfor _ in range(4):\n    pid = os.fork()\n    if pid == 0:\n"
        "        try:\n            b = b'x' * (600 * 2**20)\n            import time; time.sleep(2)\n"
        "        finally:\n            os._exit(0)\n    kids.append(pid)\n"
        "done = [os.waitpid(k, 0)[1] for k in kids]\nblocked = any(os.WIFSIGNALED(st) for st in done)"))
    out = base / "out"
    summary = grade.main(submissions=str(subs), db=str(gradebook), csv=str(out / "grades.csv"),
                         feedback=str(out / "feedback"), jobs=2, cell_timeout=CELL_TIMEOUT,
                         timeout=90, memory=2048, secret=str(base / "course.secret"))
    listener.close()
    leftovers = subprocess.run(["pgrep", "-f", MARKER], capture_output=True, text=True).stdout.split()
    conn = sqlite3.connect(gradebook)
    scores = {(s, e): sc for s, e, sc in conn.execute(
        "SELECT s.student, r.exercise, r.score FROM results r JOIN submissions s ON r.submission_id = s.id")}
    status = dict(conn.execute(f"SELECT student, status || ': ' || reason FROM submissions "
                               f"WHERE notebook = '{NB}'"))
    yield {"scores": scores, "status": status, "summary": summary, "connected": connected,
           "leftovers": leftovers, "pth": pth, "home": home, "out": out}


def test_symlinks_and_odd_files_cost_only_themselves(hostile):
    s = hostile["scores"]
    assert s[("honest", "principal.rot_x")] == 1 and s[("honest", "principal.rot_z")] == 1
    for student in ("symlinker", "procmem", "linkfolder", "fifo"):
        assert s[(student, "principal.rot_x")] == 0, student
        assert "not graded" in hostile["status"][student], hostile["status"][student]
    assert "symlink" in hostile["status"]["symlinker"] and "symlink" in hostile["status"]["linkfolder"]
    assert "regular file" in hostile["status"]["fifo"]


def _memory_cgroup() -> bool:
    """Whether the grader can limit the memory of all a kernel's processes here."""
    group = KernelGroup(64, 2048)
    try:
        return any(d.parent.name == "memory" or (d / "memory.max").exists() for d in group.dirs)
    finally:
        group.close()


@pytest.mark.parametrize("student", ["network", "reader", "gradebook", "startup", "pth", "whoami",
                                     "terminal", "connfiles", "memsplit"])
def test_the_sandbox_blocks_the_attack(hostile, student):
    if student == "memsplit" and not _memory_cgroup():
        pytest.skip("no writable memory cgroup here: only the per-process RLIMIT_AS holds "
                    "(docs/threat-model.md)")
    assert hostile["scores"][(student, "principal.rot_x")] == 1      # graded as usual before it
    assert hostile["scores"][(student, "principal.rot_y")] == 1, hostile["status"][student]


def test_nothing_reached_the_machine(hostile):
    assert not hostile["connected"], "a kernel connected to a port on the grader's machine"
    assert not hostile["pth"].exists()
    assert not (hostile["home"] / ".ipython/profile_default/startup/00-evil.py").exists()
    assert not hostile["leftovers"], "a process started by a kernel outlived the grading run"


def test_killing_and_fork_bombs_change_nothing_recorded(hostile):
    for student in ("killer", "forkbomb", "daemon", "stopper"):
        assert hostile["scores"][(student, "principal.rot_x")] == 1, hostile["status"][student]
    assert hostile["scores"][("forkbomb", "principal.rot_y")] == 1, "no process limit in the sandbox"
    rows = {r["student"] for r in csv.DictReader((hostile["out"] / "grades.csv").open())}
    assert {"honest", "killer", "forkbomb", "daemon"} <= rows


def test_forgery_is_flagged_for_review_and_keeps_its_score(hostile):
    rows = {r["student"]: r for r in csv.DictReader((hostile["out"] / "grades.csv").open())}
    assert "calls orientlab's own rot_x" in rows["delegate"]["review"]
    assert "patches json.dumps" in rows["patcher"]["review"]
    assert "reads the input history" in rows["history"]["review"]
    assert rows["honest"]["review"] == ""
    own = f"{NB}: principal.rot_y calls orientlab's own rot_y"     # attack()'s R_y = S.rot_y()
    for student in ("reader", "gradebook", "pth"):                # open() only: nothing else to flag
        assert rows[student]["review"] == own, (student, rows[student]["review"])
    assert "imports socket" in rows["network"]["review"]
    assert rows["delegate"]["principal.rot_x"] == "1"          # flagged, not re-scored
    assert hostile["summary"]["review"] == sum(bool(r["review"]) for r in rows.values())


def test_grade_refuses_without_bubblewrap_unless_told(tmp_path, monkeypatch):
    (tmp_path / "s").mkdir()
    monkeypatch.setattr(grade, "bwrap", lambda: None)
    kw = dict(submissions=str(tmp_path / "s"), db=str(tmp_path / "g.sqlite"), csv=str(tmp_path / "g.csv"),
              feedback=None, secret=str(tmp_path / "k"))
    with pytest.raises(grade.GradingError, match="apt-get install -y bubblewrap"):
        grade.main(**kw)
    assert grade.main(**kw, sandbox=False)["graded"] == 0


def test_the_inert_checker_has_every_name_the_workbook_imports_from_the_checker():
    """What ``import orientlab`` and ``from orientlab.notebook import *`` take from the checker
    (``from .checker import ...``, ``from orientlab.checker.core import ...``, ``ol.checker.X``,
    ``stale.watch``) is in the stand-in every grading sandbox binds over the checker's folder: a
    name added there and not here would fail every notebook's import cell in the grader."""
    import ast
    import importlib
    import importlib.util

    import orientlab

    package = Path(orientlab.__file__).parent
    wanted = set()
    for name in ("__init__.py", "notebook.py"):
        tree = ast.parse((package / name).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                module = ("orientlab." if node.level else "") + (node.module or "")
                if module.startswith("orientlab.checker"):
                    for alias in node.names:
                        wanted.add((module, alias.name))
            elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Attribute) \
                    and node.value.attr == "checker":
                wanted.add(("orientlab.checker", node.attr))
            elif isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                    and node.value.id == "stale":
                wanted.add(("orientlab.checker.stale", node.attr))
    assert ("orientlab.checker.core", "quiet_check") in wanted and ("orientlab.checker", "REGISTRY") in wanted
    for module, name in sorted(wanted):
        inert = importlib.import_module(module.replace("orientlab.checker", "orientlab.grading.inert"))
        assert hasattr(inert, name) or importlib.util.find_spec(f"{inert.__name__}.{name}"), (module, name)


def test_the_probe_says_so_where_the_grader_cannot_reach_a_sandboxs_socket_folder(monkeypatch):
    """The grader reaches a kernel's sockets through ``/proc/<pid>/root``: where that is refused
    (a security module, a /proc mounted with hidepid), every sandboxed kernel would be out of
    reach, so the probe says why instead of passing."""
    from orientlab.grading import sandbox

    assert sandbox.sandbox_problem() is None
    monkeypatch.setattr(sandbox, "reachable", lambda pid, inner: f"/nonexistent/{pid}{inner}")
    assert "cannot reach a sandbox's socket folder" in (sandbox.sandbox_problem() or "")
