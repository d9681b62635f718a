"""Run one submitted notebook in a fresh, limited kernel and pull its answers out as data.

The trust boundary (README, "Grading: the threat model"): the student's code runs only in
its kernel, started for this one notebook in a scratch copy of the student's folder, with a
per-cell timeout, a per-notebook timeout and a memory limit set on the kernel process.
Stored outputs are discarded before execution and outputs printed while running are
dropped.  After the student's cells, one extraction cell asks the kernel for each answer
*as JSON* — a sympy expression as a tree of allowlisted node types, a function as its
outputs on the inputs the grader sends — and this process parses that JSON and nothing
else: no pickle, no eval, no sympify of the kernel's strings.
"""

from __future__ import annotations

import inspect
import json
import os
import secrets
import shutil
import subprocess
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import nbformat
import numpy as np
from nbclient import NotebookClient
from nbclient.exceptions import CellTimeoutError, DeadKernelError

from ..checker import coerce as _coerce
from ..checker.exercises import REGISTRY, Exercise

#: Largest JSON payload accepted from a kernel (bytes).
MAX_PAYLOAD = 8_000_000
#: Output kept from the extraction cell; student cells keep none.
_MAX_KEPT_OUTPUT = MAX_PAYLOAD + 1_000_000

# Code run inside the kernel.  It is self-contained (the coerce module's source and a
# runner), so a student who patched orientlab in the kernel changes only their own data.
_RUNNER = r'''
def _orientlab_extract(user_ns, spec, nonce, seconds):
    import builtins, json, signal, threading, warnings
    import numpy as np

    class _Timeout(BaseException):
        pass

    def _call(func, args):
        def on_alarm(signum, frame):
            raise _Timeout()
        main = threading.current_thread() is threading.main_thread()
        if main:
            previous = signal.signal(signal.SIGALRM, on_alarm)
            signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return func(*args)
        finally:
            if main:
                signal.setitimer(signal.ITIMER_REAL, 0)
                signal.signal(signal.SIGALRM, previous)

    out = {}
    for item in spec:
        name, kind = item["variable"], item["kind"]
        if name not in user_ns:
            out[item["id"]] = {"missing": True}
            continue
        value = user_ns[name]
        try:
            if value is Ellipsis:
                out[item["id"]] = {"not_attempted": True}
            elif kind == "sympy":
                out[item["id"]] = {"tree": answer_tree(value)}
            elif kind == "value":
                out[item["id"]] = {"records": [{"ok": to_nested(value)}]}
            elif not callable(value):
                out[item["id"]] = {"invalid": "not a function: a " + type(value).__name__}
            else:
                records = []
                for args in item["probes"]:
                    if records and "timeout" in records[-1].get("error", ""):
                        records.append({"error": "skipped after a timeout"})
                        continue
                    args = [np.array(a, dtype=float) if isinstance(a, list) else a for a in args]
                    try:
                        result = _call(value, args)
                    except _Timeout:
                        records.append({"error": "timeout: took longer than %g s" % seconds})
                        continue
                    except BaseException as exc:
                        if isinstance(exc, KeyboardInterrupt):
                            raise
                        records.append({"error": type(exc).__name__ + ": " + str(exc)[:200]})
                        continue
                    if result is Ellipsis:
                        records.append({"not_attempted": True})
                        continue
                    try:
                        records.append({"ok": to_nested(result)})
                    except BaseException as exc:
                        records.append({"invalid": str(exc)[:200]})
                out[item["id"]] = {"records": records}
        except AnswerError as exc:
            out[item["id"]] = {"invalid": str(exc)[:300]}
        except BaseException as exc:
            if isinstance(exc, KeyboardInterrupt):
                raise
            out[item["id"]] = {"invalid": "could not read the answer (" + type(exc).__name__ + ")"}
    text = json.dumps(out, allow_nan=True)
    builtins.print(nonce + text + nonce)


def answer_tree(answer):
    if isinstance(answer, (list, tuple)) and len(answer) == 3:
        import sympy as sp
        try:
            return to_tree(sp.Matrix([[from_tree(to_tree(x)) for x in row] for row in answer]))
        except (AnswerError, TypeError, ValueError):
            pass
    return to_tree(answer)
'''


def kernel_source() -> str:
    """The self-contained source executed in the kernel to extract answers."""
    return inspect.getsource(_coerce) + "\n" + _RUNNER


def _probe_json(a):
    if isinstance(a, np.ndarray):
        return a.tolist()
    return float(a) if isinstance(a, (int, float, np.floating)) else a


def extraction_spec(exercises: list[Exercise]) -> list[dict]:
    """What the extraction cell asks for: variables, kinds and (for functions) the inputs."""
    spec = []
    for ex in exercises:
        item = {"id": ex.id, "variable": ex.variable, "kind": ex.kind}
        if ex.kind == "function":
            item["probes"] = [[_probe_json(a) for a in p.args] for p in ex.probes()]
        spec.append(item)
    return spec


def extraction_code(spec: list[dict], nonce: str, seconds: float) -> str:
    return (
        "__import__('builtins').exec(" + repr(kernel_source()) + ", "
        "_orientlab_ns := {'__name__': '_orientlab_extract'})\n"
        "_orientlab_ns['_orientlab_extract'](globals(), __import__('json').loads("
        + repr(json.dumps(spec)) + f"), {nonce!r}, {float(seconds)!r})\n"
        "del _orientlab_ns"
    )


