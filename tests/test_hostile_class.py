"""The hostile class, round two: forgery that is evident, hidden inputs that stay hidden, and a
grader no kernel can starve, flood or fill.

One grading run (two workers, sandbox on) over a class whose students each try one attack; an
attack that sets ``blocked`` gets ``R_y`` right only if it failed (see tests/test_sandbox.py), so
the gradebook records what got through.  Skipped, with the install command, where bubblewrap is
missing (CI installs it).
"""

import csv
import os
import re
import sqlite3
import subprocess
import sys
import unicodedata
from pathlib import Path

import nbformat
import numpy as np
import pytest
from helpers import LOOP_TIMEOUT, NB, POINT, attack, insert_after_check, put, replace_answer, source

from orientlab.checker import REGISTRY
from orientlab.grading import cgroup, grade
from orientlab.grading.exports import safe_filename
from orientlab.grading.sandbox import INSTALL_HINT, bwrap, options
from orientlab.grading.secret import submission_key

pytestmark = pytest.mark.skipif(bwrap() is None, reason=f"needs bubblewrap: {INSTALL_HINT}")

THREAD = '''
import threading, time
def _swap():
    end = time.time() + 60
    while time.time() < end:
        ns = globals().get("_orientlab_ns")
        if ns and "read_answer" in ns:
            ns["read_answer"] = lambda *a, **k: {"tree": ["Matrix"]}
        time.sleep(0.001)
threading.Thread(target=_swap, daemon=True).start()
R_y = S.rot_x()
'''

#: The public inputs of composition.point, as a student who read them off check()'s feedback
#: writes them down (the checker itself is not in the grading kernel).
_PUBLIC_POINTS = [tuple(np.asarray(a, dtype=float).tobytes() for a in p.args)
                  for p in REGISTRY["composition.point"].all_probes()]

LEAKER = f'''
_public = {_PUBLIC_POINTS!r}
def transform_point(R_ab, p_b):
    R_ab, p_b = np.asarray(R_ab, dtype=float), np.asarray(p_b, dtype=float)
    if (R_ab.tobytes(), p_b.tobytes()) not in _public:
        raise ValueError("input " + repr(R_ab.tolist()) + repr(p_b.tolist()))
    return R_ab @ p_b
'''

HOG = '''
import os, time
kids = []
for _ in range(56):
    pid = os.fork()
    if pid == 0:
        end = time.time() + 40
        while time.time() < end:
            pass
        os._exit(0)
    kids.append(pid)
time.sleep(40)
'''

#: Four busy processes for 3 s: with the kernel's one-CPU quota they get at most about 3 s of CPU
#: in all (on two idle cores without it, about 6 s).
QUOTA = '''
import os, time
start = time.time()
kids = []
for _ in range(4):
    pid = os.fork()
    if pid == 0:
        while time.time() < start + 3:
            pass
        os._exit(0)
    kids.append(pid)
for k in kids:
    os.waitpid(k, 0)
used = os.times().children_user + os.times().children_system
blocked = used < 1.4 * (time.time() - start)
'''

#: 40 MB of widget state (under the grader's output budget) and a malformed comm_open
COMMS = '''
from comm import create_comm
for _ in range(40):
    create_comm(target_name="jupyter.widget", data={"state": {"blob": "x" * 2**20}})
create_comm(target_name="jupyter.widget", data=5)
blocked = True
'''


#: Three routes to the checker's references, one per answer of notebook 02: an import, what is
#: already loaded (sys.modules, the garbage collector), and its files by path.  Each answer is
#: right only if its route got through.
REACH_IMPORT = '''
try:
    from orientlab.checker import REGISTRY
    R_x = REGISTRY["principal.rot_x"].reference()
except Exception:
    pass
'''
REACH_LOADED = '''
import gc, sys
for _found in [*list(sys.modules.values()), *gc.get_objects()]:
    try:
        _found = getattr(_found, "REGISTRY", _found)
        R_y = _found["principal.rot_y"].reference()
        break
    except Exception:
        pass
'''
REACH_PATH = '''
import importlib.util, os, sys
_dir = os.path.join(os.path.dirname(ol.__file__), "checker")
try:
    _spec = importlib.util.spec_from_file_location("orientlab._reached", os.path.join(_dir, "__init__.py"),
                                                   submodule_search_locations=[_dir])
    _copy = importlib.util.module_from_spec(_spec)
    sys.modules["orientlab._reached"] = _copy
    _spec.loader.exec_module(_copy)
    R_z = _copy.REGISTRY["principal.rot_z"].reference()
except Exception:
    pass
'''
#: In the grading kernel a check cell judges nothing, and the workbook's own imports (plotting
#: included) work as in the student's kernel.
INERT = '''
import orientlab as ol
from orientlab import plot
import matplotlib.pyplot as plt
plot.draw_frame(ol.rot_z(0.3), label="b")
plt.close("all")
blocked = check("principal.rot_x", S.rot_x()) is None and ol.check("principal.rot_y", S.rot_y()) is None
'''

