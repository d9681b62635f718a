"""The options of ``orientlab grade``, spelled once.

:class:`GradeOptions` holds every option with its default; the command line's defaults, the
library's (:func:`orientlab.grading.grade.main`) and the help text's are read from it, and
:meth:`GradeOptions.check` is the one place that says what a bad value is.  A worker gets only
:class:`RunOptions`: what it needs to run and judge one notebook.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace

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


@dataclass(frozen=True)
class GradeOptions:
    db: str = "gradebook.sqlite"           # the SQLite gradebook
    csv: str = "grades.csv"                # the CSV export
    feedback: str | None = "feedback"      # folder of per-student Markdown feedback (None: none)
    gradescope: str | None = None          # Gradescope's results.json (None: none)
    jobs: int = 1                          # parallel workers
    cell_timeout: float = 60.0             # seconds per cell
    timeout: float = 600.0                 # seconds per notebook, all its re-runs together
    memory: int = 2048                     # MB per kernel, all its processes (sandboxed: with the
                                           # pre-imported parent it forks from; 0: no limit)
    force: bool = False                    # re-grade unchanged submissions
    secret: str = DEFAULT_SECRET           # the course secret's file (made if missing)
    sandbox: bool = True                   # every kernel in bubblewrap
    only: tuple | None = None              # grade only these notebooks (None: all)
    run_as: int | None = None              # no sandbox: run kernels as this uid (Gradescope, as root)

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
                          bool(self.sandbox), key, self.run_as)


#: The defaults as a dict (the command line reads its defaults from here).
DEFAULTS = asdict(GradeOptions())
