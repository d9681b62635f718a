"""The options of ``orientlab grade``, spelled once.

:class:`GradeOptions` holds every option with its default and its help (:func:`option`); the
command line (:func:`orientlab.grading.cli.add_grade_options`: its flags, defaults and help) and the
library's defaults (:func:`orientlab.grading.grade.main`) are read from it, and
:meth:`GradeOptions.check` is the one place that says what a bad value is.  A worker gets only
:class:`RunOptions`: what it needs to run and judge one notebook.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, fields, replace

from .secret import DEFAULT_SECRET


class GradingError(RuntimeError):
    """The grader itself cannot run (bad arguments, unwritable outputs)."""


@dataclass(frozen=True)
class RunOptions:
    """What one worker needs for one notebook (``secret``: the key, not its file)."""

    cell_timeout: float
    timeout: float
    memory: int
    sandbox: bool
    secret: bytes | None = None
    run_as: int | None = None
    #: 0, or 1 and 2 for ``-v`` and ``-vv`` (:mod:`orientlab.grading.logs`)
    verbose: int = 0


def notebook_list(text: str) -> list[str]:
    """Notebook names from the command line: comma-separated, ``.ipynb`` optional."""
    return [n.strip().removesuffix(".ipynb") for n in text.split(",") if n.strip()]


def option(default, help: str, *, flag: str | tuple | None = None, metavar: str | None = None,
           parse=None, count: bool = False):
    """A :class:`GradeOptions` field and its command-line option, described once.

    ``help`` is the option's help text (``{default}`` in it stands for the default); ``flag`` the
    option (by default ``--`` and the field's name with dashes; a boolean that is on by default is
    turned off by ``--no-`` and its name); ``parse`` turns the text given into the value (by
    default the default's type; needed when the default is None); ``flag`` may be several
    (``("-v", "--verbose")``); ``count``: each time the flag is given adds one."""
    return field(default=default, metadata={"help": help, "flag": flag, "metavar": metavar,
                                            "parse": parse, "count": count})


def help_text(f) -> str:
    """The help of the command-line option of the GradeOptions field ``f``."""
    return f.metadata["help"].format(default=f.default)


@dataclass(frozen=True)
class GradeOptions:
    db: str = option("gradebook.sqlite", "SQLite gradebook (default: {default})")
    csv: str = option("grades.csv", "CSV export (default: {default})")
    # None (only from Python): no feedback files
    feedback: str | None = option("feedback", "folder for per-student feedback (default: {default})")
    gradescope: str | None = option(None, "also write Gradescope's results.json here",
                                    metavar="RESULTS_JSON", parse=str)
    jobs: int = option(1, "parallel workers (default: {default})")
    cell_timeout: float = option(60.0, "seconds per cell (default: {default:g})", metavar="S")
    # all the notebook's re-runs together
    timeout: float = option(600.0, "seconds per notebook (default: {default:g})", metavar="S")
    # all the kernel's processes, sandboxed with the pre-imported parent it forks from
    memory: int = option(2048, "memory limit of each kernel in MB, sandboxed with the parent it is "
                         "forked from (default: {default}; 0 = none)", metavar="MB")
    force: bool = option(False, "re-grade submissions whose hash is unchanged")
    secret: str = option(DEFAULT_SECRET, "course secret, the seed of the hidden grading inputs; made if "
                         "missing (default: {default}; keep it, never publish it)", metavar="FILE")
    sandbox: bool = option(True, "run the kernels without bubblewrap (they then run as you, with your "
                           "files and the network: only for trusted notebooks)")
    only: tuple | None = option(None, "grade only these notebooks (comma-separated names, e.g. "
                                "02-principal-rotations; default: every notebook with exercises)",
                                flag="--notebooks", metavar="A,B", parse=notebook_list)
    run_as: int | None = option(None, "with --no-sandbox, as root: run every kernel as this unprivileged "
                                "uid (e.g. 65534), killing all its processes after each notebook; needs "
                                "--jobs 1 and a uid nothing else on the machine uses", metavar="UID",
                                parse=int)
    verbose: int = option(0, "say what the grader does on standard error, and the exit status and the "
                          "end of the standard error of a kernel that failed; -vv says more",
                          flag=("-v", "--verbose"), count=True)

    def but(self, **options) -> GradeOptions:
        """These options with some changed by keyword; GradingError for a name that is not one."""
        names = {f.name for f in fields(self)}
        unknown = sorted(set(options) - names)
        if unknown:
            raise GradingError(f"unknown option {', '.join(unknown)}; the options are "
                               f"{', '.join(sorted(names))}")
        if options.get("only") is not None:
            options["only"] = tuple(options["only"])
        return replace(self, **options)

    def check(self, known_notebooks: list[str]) -> None:
        """Raise GradingError saying what is wrong with a value and what is expected."""
        if int(self.jobs) < 1:
            raise GradingError(f"--jobs must be at least 1, got {self.jobs}")
        if self.cell_timeout <= 0 or self.timeout <= 0:
            raise GradingError("--cell-timeout and --timeout must be positive (seconds)")
        if self.memory and int(self.memory) < 256:
            raise GradingError(f"--memory {self.memory} MB is too small to start a kernel (at least 256)")
        if self.run_as is not None and (self.sandbox or int(self.jobs) != 1 or int(self.run_as) <= 0):
            raise GradingError("--run-as UID needs --no-sandbox, --jobs 1 and an unprivileged uid "
                               f"(e.g. 65534), got uid {self.run_as}, jobs {self.jobs}")
        unknown = [nb for nb in (self.only or ()) if nb not in known_notebooks]
        if unknown:
            raise GradingError(f"unknown notebook {', '.join(map(str, unknown))}; the notebooks with "
                               f"exercises are {', '.join(known_notebooks)}")

    def run(self, key: bytes | None) -> RunOptions:
        return RunOptions(float(self.cell_timeout), float(self.timeout), int(self.memory or 0),
                          bool(self.sandbox), key, self.run_as, int(self.verbose or 0))


#: The defaults as a dict (the command line reads its defaults from here).
DEFAULTS = asdict(GradeOptions())
