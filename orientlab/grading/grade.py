"""``orientlab grade``: grade ``SUBMISSIONS/<student>/<notebook>.ipynb`` into a gradebook.

Each submitted notebook runs in its own fresh kernel (see :mod:`orientlab.grading.kernel`);
the answers come back as data and are judged here, in the grader's process, by the same
checker the students use.  One bad file costs only that notebook: the reason is recorded
and the batch goes on.  The CSV, the feedback files and Gradescope's ``results.json`` are
exports of the gradebook, each written atomically.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import multiprocessing
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import nbformat

from ..checker.core import judge
from ..checker.exercises import REGISTRY
from ..checker.probes import CallTimeout, time_limit
from ..checker.result import Result
from . import gradebook
from .kernel import notebook_exercises, run_notebook
from .release import write_atomic
from .secret import DEFAULT_SECRET, SecretError, load_or_create

DEFAULTS = {
    "db": "gradebook.sqlite",
    "csv": "grades.csv",
    "feedback": "feedback",
    "gradescope": None,
    "jobs": 1,
    "cell_timeout": 60.0,
    "timeout": 600.0,
    "memory": 2048,
    "force": False,
    "secret": DEFAULT_SECRET,
}

#: Seconds the grader spends judging one exercise (sympy proofs of hostile expressions).
JUDGE_SECONDS = 30


class GradingError(RuntimeError):
    """The grader itself cannot run (bad arguments, unwritable outputs)."""


def notebooks() -> list[str]:
    """The notebooks that have exercises, in order."""
    return sorted({ex.notebook for ex in REGISTRY.values()})


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _zero(ex, status: str, message: str) -> dict:
    return Result(ex.id, status, 0.0, float(ex.points), message).to_dict()


def judge_payload(exercises, payload: dict | None, reason: str, secret: bytes | None = None) -> list[dict]:
    """Results (as dicts) of a notebook's exercises from the kernel's payload.

    The same :func:`orientlab.checker.core.judge` as a notebook's ``check()``, on the public and
    the hidden inputs.  Whatever the payload holds, each exercise costs at most
    ``JUDGE_SECONDS`` and only itself.
    """
    out = []
    for ex in exercises:
        item = payload.get(ex.id) if isinstance(payload, dict) else None
        if type(item) is not dict:
            why = reason or "the answer could not be read back"
            out.append(_zero(ex, "invalid", f"Not graded: {why}."))
            continue
        try:
            with time_limit(JUDGE_SECONDS):
                result = judge(ex, item, probes=ex.all_probes(secret), secret=secret).to_dict()
        except (Exception, CallTimeout) as exc:  # noqa: BLE001 - costs only this exercise
            result = _zero(ex, "invalid", f"The answer could not be judged ({type(exc).__name__}).")
        out.append(result)
    return out


def grade_notebook(student: str, notebook: str, path: str | None, sha256: str | None,
                   options: dict) -> dict:
    """Grade one student's notebook (``sha256`` of its file); never raises.  Returns the record."""
    exercises = notebook_exercises(notebook)
    base = {"student": student, "notebook": notebook, "path": path, "sha256": sha256, "seconds": None}
    if path is None:
        return {**base, "status": "missing", "reason": "missing notebook",
                "results": [_zero(ex, "not-attempted", "The notebook was not submitted.")
                            for ex in exercises]}
    p = Path(path)
    try:
        nbformat.read(p, as_version=4)
    except Exception as exc:  # noqa: BLE001 - any unreadable file
        text = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
        return {**base, "status": "invalid-file", "reason": f"not a valid notebook ({text})",
                "results": [_zero(ex, "invalid", "The notebook file could not be read.")
                            for ex in exercises]}
    try:
        report = run_notebook(p, exercises, cell_timeout=options["cell_timeout"],
                              timeout=options["timeout"], memory_mb=options["memory"],
                              secret=options.get("secret"))
    except Exception as exc:  # noqa: BLE001 - the grader must go on
        return {**base, "status": "error", "reason": f"could not run ({type(exc).__name__}: {exc})"[:300],
                "results": [_zero(ex, "invalid", "Not graded: the notebook could not be run.")
                            for ex in exercises]}
    reason = "; ".join(dict.fromkeys(report.reasons))
    results = judge_payload(exercises, report.payload, reason, options.get("secret"))
    status = "graded" if not report.reasons else "partial"
    return {**base, "status": status, "reason": reason, "results": results,
            "seconds": round(report.seconds, 2)}


