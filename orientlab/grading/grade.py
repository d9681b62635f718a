"""``orientlab grade``: grade ``SUBMISSIONS/<student>/<notebook>.ipynb`` into a gradebook.

Each submitted notebook runs in its own fresh kernel (see :mod:`orientlab.grading.kernel`);
the answers come back as data and are judged here, in the grader's process, by the same
checker the students use.  One bad file costs only that notebook: the reason is recorded
and the batch goes on.  The CSV, the feedback files and Gradescope's ``results.json`` are
exports of the gradebook, each written atomically.
"""

from __future__ import annotations

import hashlib
import json
import logging
import multiprocessing
import os
import sys
import time
from pathlib import Path
from typing import NamedTuple

import nbformat

from ..checker.core import judge_payload
from ..checker.exercises import notebooks as registered_notebooks
from ..checker.result import result
from . import cgroup, gradebook, kernel, logs
from .exports import export_all, printable
from .files import read_regular, remove_stale_scratch
from .kernel import notebook_exercises, run_notebook
from .names import alike, find, shown
from .options import GradeOptions, GradingError, RunOptions
from .parent import Parent
from .sandbox import INSTALL_HINT, MAX_PROCESSES, bwrap, missing_options, sandbox_problem
from .secret import SecretError, load_or_create, submission_key
from .tamper import scan

log = logging.getLogger(__name__)

#: Largest submitted notebook read (bytes).
MAX_NOTEBOOK_BYTES = 20 * 1024 * 1024
#: Statuses that a re-run grades again even when the file is unchanged (the grader failed, not
#: the student).
RETRY = ("error",)

#: The options ``main`` starts from (its keyword arguments change them).
DEFAULT_OPTIONS = GradeOptions()


def notebooks() -> list[str]:
    """The notebooks that have exercises, in order."""
    return registered_notebooks()


def _zero(ex, status: str, message: str) -> dict:
    return result(ex, status, message).to_dict()


def grade_notebook(student: str, notebook: str, path: str | None, sha256: str | None,
                   options: RunOptions, data: bytes | None = None, problem: str | None = None,
                   parent: Parent | None = None) -> dict:
    """Grade one student's notebook (``data``: its bytes as read once, ``sha256`` their hash;
    ``problem``: why it could not be read; ``parent``: the student's pre-imported parent, which
    forks its kernels); never raises.  Returns the record."""
    logs.configure(options.verbose)         # in a worker too
    exercises = notebook_exercises(notebook)
    base = {"student": student, "notebook": notebook, "path": shown(path) if path else path,
            "sha256": sha256, "seconds": None}
    if problem is not None:
        return {**base, "status": "invalid-file", "reason": f"not graded: the file is {problem}",
                "results": [_zero(ex, "invalid", f"The notebook was not graded: the file is {problem}.")
                            for ex in exercises]}
    if path is None or data is None:
        return {**base, "status": "missing", "reason": "missing notebook",
                "results": [_zero(ex, "not-attempted", "The notebook was not submitted.")
                            for ex in exercises]}
    try:
        nb = nbformat.reads(data.decode("utf-8"), as_version=4)
    except Exception as exc:  # noqa: BLE001 - any unreadable file
        text = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
        return {**base, "status": "invalid-file", "reason": f"not a valid notebook ({printable(text)})",
                "results": [_zero(ex, "invalid", "The notebook file could not be read.")
                            for ex in exercises]}
    flags = scan(nb, exercises)
    key = submission_key(options.secret, data) if options.secret else None
    try:
        with logs.grading(shown(student), notebook):
            report = run_notebook(nb, Path(path).parent, exercises, cell_timeout=options.cell_timeout,
                                  timeout=options.timeout, memory_mb=options.memory, secret=key,
                                  sandboxed=options.sandbox, notebook_name=notebook, run_as=options.run_as,
                                  parent=parent)
    except Exception as exc:  # noqa: BLE001 - the grader must go on
        why = printable(f"could not run ({type(exc).__name__}: {exc})", 300)
        log.debug("%s, %s: %s", shown(student), notebook, why, exc_info=True)
        return {**base, "status": "error", "reason": why,
                "review": [printable(", ".join(flags), 2000)] if flags else [],
                "results": [_zero(ex, "invalid", "Not graded: the notebook could not be run.")
                            for ex in exercises]}
    for note in report.notes:       # the instructor's, not the student's: on the grader's log
        print(f"orientlab grade: {shown(student)}, {notebook}: {note}", file=sys.stderr)
    reason = "; ".join(dict.fromkeys(report.reasons))
    results = judge_payload(exercises, report.payload, reason, key)
    by_reason: dict[str, list[str]] = {}
    for r in results:
        if r.get("review"):
            by_reason.setdefault(r["review"], []).append(r["exercise_id"])
    flags += [f"{', '.join(ids)} {why}" for why, ids in by_reason.items()]
    status = "graded" if not report.reasons else "partial"
    log.debug("%s, %s: %s in %.1f s", shown(student), notebook, status, report.seconds)
    return {**base, "status": status, "reason": printable(reason, 2000), "results": results,
            "seconds": round(report.seconds, 2),   # a flagged score stands; a person looks
            "review": [printable(", ".join(flags), 2000)] if flags else []}


