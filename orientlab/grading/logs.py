"""What the grader says with ``orientlab grade -v``: the ``orientlab.grading.*`` loggers
(``logging.getLogger(__name__)`` in each module) on standard error, at INFO with ``-v`` and DEBUG
with ``-vv``; without ``-v`` nothing is configured and these loggers say nothing (they log at INFO
and DEBUG only), so the grader's output is what it always was.

At INFO: why a notebook's run stopped (a timeout, a dead kernel), the exit status and the end of
the standard error of a kernel forked by a student's parent that failed (the end of its standard
error for a kernel started on its own), a parent that could not
start or was lost (its notebooks then run in sandboxes of their own), a grading worker that died.
At DEBUG: each notebook graded and how long it took, the bubblewrap command of each sandbox, the
traceback of a notebook the grader could not run.
"""

from __future__ import annotations

import contextlib
import contextvars
import logging
import sys

#: The loggers of the grading modules are below this one.
ROOT = "orientlab.grading"
_where: contextvars.ContextVar[str] = contextvars.ContextVar("orientlab_grading_where", default="")


class _Stderr(logging.StreamHandler):
    """A handler that writes to whatever ``sys.stderr`` is when it writes (as the grader's
    ``print(..., file=sys.stderr)`` does)."""

    @property
    def stream(self):
        return sys.stderr

    @stream.setter
    def stream(self, value):
        pass


class _Where(logging.Filter):
    def filter(self, record):
        record.where = _where.get()
        return True


_handler = _Stderr()
_handler.addFilter(_Where())
_handler.setFormatter(logging.Formatter("orientlab grade: %(where)s%(message)s"))


def configure(verbose: int) -> None:
    """Say INFO (``verbose`` 1) or DEBUG (2 or more) of the grading loggers on standard error;
    with 0, nothing (as without ``-v``).  Called by ``orientlab grade`` and in each worker."""
    logger = logging.getLogger(ROOT)
    if not verbose:
        logger.removeHandler(_handler)
        logger.setLevel(logging.NOTSET)
        return
    logger.setLevel(logging.INFO if verbose == 1 else logging.DEBUG)
    if _handler not in logger.handlers:
        logger.addHandler(_handler)


@contextlib.contextmanager
def grading(student: str, notebook: str):
    """Within it, every line logged names the student (as shown) and the notebook."""
    token = _where.set(f"{student}, {notebook}: ")
    try:
        yield
    finally:
        _where.reset(token)


def forked_kernel_ended(session, parent) -> None:
    """Log how a kernel forked by ``parent`` ended when its session stopped early or the parent
    was lost: its exit status and the end of its standard error (kept in the sandbox by the
    parent: :meth:`orientlab.grading.parent.Parent.death`).  Asks the parent only at INFO."""
    from .exports import printable

    log = logging.getLogger(f"{ROOT}.kernel")
    if not log.isEnabledFor(logging.INFO):
        return
    if session.parent_gone:
        log.info("the student's parent is gone (%s): the notebook runs in a sandbox of its own",
                 printable(str(session.reason), 300))
    elif session.reason:
        log.info("the kernel stopped (%s); it ended with %s", printable(str(session.reason), 300),
                 printable(parent.death(), 1800))


#: Where a kernel not forked by a parent writes its standard error with ``-v`` (in the notebook's
#: scratch folder, beside the kernel's working folder, removed with it).
OWN_KERNEL_STDERR = "kernel-stderr"


def keeps_stderr() -> bool:
    """Whether a kernel's standard error is kept to be logged (``-v``)."""
    return logging.getLogger(f"{ROOT}.kernel").isEnabledFor(logging.INFO)


def own_kernel_ended(session, stderr_path) -> None:
    """Log the end of the standard error of a kernel started on its own (a sandbox of its own,
    no sandbox, ``--run-as``) whose session stopped early, kept at ``stderr_path`` with ``-v``."""
    from .exports import printable
    from .parent import STDERR_TAIL, stderr_words

    log = logging.getLogger(f"{ROOT}.kernel")
    if not session.reason or not log.isEnabledFor(logging.INFO):
        return
    try:
        with open(stderr_path, "rb") as f:
            f.seek(max(0, f.seek(0, 2) - STDERR_TAIL))
            text = f.read(STDERR_TAIL).decode("utf-8", "replace")
    except OSError:
        text = ""
    tail = stderr_words(text)
    log.info("the kernel stopped (%s); %s", printable(str(session.reason), 300),
             printable(f"its standard error: {tail}" if tail else "nothing on its standard error", 1800))
