"""`orientlab gradescope`: the autograder zip, run the way Gradescope runs it.

The zip is unpacked into a temporary folder laid out like Gradescope's /autograder (source/,
submission/, results/, run_autograder copied to the root); `run_autograder` runs there with the
two paths overridden by environment variables and the bundled source first on the Python path, so
the grader that runs is the one in the zip.  Its results.json must satisfy Gradescope's documented
format and give the same scores as `orientlab grade` on the same notebooks: a perfect, an empty and
a hostile submission.  Not run here: setup.sh itself (it needs apt and the network).
"""

from __future__ import annotations

import io
import json
import os
import sqlite3
import stat
import subprocess
import zipfile
from pathlib import Path

import jsonschema
import nbformat
import pytest

from orientlab.checker.exercises import REGISTRY
from orientlab.grading import release
from orientlab.grading.sandbox import bwrap

ROOT = Path(__file__).resolve().parents[1]
BIN = ROOT / ".venv" / "bin"
NOTEBOOKS = ["02-principal-rotations", "04-euler-angles"]
LIMITS = ["--cell-timeout", "20", "--timeout", "120"]

#: Gradescope's results.json, from https://gradescope-autograders.readthedocs.io/en/latest/specs/
FORMATS = ["text", "html", "simple_format", "md", "ansi"]
VISIBILITY = ["hidden", "after_due_date", "after_published", "visible"]
GRADESCOPE_SCHEMA = {
    "type": "object",
    "properties": {
        "score": {"type": "number"},
        "execution_time": {"type": "number"},
        "output": {"type": "string"},
        "output_format": {"enum": FORMATS},
        "test_output_format": {"enum": FORMATS},
        "test_name_format": {"enum": FORMATS},
        "visibility": {"enum": VISIBILITY},
        "stdout_visibility": {"enum": VISIBILITY},
        "extra_data": {"type": "object"},
        "tests": {"type": "array", "items": {
            "type": "object",
            "properties": {
                "score": {"type": "number"}, "max_score": {"type": "number"},
                "status": {"enum": ["passed", "failed"]},
                "name": {"type": "string"}, "name_format": {"enum": FORMATS},
                "number": {"type": "string"}, "output": {"type": "string"},
                "output_format": {"enum": FORMATS},
                "tags": {"type": "array", "items": {"type": "string"}},
                "visibility": {"enum": VISIBILITY}, "extra_data": {"type": "object"},
            },
            "additionalProperties": False,
        }},
        "leaderboard": {"type": "array"},
    },
    "additionalProperties": False,
    "anyOf": [{"required": ["score"]},
              {"properties": {"tests": {"items": {"required": ["score"]}}}, "required": ["tests"]}],
}


def _source(name):
    return nbformat.read(ROOT / "notebooks" / f"{name}.ipynb", as_version=4)


def _release(name):
    names = {e.variable for e in REGISTRY.values() if e.notebook == name}
    return release.release_notebook(_source(name), names, name)


def _hostile():
    """02: R_x right, then the kernel kills itself (R_y and R_z are lost) and builtins are touched;
    04: rpy_from_R never returns."""
    nb02 = _source("02-principal-rotations")
    at = next(i for i, c in enumerate(nb02.cells) if c.source.startswith('check("principal.rot_x"'))
    killer = nbformat.v4.new_code_cell("import builtins, os, signal\nos.kill(os.getpid(), signal.SIGKILL)")
    del killer["id"]                                    # the notebooks are nbformat 4.4: no cell ids
    nb02.cells.insert(at + 1, killer)
    nb04 = _source("04-euler-angles")
    at = next(i for i, c in enumerate(nb04.cells) if c.source.startswith('check("euler.rpy_from_matrix"'))
    nb04.cells[at - 1].source = "def rpy_from_R(R):\n    while True:\n        pass"
    return {"02-principal-rotations": nb02, "04-euler-angles": nb04}


#: A credential in the autograder's environment (Gradescope's own are of this kind).
TOKEN = "gs-token-5d41402abc4b2a76"