class Parents:
    """The pre-imported parents of one grading process, one student's at a time.  With ``ahead``,
    the next student's is started as soon as this student's is taken, so that its imports run
    while this student's notebooks are graded, on the core ``--jobs 1`` leaves idle.  Never with
    more jobs: there the imports would take CPU from a kernel whose calls have time limits."""

    def __init__(self):
        self._next: Parent | None = None

    @staticmethod
    def _launch(options: RunOptions) -> Parent | None:
        try:
            return Parent(options.memory, kernel.MAX_FILE_BYTES, MAX_PROCESSES, wait=False)
        except Exception as exc:  # noqa: BLE001 - grading goes on without it
            log.info("a student's parent could not be started (%s): each notebook gets a sandbox of "
                     "its own", printable(f"{type(exc).__name__}: {exc}", 300))
            return None

    def take(self, options: RunOptions, ahead: bool = False) -> Parent | None:
        """A parent for one student's kernels, or None (no sandbox, or it would not start: each
        kernel then gets a sandbox of its own, as the parent's would be)."""
        if not options.sandbox:
            return None
        parent, self._next = self._next, None
        parent = parent or self._launch(options)
        if parent is not None:
            try:
                parent.wait_ready()
            except Exception as exc:  # noqa: BLE001 - it removed itself
                log.info("a student's parent did not start (%s): each notebook gets a sandbox of its "
                         "own", printable(f"{type(exc).__name__}: {exc}", 300))
                parent = None
        if ahead:
            self.prepare(options)
        return parent

    def prepare(self, options: RunOptions) -> None:
        """Start the next parent now (if none is waiting), to be taken later."""
        if options.sandbox and self._next is None:
            self._next = self._launch(options)

    def close(self) -> None:
        if self._next is not None:
            self._next.close()
            self._next = None


def grade_student(tasks, parents: Parents, ahead: bool = False):
    """Grade one student's notebooks (each task as :func:`grade_notebook` takes it), in order,
    yielding each record as it is done; sandboxed, their kernels are forked from one parent
    (:mod:`orientlab.grading.parent`), taken from ``parents`` when the first notebook to run needs
    it (``ahead``: another student follows)."""
    parent = None                       # not taken yet; False: none for this student
    try:
        for task in tasks:
            if parent is None and task[5] is not None and task[6] is None:   # data, no problem
                parent = parents.take(task[4], ahead) or False
            yield grade_notebook(*task, parent=parent) if parent else grade_notebook(*task)
    finally:
        if parent:
            parent.close()


def by_student(tasks) -> list[list]:
    """``tasks`` grouped by student (the first field), in the order students first appear."""
    groups: dict = {}
    for t in tasks:
        groups.setdefault(t[0], []).append(t)
    return list(groups.values())


class Submitted(NamedTuple):
    """One notebook of one student as found in SUBMISSIONS (``path`` None: not found;
    ``problem``: why it cannot be read; ``notes``: what the student is told about the file)."""

    student: str
    notebook: str
    path: str | None
    problem: str | None
    notes: tuple[str, ...] = ()


