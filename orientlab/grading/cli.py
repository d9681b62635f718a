"""The ``orientlab`` command: a thin layer over :func:`release.main`, :func:`grade.main`,
:func:`report.main` and :func:`gradescope.build`."""

from __future__ import annotations

import argparse
import sys
from dataclasses import fields
from pathlib import Path

from . import grade, gradescope, release, report
from .options import DEFAULTS, GradeOptions, GradingError, help_text, notebook_list

GRADE_HELP = """\
Grade SUBMISSIONS/<student>/<notebook>.ipynb (notebook names as released).

Each notebook runs in its own fresh kernel, in a scratch copy of the student's folder, with a
per-cell timeout, a per-notebook timeout and a memory limit. Answers are read back as data and
judged in this process by the checker; nothing the kernel prints or stores is believed.

Writes a SQLite gradebook (re-runs skip unchanged submissions; --force re-grades), a CSV with one
row per student (one column per exercise, total, max, and notes with the reasons for points lost
other than wrong answers: timeout, dead kernel, missing notebook, invalid file), one feedback file
per student (Markdown: each exercise's status and the checker's message, never a reference answer
or a hidden input) and optionally Gradescope's results.json.

Exit status 0 when the run completed, whatever the students scored; 2 when the grader itself could
not run (bad arguments, unwritable outputs).
"""

RELEASE_HELP = """\
Build the student notebooks: every ### BEGIN SOLUTION .. ### END SOLUTION region becomes a stub
that assigns `...` (`return ...` inside a function), hidden-test regions
(### BEGIN HIDDEN TESTS .. ### END HIDDEN TESTS) are removed, outputs and execution counts are
cleared. Fails, naming the notebook and cell, if any text of a solution would survive.
"""


REPORT_HELP = """\
What the class got wrong, from the gradebook: a self-contained HTML page (index.html, no external
request; it reads on a phone and in print), its figures as PNG, a Markdown summary for an
announcement (summary.md) and the grades for an LMS (lms-canvas.csv, lms-moodle.csv: one column,
the assignment's points). Per exercise: the score distribution, the share correct / incorrect /
invalid / not attempted, and the mistakes the checker named, most frequent first, each with every
explanation students were shown and the notebook section that teaches it. Across the class: the
mistakes ranked by how many students made them in any exercise; with --compare, side by side with
another gradebook (another section or assignment). Per notebook: where students stopped. Per
student: a sortable table of every exercise, and per mistake the students to invite to office
hours. And the submissions flagged for review. Class-level figures and summary.md never name a
student; --anonymous replaces names everywhere and leaves out the per-student parts and the LMS
files.
"""

GRADESCOPE_HELP = """\
Build Gradescope's autograder zip: setup.sh (installs Python, bubblewrap and this orientlab on
Gradescope's Ubuntu image), run_autograder (grades /autograder/submission/*.ipynb with the same
grader as `orientlab grade` and writes /autograder/results/results.json: one test per exercise,
its score and the checker's message) and the course secret, so the hidden grading inputs are the
same as in your local grading. The zip holds the secret: upload it to Gradescope, never publish it.
"""


def add_option(parser, f) -> None:
    """The command-line option of the GradeOptions field ``f``, from what the field says of it
    (:func:`options.option`): flag, help, metavar, parser; its default is the field's."""
    meta = f.metadata
    flags = (meta["flag"],) if isinstance(meta["flag"], str) else meta["flag"]
    if meta.get("count"):                     # -v, -vv
        parser.add_argument(*flags, dest=f.name, action="count", default=f.default, help=help_text(f))
        return
    if isinstance(f.default, bool):           # a switch: --force sets it, --no-sandbox clears it
        flag = meta["flag"] or ("--no-" if f.default else "--") + f.name.replace("_", "-")
        parser.add_argument(flag, dest=f.name, action="store_false" if f.default else "store_true",
                            help=help_text(f))
        return
    parser.add_argument(*(flags or ["--" + f.name.replace("_", "-")]), dest=f.name,
                        type=meta["parse"] or type(f.default), default=f.default,
                        metavar=meta["metavar"], help=help_text(f))


def add_grade_options(parser, names=None) -> None:
    """The options of every GradeOptions field (or of those in ``names``), in the fields' order."""
    for f in fields(GradeOptions):
        if names is None or f.name in names:
            add_option(parser, f)


#: The limits of each grading kernel (``orientlab gradescope`` takes them too).
KERNEL_LIMITS = ("cell_timeout", "timeout", "memory")


