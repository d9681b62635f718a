"""Reading a student's answer into plain data, under a time limit the answer cannot disable.

This module is self-contained on purpose: besides the student's process (``check``), its
source runs inside a grading kernel next to :mod:`orientlab.checker.coerce` and
:mod:`orientlab.checker.vocabulary`, so it imports nothing from orientlab at run time there.  What
it returns is plain JSON in that vocabulary's words; the judge types it
(:class:`orientlab.checker.reading.Reading`).

Everything that touches the student's object (calling a function answer, reading its result,
walking a sympy answer's tree) runs in a forked child process (:func:`run_isolated`) that the
parent kills at a deadline.  The answer may loop, disable ``signal`` timers, raise
``KeyboardInterrupt``, call ``os._exit`` or exhaust memory: only the child suffers, and the
parent records what happened.  Where ``fork`` does not exist (Windows) the same code runs in
the process itself with a best-effort ``signal`` timer.
"""

from __future__ import annotations

import io
import json
import os
import select
import signal
import sys
import threading
import time
import traceback
import warnings
from contextlib import contextmanager

import numpy as np

if __package__:  # inside orientlab; in a grading kernel the coerce and vocabulary sources come first
    from .coerce import AnswerError, answer_tree, to_nested  # noqa: F401
    from .vocabulary import (
        DIED,
        ERROR,
        FROM_LIST,
        FUNCTION,
        INVALID,
        NOT_ATTEMPTED,
        OK,
        ORIENTLAB_CALLS,
        RECORDS,
        SKIPPED,
        SYMPY,
        TIMEOUT,
        TREE,
        UNFINISHED,
        VALUE,
        WITH_REFERENCE,
    )

#: Seconds one call of a student's function may take.
CALL_TIME_LIMIT = 2.0
#: Seconds per call that all the calls of a function answer may take together: the budget grows
#: with the number of inputs, so an answer in time for check() is in time for grading, which
#: calls it on the hidden inputs too (one rule, the same verdict).
SECONDS_PER_CALL = 0.25
#: Seconds reading one value or sympy answer may take.
ANSWER_TIME_LIMIT = 2.4


def calls_budget(calls: int) -> float:
    """Seconds all ``calls`` calls of one function answer may take together."""
    return SECONDS_PER_CALL * max(1, calls)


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
    except CallTimeout:           # a __str__ that runs past the call's time limit: a timeout
        raise
    except BaseException:  # noqa: BLE001 - a hostile __str__
        text = ""
    frames = traceback.extract_tb(exc.__traceback__)
    where = f" (line {frames[-1].lineno})" if frames else ""
    return f"{name}: {text[:200]}{where}" if text else f"{name}{where}"


# --- the isolated runner ----------------------------------------------------------------

def _child(gen, write_fd):
    """In the forked child: write each value ``gen()`` yields as one JSON line, then exit."""
    code = 0
    me = os.getpid()
    try:
        try:
            os.setpgid(0, 0)           # its own process group: the parent kills what it forks
        except OSError:
            pass
        sys.stdout = sys.stderr = io.StringIO()      # the kernel's streams belong to the parent
        sys.stdin = io.StringIO()
        with os.fdopen(write_fd, "w", buffering=1) as out:
            for value in gen():
                if os.getpid() != me:  # an answer that forked: only the child itself reports
                    os._exit(0)
                out.write(json.dumps(value, allow_nan=True) + "\n")
                out.flush()
    except BaseException:  # noqa: BLE001 - whatever happens, the child must not return
        code = 3
    finally:
        os._exit(code)


def _reap(pid: int, kill: bool, deadline: float):
    """The exit status of the child ``pid`` (killed first if ``kill``, or once ``deadline``
    passes), or None if it could not be waited for."""
    while True:
        if kill:
            for send in (os.killpg, os.kill):
                try:
                    send(pid, signal.SIGKILL)
                except OSError:
                    pass
        try:
            done, status = os.waitpid(pid, 0 if kill else os.WNOHANG)
        except ChildProcessError:
            return None
        if done:
            return status
        kill = time.monotonic() >= deadline
        time.sleep(0.001)


def _drain(fd) -> list:
    """What is left to read in a pipe, without waiting."""
    out = []
    while select.select([fd], [], [], 0)[0]:
        data = os.read(fd, 1 << 16)
        if not data:
            break
        out.append(data)
    return out


def _run_here(gen, seconds):
    """The fallback of :func:`run_isolated`: in this process, with a signal timer."""
    values = []
    try:
        with time_limit(seconds):
            values.extend(gen())
    except CallTimeout:
        return values, "timeout"
    return values, "done"