def collect(submissions: Path, names=None) -> list[Submitted]:
    """Every student folder's notebooks ``names`` (by default all that have exercises), found by
    the rules of :func:`.names.find` (the Gradescope bundle's): copies' names, nested folders,
    the newest of several copies, any notebook when the assignment has one.  A missing notebook's
    notes also list what the folder held instead.

    Nothing is followed: a student folder or a notebook that is a symlink, or not a regular file,
    is recorded with the problem (it costs only itself)."""
    tasks = []
    names = list(names or notebooks())
    for entry in sorted(os.scandir(submissions), key=lambda e: e.name):
        student = shown(entry.name)
        if entry.name.startswith("."):
            continue
        if entry.is_symlink():
            tasks += [Submitted(student, name, None, "in a folder that is a symlink") for name in names]
            continue
        if not entry.is_dir(follow_symlinks=False):
            continue
        found = find(Path(entry.path), names)
        for name in names:
            path = found.chosen(name)
            notes = found.notes(name) + (found.ignored_note() if path is None else [])
            tasks.append(Submitted(student, name, None if path is None else str(path), None, tuple(notes)))
    return tasks


def not_students(submissions: Path) -> list[str]:
    """What ``SUBMISSIONS`` holds that is not graded as a student: folders whose names start with
    a dot and plain files (shown escaped)."""
    return sorted(shown(e.name) for e in os.scandir(submissions)
                  if e.name.startswith(".") or not (e.is_dir(follow_symlinks=False) or e.is_symlink()))


def fingerprint(data: bytes | None) -> str | None:
    """The hash of a notebook's cells (type and source, white space at the ends stripped): two
    notebooks with the same fingerprint are the same work whatever their outputs and metadata."""
    if data is None:
        return None
    try:
        nb = nbformat.reads(data.decode("utf-8"), as_version=4)
        cells = [[c.cell_type, c.source.strip()] for c in nb.cells]
    except Exception:  # noqa: BLE001 - not a notebook: nothing to compare
        return None
    return hashlib.sha256(json.dumps(cells).encode()).hexdigest()


def _flag_alike(conn, prints: dict, students: list[str]) -> int:
    """Flag for review the submissions that are another student's, cell for cell (where they
    earned points: an untouched release is the same for everyone), and those of students whose
    folder names read the same; how many flags were added."""
    added = 0
    groups: dict = {}
    for (student, notebook), fp in prints.items():
        if fp is not None:
            groups.setdefault((notebook, fp), []).append(student)
    for (notebook, _), members in groups.items():
        if len(members) > 1 and any(gradebook.points(conn, m, notebook) > 0 for m in members):
            for m in members:
                others = ", ".join(repr(o) for o in sorted(members) if o != m)
                added += gradebook.add_review(conn, m, notebook, f"the same cells as {others[:300]}")
    for group in alike(students):
        for m in group:
            others = ", ".join(repr(o) for o in group if o != m)
            for notebook in {nb for (st, nb) in prints if st == m}:
                added += gradebook.add_review(conn, m, notebook,
                                              f"folder name reads the same as {others[:300]}")
    return added


def _read_submission(path: str | None, problem: str | None):
    """(data, sha256, problem): the file read once, the hash of what was read."""
    if path is None:
        return None, ("unreadable:" + problem if problem else None), problem
    try:
        data = read_regular(Path(path), MAX_NOTEBOOK_BYTES)
    except OSError as exc:
        why = str(exc) or "unreadable"
        return None, "unreadable:" + why, why
    return data, hashlib.sha256(data).hexdigest(), None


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


def _check_writable(path: Path, what: str) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        probe = path.parent / f".orientlab-write-test-{path.name}"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise GradingError(f"cannot write the {what} at {path}: {exc.strerror or exc}") from None


def _sandbox_check(sandbox: bool, run_as: int | None = None) -> None:
    if not sandbox and run_as is not None:
        if os.geteuid() != 0:
            raise GradingError("running the kernels as another user needs the grader to run as root")
        return
    if not sandbox:
        print("orientlab grade: --no-sandbox: the kernels run as you, with your files and the "
              "network; a submission can read, change or delete anything you can (docs/threat-model.md)",
              file=sys.stderr)
        return
    if bwrap() is None:
        raise GradingError("bubblewrap (bwrap) is needed to sandbox the grading kernels and is not "
                           f"installed; install it with: {INSTALL_HINT} (or pass --no-sandbox to "
                           "grade without a sandbox)")
    problem = sandbox_problem()
    if problem:
        raise GradingError(f"bubblewrap cannot create a sandbox here ({printable(problem, 200)}); "
                           "pass --no-sandbox to grade without one")
    for lost in missing_options():
        print(f"orientlab grade: this bubblewrap is older than the sandbox prefers: {lost}", file=sys.stderr)


