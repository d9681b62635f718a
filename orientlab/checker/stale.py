"""Answers whose defining cell failed, so that a check never judges an older value as the answer.

A student edits the cell that defines ``R_x`` into a SyntaxError and runs it: the cell shows the
error, but ``R_x`` still holds the value of the last run that worked.  :func:`watch` registers
IPython hooks that notice it (the cell defines the variable, raised, and left the variable's
object as it was); :func:`failed` then tells ``check()`` which cell raised what.  The grader
uses :func:`defines` to name the cell whose error left an answer undefined.
"""

from __future__ import annotations

import re

_failed: dict[str, str] = {}
_MISSING = object()


def defines(source: str, variable: str) -> bool:
    """Whether a cell assigns ``variable`` (``R_x = ...``) or defines it (``def rodrigues(``) at
    the start of a line."""
    v = re.escape(variable)
    pattern = rf"^[ \t]*(?:def[ \t]+{v}[ \t]*\(|{v}[ \t]*(?::[^=\n]*)?=(?!=))"
    return re.search(pattern, source, re.M) is not None


def error_text(exc: BaseException) -> str:
    """``"SyntaxError: invalid syntax (line 2)"``, short and without a traceback."""
    try:
        text = str(exc.msg if isinstance(exc, SyntaxError) and exc.msg else exc)
    except Exception:  # noqa: BLE001 - a hostile __str__
        text = ""
    line = f" (line {exc.lineno})" if isinstance(exc, SyntaxError) and exc.lineno else ""
    return f"{type(exc).__name__}: {text[:150]}{line}" if text else type(exc).__name__


def failed(variable: str) -> str | None:
    """Why ``variable`` holds an older value (``"cell [12] raised SyntaxError: ..."``), or None."""
    return _failed.get(variable)


def watch(shell, variables) -> None:
    """Register the pre/post-run hooks on an IPython ``shell`` for the answer ``variables``."""
    before: dict[str, int] = {}

    def pre_run_cell(info):
        before.clear()
        source = getattr(info, "raw_cell", "") or ""
        for v in variables:
            if defines(source, v):
                before[v] = id(shell.user_ns.get(v, _MISSING))

    def post_run_cell(result):
        err = result.error_before_exec or result.error_in_exec
        for v, old in before.items():
            if err is not None and id(shell.user_ns.get(v, _MISSING)) == old:
                count = result.execution_count
                where = f"cell [{count}]" if count else "its cell"
                _failed[v] = f"{where} raised {error_text(err)}"
            else:
                _failed.pop(v, None)

    shell.events.register("pre_run_cell", pre_run_cell)
    shell.events.register("post_run_cell", post_run_cell)