def run_isolated(gen, seconds: float) -> tuple[list, str]:
    """Run the generator function ``gen`` in a forked child; collect what it yields in time.

    Returns ``(values, end)``: the JSON-able values yielded before the end, and ``end`` one of
    ``"done"``, ``"timeout"`` (killed at the deadline: ``seconds`` of the child's own time, the
    time it waited for a CPU not counted, :func:`run_delay`) or ``"died"`` (the child ended without
    finishing: ``os._exit``, a signal, memory).  Without ``fork`` (or when no process can be
    forked) the generator runs here, under a signal timer.
    """
    if not hasattr(os, "fork"):
        return _run_here(gen, seconds)
    main = threading.current_thread() is threading.main_thread()
    saved = {}
    if main:        # an answer's SIGCHLD = SIG_IGN would reap the child before waitpid; a SIGINT
        for sig, handler in ((signal.SIGCHLD, signal.SIG_DFL), (signal.SIGINT, signal.SIG_IGN)):
            saved[sig] = signal.signal(sig, handler)   # it sends its parent must not stop the check
    try:
        return _fork_and_collect(gen, seconds)
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)


#: At most this many times ``seconds`` is added to a reading's deadline for the time its child
#: waited for a CPU (an answer that forks hogs to slow itself gains no more than that).
MAX_WAIT_FACTOR = 3.0


def run_delay(pid: int) -> float:
    """Seconds the process ``pid`` has spent runnable but waiting for a CPU (Linux's
    ``/proc/<pid>/schedstat``, its second field, in ns); 0.0 where that is not known.  A reading
    gets its time limit of *its own* time: wall-clock minus this wait, so a machine busy grading
    other notebooks does not turn a correct answer into "did not finish"."""
    try:
        with open(f"/proc/{pid}/schedstat", "rb") as f:
            return int(f.read().split()[1]) / 1e9
    except (OSError, ValueError, IndexError):
        return 0.0


def _fork_and_collect(gen, seconds):
    read_fd, write_fd = os.pipe()
    try:
        pid = os.fork()
    except OSError:                     # no process to be had (a process limit): run it here
        os.close(read_fd)
        os.close(write_fd)
        return _run_here(gen, seconds)
    if pid == 0:                                      # pragma: no cover - the child
        os.close(read_fd)
        _child(gen, write_fd)
    os.close(write_fd)
    deadline = time.monotonic() + seconds
    most = MAX_WAIT_FACTOR * seconds
    chunks, end, status = [], None, None
    try:
        while True:
            left = deadline + min(run_delay(pid), most) - time.monotonic()
            if left <= 0:
                end = "timeout"
                break
            ready, _, _ = select.select([read_fd], [], [], min(left, 0.05))
            if not ready:
                # the child may have ended while a process it forked holds the pipe open
                try:
                    done, st = os.waitpid(pid, os.WNOHANG)
                except ChildProcessError:
                    done, st = pid, None
                if done:
                    status = st
                    chunks.extend(_drain(read_fd))
                    break
                continue
            data = os.read(read_fd, 1 << 16)
            if not data:
                break
            chunks.append(data)
            if sum(map(len, chunks)) > 16_000_000:
                end = "died"
                break
    finally:
        os.close(read_fd)
        if status is None:
            status = _reap(pid, kill=end is not None, deadline=deadline)
        try:
            os.killpg(pid, signal.SIGKILL)          # whatever the answer forked and left behind
        except OSError:
            pass
    if end is None and status is None:
        end = "died"                      # the child could not be waited for
    if end is None:
        end = "done" if os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0 else "died"
    values = []
    for line in b"".join(chunks).decode("utf-8", "replace").split("\n"):
        if not line:
            continue
        try:
            values.append(json.loads(line))
        except ValueError:
            end = "died"           # a line cut short by the kill
            break
    return values, end


# --- calling function answers -------------------------------------------------------------

def _call_records(func, probe_args, seconds):
    """Yield one record per probe (see :func:`run_probes`).

    Everything of the answer's that runs for one call is under that call's time limit: the call
    itself, the ``__str__`` of what it raised and the reading of what it returned."""
    for args in probe_args:
        fresh = tuple(np.array(a, dtype=float) if isinstance(a, (np.ndarray, list)) else a
                      for a in args)
        try:
            with time_limit(seconds), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                record = _one_record(func, fresh)
        except CallTimeout as exc:
            yield {TIMEOUT: str(exc)}
            return
        yield record