def collect(submissions: Path) -> list[tuple[str, str, str | None]]:
    """(student, notebook, path or None) for every student folder and every graded notebook."""
    tasks = []
    for folder in sorted(p for p in submissions.iterdir() if p.is_dir() and not p.name.startswith(".")):
        for name in notebooks():
            path = folder / f"{name}.ipynb"
            tasks.append((folder.name, name, str(path) if path.is_file() else None))
    return tasks


class Progress:
    """done/total, failures and the time left, on one line of stderr."""

    def __init__(self, total: int, stream=None):
        self.total, self.done, self.failed = total, 0, 0
        self.start = time.monotonic()
        self.stream = stream or sys.stderr
        self.tty = getattr(self.stream, "isatty", lambda: False)()

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += bool(failed)
        elapsed = time.monotonic() - self.start
        left = elapsed / self.done * (self.total - self.done)
        width = 30
        bar = "#" * int(width * self.done / max(self.total, 1))
        line = (f"[{bar:<{width}}] {self.done}/{self.total} graded, {self.failed} with problems, "
                f"{left:.0f} s left")
        self.stream.write(("\r" + line) if self.tty else line + "\n")
        if self.tty and self.done == self.total:
            self.stream.write("\n")
        self.stream.flush()


def export_csv(conn, path: Path) -> None:
    """One row per student: id, one column per exercise, total, max, notes."""
    ids = list(REGISTRY)
    maxima = {ex.id: float(ex.points) for ex in REGISTRY.values()}
    buf = io.StringIO()
    w = csv.writer(buf)
    w.writerow(["student", *ids, "total", "max", "notes"])
    for student, by_ex in gradebook.scores(conn).items():
        notes = [f"{s['notebook']}: {s['reason']}" for s in gradebook.submissions(conn, student)
                 if s["reason"]]
        row = [by_ex.get(i, 0.0) for i in ids]
        w.writerow([student, *[f"{v:g}" for v in row], f"{sum(row):g}", f"{sum(maxima.values()):g}",
                    "; ".join(notes)])
    write_atomic(path, buf.getvalue())


def _printable(text: str, limit: int = 1000) -> str:
    """One line of text without control characters (messages may quote a student's exception)."""
    clean = "".join(ch if ch.isprintable() else " " for ch in str(text))
    return " ".join(clean.split())[:limit]


_ICON = {"correct": "✔", "incorrect": "✘", "not-attempted": "○", "invalid": "?"}


def feedback_markdown(conn, student: str) -> str:
    """The student's feedback: each exercise's status and the checker's message."""
    subs = gradebook.submissions(conn, student)
    total = maximum = 0.0
    lines = [f"# Feedback for {student}", ""]
    for s in subs:
        lines.append(f"## {s['notebook']}")
        if s["reason"]:
            lines.append(f"*Note: {s['reason']}.*")
        lines.append("")
        for r in gradebook.results(conn, s["id"]):
            total += r["score"]
            maximum += r["max_score"]
            msg = _printable(r["message"])
            lines.append(f"- {_ICON.get(r['status'], '?')} **{r['exercise_id']}** "
                         f"({r['score']:g}/{r['max_score']:g}, {r['status']}): {msg}")
        lines.append("")
    lines.insert(2, f"**Total: {total:g} / {maximum:g}**\n")
    return "\n".join(lines)


def export_feedback(conn, folder: Path) -> None:
    for student in gradebook.students(conn):
        write_atomic(folder / f"{student}.md", feedback_markdown(conn, student))


def gradescope_results(conn, student: str) -> dict:
    tests, total = [], 0.0
    for s in gradebook.submissions(conn, student):
        for r in gradebook.results(conn, s["id"]):
            total += r["score"]
            tests.append({"name": r["exercise_id"], "score": r["score"], "max_score": r["max_score"],
                          "output": r["message"],
                          "status": "passed" if r["status"] == "correct" else "failed"})
    return {"score": total, "tests": tests}


def export_gradescope(conn, path: Path) -> None:
    """Gradescope's results.json: the format itself for one student, keyed by student for several."""
    studs = gradebook.students(conn)
    data = gradescope_results(conn, studs[0]) if len(studs) == 1 else {
        s: gradescope_results(conn, s) for s in studs}
    write_atomic(path, json.dumps(data, indent=1))


