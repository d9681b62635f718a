"""`orientlab grade` beside `nbgrader autograde` on the same generated class, in one run.

    .venv/bin/python bench/bench_grading.py [--students 20] [--jobs 1 2] [--nbgrader PYTHON]
                                            [--no-sandbox-too]
    make bench-grading            # builds build/nbgrader-venv (nbgrader: a bench-only dependency)

Each generated student hands in every notebook with the solutions in place (the slowest case:
every check runs).  orientlab grades with the sandbox at each --jobs, and once without it;
nbgrader, when a Python that has it is given, autogrades the same notebooks (a course folder
with the source notebooks as the assignment and one submitted folder per student; at N jobs the
class is split over N course folders autograded at the same time, since nbgrader itself runs one
notebook at a time).  Reported: wall seconds per notebook, orientlab / nbgrader, and the time a
class of 200 students x 8 notebooks would take at that rate.
"""

import argparse
import os
import shutil
import sqlite3
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from orientlab.grading import grade

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
ASSIGNMENT = "workbook"
NBGRADER_CONFIG = """c = get_config()
c.CourseDirectory.root = {root!r}
c.CourseDirectory.course_id = "orientlab-bench"
c.ClearSolutions.enforce_metadata = False
"""


def make_class(folder: Path, students: int, names: list[Path]) -> None:
    for k in range(students):
        student = folder / f"student{k:03d}"
        student.mkdir(parents=True)
        for p in names:
            shutil.copy(p, student / p.name)


def orientlab_seconds(subs: Path, tmp: Path, jobs: int, sandbox: bool) -> float:
    """Seconds to grade the class; says so on stderr if any notebook was not graded in full (a
    fast run whose kernels time out or die is no figure)."""
    out = tmp / f"out{jobs}{sandbox}"
    t = time.perf_counter()
    grade.main(submissions=str(subs), db=str(out / "gb.sqlite"), csv=str(out / "g.csv"),
               feedback=str(out / "fb"), jobs=jobs, progress_stream=open(os.devnull, "w"),
               secret=str(tmp / "course.secret"), sandbox=sandbox)
    seconds = time.perf_counter() - t
    with sqlite3.connect(out / "gb.sqlite") as conn:
        short = conn.execute("SELECT count(*) FROM submissions WHERE status != 'graded'").fetchone()[0]
        lost = conn.execute("SELECT count(*) FROM results WHERE status != 'correct'").fetchone()[0]
    if short or lost:
        print(f"WARNING: --jobs {jobs}: {short} notebook(s) not graded in full, {lost} answer(s) not "
              "correct: the class hands in the solutions, so this time is not a grading figure",
              file=sys.stderr, flush=True)
    return seconds


def nbgrader_seconds(python: str, tmp: Path, students: int, names: list[Path], jobs: int) -> float:
    """Autograde the class with nbgrader, split over ``jobs`` course folders run at once."""
    env = {**os.environ, "MPLBACKEND": "Agg",         # nbgrader runs `alembic` from its venv's bin
           "PATH": os.path.dirname(python) + os.pathsep + os.environ.get("PATH", "")}
    courses = []
    for j in range(jobs):
        root = tmp / f"nbgrader{jobs}-{j}"
        (root / "source" / ASSIGNMENT).mkdir(parents=True)
        for p in names:
            shutil.copy(p, root / "source" / ASSIGNMENT / p.name)
        (root / "nbgrader_config.py").write_text(NBGRADER_CONFIG.format(root=str(root)))
        for k in range(j, students, jobs):
            sub = root / "submitted" / f"student{k:03d}" / ASSIGNMENT
            sub.mkdir(parents=True)
            for p in names:
                shutil.copy(p, sub / p.name)
        made = subprocess.run([python, "-m", "nbgrader", "generate_assignment", ASSIGNMENT, "--force"],
                              cwd=root, env=env, capture_output=True, text=True)
        if made.returncode != 0:
            raise SystemExit(f"nbgrader generate_assignment failed:\n{made.stderr[-2000:]}")
        courses.append(root)
    t = time.perf_counter()
    procs = [subprocess.Popen([python, "-m", "nbgrader", "autograde", ASSIGNMENT, "--force"], cwd=root,
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for root in courses]
    for p in procs:
        _, err = p.communicate()
        if p.returncode != 0:
            raise SystemExit(f"nbgrader autograde failed:\n{err[-2000:]}")
    seconds = time.perf_counter() - t
    graded = [p for root in courses for p in (root / "autograded").glob(f"*/{ASSIGNMENT}/*.ipynb")]
    if len(graded) != students * len(names):
        raise SystemExit(f"nbgrader autograded {len(graded)} notebooks, expected {students * len(names)}")
    failed = [p.name for p in graded if '"output_type": "error"' in p.read_text()]
    if failed:
        raise SystemExit(f"nbgrader's kernel raised in {failed}: the comparison would not be fair")
    return seconds


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--students", type=int, default=20)
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--nbgrader", metavar="PYTHON", help="a Python with nbgrader and orientlab installed")
    ap.add_argument("--no-sandbox-too", action="store_true", help="also grade once without the sandbox")
    args = ap.parse_args()
    names = [p for p in sorted(NOTEBOOKS.glob("*.ipynb")) if p.stem in grade.notebooks()]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        subs = tmp / "subs"
        make_class(subs, args.students, names)
        n = args.students * len(names)
        print(f"{args.students} students x {len(names)} notebooks = {n} notebook runs, "
              f"{os.cpu_count()} cores; seconds per notebook (wall time / {n})")
        for jobs in args.jobs:
            ours = orientlab_seconds(subs, tmp, jobs, True) / n
            line = f"--jobs {jobs}: orientlab {ours:.2f} s (200 x 8 notebooks: {ours * 1600 / 60:.1f} min)"
            if args.nbgrader:
                theirs = nbgrader_seconds(os.path.abspath(args.nbgrader), tmp, args.students, names, jobs) / n
                line += f", nbgrader autograde {theirs:.2f} s, ratio orientlab / nbgrader {ours / theirs:.2f}"
            print(line, flush=True)
        if args.no_sandbox_too:
            bare = orientlab_seconds(subs, tmp, min(args.jobs), False) / n
            print(f"--jobs {min(args.jobs)} --no-sandbox: orientlab {bare:.2f} s")


if __name__ == "__main__":
    main()