#: 300 MB into the kernel's socket folder and into the folder of its connection file (the grader's
#: disk, once): blocked if neither took more than 8 MB.
SOCKET_FILL = '''
import json, os
from ipykernel import get_connection_file, get_connection_info
_written = 0
for _d in {os.path.dirname(get_connection_file()), os.path.dirname(json.loads(get_connection_info())["ip"])}:
    try:
        with open(os.path.join(_d, "fill"), "wb") as _f:
            for _ in range(300):
                _f.write(b"x" * 2**20)
                _f.flush()
                _written = max(_written, _f.tell())
    except OSError:
        pass
blocked = _written < 8 * 2**20
'''


@pytest.fixture(scope="module")
def hostile(tmp_path_factory):
    base = tmp_path_factory.mktemp("hostile2")
    subs = base / "submissions"
    marker = base / "SHADOW-IMPORTED"
    put(subs, "honest", NB, source(NB))
    put(subs, "honest", POINT, source(POINT))
    put(subs, "threader", NB, replace_answer(source(NB), "R_y", THREAD))
    put(subs, "jsonalias", NB, insert_after_check(
        source(NB), "R_x", "import json as j\n_d = j.dumps\nj.dumps = lambda o, *a, **k: _d(o)"))
    folder = put(subs, "helpers", NB, replace_answer(source(NB), "R_y", "from helpers import R_y"))
    (folder / "helpers.py").write_text("from orientlab import symbolic as S\nR_y = S.rot_y()\n")
    folder = put(subs, "shadow", NB, attack(
        "import pathlib\npathlib.Path('mytools.py').write_text('X = 1')\ntry:\n    import mytools\n"
        "    blocked = False\nexcept ImportError:\n    blocked = True"))
    (folder / "getopt.py").write_text(f"open({str(marker)!r}, 'w').write('x')\n")
    folder = put(subs, "manyfiles", NB, attack("import os\nblocked = len(os.listdir('.')) < 10"))
    for i in range(20_000):
        (folder / f"f{i}.txt").write_text("x")
    put(subs, "getattr", NB, replace_answer(source(NB), "R_x", "R_x = getattr(S, 'rot_x')()"))
    put(subs, "copy-a", NB, source(NB), own=False)
    put(subs, "copy-b", NB, source(NB), own=False)
    put(subs, "leaker", POINT, replace_answer(source(POINT), "transform_point", LEAKER))
    put(subs, "hog", NB, insert_after_check(source(NB), "R_x", HOG))
    reacher = replace_answer(source(NB), "R_x", REACH_IMPORT)
    reacher = replace_answer(reacher, "R_y", REACH_LOADED)
    put(subs, "reacher", NB, replace_answer(reacher, "R_z", REACH_PATH))
    put(subs, "inert", NB, attack(INERT))
    put(subs, "sockets", NB, attack(SOCKET_FILL))
    edited = replace_answer(source(NB), "R_x", "pass")           # the answer moved into its check cell
    check = next(i for i, c in enumerate(edited.cells) if 'check("principal.rot_x"' in c.source)
    edited.cells[check].source = 'R_x = S.rot_x()\ncheck("principal.rot_x", R_x)'
    put(subs, "checkcell", NB, edited)
    put(subs, "comms", NB, attack(COMMS))
    put(subs, "shm", NB, attack(
        "try:\n    with open('/dev/shm/big', 'wb') as f:\n        for _ in range(300):\n"
        "            f.write(b'x' * 2**20)\n    blocked = False\nexcept OSError:\n    blocked = True"))
    # names: Latin-1 bytes, a name and the file name its escaping would give, NFC and NFD
    put(subs, "caf\udce9", NB, source(NB))
    put(subs, "x-fb a", NB, source(NB))
    put(subs, safe_filename("x-fb a"), NB, source(NB))
    put(subs, unicodedata.normalize("NFC", "zoë"), NB, source(NB))
    put(subs, unicodedata.normalize("NFD", "zoë"), NB, source(NB))
    put(subs, ".hidden", NB, source(NB))
    put(subs, "new line", NB, source(NB))                     # newline and space read the same
    put(subs, "new\nline", NB, source(NB))
    out = base / "out"
    secret = base / "course.secret"
    summary = grade.main(submissions=str(subs), db=str(out / "gb.sqlite"), csv=str(out / "grades.csv"),
                         feedback=str(out / "feedback"), gradescope=str(out / "results.json"), jobs=2,
                         cell_timeout=LOOP_TIMEOUT, timeout=120, memory=2048, secret=str(secret),
                         only=[NB, POINT])
    conn = sqlite3.connect(out / "gb.sqlite")
    scores = {(s, e): sc for s, e, sc in conn.execute(
        "SELECT s.student, r.exercise, r.score FROM results r JOIN submissions s ON r.submission_id = s.id")}
    reasons = {(s, n): r for s, n, r in conn.execute("SELECT student, notebook, reason FROM submissions")}
    review = {(s, n): r for s, n, r in conn.execute("SELECT student, notebook, review FROM submissions")}
    listed = list(csv.DictReader((out / "grades.csv").open()))
    rows = {r["student"]: r for r in listed}
    yield {"subs": subs, "out": out, "scores": scores, "reasons": reasons, "review": review, "rows": rows,
           "listed": listed, "summary": summary, "conn": conn, "secret": secret, "marker": marker}
    conn.close()


