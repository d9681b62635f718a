"""Calling a student's function on test inputs, with a time limit, returning plain data.

This module is self-contained on purpose: besides the student's process (``check``), its
source runs inside a grading kernel next to :mod:`orientlab.checker.coerce`, so it imports
nothing from orientlab at run time there.
"""

from __future__ import annotations

import signal
import threading
import traceback
import warnings
from contextlib import contextmanager

import numpy as np

if __package__:  # inside orientlab; in a grading kernel the coerce source is loaded first
    from .coerce import AnswerError, answer_tree, to_nested  # noqa: F401

#: Seconds one call of a student's function may take.
CALL_TIME_LIMIT = 2.0


class CallTimeout(BaseException):
    """A student's function ran past its time limit (a BaseException: ``except Exception`` misses it)."""


@contextmanager
def time_limit(seconds):
    """Raise CallTimeout in the block after ``seconds`` (main thread, POSIX); else no limit."""
    usable = hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()
    if not usable or seconds is None:
        yield
        return

    def on_alarm(signum, frame):
        raise CallTimeout(f"took longer than {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def exception_text(exc: BaseException) -> str:
    """``"ExcType: message (line N)"`` without a traceback."""
    name = type(exc).__name__
    try:
        text = str(exc)
    except Exception:  # noqa: BLE001 - a hostile __str__
        text = ""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (line {frames[-1].lineno})" if frames else ""
    return f"{name}: {text[:200]}{where}" if text else f"{name}{where}"


def run_probes(func, probe_args, seconds=CALL_TIME_LIMIT) -> list:
    """Call ``func`` on each argument tuple; return plain data, one record per call.

    Records: ``{"ok": nested floats}``, ``{"not_attempted": True}`` (the function
    returned ``...``), ``{"error": "ExcType: message"}`` or ``{"invalid": message}``
    (the result could not be read as numbers).  Arguments are fresh float arrays, so a
    function that modifies its inputs changes nothing else.  After one timeout the
    remaining calls are skipped.
    """
    out = []
    for args in probe_args:
        if out and str(out[-1].get("error", "")).startswith(("timeout", "skipped")):
            out.append({"error": "skipped after a timeout"})
            continue
        fresh = tuple(np.array(a, dtype=float) if isinstance(a, (np.ndarray, list)) else a
                      for a in args)
        try:
            with time_limit(seconds), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                value = func(*fresh)
        except CallTimeout as exc:
            out.append({"error": f"timeout: {exc}"})
            continue
        except RecursionError:
            out.append({"error": "RecursionError: maximum recursion depth exceeded"})
            continue
        except KeyboardInterrupt:
            raise
        except BaseException as exc:  # noqa: BLE001 - a student's function may raise anything
            out.append({"error": exception_text(exc)})
            continue
        if value is Ellipsis:
            out.append({"not_attempted": True})
            continue
        try:
            out.append({"ok": to_nested(value)})
        except AnswerError as exc:
            out.append({"invalid": str(exc)})
        except Exception as exc:  # noqa: BLE001 - reading a hostile object
            out.append({"invalid": f"could not read the result ({type(exc).__name__})"})
    return out


def read_answer(value, kind: str, probe_args, seconds=CALL_TIME_LIMIT) -> dict:
    """One answer as plain data: what the grader's kernel sends back for an exercise."""
    if value is Ellipsis:
        return {"not_attempted": True}
    try:
        if kind == "sympy":
            return {"tree": answer_tree(value)}
        if kind == "value":
            return {"records": [{"ok": to_nested(value)}]}
        if not callable(value):
            return {"invalid": f"not a function: a {type(value).__name__}"}
        return {"records": run_probes(value, probe_args, seconds)}
    except AnswerError as exc:
        return {"invalid": str(exc)[:300]}
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001
        return {"invalid": f"could not read the answer ({type(exc).__name__})"}
