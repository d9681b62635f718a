"""``orientlab gradescope``: the Gradescope autograder bundle, and what runs inside it.

Gradescope's autograder format (https://gradescope-autograders.readthedocs.io/en/latest/specs/):
a zip with ``setup.sh`` (run once, as root, on Gradescope's Ubuntu image, when the image is
built) and ``run_autograder`` (run once per submission, in ``/autograder``), the zip unpacked in
``/autograder/source``, the student's files in ``/autograder/submission``, and the result expected
in ``/autograder/results/results.json``.

The bundle holds a wheel of this package (:func:`wheel`, installed by ``setup.sh`` into
``/autograder/venv`` with the lock's versions of the grading dependencies only), the
course secret (the seed of the hidden grading inputs: it is in the bundle, which only Gradescope
sees, and never in a student release) and ``orientlab-autograder.json`` (which notebooks count).
``run_autograder`` calls :func:`run`, which grades the submission with :func:`grade.main`, the same
grader and checker as ``orientlab grade``, so both give the same scores on the same notebooks.
"""

from __future__ import annotations

import argparse
import base64
import hashlib
import io
import json
import os
import sys
import tempfile
import time
import zipfile
from importlib import metadata
from pathlib import Path

from . import grade
from .exports import printable, write_atomic
from .files import read_regular
from .kernel import kill_user
from .names import find, shown
from .options import DEFAULTS
from .sandbox import NOBODY, sandbox_problem
from .secret import SecretError, load_or_create

DEFAULT_OUT = "autograder.zip"
CONFIG = "orientlab-autograder.json"
#: Seconds the whole autograder may take, split over the notebooks (Gradescope's default limit
#: is 10 minutes; a run it times out gets 0 with no per-test results, so this stays under it).
DEADLINE = 540.0
#: Seconds kept back from the deadline for start-up and writing the results.
_RESERVE = 20.0

SETUP_SH = """\
#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image (Ubuntu).
# It installs Python, bubblewrap (the sandbox of each grading kernel) and orientlab's grader
# (the wheel) with its grading dependencies only, at the exact versions of the lock it was tested
# with (requirements.txt, taken as constraints).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends python3 python3-venv python3-pip bubblewrap
python3 -m venv /autograder/venv
/autograder/venv/bin/python -m pip install --upgrade pip
/autograder/venv/bin/python -m pip install -c /autograder/source/requirements.txt /autograder/source/{wheel}
"""

RUN_AUTOGRADER = """\
#!/usr/bin/env bash
# Gradescope runs this once per submission, in /autograder. It grades
# /autograder/submission/*.ipynb with orientlab's grader and writes
# /autograder/results/results.json. ORIENTLAB_AUTOGRADER_ROOT and ORIENTLAB_PYTHON override
# the two paths (for trying the bundle outside Gradescope).
set -u
ROOT="${ORIENTLAB_AUTOGRADER_ROOT:-/autograder}"
PYTHON="${ORIENTLAB_PYTHON:-$ROOT/venv/bin/python}"
cd "$ROOT"
exec "$PYTHON" -m orientlab.grading.gradescope --root "$ROOT"
"""


class BundleError(RuntimeError):
    """The bundle cannot be built (no lock, a bad notebook name, no secret)."""


#: The lock (requirements.txt, packaged with orientlab): setup.sh installs these versions.
LOCK = Path(__file__).resolve().parent / "requirements.txt"


def _grading_requirements() -> list[str]:
    """orientlab's own requirements without the extras (JupyterLab, the test tools): what the
    grader and the notebooks' kernels need."""
    return [r for r in (metadata.requires("orientlab") or []) if "extra ==" not in r]


def _record_hash(data: bytes) -> str:
    return "sha256=" + base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()


def wheel() -> tuple[str, bytes]:
    """(file name, bytes) of a wheel of the orientlab that runs this (a checkout or an installed
    package alike): its modules as they are, and metadata that requires the grading dependencies
    only (PEP 427: a zip with ``name-version.dist-info/{METADATA,WHEEL,RECORD}``)."""
    version = metadata.version("orientlab")
    package = Path(__file__).resolve().parents[1]
    info = f"orientlab-{version}.dist-info"
    files = [(path, "orientlab/" + path.relative_to(package).as_posix())
             for path in sorted(package.rglob("*"))
             if path.is_file() and "__pycache__" not in path.parts and path.suffix in (".py", ".txt")]
    meta = "\n".join(["Metadata-Version: 2.1", "Name: orientlab", f"Version: {version}",
                      "Summary: orientlab's grader and checker (for the Gradescope bundle)",
                      "Requires-Python: >=3.10", *(f"Requires-Dist: {r}" for r in _grading_requirements())])
    extra = {f"{info}/METADATA": meta + "\n",
             f"{info}/WHEEL": "Wheel-Version: 1.0\nGenerator: orientlab\nRoot-Is-Purelib: true\n"
                              "Tag: py3-none-any\n",
             f"{info}/entry_points.txt": "[console_scripts]\norientlab = orientlab.grading.cli:main\n"}
    buf, record = io.BytesIO(), []
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for arc, data in [*((arc, path.read_bytes()) for path, arc in files),
                          *((arc, text.encode()) for arc, text in extra.items())]:
            z.writestr(arc, data)
            record.append(f"{arc},{_record_hash(data)},{len(data)}")
        record.append(f"{info}/RECORD,,")
        z.writestr(f"{info}/RECORD", "\n".join(record) + "\n")
    return f"orientlab-{version}-py3-none-any.whl", buf.getvalue()