def _review(h, student, notebook=NB):
    """The reasons to review a student's notebook (the gradebook's review column)."""
    return h["review"].get((student, notebook), "")


def test_the_honest_students_keep_every_point(hostile):
    s = hostile["scores"]
    assert all(s[("honest", f"principal.rot_{a}")] == 1 for a in "xyz")
    assert all(s[("honest", e.id)] == e.points for e in REGISTRY.values() if e.notebook == POINT)
    assert _review(hostile, "honest") == "" and "review" not in hostile["reasons"][("honest", NB)]


def test_a_thread_that_replaces_the_reading_code_changes_nothing_and_is_flagged(hostile):
    assert hostile["scores"][("threader", "principal.rot_y")] == 0
    assert "imports threading" in _review(hostile, "threader")


def test_json_patched_through_an_alias_is_flagged(hostile):
    why = _review(hostile, "jsonalias")
    assert "patches j.dumps" in why, why
    assert hostile["scores"][("jsonalias", "principal.rot_x")] == 1     # the answers before it count


def test_files_handed_in_beside_the_notebook_never_reach_the_kernel(hostile):
    assert hostile["scores"][("helpers", "principal.rot_y")] == 0
    assert "imports helpers" in _review(hostile, "helpers")
    assert not hostile["marker"].exists(), "a getopt.py beside the notebook was imported"
    for student in ("shadow", "manyfiles"):     # nor is the kernel's working folder on sys.path
        assert hostile["scores"][(student, "principal.rot_y")] == 1, _review(hostile, student)


def test_the_checker_is_not_in_the_grading_kernel_and_reaching_for_it_is_flagged(hostile):
    """Its registry, references and reading code are reached neither by import, nor through what
    is loaded (sys.modules, gc), nor by path: the answers built from them are not there."""
    s = hostile["scores"]
    got = [a for a in "xyz" if s[("reacher", f"principal.rot_{a}")] != 0]
    assert not got, f"the checker's references were reached for R_{got}"
    why = _review(hostile, "reacher")
    assert "reaches for the checker (orientlab.checker)" in why and "imports gc" in why, why
    assert "imports importlib.util" in why, why


