"""Time `orientlab grade` on generated submissions and project a class of 200.

    .venv/bin/python bench/bench_grading.py [--students 3] [--jobs 1 2]

Each generated student hands in every notebook with the solutions in place (the slowest
case: every check runs).  Reports the wall time per notebook, sequential and in parallel,
and the projected time for 200 students x all notebooks, against the ideal
(one notebook's run time x 200 x notebooks / cores).
"""

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from orientlab.grading import grade

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--students", type=int, default=3)
    ap.add_argument("--jobs", type=int, nargs="+", default=[1, 2])
    args = ap.parse_args()
    names = [p for p in sorted(NOTEBOOKS.glob("*.ipynb")) if p.stem in grade.notebooks()]
    with tempfile.TemporaryDirectory() as tmp:
        subs = Path(tmp) / "subs"
        for k in range(args.students):
            folder = subs / f"student{k:03d}"
            folder.mkdir(parents=True)
            for p in names:
                shutil.copy(p, folder / p.name)
        n = args.students * len(names)
        print(f"{args.students} students x {len(names)} notebooks = {n} notebook runs, "
              f"{os.cpu_count()} cores")
        per = {}
        runs = [(jobs, True) for jobs in args.jobs] + [(min(args.jobs), False)]
        for jobs, sandbox in runs:
            out = Path(tmp) / f"out{jobs}{sandbox}"
            t = time.perf_counter()
            grade.main(submissions=str(subs), db=str(out / "gb.sqlite"), csv=str(out / "g.csv"),
                       feedback=str(out / "fb"), jobs=jobs, progress_stream=open(os.devnull, "w"),
                       secret=str(Path(tmp) / "course.secret"), sandbox=sandbox)
            seconds = (time.perf_counter() - t) / n
            if sandbox:
                per[jobs] = seconds
            print(f"--jobs {jobs}{'' if sandbox else ' --no-sandbox'}: {seconds:.2f} s per notebook; "
                  f"200 students x {len(names)} notebooks -> {seconds * 200 * len(names) / 60:.1f} min")
        one = per[min(per)]
        cores = os.cpu_count() or 1
        print(f"ideal with {cores} cores: {one * 200 * len(names) / cores / 60:.1f} min "
              f"(one notebook's run time x 200 x {len(names)} / cores)")


if __name__ == "__main__":
    main()