def _one_record(func, args) -> dict:
    """The record of one call (run under the call's time limit: a CallTimeout passes through)."""
    try:
        value = func(*args)
    except CallTimeout:
        raise
    except RecursionError:
        return _raised("RecursionError: maximum recursion depth exceeded")
    except BaseException as exc:  # noqa: BLE001 - a student's function may raise anything
        return _raised(exception_text(exc))
    if value is Ellipsis:
        return {NOT_ATTEMPTED: True}
    try:
        return {OK: to_nested(value)}
    except CallTimeout:
        raise
    except AnswerError as exc:
        return {INVALID: str(exc)[:300]}
    except BaseException as exc:  # noqa: BLE001 - reading a hostile object
        return {INVALID: f"could not read the result ({type(exc).__name__})"}


def _raised(text: str) -> dict:
    """The record of a call that raised (``text``: :func:`exception_text`): UNFINISHED when what
    it raised is about a ``...`` it used (``'ellipsis'``: an answer it calls returns ``...``),
    else ERROR.  Classified here, once, from the exception's message: the judge reads the
    outcome."""
    unfinished = "'ellipsis'" in text or "ellipsis" in text.split(":")[-1]
    return {UNFINISHED if unfinished else ERROR: text}


#: Modules of orientlab's implementation: an answer that calls into them (other than through
#: HELPERS) hands in orientlab's work as its own, which the grader flags for review.
IMPLEMENTATION = ("orientlab.so3", "orientlab.euler", "orientlab.axis_angle", "orientlab.quaternion",
                  "orientlab.symbolic", "orientlab._kernels", "orientlab._arrays")
#: orientlab functions an answer may use: tools, not answers of an exercise.
HELPERS = frozenset({"hat", "vee", "is_rotation_matrix", "angle_between", "random_rotations",
                     "quat_conjugate", "quat_norm", "quat_normalize"})


def _profiler(found: set):
    """A sys.setprofile function adding to ``found`` each orientlab implementation function
    entered from outside orientlab's implementation."""
    def profile(frame, event, arg):
        if event != "call":
            return
        module = frame.f_globals.get("__name__", "")
        if module in IMPLEMENTATION and frame.f_code.co_name not in HELPERS:
            back = frame.f_back
            if back is None or back.f_globals.get("__name__", "") not in IMPLEMENTATION:
                found.add(f"{module}.{frame.f_code.co_name}")
    return profile


def _watched_records(func, probe_args, seconds):
    """_call_records, then ``{ORIENTLAB_CALLS: [...]}``: what of orientlab's implementation the
    answer called (recorded with sys.setprofile, in the reading child)."""
    found: set = set()
    sys.setprofile(_profiler(found))
    try:
        yield from _call_records(func, probe_args, seconds)
    finally:
        sys.setprofile(None)
    yield {ORIENTLAB_CALLS: sorted(found)}


def run_probes(func, probe_args, seconds=CALL_TIME_LIMIT, total=None, calls=None) -> list:
    """Call ``func`` on each argument tuple in an isolated child; one plain-data record per call.

    Records, each ``{outcome: value or text}`` (the call outcomes of
    :mod:`orientlab.checker.vocabulary`): ``{OK: nested floats}``, ``{NOT_ATTEMPTED: True}`` (the
    function returned ``...``), ``{ERROR: "ExcType: message"}`` (or UNFINISHED), ``{INVALID:
    message}`` (the result could not be read as numbers).  Arguments are fresh float arrays, so
    a function that modifies its inputs changes nothing else.  After a TIMEOUT (one call past
    ``seconds``, or all calls past ``total``, by default :func:`calls_budget`) the remaining
    calls are SKIPPED; a child that DIED is reported on the call it died in.  ``calls``, a list,
    receives the orientlab implementation functions the answer called.
    """
    probe_args = list(probe_args)
    total = calls_budget(len(probe_args)) if total is None else total
    values, end = run_isolated(lambda: _watched_records(func, probe_args, seconds),
                               max(float(total), float(seconds)) + 0.3)
    values = [r for r in values if type(r) is dict]
    if calls is not None:
        calls.extend(str(c)[:80] for r in values if type(r.get(ORIENTLAB_CALLS)) is list
                     for c in r[ORIENTLAB_CALLS][:20])
    records = [r for r in values if ORIENTLAB_CALLS not in r][:len(probe_args)]
    if len(records) < len(probe_args):
        if not (records and TIMEOUT in records[-1]):
            records.append({TIMEOUT: f"all calls together took longer than {total:g} s"}
                           if end == "timeout" else
                           {DIED: "your function ended the process (os._exit, a signal or running "
                                  "out of memory)"})
        while len(records) < len(probe_args):
            records.append({SKIPPED: "skipped after a timeout"})
    return records