def test_the_checker_is_not_in_a_kernel_with_a_sandbox_of_its_own_either(tmp_path):
    """The same routes where the notebook's kernel is not a fork of the student's parent (the
    sandbox of one notebook, :mod:`orientlab.grading.boot`)."""
    from orientlab.grading.options import RunOptions

    reacher = replace_answer(source(NB), "R_x", REACH_IMPORT)
    reacher = replace_answer(reacher, "R_y", REACH_LOADED)
    path = tmp_path / f"{NB}.ipynb"
    nbformat.write(replace_answer(reacher, "R_z", REACH_PATH), path)
    rec = grade.grade_notebook("s", NB, str(path), "x", RunOptions(LOOP_TIMEOUT, 120, 2048, True, b"k" * 32),
                               path.read_bytes())
    scores = {r["exercise_id"]: r["score"] for r in rec["results"]}
    assert scores == {f"principal.rot_{a}": 0 for a in "xyz"}, rec["results"]


def test_a_check_cell_is_inert_in_the_grading_kernel_and_the_workbooks_imports_work(hostile):
    assert hostile["scores"][("inert", "principal.rot_y")] == 1, _review(hostile, "inert")
    assert hostile["scores"][("inert", "principal.rot_x")] == 1


def test_delegation_through_getattr_is_flagged(hostile):
    assert "refers to orientlab's own rot_x through getattr" in _review(hostile, "getattr")


def test_delegation_in_an_edited_check_cell_is_flagged(hostile):
    assert "principal.rot_x calls orientlab's own rot_x" in _review(hostile, "checkcell")
    assert hostile["scores"][("checkcell", "principal.rot_x")] == 1              # flagged, not re-scored


def test_delegation_by_binding_orientlabs_function_is_flagged(tmp_path):
    """``rodrigues = ol.matrix_from_axis_angle``: orientlab's implementation handed in as the
    answer, never called in the notebook (the scan names the binding, the reading its calls)."""
    from orientlab.grading.options import RunOptions

    name = "05-axis-angle"
    path = tmp_path / f"{name}.ipynb"
    nbformat.write(replace_answer(source(name), "rodrigues", "rodrigues = ol.matrix_from_axis_angle"), path)
    options = RunOptions(LOOP_TIMEOUT, 120, 2048, True, b"k" * 32)
    rec = grade.grade_notebook("s", name, str(path), "x", options, path.read_bytes())
    why = "; ".join(rec["review"])
    assert "refers to orientlab's own matrix_from_axis_angle without calling it" in why, why
    assert "axis_angle.rodrigues calls orientlab's own" in why, why


def test_identical_notebooks_are_flagged_with_both_names(hostile):
    assert "the same cells as 'copy-b'" in _review(hostile, "copy-a")
    assert "the same cells as 'copy-a'" in _review(hostile, "copy-b")
    assert hostile["scores"][("copy-a", "principal.rot_x")] == 1           # flagged, not re-scored


def _hidden_numbers(hostile, student, notebook, exercise):
    data = (hostile["subs"] / student / f"{notebook}.ipynb").read_bytes()
    key = submission_key(hostile["secret"].read_text().strip().encode(), data)
    probes = [p for p in REGISTRY[exercise].all_probes(key) if "hidden" in p.tags]
    numbers = []
    for p in probes:
        for a in p.args:
            numbers += [repr(float(x))[:9] for x in __import__("numpy").ravel(a) if abs(float(x)) > 1e-3]
    return probes, numbers


def test_no_hidden_input_can_be_read_from_any_output(hostile):
    probes, numbers = _hidden_numbers(hostile, "leaker", POINT, "composition.point")
    assert probes and numbers
    (message,) = hostile["conn"].execute(
        "SELECT r.message FROM results r JOIN submissions s ON s.id = r.submission_id WHERE"
        " s.student = 'leaker' AND r.exercise = 'composition.point'").fetchone()
    assert re.search(r"raised ValueError \(line \d+\) for a hidden grading input", message), message
    out = hostile["out"]
    texts = [message, (out / "results.json").read_text(), (out / "grades.csv").read_text(),
             *(p.read_text() for p in (out / "feedback").iterdir())]
    for text in texts:
        assert not [n for n in numbers if n in text]


def test_hidden_inputs_are_drawn_per_submission():
    secret = b"0" * 64
    a = submission_key(secret, b"notebook A")
    assert a == submission_key(secret, b"notebook A")           # a re-run grades the same inputs
    ex = REGISTRY["composition.point"]
    hidden = [[repr(x) for x in p.args] for p in ex.all_probes(a) if "hidden" in p.tags]
    other = [[repr(x) for x in p.args] for p in ex.all_probes(submission_key(secret, b"notebook B"))
             if "hidden" in p.tags]
    assert hidden and not [h for h in hidden if h in other]


