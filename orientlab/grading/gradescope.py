"""``orientlab gradescope``: the Gradescope autograder bundle, and what runs inside it.

Gradescope's autograder format (https://gradescope-autograders.readthedocs.io/en/latest/specs/):
a zip with ``setup.sh`` (run once, as root, on Gradescope's Ubuntu image, when the image is
built) and ``run_autograder`` (run once per submission, in ``/autograder``), the zip unpacked in
``/autograder/source``, the student's files in ``/autograder/submission``, and the result expected
in ``/autograder/results/results.json``.

The bundle holds this package's source (installed by ``setup.sh`` into ``/autograder/venv``), the
course secret (the seed of the hidden grading inputs: it is in the bundle, which only Gradescope
sees, and never in a student release) and ``orientlab-autograder.json`` (which notebooks count).
``run_autograder`` calls :func:`run`, which grades the submission with :func:`grade.main`, the same
grader and checker as ``orientlab grade``, so both give the same scores on the same notebooks.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import sys
import tempfile
import time
import zipfile
from pathlib import Path

from . import grade
from .exports import printable, write_atomic
from .kernel import kill_user, read_regular
from .names import export_of, notebook_of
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
#: Folders searched in /autograder/submission (an uploaded zip may nest the notebooks).
MAX_DEPTH = 3

SETUP_SH = """\
#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image (Ubuntu).
# It installs Python, bubblewrap (the sandbox of each grading kernel) and orientlab with the
# exact versions of the lock it was tested with (requirements.txt, taken as constraints).
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
apt-get update
apt-get install -y --no-install-recommends python3 python3-venv python3-pip bubblewrap
python3 -m venv /autograder/venv
/autograder/venv/bin/python -m pip install --upgrade pip
/autograder/venv/bin/python -m pip install -c /autograder/source/requirements.txt /autograder/source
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
    """The bundle cannot be built (no source checkout, a bad notebook name, no secret)."""


def source_root() -> Path:
    """The checkout this package runs from (its pyproject.toml is what setup.sh installs)."""
    root = Path(__file__).resolve().parents[2]
    pyproject = root / "pyproject.toml"
    if not pyproject.is_file() or 'name = "orientlab"' not in pyproject.read_text(encoding="utf-8"):
        raise BundleError(f"`orientlab gradescope` packs the source it runs from, and {root} is not an "
                          "orientlab checkout: run it from a clone (make venv)")
    return root


def _source_files(root: Path):
    for name in ("pyproject.toml", "requirements.txt", "README.md", "LICENSE"):
        if (root / name).is_file():
            yield root / name, name
    for path in sorted((root / "orientlab").rglob("*")):
        if path.is_file() and "__pycache__" not in path.parts and path.suffix in (".py", ".json", ".txt"):
            yield path, path.relative_to(root).as_posix()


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
    root = source_root()
    if float(deadline) < 30:
        raise BundleError(f"--deadline {deadline} s is too short to grade a notebook (at least 30)")
    config = {"notebooks": notebooks, "cell_timeout": float(cell_timeout), "timeout": float(timeout),
              "memory": int(memory), "deadline": float(deadline)}
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        for name, text in (("setup.sh", SETUP_SH), ("run_autograder", RUN_AUTOGRADER)):
            info = zipfile.ZipInfo(name, date_time=time.localtime()[:6])
            info.external_attr = 0o100755 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(info, text)
        for path, arc in _source_files(root):
            z.write(path, arc)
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
    nothing followed, at most MAX_DEPTH folders down); returns notes for the student.

    A file is a notebook under any name a copy of it gets (:mod:`.names`: "X (1).ipynb",
    "X-Copy1.ipynb", other case or separators); of several copies the newest is graded and the
    note says which; an export (X.html, X.pdf) without the notebook is named as such."""
    copies: dict[str, list[Path]] = {}
    exports: dict[str, list[str]] = {}
    others: list[Path] = []
    for top, dirs, files in os.walk(submission, followlinks=False):
        depth = len(Path(top).relative_to(submission).parts)
        dirs[:] = sorted(d for d in dirs if not d.startswith(".") and depth < MAX_DEPTH)
        for name in sorted(files):
            path = Path(top) / name
            nb = notebook_of(name, names)
            if nb is not None:
                copies.setdefault(nb, []).append(path)
            elif export_of(name, names):
                exports.setdefault(export_of(name, names), []).append(path.relative_to(submission).as_posix())
            else:
                others.append(path)
    lone = [p for p in others if p.name.lower().endswith(".ipynb")]
    if len(names) == 1 and not copies and lone:       # one notebook asked for: whatever its name
        copies[names[0]] = lone
        others = [p for p in others if p not in lone]
    notes = []
    for nb, paths in copies.items():
        def newest(p):
            try:
                return (p.lstat().st_mtime, -len(p.parts))
            except OSError:
                return (0.0, 0)
        paths.sort(key=newest, reverse=True)
        shown = [printable(p.relative_to(submission).as_posix(), 100) for p in paths]
        try:
            data = read_regular(paths[0], grade.MAX_NOTEBOOK_BYTES)
        except OSError as exc:
            notes.append(f"{shown[0]}: not read ({printable(exc, 200)})")
            continue
        (dest / f"{nb}.ipynb").write_bytes(data)
        if len(paths) > 1:
            notes.append(f"{nb}: {len(paths)} copies were uploaded ({', '.join(shown)}); graded the "
                         f"newest, {shown[0]}")
        elif paths[0].name != f"{nb}.ipynb":
            notes.append(f"graded {shown[0]} as {nb}.ipynb")
    for nb, files in exports.items():
        if nb not in copies:
            notes.append(f"{nb}: only {', '.join(printable(f, 100) for f in files)} was uploaded, an "
                         f"export, not the notebook; upload {nb}.ipynb (JupyterLab: File > Download)")
    for nb in names:
        if nb not in copies and nb not in exports:
            notes.append(f"{nb}.ipynb was not uploaded")
    if others:
        shown = [printable(p.relative_to(submission).as_posix(), 100) for p in others[:20]]
        notes.append(f"ignored (not a notebook of this assignment): {', '.join(shown)}"
                     + (f" and {len(others) - 20} more" if len(others) > 20 else ""))
    return notes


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