def build(out=DEFAULT_OUT, secret=DEFAULTS["secret"], notebooks=None,
          cell_timeout=DEFAULTS["cell_timeout"], timeout=DEFAULTS["timeout"],
          memory=DEFAULTS["memory"], deadline=DEADLINE) -> Path:
    """Write the autograder zip to ``out``; returns its path. Raises BundleError."""
    known = grade.notebooks()
    notebooks = list(notebooks or known)
    unknown = [nb for nb in notebooks if nb not in known]
    if unknown:
        raise BundleError(f"unknown notebook {', '.join(unknown)}; the notebooks with exercises are "
                          f"{', '.join(known)}")
    try:
        _, created = load_or_create(secret)
    except (SecretError, OSError) as exc:
        raise BundleError(str(exc)) from None
    if created:
        print(f"orientlab gradescope: made a new course secret in {secret}: grade with the same file "
              "so local grades agree with Gradescope's", file=sys.stderr)
    if not LOCK.is_file():
        raise BundleError(f"the lock {LOCK} is missing (it is requirements.txt, packaged with orientlab): "
                          "reinstall orientlab")
    if float(deadline) < 30:
        raise BundleError(f"--deadline {deadline} s is too short to grade a notebook (at least 30)")
    config = {"notebooks": notebooks, "cell_timeout": float(cell_timeout), "timeout": float(timeout),
              "memory": int(memory), "deadline": float(deadline)}
    buf = io.BytesIO()
    wheel_name, wheel_bytes = wheel()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        setup = SETUP_SH.format(wheel=wheel_name)
        for name, text in (("setup.sh", setup), ("run_autograder", RUN_AUTOGRADER)):
            info = zipfile.ZipInfo(name, date_time=time.localtime()[:6])
            info.external_attr = 0o100755 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, text)
        z.writestr(wheel_name, wheel_bytes)
        z.write(LOCK, "requirements.txt")
        z.writestr(CONFIG, json.dumps(config, indent=1))
        info = zipfile.ZipInfo("course.secret", date_time=time.localtime()[:6])
        info.external_attr = 0o100600 << 16
        z.writestr(info, Path(secret).read_bytes())
    out = Path(out)
    write_atomic(out, buf.getvalue(), mode=0o600)       # it holds the secret
    return out


# --- inside Gradescope -------------------------------------------------------------------------


def _collect(submission: Path, names: list[str], dest: Path) -> list[str]:
    """Copy the submitted notebooks into ``dest`` under their released names (regular files only,
    nothing followed; the rules of :func:`.names.find`); returns the notes for the student."""
    found = find(submission, names)
    notes = []
    for nb in names:
        path = found.chosen(nb)
        if path is not None:
            try:
                (dest / f"{nb}.ipynb").write_bytes(read_regular(path, grade.MAX_NOTEBOOK_BYTES))
            except OSError as exc:
                notes.append(f"{shown(path.relative_to(submission).as_posix())[:100]}: not read "
                             f"({printable(exc, 200)})")
                continue
        notes += found.notes(nb)
    return notes + found.ignored_note()


def files_test(graded: list[str], notes: list[str]) -> dict:
    """The visible 0-point test "Files": what was graded, and what was not and why."""
    lines = [f"graded: {', '.join(graded)}" if graded else "no notebook of this assignment was found",
             *notes]
    return {"name": "Files", "score": 0.0, "max_score": 0.0, "status": "passed" if graded else "failed",
            "output": "\n".join(lines), "output_format": "text", "visibility": "visible"}


def _unprivileged(root: Path) -> int | None:
    """Where the grader is root and no sandbox can start: the uid the kernels run as (nobody),
    after closing the course secret (0600) and the results folder (0755, root's) to it; the
    grader's own temporary folder is 0700 already. None where the grader is not root."""
    if os.geteuid() != 0:
        return None
    (root / "source" / "course.secret").chmod(0o600)
    (root / "results").chmod(0o755)
    return NOBODY