def build_parser() -> argparse.ArgumentParser:
    d = DEFAULTS
    parser = argparse.ArgumentParser(prog="orientlab", description="orientlab instructor tools")
    sub = parser.add_subparsers(dest="command", required=True)

    r = sub.add_parser("release", help="build the student notebooks", description=RELEASE_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    r.add_argument("--source", default=release.DEFAULT_SOURCE,
                   help=f"folder of source notebooks (default: {release.DEFAULT_SOURCE})")
    r.add_argument("--out", default=release.DEFAULT_OUT,
                   help=f"folder for the release notebooks (default: {release.DEFAULT_OUT})")

    g = sub.add_parser("grade", help="grade a folder of submissions", description=GRADE_HELP,
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    g.add_argument("submissions", metavar="SUBMISSIONS", help="folder with one sub-folder per student")
    add_grade_options(g)

    p = sub.add_parser("report", help="what the class got wrong (HTML, PNG, Markdown)",
                       description=REPORT_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--db", default=report.DEFAULT_DB, help=f"the gradebook (default: {report.DEFAULT_DB})")
    p.add_argument("--out", default=report.DEFAULT_OUT,
                   help=f"folder for the report (default: {report.DEFAULT_OUT})")
    p.add_argument("--anonymous", action="store_true", help="no student names anywhere in the report "
                   "(pseudonyms keyed by the course secret: stable for the course, not computable "
                   "from the roster)")
    p.add_argument("--secret", default=d["secret"], metavar="FILE",
                   help=f"the course secret that keys the pseudonyms (default: {d['secret']})")
    p.add_argument("--compare", default=None, metavar="DB2",
                   help="another gradebook (another section, another assignment): its mistakes side "
                        "by side with this one's")
    p.add_argument("--assignment", default=None, metavar="NAME",
                   help="the grade column's name in the LMS files (default: 'orientlab' and the "
                        "notebooks graded); use the LMS assignment's exact name to fill it")

    z = sub.add_parser("gradescope", help="build the Gradescope autograder zip",
                       description=GRADESCOPE_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    z.add_argument("--out", default=gradescope.DEFAULT_OUT,
                   help=f"the zip to write (default: {gradescope.DEFAULT_OUT})")
    z.add_argument("--secret", default=d["secret"], metavar="FILE",
                   help=f"course secret to include (default: {d['secret']}; made if missing)")
    z.add_argument("--notebooks", type=notebook_list, default=None, metavar="A,B",
                   help="the notebooks this Gradescope assignment grades (default: all)")
    z.add_argument("--deadline", type=float, default=gradescope.DEADLINE, metavar="SECONDS",
                   help=f"seconds the whole autograder may take, split over the notebooks (default: "
                        f"{gradescope.DEADLINE:g}, under Gradescope's 10-minute limit)")
    add_grade_options(z, KERNEL_LIMITS)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if args.command == "release":
            written = release.main(source=args.source, out=args.out)
            print(f"released {len(written)} notebooks into {args.out}")
        elif args.command == "report":
            # report.main's own defaults stand for what was not given
            given = {k: v for k, v in (("compare", args.compare), ("assignment", args.assignment))
                     if v is not None}
            written = report.main(db=args.db, out=args.out, anonymous=args.anonymous,
                                  secret=args.secret, **given)
            print(f"report: {written[0]} (open it in a browser); also "
                  + ", ".join(Path(w).name for w in written[1:]))
        elif args.command == "gradescope":
            out = gradescope.build(out=args.out, secret=args.secret, notebooks=args.notebooks,
                                   cell_timeout=args.cell_timeout, timeout=args.timeout,
                                   memory=args.memory, deadline=args.deadline)
            print(f"wrote {out}: upload it as the assignment's autograder on Gradescope "
                  "(Configure Autograder > Zip file upload); it holds the course secret")
        else:
            summary = grade.main(submissions=args.submissions,
                                 **{f.name: getattr(args, f.name) for f in fields(GradeOptions)})
            print(f"graded {summary['graded']} notebooks ({summary['skipped']} unchanged, skipped; "
                  f"{summary['problems']} with problems; {summary.get('review', 0)} flagged for "
                  f"review, see the CSV's review column); gradebook {args.db}, CSV {args.csv}")
    except (release.ReleaseError, GradingError, report.ReportError, gradescope.BundleError) as exc:
        print(f"orientlab {args.command}: error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