def _with_references(func, depends) -> bool:
    """In this (child) process, point the names ``func`` calls (``depends``: name -> [module,
    attribute]) at the reference implementations; False if ``func`` has no such globals."""
    import importlib

    names = getattr(func, "__globals__", None)
    if type(names) is not dict or not all(name in names for name in depends):
        return False
    for name, (module, attribute) in depends.items():
        names[name] = getattr(importlib.import_module(module), attribute)
    return True


def _records_with_references(func, probe_args, seconds, total, depends) -> list | None:
    """The records of ``func`` with the functions it depends on replaced by the references, or
    None (no such globals, or it did not finish)."""
    def gen():
        if _with_references(func, depends):
            yield from _call_records(func, probe_args, seconds)
    records, end = run_isolated(gen, max(float(total), float(seconds)) + 0.3)
    return records if end == "done" and len(records) == len(probe_args) else None


def _tree_reading(value):
    """A sympy answer's reading (in the reading child)."""
    tree = answer_tree(value)
    yield {NOT_ATTEMPTED: True} if tree == "not-attempted" else \
        {TREE: tree, FROM_LIST: type(value) in (list, tuple)}


def _numbers_reading(value):
    """A value answer's reading: one call record, its numbers (in the reading child)."""
    yield {RECORDS: [{OK: to_nested(value)}]}


def _read_guarded(reader, value):
    try:
        yield from reader(value)
    except AnswerError as exc:
        yield {INVALID: str(exc)[:300]}
    except BaseException as exc:  # noqa: BLE001 - a hostile object
        yield {INVALID: f"could not read the answer ({type(exc).__name__})"}


def _read_once(reader, value, total):
    """The reading of an answer that is not called (``reader``: how), in a child under ``total``
    seconds (default :data:`ANSWER_TIME_LIMIT`)."""
    total = ANSWER_TIME_LIMIT if total is None else total
    got, end = run_isolated(lambda: _read_guarded(reader, value), total)
    if got and type(got[0]) is dict:
        return got[0]
    if end == "timeout":
        return {INVALID: f"reading the answer took longer than {total:g} s"}
    return {INVALID: "reading the answer ended the process"}


def _read_calls(func, probe_args, seconds, total, depends):
    """The reading of a function answer: a call record per input (see :func:`read_answer`)."""
    try:
        is_callable = callable(func)
    except BaseException:  # noqa: BLE001
        is_callable = False
    if not is_callable:
        try:
            name = type(func).__name__
        except BaseException:  # noqa: BLE001
            name = "object"
        return {INVALID: f"a {str(name)[:40]} cannot be called"}
    calls: list = []
    reading = {RECORDS: run_probes(func, probe_args, seconds, total, calls)}
    if calls:
        reading[ORIENTLAB_CALLS] = calls
    if depends:
        budget = calls_budget(len(probe_args)) if total is None else total
        fixed = _records_with_references(func, list(probe_args), seconds, budget, depends)
        if fixed is not None:
            reading[WITH_REFERENCE] = fixed
    return reading


def _read_tree(value, probe_args, seconds, total, depends):
    """The reading of a sympy answer: its tree (see :func:`read_answer`)."""
    return _read_once(_tree_reading, value, total)


def _read_numbers(value, probe_args, seconds, total, depends):
    """The reading of a value answer: one call record of its numbers (see :func:`read_answer`)."""
    return _read_once(_numbers_reading, value, total)


#: How an answer of each kind is read, by the kind's name: the reading runs where the checker's
#: answer kinds (:mod:`orientlab.checker.answers`) may not be, in a grading kernel.
READERS = {FUNCTION: _read_calls, SYMPY: _read_tree, VALUE: _read_numbers}


def read_answer(value, kind: str, probe_args, seconds=CALL_TIME_LIMIT, total=None, depends=None) -> dict:
    """One answer as plain data, a reading (:mod:`orientlab.checker.vocabulary`): the same in
    ``check()`` and in the grader's kernel.

    ``{NOT_ATTEMPTED: True}``, ``{INVALID: why}``, ``{TREE: ..., FROM_LIST: bool}`` for a
    sympy answer, or ``{RECORDS: [...]}`` for a value or a function answer (``kind``, one of
    :data:`READERS`).  ``total``: the seconds for all calls (default :func:`calls_budget`) or for
    reading a value (default :data:`ANSWER_TIME_LIMIT`).  ``depends`` (name -> [module,
    attribute]): the other answers a function answer calls; its records with them replaced by the
    references are added as WITH_REFERENCE, so a mistake is blamed on the function at fault.
    """
    if value is Ellipsis:
        return {NOT_ATTEMPTED: True}
    return READERS[kind](value, probe_args, seconds, total, depends)