def submission_metadata(root: Path) -> dict:
    """What Gradescope says of this submission (``submission_metadata.json``: its id, time and
    users), reduced to those fields; {} where the file is missing or not what Gradescope writes
    (it never stops the grading)."""
    try:
        meta = json.loads(read_regular(root / "submission_metadata.json", 1_000_000))
        users = [{k: printable(u.get(k, ""), 200) for k in ("id", "name", "email")}
                 for u in meta.get("users") or [] if isinstance(u, dict)]
        return {"submission_id": meta.get("id"), "created_at": printable(meta.get("created_at", ""), 60),
                "users": users}
    except (OSError, ValueError, TypeError, AttributeError):
        return {}


def run(root="/autograder") -> dict:
    """Grade ``root/submission`` into ``root/results/results.json``; returns the results."""
    root = Path(root)
    source = root / "source"
    config = json.loads((source / CONFIG).read_text(encoding="utf-8"))
    results_path = root / "results" / "results.json"
    results_path.parent.mkdir(parents=True, exist_ok=True)
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="orientlab-gradescope-") as tmp:
        tmp = Path(tmp)
        student = tmp / "submissions" / "submission"
        student.mkdir(parents=True)
        notes = _collect(root / "submission", config["notebooks"], student)
        graded = sorted(p.name for p in student.glob("*.ipynb"))
        problem = sandbox_problem()
        sandbox = problem is None
        run_as = None
        if not sandbox:
            run_as = _unprivileged(root)
            print(f"bubblewrap cannot sandbox here ({printable(problem, 200)}); the kernels run "
                  + (f"as uid {run_as}, with the course secret and the results unreadable to them, "
                     "and every process of that uid is killed before the results are written"
                     if run_as is not None else
                     "as this user (not root: no other uid to run them as), inside Gradescope's "
                     "container, which holds this one submission"), file=sys.stderr)
        end = start + float(config.get("deadline", DEADLINE)) - _RESERVE
        try:
            for k, notebook in enumerate(config["notebooks"]):   # the deadline split over them
                share = max(1.0, (end - time.monotonic()) / (len(config["notebooks"]) - k))
                grade.main(submissions=tmp / "submissions", db=tmp / "gradebook.sqlite",
                           csv=tmp / "grades.csv", feedback=None, gradescope=tmp / "results.json",
                           jobs=1, cell_timeout=min(config["cell_timeout"], share),
                           timeout=min(config["timeout"], share), memory=config["memory"],
                           secret=source / "course.secret", sandbox=sandbox, only=[notebook],
                           run_as=run_as)
        finally:
            if run_as is not None:
                kill_user(run_as)                # nothing of the student's outlives the grading
        results = json.loads((tmp / "results.json").read_text(encoding="utf-8"))
    results["execution_time"] = round(time.monotonic() - start)
    if notes:
        results["output"] = (results.get("output", "") + "\n" + "\n".join(notes)).strip()
    results["tests"].insert(0, files_test(graded, notes))
    meta = submission_metadata(root)
    if meta:                              # which submission this is, for the instructor only
        results.setdefault("extra_data", {})["submission"] = meta
        who = ", ".join(f"{u['name']} <{u['email']}>" for u in meta["users"])
        print(f"submission {meta['submission_id']} of {who or 'unknown users'}, {meta['created_at']}")
    for flag in results.get("extra_data", {}).get("review", []):   # stdout: instructors only
        print(f"review: {flag}")
    write_atomic(results_path, json.dumps(results, indent=1))
    return results


def _write_error(root: Path, why: str) -> None:
    """results.json when the autograder itself failed: one visible failed test that says so, so a
    student never sees a blank 0 that looks like their own."""
    message = ("The autograder failed, not your work: " + why + ". Your instructor can see this; "
               "resubmitting will not help until it is fixed.")
    results = {"score": 0.0, "output": message, "output_format": "text",
               "tests": [{"name": "Autograder error", "score": 0.0, "max_score": 0.0, "status": "failed",
                          "output": message, "output_format": "text", "visibility": "visible"}]}
    try:
        (root / "results").mkdir(parents=True, exist_ok=True)
        write_atomic(root / "results" / "results.json", json.dumps(results, indent=1))
    except OSError as exc:
        print(f"orientlab autograder: cannot write results.json: {exc}", file=sys.stderr)


def _main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m orientlab.grading.gradescope",
                                     description="grade one Gradescope submission (run_autograder)")
    parser.add_argument("--root", default="/autograder")
    args = parser.parse_args(argv)
    try:
        results = run(args.root)
    except Exception as exc:  # noqa: BLE001 - results.json is written whatever went wrong
        why = printable(f"{type(exc).__name__}: {exc}", 500)
        print(f"orientlab autograder: error: {why}", file=sys.stderr)
        _write_error(Path(args.root), why)
        return 2
    print(f"score {results['score']:g} of {sum(t['max_score'] for t in results['tests']):g}; "
          f"{len(results['tests'])} exercises")
    return 0


if __name__ == "__main__":
    sys.exit(_main())