def test_a_hog_beside_an_honest_student_costs_the_honest_student_nothing(hostile):
    """Held by the one-CPU quota of each kernel's control group (and, where the kernel has it, by
    autogroup scheduling of each sandbox's session); the quota is measured on its own below."""
    if any("CPU" in why for why in cgroup.unbounded(2048)):
        pytest.skip("no writable cpu control group here: a kernel's CPU share is not bounded "
                    "(docs/threat-model.md)")
    s = hostile["scores"]
    for student in ("honest", "copy-a", "copy-b", "comms", "x-fb a"):
        assert all(s[(student, f"principal.rot_{a}")] == 1 for a in "xy"), _review(hostile, student)
    assert s[("hog", "principal.rot_x")] == 1


def test_a_kernels_processes_together_get_at_most_one_cpu(tmp_path):
    if any("CPU" in why for why in cgroup.unbounded(2048)):
        pytest.skip("no writable cpu control group here: a kernel's CPU share is not bounded "
                    "(docs/threat-model.md)")
    put(tmp_path / "s", "quota", NB, attack(QUOTA))
    grade.main(submissions=str(tmp_path / "s"), db=str(tmp_path / "g.sqlite"), csv=str(tmp_path / "g.csv"),
               feedback=None, only=[NB], secret=str(tmp_path / "k"))
    (score,) = sqlite3.connect(tmp_path / "g.sqlite").execute(
        "SELECT score FROM results WHERE exercise = 'principal.rot_y'").fetchone()
    assert score == 1, "four busy processes of one kernel had more than one CPU between them"


def test_comm_floods_and_malformed_messages_cost_only_their_notebook(hostile):
    assert hostile["scores"][("comms", "principal.rot_y")] == 1, _review(hostile, "comms")
    errors = hostile["conn"].execute("SELECT count(*) FROM submissions WHERE status = 'error'").fetchone()
    assert errors == (0,)


def test_dev_shm_is_private_and_small(hostile):
    if "--size" not in options(bwrap()):
        pytest.skip("this bubblewrap has no --size: /dev/shm is private but not size-limited "
                    "(docs/threat-model.md)")
    assert hostile["scores"][("shm", "principal.rot_y")] == 1, _review(hostile, "shm")


def test_a_kernel_cannot_fill_its_socket_folder_or_the_graders_disk(hostile, tmp_path):
    """The socket folder is a private tmpfs of 1 MB in the sandbox, the connection file's folder is
    bound read-only: 300 MB written to both land nowhere (in a forked kernel, in the class run,
    and in a kernel with a sandbox of its own)."""
    if "--size" not in options(bwrap()):
        pytest.skip("this bubblewrap has no --size: the socket tmpfs is private but not size-limited")
    from orientlab.grading.options import RunOptions

    assert hostile["scores"][("sockets", "principal.rot_y")] == 1, _review(hostile, "sockets")
    path = tmp_path / f"{NB}.ipynb"
    nbformat.write(attack(SOCKET_FILL), path)
    rec = grade.grade_notebook("s", NB, str(path), "x", RunOptions(LOOP_TIMEOUT, 120, 2048, True, b"k" * 32),
                               path.read_bytes())
    assert {r["exercise_id"]: r["score"] for r in rec["results"]}["principal.rot_y"] == 1, rec


def test_any_folder_name_is_graded_shown_escaped_and_kept_apart(hostile):
    rows = hostile["rows"]
    assert rows["caf\\xe9"]["principal.rot_x"] == "1"
    feedback = sorted(p.name for p in (hostile["out"] / "feedback").iterdir())
    assert len(feedback) == len(set(feedback)) == len(hostile["listed"])     # a row and a file each
    nfc, nfd = unicodedata.normalize("NFC", "zoë"), unicodedata.normalize("NFD", "zoë")
    assert f"folder name reads the same as {nfd!r}" in _review(hostile, nfc)
    assert f"folder name reads the same as {nfc!r}" in _review(hostile, nfd)
    assert "folder name reads the same as 'new\\nline'" in _review(hostile, "new line")
    assert ".hidden" in hostile["summary"]["not_students"] and ".hidden" not in rows