class _QuietClient(NotebookClient):
    """A NotebookClient that keeps no output of student cells (printing megabytes is harmless)."""

    keep_output = False
    _kept = 0

    def output(self, outs, msg, display_id, cell_index):
        if not self.keep_output:
            return None
        content = msg.get("content", {})
        size = len(content.get("text", "")) + len(json.dumps(content.get("data", {})))
        if self._kept + size > _MAX_KEPT_OUTPUT:
            return None
        self._kept += size
        return super().output(outs, msg, display_id, cell_index)


@dataclass
class RunReport:
    """What running one notebook produced: the extracted payload and what went wrong."""

    payload: dict | None = None
    reasons: list[str] = field(default_factory=list)
    seconds: float = 0.0


def _limits(memory_mb: int):
    def apply():
        import resource

        if memory_mb:
            limit = int(memory_mb) * 1024 * 1024
            resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    return apply


def _kernel_env() -> dict:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("ORIENTLAB_", "JPY_"))}
    env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1",
               MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    return env


def _run_cells(nb, cells: list[int], workdir: Path, spec, *, cell_timeout, deadline,
               memory_mb, call_seconds) -> tuple[dict | None, int | None, str | None]:
    """Execute ``cells`` of ``nb`` then the extraction cell in one fresh kernel.

    Returns (payload or None, index of the cell that failed fatally or None, reason).
    """
    client = _QuietClient(nb, timeout=cell_timeout, kernel_name="python3", allow_errors=True,
                          interrupt_on_timeout=False, startup_timeout=60,
                          resources={"metadata": {"path": str(workdir)}})
    nonce = "@@" + secrets.token_hex(16) + "@@"
    try:
        with client.setup_kernel(cwd=str(workdir), env=_kernel_env(), preexec_fn=_limits(memory_mb),
                                 stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL):
            for index in cells:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None, index, "notebook timeout"
                client.timeout = max(1, int(min(cell_timeout, remaining)))
                try:
                    client.execute_cell(nb.cells[index], index)
                except CellTimeoutError:
                    limit = "notebook timeout" if remaining < cell_timeout else "cell timeout"
                    return None, index, f"{limit} in cell {index}"
                except DeadKernelError:
                    return None, index, f"kernel died in cell {index}"
                nb.cells[index].outputs = []
            extract = nbformat.v4.new_code_cell(extraction_code(spec, nonce, call_seconds))
            nb.cells.append(extract)
            client.keep_output = True
            remaining = deadline - time.monotonic()
            client.timeout = max(5, int(min(max(cell_timeout, 5 * call_seconds * 10), remaining + 30)))
            try:
                client.execute_cell(extract, len(nb.cells) - 1)
            except CellTimeoutError:
                return None, None, "timeout while reading the answers"
            except DeadKernelError:
                return None, None, "kernel died while reading the answers"
            finally:
                nb.cells.pop()
    except DeadKernelError:
        return None, None, "kernel died"
    except RuntimeError as exc:  # kernel failed to start (e.g. memory limit too small)
        return None, None, f"kernel could not start ({exc})"
    return _parse(extract.outputs, nonce)


def _parse(outputs, nonce):
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream"
                   and o.get("name") == "stdout")
    parts = text.split(nonce)
    if len(parts) != 3:
        return None, None, "the answers could not be read back from the kernel"
    body = parts[1]
    if len(body) > MAX_PAYLOAD:
        return None, None, "the answers are too large to read back"
    try:
        payload = json.loads(body)
    except ValueError:
        return None, None, "the kernel sent back malformed answers"
    if type(payload) is not dict:
        return None, None, "the kernel sent back malformed answers"
    return payload, None, None


def run_notebook(path: Path, exercises: list[Exercise], *, cell_timeout: float, timeout: float,
                 memory_mb: int, call_seconds: float = 2.0) -> RunReport:
    """Execute a submitted notebook in a scratch copy of its folder and extract the answers.

    When the kernel dies, a cell times out or the notebook runs out of time, the notebook is
    run again in a fresh kernel up to the cell before the failure, so the answers given
    before it still count; the reasons are reported.
    """
    start = time.monotonic()
    report = RunReport()
    nb = nbformat.read(path, as_version=4)
    code_cells = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    for c in nb.cells:
        if c.cell_type == "code":
            c.outputs, c.execution_count = [], None
    spec = extraction_spec(exercises)
    scratch = Path(tempfile.mkdtemp(prefix="orientlab-grade-"))
    try:
        cells = code_cells
        for attempt in range(3):
            workdir = scratch / f"run{attempt}" / "work"
            workdir.parent.mkdir(parents=True)
            shutil.copytree(path.parent, workdir, symlinks=True,
                            ignore=shutil.ignore_patterns(".ipynb_checkpoints"))
            deadline = time.monotonic() + timeout
            payload, failed_at, reason = _run_cells(
                nb, cells, workdir, spec, cell_timeout=cell_timeout, deadline=deadline,
                memory_mb=memory_mb, call_seconds=call_seconds)
            if reason:
                report.reasons.append(reason)
            if payload is not None:
                report.payload = payload
                break
            # keep the answers given before the failure: replay only the cells before it
            stop = failed_at if failed_at is not None else (cells[-1] if cells else None)
            if stop is None:
                break
            before = [i for i in cells if i < stop]
            if attempt >= 1 and before:
                before = before[:-1]    # the kernel died after the failing cell: back off one more
            cells = before
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    report.seconds = time.monotonic() - start
    return report


def notebook_exercises(notebook: str) -> list[Exercise]:
    """The registered exercises of one notebook (by its stem)."""
    return [ex for ex in REGISTRY.values() if ex.notebook == notebook]