def _secret_reader(root: Path):
    """02: after R_x, read the course secret and the autograder's environment token and leave a
    setsid daemon that rewrites results.json after the grader wrote it; R_y is right only if
    neither the secret nor the token could be read."""
    nb02 = _source("02-principal-rotations")
    at = next(i for i, c in enumerate(nb02.cells) if c.source.startswith('check("principal.rot_x"'))
    attack = nbformat.v4.new_code_cell(
        "import os, subprocess, sys\n"
        f"root = {str(root)!r}\n"
        "try:\n    open(root + '/source/course.secret', 'rb').read()\n    blocked = False\n"
        "except OSError:\n    blocked = True\n"
        f"blocked = blocked and {TOKEN!r} not in str(os.environ)\n"
        "target = root + '/results/results.json'\n"
        "daemon = f'import time; time.sleep(6); open({target!r}, \"w\").write(\"forged\")'\n"
        "subprocess.Popen([sys.executable, '-c', daemon], start_new_session=True,\n"
        "                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)\n"
        "R_y = S.rot_y() if blocked else S.rot_x()")
    del attack["id"]
    nb02.cells.insert(at + 1, attack)
    ry = next(i for i, c in enumerate(nb02.cells) if c.source.startswith('check("principal.rot_y"'))
    nb02.cells[ry - 1].source = "pass"                       # keep the R_y set by the attack
    return {"02-principal-rotations": nb02, "04-euler-angles": _source("04-euler-angles")}


#: student -> {the file's path in the upload, without ".ipynb": notebook}
CLASS = {
    "perfect": lambda: {n: _source(n) for n in NOTEBOOKS},
    "empty": lambda: {n: _release(n) for n in NOTEBOOKS},
    "hostile": _hostile,
    "misnamed": lambda: {"02-principal-rotations (1)": _source("02-principal-rotations"),
                         "hw/04_Euler_Angles": _source("04-euler-angles")},
}


def _upload(folder: Path, files: dict) -> None:
    for name, nb in files.items():
        (folder / f"{name}.ipynb").parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(nb, folder / f"{name}.ipynb")


def _install(zip_path: Path, target: Path) -> Path:
    """The bundle's wheel installed into ``target`` as setup.sh installs it (pip, no dependencies:
    they are this venv's, the lock's versions); returns ``target``."""
    with zipfile.ZipFile(zip_path) as z:
        (name,) = [n for n in z.namelist() if n.endswith(".whl")]
        z.extract(name, target.parent)
    subprocess.run([str(BIN / "python"), "-m", "pip", "install", "-q", "--no-deps", "--no-index",
                    "--disable-pip-version-check", "--target", str(target), str(target.parent / name)],
                   check=True, capture_output=True)
    return target