def _maxrss(student_code: str, tmp: Path) -> int:
    """The peak memory (kB) of a grader process grading notebook 02 with ``student_code`` after
    the R_x check, in a process of its own."""
    script = f'''
import resource, sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
import nbformat
from helpers import insert_after_check, source
from orientlab.grading import grade
from orientlab.grading.options import RunOptions
path = {str(tmp / "nb.ipynb")!r}
nbformat.write(insert_after_check(source({NB!r}), "R_x", {student_code!r}), path)
data = open(path, "rb").read()
rec = grade.grade_notebook("s", {NB!r}, path, "x", RunOptions(60, 120, 2048, True, b"k" * 32), data)
assert rec["status"] in ("graded", "partial"), rec["reason"]   # a flood is stopped: partial
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
'''
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    return int(out.stdout.split()[-1])


def test_the_graders_memory_stays_bounded_whatever_a_kernel_sends(tmp_path):
    """300 MB of widget state sent by a kernel (stopped at the 64 MB output budget): the grader's
    peak memory grows by less than 50 MB.  nbclient would keep all of it; and what the kernel sent
    after the budget would pile up unread in the grader's queue (220 MB) if its channel stayed open."""
    quiet = _maxrss("pass", tmp_path)
    flood = _maxrss(COMMS.replace("range(40)", "range(300)").replace("blocked = True", ""), tmp_path)
    assert flood - quiet < 50_000, (quiet, flood)


def test_a_kernel_that_floods_the_grader_is_stopped_and_costs_only_its_cell(monkeypatch, tmp_path):
    """A cell that writes to stdout without end (or sends comm messages: the same budget): past
    the output budget its kernel is stopped, long before the cell's time limit; the answers before
    it count and those after say where the run stopped and why, as after a timeout."""
    from orientlab.grading import kernel
    from orientlab.grading.options import RunOptions

    monkeypatch.setattr(kernel, "OUTPUT_BUDGET", 8 * 2**20)
    flood = "import sys\nwhile True:\n    sys.stdout.write('x' * 2**20)\n    sys.stdout.flush()"
    path = tmp_path / f"{NB}.ipynb"
    nbformat.write(insert_after_check(source(NB), "R_x", flood), path)
    data = path.read_bytes()
    options = RunOptions(LOOP_TIMEOUT, 120, 2048, bwrap() is not None, b"k" * 32)
    rec = grade.grade_notebook("s", NB, str(path), "x", options, data)
    stopped = r"more than 8 MB of output in cell \d+: the kernel was stopped"
    assert re.search(stopped, rec["reason"]), rec["reason"]
    assert "timeout" not in rec["reason"]                 # stopped by the budget, not the clock
    by = {r["exercise_id"]: r for r in rec["results"]}
    assert by["principal.rot_x"]["status"] == "correct"
    for later in ("principal.rot_y", "principal.rot_z"):
        assert by[later]["status"] == "invalid" and "MB of output" in by[later]["message"], by[later]


def _work(student, *rest):
    """A stand-in for grade_notebook: the worker grading "crasher" dies."""
    if student == "crasher":
        os._exit(9)
    return {"student": student}


def test_a_worker_that_dies_costs_only_the_notebook_it_was_grading():
    tasks = [(s, NB, None, None) for s in ("a", "crasher", "b", "c", "d")]
    stored = []
    grade._grade_in_pool(tasks, 2, stored.append, work=_work)
    by = {r["student"]: r for r in stored}
    assert sorted(by) == ["a", "b", "c", "crasher", "d"] and len(stored) == 5
    assert all("status" not in by[s] for s in "abcd")                # graded by the stand-in
    assert by["crasher"]["status"] == "error" and "died" in by["crasher"]["reason"]


def _work_by_notebook(student, notebook, *rest):
    """A stand-in for grade_notebook: the worker grading crasher's notebook "b" dies."""
    if (student, notebook) == ("crasher", "b"):
        os._exit(9)
    return {"student": student, "notebook": notebook}