def main(*, submissions, options: GradeOptions | None = None, progress_stream=None, **given) -> dict:
    """Grade a folder of submissions with ``options`` (by default :data:`DEFAULT_OPTIONS`),
    changed by any :class:`GradeOptions` field given by keyword; returns a summary dict.  Raises
    GradingError."""
    opts = (options or DEFAULT_OPTIONS).but(**given)
    logs.configure(int(opts.verbose or 0))
    sub = Path(submissions)
    if not sub.is_dir():
        raise GradingError(f"SUBMISSIONS must be a folder of student folders; {sub} is not a folder")
    opts.check(notebooks())
    _sandbox_check(opts.sandbox, opts.run_as)
    if opts.sandbox or opts.run_as is not None:
        for why in cgroup.unbounded(int(opts.memory or 0)):
            print(f"orientlab grade: no control group can be made here, so nothing bounds {why} "
                  "(docs/threat-model.md)", file=sys.stderr)
    outputs = [(Path(opts.db), "gradebook"), (Path(opts.csv), "CSV")]
    if opts.gradescope:
        outputs.append((Path(opts.gradescope), "Gradescope results"))
    if opts.feedback:
        outputs.append((Path(opts.feedback) / "x.md", "feedback"))
    for path, what in outputs:
        _check_writable(path, what)
    try:
        conn = gradebook.connect(opts.db)
    except Exception as exc:  # noqa: BLE001 - e.g. a file that is not a database
        raise GradingError(f"cannot open the gradebook {opts.db}: {exc}") from None
    try:
        key, created = load_or_create(opts.secret)
    except (SecretError, OSError) as exc:
        raise GradingError(str(exc)) from None
    if created:
        print(f"orientlab grade: made a new course secret in {opts.secret} (the seed of the hidden "
              "grading inputs): keep it, never publish it", file=sys.stderr)
    run = opts.run(key)
    parents = Parents()
    if int(opts.jobs) == 1:
        parents.prepare(run)        # its imports run while the submissions are read
    try:
        return _grade_all(opts, sub, conn, run, parents, progress_stream)
    finally:
        parents.close()
        conn.close()


def _grade_all(opts: GradeOptions, sub: Path, conn, run: RunOptions, parents: Parents,
               progress_stream) -> dict:
    """``main`` after its checks: grade what changed, flag copies, export."""
    left = remove_stale_scratch() + cgroup.remove_stale()
    if left:
        print(f"orientlab grade: removed {left} scratch folder(s) and control group(s) a killed run "
              "left behind", file=sys.stderr)
    ignored = not_students(sub)
    if ignored:
        print(f"orientlab grade: not student folders, not graded: {', '.join(ignored[:20])}"
              + (f" and {len(ignored) - 20} more" if len(ignored) > 20 else ""), file=sys.stderr)
    tasks, skipped, prints = [], 0, {}
    notes = {}
    for student, notebook, path, problem, note in collect(sub, opts.only):
        notes[(student, notebook)] = "; ".join(note)
        data, digest, problem = _read_submission(path, problem)
        prints[(student, notebook)] = fingerprint(data)
        stored = gradebook.graded_hash(conn, student, notebook)
        if not opts.force and stored is not None and stored[0] == digest and stored[1] not in RETRY:
            skipped += 1                                    # unchanged (or still missing)
            continue
        tasks.append((student, notebook, path, digest, run, data, problem))
    bar = Progress(len(tasks), progress_stream)
    problems = review = 0

    def store(rec):
        nonlocal problems, review
        failed = rec["status"] != "graded"
        problems += failed
        review += bool(rec.get("review"))
        reason = "; ".join(filter(None, [notes.get((rec["student"], rec["notebook"])), rec["reason"]]))
        gradebook.record(conn, student=rec["student"], notebook=rec["notebook"], path=rec["path"],
                         sha256=rec["sha256"], status=rec["status"], reason=reason,
                         results=rec["results"], seconds=rec["seconds"], review=rec.get("review") or [])
        bar.update(failed)

    if int(opts.jobs) == 1 or len(tasks) <= 1:
        groups = by_student(tasks)
        for k, group in enumerate(groups):
            for rec in grade_student(group, parents, ahead=k + 1 < len(groups)):
                store(rec)
    else:
        _grade_in_pool(tasks, int(opts.jobs), store)
    review += _flag_alike(conn, prints, sorted({st for st, _ in prints}))
    export_all(conn, opts)
    return {"graded": len(tasks), "skipped": skipped, "problems": problems, "review": review,
            "not_students": ignored}