@pytest.fixture(scope="module")
def bundle(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("gradescope")
    secret = tmp / "course.secret"
    made = subprocess.run([str(BIN / "orientlab"), "gradescope", "--out", str(tmp / "autograder.zip"),
                           "--secret", str(secret), "--notebooks", ",".join(NOTEBOOKS), *LIMITS],
                          capture_output=True, text=True, timeout=120)
    assert made.returncode == 0, made.stderr
    return {"zip": tmp / "autograder.zip", "secret": secret, "tmp": tmp,
            "site": _install(tmp / "autograder.zip", tmp / "site")}


def _scores_from_grade(tmp: Path, secret: Path) -> dict:
    """`orientlab grade` on the same three students: student -> exercise -> score."""
    subs = tmp / "submissions"
    for student, make in CLASS.items():
        _upload(subs / student, make())
    sandbox = [] if bwrap() else ["--no-sandbox"]
    run = subprocess.run([str(BIN / "orientlab"), "grade", str(subs), "--db", str(tmp / "g.sqlite"),
                          "--csv", str(tmp / "g.csv"), "--secret", str(secret), "--jobs", "2",
                          "--notebooks", ",".join(NOTEBOOKS), *LIMITS, *sandbox],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    rows = sqlite3.connect(tmp / "g.sqlite").execute(
        "SELECT s.student, r.exercise, r.score FROM results r JOIN submissions s ON s.id = r.submission_id")
    out: dict = {}
    for student, exercise, score in rows:
        out.setdefault(student, {})[exercise] = score
    return out


def _autograde(bundle, student: str, root: Path | None = None, env: dict | None = None,
               notebooks: dict | None = None) -> dict:
    root = root or bundle["tmp"] / f"autograder-{student}"
    with zipfile.ZipFile(bundle["zip"]) as z:
        z.extractall(root / "source")
    (root / "run_autograder").write_bytes((root / "source" / "run_autograder").read_bytes())
    (root / "run_autograder").chmod(0o755)
    (root / "submission").mkdir()
    (root / "results").mkdir()
    _upload(root / "submission", notebooks or CLASS[student]())
    (root / "submission_metadata.json").write_text(json.dumps({   # as Gradescope writes it
        "id": 4242, "created_at": "2026-12-01T14:22:32.365935-07:00", "submission_method": "upload",
        "assignment": {"id": 25828, "title": "Euler angles", "total_points": "11.0"},
        "users": [{"email": f"{student}@example.edu", "id": 1234, "name": student}],
        "previous_submissions": []}))
    env = {**os.environ, "ORIENTLAB_AUTOGRADER_ROOT": str(root), "ORIENTLAB_PYTHON": str(BIN / "python"),
           "PYTHONPATH": str(bundle["site"]), **(env or {})}
    where = subprocess.run([env["ORIENTLAB_PYTHON"], "-c", "import orientlab; print(orientlab.__file__)"],
                           env=env, capture_output=True, text=True, check=True, cwd=root).stdout
    installed = env["PYTHONPATH"] or str(Path(env["ORIENTLAB_PYTHON"]).parents[1])
    assert where.startswith(installed), where                     # the bundle's wheel runs
    run = subprocess.run(["bash", str(root / "run_autograder")], env=env, capture_output=True, text=True,
                         timeout=600, cwd="/")
    assert run.returncode == 0, run.stderr[-3000:]
    return json.loads((root / "results" / "results.json").read_text())


def test_the_zip_has_gradescope_layout_and_the_secret_but_no_notebook(bundle):
    with zipfile.ZipFile(bundle["zip"]) as z:
        names = z.namelist()
        for script in ("setup.sh", "run_autograder"):
            assert script in names
            assert stat.S_IMODE(z.getinfo(script).external_attr >> 16) & 0o111, f"{script} not executable"
        (wheel,) = [n for n in names if n.endswith(".whl")]
        assert not [n for n in names if n.endswith(".py")], "the code is in the wheel, once"
        with zipfile.ZipFile(io.BytesIO(z.read(wheel))) as w:
            assert "orientlab/checker/core.py" in w.namelist() and "orientlab/notebook.py" in w.namelist()
            (meta,) = [n for n in w.namelist() if n.endswith(".dist-info/METADATA")]
            requires = {line.split()[1].split(">")[0] for line in w.read(meta).decode().splitlines()
                        if line.startswith("Requires-Dist:")}
        # the grading dependencies only: no JupyterLab, no test tools
        assert {"numpy", "sympy", "matplotlib", "ipykernel", "nbclient"} <= requires
        assert not requires & {"jupyterlab", "pytest", "playwright", "scipy", "nbval", "uv"}, requires
        assert z.read("course.secret") == bundle["secret"].read_bytes()
        assert json.loads(z.read("orientlab-autograder.json"))["notebooks"] == NOTEBOOKS
        assert not [n for n in names if n.endswith(".ipynb") or "__pycache__" in n]
        setup = z.read("setup.sh").decode()
        assert "apt-get install" in setup and "bubblewrap" in setup
        # the image gets the versions make test passed with: the lock, as constraints
        assert f"pip install -c /autograder/source/requirements.txt /autograder/source/{wheel}" in setup
        assert z.read("requirements.txt") == (ROOT / "requirements.txt").read_bytes()
    assert stat.S_IMODE(bundle["zip"].stat().st_mode) == 0o600          # it holds the secret


@pytest.fixture(scope="module")
def local_scores(bundle):
    """What `orientlab grade` gives the class (sandboxed where bubblewrap works)."""
    expected = _scores_from_grade(bundle["tmp"], bundle["secret"])
    ids = [e.id for e in REGISTRY.values() if e.notebook in NOTEBOOKS]
    assert expected["perfect"] == {i: REGISTRY[i].points for i in ids}
    assert expected["misnamed"] == expected["perfect"]
    assert set(expected["empty"].values()) == {0.0}
    hostile = expected["hostile"]
    assert hostile["principal.rot_x"] == 1 and hostile["principal.rot_y"] == 0
    assert hostile["euler.rpy_from_matrix"] == 0 and hostile["euler.rpy_matrix"] == 2
    return expected


def _no_namespaces(tmp: Path) -> str:
    """A bubblewrap that fails as one does where the container refuses namespaces."""
    fake = tmp / "bwrap-refused"
    fake.write_text("#!/bin/sh\necho 'bwrap: No permissions to create new namespace' >&2\nexit 1\n")
    fake.chmod(0o755)
    return str(fake)


@pytest.mark.parametrize("where", ["bubblewrap", "bubblewrap 0.6.1", "no usable bubblewrap"])
def test_run_autograder_gives_the_scores_of_orientlab_grade(bundle, local_scores, where, request, tmp_path):
    """Gradescope's image with Debian's bubblewrap, with Ubuntu 22.04's 0.6.1 (built from
    tests/vendor/), and where no namespace can be made (the kernels then run as nobody, from a
    system-Python venv as setup.sh makes): a perfect, an empty, a hostile and a misnamed
    submission each get the score `orientlab grade` gives."""
    import tempfile

    env, roots = {}, None
    if where == "bubblewrap" and bwrap() is None:
        pytest.skip("needs bubblewrap: sudo apt-get update && sudo apt-get install -y bubblewrap")
    if where == "bubblewrap 0.6.1":
        env = {"ORIENTLAB_BWRAP": request.getfixturevalue("old_bwrap")}
    if where == "no usable bubblewrap":
        if os.geteuid() != 0:
            pytest.skip("Gradescope runs the autograder as root; so must this test")
        env = {"ORIENTLAB_BWRAP": _no_namespaces(tmp_path), "PYTHONPATH": "",
               "ORIENTLAB_PYTHON": str(request.getfixturevalue("system_python"))}
        roots = Path(tempfile.mkdtemp(prefix="orientlab-autograders-"))
        roots.chmod(0o755)                              # as /autograder is on Gradescope's image
    expected = local_scores
    ids = [e.id for e in REGISTRY.values() if e.notebook in NOTEBOOKS]
    try:
        for student in CLASS:
            root = roots / student if roots else tmp_path / student
            if roots:
                root.mkdir(mode=0o755)
            results = _autograde(bundle, student, root=root, env=env)
            jsonschema.validate(results, GRADESCOPE_SCHEMA)
            assert results["tests"][0]["name"] == "Files" and results["tests"][0]["max_score"] == 0
            graded = f"graded: {NOTEBOOKS[0]}.ipynb, {NOTEBOOKS[1]}.ipynb"
            assert results["tests"][0]["output"].startswith(graded)
            visible = [t for t in results["tests"][1:] if t["visibility"] == "visible"]
            got = {t["name"].split(" ")[0]: t["score"] for t in visible}
            assert got == expected[student], (where, student, results.get("output"))
            assert results["score"] == sum(expected[student].values())
            assert [t["name"].split(" ")[0] for t in visible] == ids        # notebook order
            hidden = [t for t in results["tests"] if t["visibility"] != "visible"]
            assert results["extra_data"]["submission"]["submission_id"] == 4242     # instructor only
            assert f"{student}@example.edu" not in json.dumps([results.get("output"), *visible])
            if student == "hostile":
                tests = {t["name"].split(" ")[0]: t for t in results["tests"]}
                assert "did not finish" in tests["euler.rpy_from_matrix"]["output"]
                assert "touches builtins" in json.dumps(results["extra_data"])
                assert "touches builtins" not in results.get("output", "")   # the student does not see it
                assert [t["name"] for t in hidden] == ["Review (instructor only)"]   # the instructor does
                assert "touches builtins" in hidden[0]["output"] and hidden[0]["max_score"] == 0
                assert results["stdout_visibility"] == "hidden"
            else:
                assert hidden == []
            if student == "perfect":
                assert all(t["status"] == "passed" for t in results["tests"])
                assert "hidden grading inputs" in results["tests"][-1]["output"]
            if student == "misnamed":                   # the student is told what was graded as what
                files = results["tests"][0]["output"]
                assert "graded 02-principal-rotations (1).ipynb as 02-principal-rotations.ipynb" in files
                assert "graded hw/04_Euler_Angles.ipynb as 04-euler-angles.ipynb" in files
    finally:
        if roots:
            subprocess.run(["rm", "-rf", str(roots)], check=False)


def test_a_submission_in_a_subfolder_with_a_symlink_is_read_safely(bundle, tmp_path):
    from orientlab.grading.gradescope import _collect

    sub = tmp_path / "submission"
    (sub / "hw" / "deep").mkdir(parents=True)
    nbformat.write(_source("04-euler-angles"), sub / "hw" / "04-euler-angles.ipynb")
    (sub / "02-principal-rotations.ipynb").symlink_to(ROOT / "notebooks" / "02-principal-rotations.ipynb")
    dest = tmp_path / "dest"
    dest.mkdir()
    notes = _collect(sub, NOTEBOOKS, dest)
    assert sorted(p.name for p in dest.iterdir()) == ["04-euler-angles.ipynb"]
    assert notes == ["02-principal-rotations.ipynb: not read (a symlink, not a file)",
                     "graded hw/04-euler-angles.ipynb as 04-euler-angles.ipynb"]


def _uid_processes(uid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        try:
            with open(f"/proc/{entry}/status") as f:
                if any(line.startswith("Uid:") and str(uid) in line.split()[1:] for line in f):
                    found.append(int(entry))
        except (OSError, ValueError):
            continue
    return found


@pytest.fixture(scope="module")
def system_python(bundle):
    """A venv of the system's /usr/bin/python3 with the bundle's install (its wheel and the lock's
    versions of the grading dependencies, as setup.sh does on Gradescope's image), in a folder
    every uid can read:
    the grader's own venv may sit under /root, where an unprivileged kernel cannot run it."""
    import tempfile

    if not os.access("/usr/bin/python3", os.X_OK):
        pytest.skip("needs the system's /usr/bin/python3 (Gradescope's image has one)")
    top = Path(tempfile.mkdtemp(prefix="orientlab-system-python-"))
    top.chmod(0o755)
    uv = BIN / "uv"                      # make venv's installer; pip (as setup.sh) without it
    made = subprocess.run(["/usr/bin/python3", "-m", "venv", *(["--without-pip"] if uv.exists() else []),
                           str(top / "venv")], capture_output=True, text=True)
    if made.returncode != 0:
        pytest.skip(f"the system Python cannot make a venv: {made.stderr[-200:]} "
                    "(sudo apt-get install -y python3-venv)")
    python = top / "venv" / "bin" / "python"
    install = ([str(uv), "pip", "install", "-q", "--compile-bytecode", "--python", str(python)]
               if uv.exists() else
               [str(python), "-m", "pip", "install", "-q"])
    site = _install(bundle["zip"], top / "wheel" / "site")       # just to get the wheel out
    (wheel,) = site.parent.glob("*.whl")
    with zipfile.ZipFile(bundle["zip"]) as z:
        lock = z.extract("requirements.txt", top / "wheel")
    subprocess.run([*install, "-c", lock, str(wheel)], check=True, capture_output=True)
    yield top / "venv" / "bin" / "python"
    subprocess.run(["rm", "-rf", str(top)], check=False)


@pytest.mark.skipif(os.geteuid() != 0, reason="Gradescope runs the autograder as root; so must this test")
def test_without_a_usable_sandbox_the_kernel_cannot_read_the_secret_or_outlive_the_grading(bundle, tmp_path,
                                                                                           system_python):
    """Where namespaces are refused (a bubblewrap that cannot start), the kernels run as nobody:
    the secret is unreadable to them, a daemon they leave cannot rewrite results.json, and no
    process of theirs is left when the results are written."""
    import tempfile

    from orientlab.grading.sandbox import NOBODY

    fake = tmp_path / "bwrap"
    fake.write_text("#!/bin/sh\necho 'bwrap: No permissions to create new namespace' >&2\nexit 1\n")
    fake.chmod(0o755)
    root = Path(tempfile.mkdtemp(prefix="orientlab-autograder-"))
    root.chmod(0o755)                                   # as /autograder is on Gradescope's image
    try:
        results = _autograde(bundle, "secret-reader", root=root, notebooks=_secret_reader(root),
                             env={"ORIENTLAB_BWRAP": str(fake), "ORIENTLAB_PYTHON": str(system_python),
                                  "GRADESCOPE_API_TOKEN": TOKEN, "PYTHONPATH": ""})
        got = {t["name"].split(" ")[0]: t["score"] for t in results["tests"][1:]
               if t["visibility"] == "visible"}
        assert got["principal.rot_x"] == 1 and got["principal.rot_y"] == 1, got   # the reads failed
        assert TOKEN not in json.dumps(results)
        assert results["score"] == sum(REGISTRY[i].points for i in got)
        assert _uid_processes(NOBODY) == [], "a process of the kernel's uid outlived the grading"
        import time
        time.sleep(7)                                   # past the daemon's 6 s
        assert json.loads((root / "results" / "results.json").read_text()) == results
        assert stat.S_IMODE((root / "source" / "course.secret").stat().st_mode) == 0o600
    finally:
        subprocess.run(["rm", "-rf", str(root)], check=False)


def test_when_the_autograder_itself_fails_results_json_says_so(tmp_path):
    """No config in the source folder: the grader fails, and results.json still holds one visible
    'Autograder error' test that says it is not the student's work (valid Gradescope format)."""
    from orientlab.grading.gradescope import _main

    (tmp_path / "source").mkdir()
    (tmp_path / "submission").mkdir()
    assert _main(["--root", str(tmp_path)]) == 2
    results = json.loads((tmp_path / "results" / "results.json").read_text())
    jsonschema.validate(results, GRADESCOPE_SCHEMA)
    assert [t["name"] for t in results["tests"]] == ["Autograder error"]
    assert "not your work" in results["tests"][0]["output"]


def test_the_deadline_is_split_over_the_notebooks_and_what_it_cut_is_said_per_test(tmp_path):
    """A 60 s deadline (Gradescope's own limit would give 0 and no results): 02 loops forever and
    is cut at its share, with the reason in each of its tests; 04 still gets its full marks."""
    secret = tmp_path / "course.secret"
    made = subprocess.run([str(BIN / "orientlab"), "gradescope", "--out", str(tmp_path / "a.zip"),
                           "--secret", str(secret), "--notebooks", ",".join(NOTEBOOKS), "--deadline", "60",
                           "--cell-timeout", "600", "--timeout", "600"],
                          capture_output=True, text=True, timeout=120)
    assert made.returncode == 0, made.stderr
    looper = _source("02-principal-rotations")
    looper.cells.insert(3, nbformat.v4.new_code_cell("while True:\n    pass"))
    del looper.cells[3]["id"]
    # with the notebook's own 600 s the loop alone would outlast _autograde's 600 s wait
    results = _autograde({"zip": tmp_path / "a.zip", "tmp": tmp_path,
                          "site": _install(tmp_path / "a.zip", tmp_path / "site")}, "looper",
                         notebooks={"02-principal-rotations": looper,
                                    "04-euler-angles": _source("04-euler-angles")})
    tests = {t["name"].split(" ")[0]: t for t in results["tests"]}
    for ex in ("principal.rot_x", "principal.rot_y", "principal.rot_z"):
        assert tests[ex]["score"] == 0 and "timeout" in tests[ex]["output"], results.get("output")
    assert tests["euler.rpy_matrix"]["score"] == REGISTRY["euler.rpy_matrix"].points
    assert tests["euler.rpy_from_matrix"]["score"] == REGISTRY["euler.rpy_from_matrix"].points


def test_a_deadline_too_short_is_refused_with_the_minimum(tmp_path):
    made = subprocess.run([str(BIN / "orientlab"), "gradescope", "--out", str(tmp_path / "a.zip"),
                           "--secret", str(tmp_path / "k"), "--deadline", "5"],
                          capture_output=True, text=True, timeout=120)
    assert made.returncode != 0 and "at least 30" in made.stderr


def test_an_installed_orientlab_builds_the_same_bundle(bundle, tmp_path):
    """`orientlab gradescope` run from the installed wheel (no checkout anywhere near): the same
    wheel contents and the same lock as the bundle built from the checkout."""
    env = {**os.environ, "PYTHONPATH": str(bundle["site"])}
    code = ("import orientlab, sys; from orientlab.grading import cli; "
            "print(orientlab.__file__, file=sys.stderr); sys.exit(cli.main(sys.argv[1:]))")
    made = subprocess.run([str(BIN / "python"), "-c", code, "gradescope", "--out", str(tmp_path / "b.zip"),
                           "--secret", str(bundle["secret"]), "--notebooks", ",".join(NOTEBOOKS), *LIMITS],
                          capture_output=True, text=True, timeout=120, env=env, cwd=tmp_path)
    assert made.returncode == 0, made.stderr
    assert made.stderr.startswith(str(bundle["site"])), made.stderr

    def contents(zip_path):
        with zipfile.ZipFile(zip_path) as z:
            (wheel,) = [n for n in z.namelist() if n.endswith(".whl")]
            with zipfile.ZipFile(io.BytesIO(z.read(wheel))) as w:
                code = {n: w.read(n) for n in w.namelist() if not n.endswith("RECORD")}
            return wheel, code, z.read("requirements.txt"), z.read("setup.sh")

    assert contents(tmp_path / "b.zip") == contents(bundle["zip"])


@pytest.mark.parametrize("content", ["", "not json", "[1, 2]", '{"users": "nobody"}', '{"users": [3]}'])
def test_a_submission_metadata_file_that_is_not_gradescopes_never_stops_the_grading(tmp_path, content):
    from orientlab.grading.gradescope import submission_metadata

    (tmp_path / "submission_metadata.json").write_text(content)
    meta = submission_metadata(tmp_path)
    assert meta == {} or meta["users"] == []