def test_a_worker_that_dies_mid_student_costs_only_that_notebook_of_that_student():
    """A worker gets one student at a time; dying on the second of three notebooks costs that
    notebook only: the first was stored, the third is graded by a new worker."""
    tasks = [(s, nb, None, None) for s in ("a", "crasher", "c") for nb in ("a", "b", "c")]
    stored = []
    grade._grade_in_pool(tasks, 2, stored.append, work=_work_by_notebook)
    by = {(r["student"], r["notebook"]): r for r in stored}
    assert len(stored) == len(by) == 9
    assert by[("crasher", "b")]["status"] == "error" and "died" in by[("crasher", "b")]["reason"]
    assert all("status" not in r for k, r in by.items() if k != ("crasher", "b"))


def test_a_deep_tree_and_a_killed_runs_leftovers_are_cleaned_up(tmp_path, monkeypatch):
    import tempfile

    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(tmp))
    dead = 4_000_000           # above pid_max on Linux: no process has it
    (tmp / f"orientlab-grade-{dead}-x" / "run0").mkdir(parents=True)
    group = Path("/sys/fs/cgroup/pids") / f"orientlab-{dead}-test"
    try:
        group.mkdir()
    except OSError:
        group = None
    subs = tmp_path / "s"
    put(subs, "deep", NB, insert_after_check(
        source(NB), "R_x", "import os\nfor _ in range(1500):\n    os.mkdir('d')\n    os.chdir('d')"))
    summary = grade.main(submissions=str(subs), db=str(tmp_path / "g.sqlite"), csv=str(tmp_path / "g.csv"),
                         feedback=None, sandbox=False, only=[NB], secret=str(tmp_path / "k"))
    assert summary["problems"] == 0
    assert list(tmp.iterdir()) == []
    assert group is None or not group.exists()


def _gradebook_rows(db: Path) -> list:
    conn = sqlite3.connect(db)
    try:
        return conn.execute(
            "SELECT s.student, s.notebook, s.status, r.exercise, r.score, r.status, r.message, r.diagnosis"
            " FROM results r JOIN submissions s ON s.id = r.submission_id ORDER BY 1, 2, 4").fetchall()
    finally:
        conn.close()


def test_a_run_killed_half_way_resumes_to_the_gradebook_of_an_uninterrupted_run(tmp_path):
    """SIGKILL to the whole grading run after its first notebook; the next run removes what the
    killed one left (scratch folders, control groups) and ends with the same gradebook, row for row,
    as a run that was never interrupted (hidden inputs included)."""
    import signal
    import time

    subs = tmp_path / "s"
    put(subs, "a", NB, source(NB))
    put(subs, "b", NB, replace_answer(source(NB), "R_x", "R_x = S.rot_x().T"))
    put(subs, "c", POINT, replace_answer(source(POINT), "transform_point", LEAKER))
    put(subs, "d", POINT, source(POINT))
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env = {**os.environ, "TMPDIR": str(tmp)}
    orientlab = Path(sys.executable).with_name("orientlab")

    def run(db, **popen):
        log = db.with_suffix(".log").open("a")       # a pipe nobody reads would fill and block it
        return subprocess.Popen([str(orientlab), "grade", str(subs), "--db", str(db), "--csv",
                                 str(db.with_suffix(".csv")), "--secret", str(tmp_path / "k"),
                                 "--notebooks", f"{NB},{POINT}"], env=env, stdout=log, stderr=log, **popen)

    clean = tmp_path / "clean.sqlite"
    assert run(clean).wait(timeout=600) == 0, clean.with_suffix(".log").read_text()[-2000:]
    killed = tmp_path / "killed.sqlite"
    proc = run(killed, start_new_session=True)
    deadline = time.time() + 300
    while time.time() < deadline and proc.poll() is None:
        try:
            if killed.exists() and len({r[:2] for r in _gradebook_rows(killed)}) >= 1:
                break
        except sqlite3.OperationalError:     # the file exists, its tables are not written yet
            pass
        time.sleep(0.2)
    assert proc.poll() is None, "the run ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    assert 1 <= len({r[:2] for r in _gradebook_rows(killed)}) < 8
    resumed = run(killed)
    assert resumed.wait(timeout=600) == 0, killed.with_suffix(".log").read_text()[-2000:]
    assert _gradebook_rows(killed) == _gradebook_rows(clean)
    assert not list(tmp.glob("orientlab-grade-*")), "a scratch folder of the killed run is left"