def _failed_record(task, why):
    student, notebook, path, digest = task[:4]
    return {"student": student, "notebook": notebook, "path": path, "sha256": digest, "seconds": None,
            "status": "error", "reason": printable(why, 300),
            "results": [_zero(ex, "invalid", "Not graded: the grader failed; the next run retries it.")
                        for ex in notebook_exercises(notebook)]}


#: Address space of each grading worker (bytes): a worker that a kernel's messages blow up dies
#: alone, charged to that notebook only.
WORKER_MEMORY = 8 * 1024**3


def _worker(conn, work) -> None:
    """A grading worker: grade each student's tasks received on ``conn`` (with ``work`` per task
    if given, else :func:`grade_student`, no parent started ahead: see :class:`Parents`), sending
    each record back, then ``"done"``."""
    import resource

    try:
        resource.setrlimit(resource.RLIMIT_AS, (WORKER_MEMORY, WORKER_MEMORY))
    except (ValueError, OSError):
        pass
    parents = Parents()
    try:
        while True:
            group = conn.recv()
            if group is None:
                return
            records = grade_student(group, parents) if work is None else (work(*t) for t in group)
            for rec in records:
                conn.send(rec)
            conn.send("done")
    finally:
        parents.close()


def _start_worker(ctx, work):
    conn, child = ctx.Pipe()
    proc = ctx.Process(target=_worker, args=(child, work), daemon=True)
    proc.start()
    child.close()
    return proc, conn


def _grade_in_pool(tasks, jobs, store, attempts=2, work=None):
    """Grade ``tasks`` in ``jobs`` worker processes, one student at a time each (a student's
    kernels fork from one parent).  A worker that dies costs only the notebook it was grading:
    that notebook is tried again in a new worker (at most ``attempts`` times in all, then
    recorded as an error the next run retries), with the student's notebooks not yet graded;
    the others go on."""
    from multiprocessing.connection import wait

    ctx = multiprocessing.get_context("spawn")
    index = {id(t): i for i, t in enumerate(tasks)}
    todo = [[index[id(t)] for t in g] for g in by_student(tasks)][::-1]
    tries = dict.fromkeys(range(len(tasks)), 0)
    busy: dict = {}                     # connection -> (process, task indices not yet stored)
    idle: list = []
    try:
        while todo or busy:
            while todo and len(busy) < jobs:
                proc, conn = idle.pop() if idle else _start_worker(ctx, work)
                group = todo.pop()
                try:
                    conn.send([tasks[i] for i in group])
                except OSError:             # an idle worker that died: a new one, no try lost
                    conn.close()
                    proc.join(timeout=5)
                    todo.append(group)
                    continue
                busy[conn] = (proc, group)
            ready = wait([*busy, *(p.sentinel for p, _ in busy.values())])
            for conn, (proc, group) in list(busy.items()):
                if conn not in ready and proc.sentinel not in ready:
                    continue
                try:
                    while conn.poll():
                        rec = conn.recv()
                        if rec == "done":
                            del busy[conn]
                            idle.append((proc, conn))
                            break
                        store(rec)
                        group.pop(0)
                except (EOFError, OSError):
                    pass
                if conn not in busy or proc.is_alive():
                    continue
                del busy[conn]
                conn.close()
                log.info("a grading worker died (exit %s)", proc.exitcode)
                if not group:
                    continue
                tries[group[0]] += 1
                if tries[group[0]] >= attempts:
                    store(_failed_record(tasks[group[0]], f"the grader's worker process died (exit "
                                                          f"{proc.exitcode}) grading this notebook"))
                    group = group[1:]
                if group:
                    todo.append(group)
    finally:
        for _proc, conn in idle + [(p, c) for c, (p, _) in busy.items()]:
            try:
                conn.send(None)
            except OSError:
                pass
        for proc, _ in idle + list(busy.values()):
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