def _check_writable(path: Path, what: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        probe = path.parent / f".orientlab-write-test-{path.name}"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise GradingError(f"cannot write the {what} at {path}: {exc.strerror or exc}") from None


def main(*, submissions, db=DEFAULTS["db"], csv=DEFAULTS["csv"], feedback=DEFAULTS["feedback"],
         gradescope=DEFAULTS["gradescope"], jobs=DEFAULTS["jobs"],
         cell_timeout=DEFAULTS["cell_timeout"], timeout=DEFAULTS["timeout"],
         memory=DEFAULTS["memory"], force=DEFAULTS["force"], secret=DEFAULTS["secret"],
         progress_stream=None) -> dict:
    """Grade a folder of submissions; returns a summary dict.  Raises GradingError."""
    sub = Path(submissions)
    if not sub.is_dir():
        raise GradingError(f"SUBMISSIONS must be a folder of student folders; {sub} is not a folder")
    if int(jobs) < 1:
        raise GradingError(f"--jobs must be at least 1, got {jobs}")
    if cell_timeout <= 0 or timeout <= 0:
        raise GradingError("--cell-timeout and --timeout must be positive (seconds)")
    if memory and int(memory) < 256:
        raise GradingError(f"--memory {memory} MB is too small to start a kernel (at least 256)")
    outputs = [(Path(db), "gradebook"), (Path(csv), "CSV")]
    if gradescope:
        outputs.append((Path(gradescope), "Gradescope results"))
    if feedback:
        outputs.append((Path(feedback) / "x.md", "feedback"))
    for path, what in outputs:
        _check_writable(path, what)
    try:
        conn = gradebook.connect(db)
    except Exception as exc:  # noqa: BLE001 - e.g. a file that is not a database
        raise GradingError(f"cannot open the gradebook {db}: {exc}") from None
    try:
        key, created = load_or_create(secret)
    except (SecretError, OSError) as exc:
        raise GradingError(str(exc)) from None
    if created:
        print(f"orientlab grade: made a new course secret in {secret} (the seed of the hidden "
              "grading inputs): keep it, never publish it", file=sys.stderr)
    options = {"cell_timeout": float(cell_timeout), "timeout": float(timeout), "memory": int(memory or 0),
               "secret": key}
    tasks, skipped = [], 0
    for student, notebook, path in collect(sub):
        digest = _sha256(Path(path)) if path else None
        stored = gradebook.graded_hash(conn, student, notebook)
        if not force and stored is not None and stored[0] == digest:   # unchanged (or still missing)
            skipped += 1
            continue
        tasks.append((student, notebook, path, digest))
    bar = Progress(len(tasks), progress_stream)
    problems = 0

    def store(rec):
        nonlocal problems
        failed = rec["status"] != "graded"
        problems += failed
        gradebook.record(conn, student=rec["student"], notebook=rec["notebook"], path=rec["path"],
                         sha256=rec["sha256"], status=rec["status"], reason=rec["reason"],
                         results=rec["results"], seconds=rec["seconds"])
        bar.update(failed)

    if int(jobs) == 1 or len(tasks) <= 1:
        for t in tasks:
            store(grade_notebook(*t, options))
    else:
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(max_workers=int(jobs), mp_context=ctx) as pool:
            futures = {pool.submit(grade_notebook, *t, options): t for t in tasks}
            for fut in as_completed(futures):
                try:
                    rec = fut.result()
                except Exception as exc:  # noqa: BLE001 - a worker crashed: record, go on
                    student, notebook, path, digest = futures[fut]
                    rec = {"student": student, "notebook": notebook, "path": path, "sha256": digest,
                           "seconds": None, "status": "error", "reason": f"grader worker failed ({exc})",
                           "results": [_zero(ex, "invalid", "Not graded: the grader failed.")
                                       for ex in notebook_exercises(notebook)]}
                store(rec)
    export_csv(conn, Path(csv))
    if feedback:
        export_feedback(conn, Path(feedback))
    if gradescope:
        export_gradescope(conn, Path(gradescope))
    conn.close()
    return {"graded": len(tasks), "skipped": skipped, "problems": problems}
