"""Run one submitted notebook in a fresh, limited kernel and pull its answers out as data.

The trust boundary (docs/threat-model.md): the student's code runs only in
its kernel, started for this one notebook in a scratch copy of the student's folder, with a
per-cell timeout, a per-notebook timeout and a memory limit set on the kernel process.
Stored outputs are discarded before execution and outputs printed while running are
dropped.  After the student's cells, one extraction cell asks the kernel for each answer
*as JSON* — a sympy expression as a tree of allowlisted node types, a function as its
outputs on the inputs the grader sends — and this process parses that JSON and nothing
else: no pickle, no eval, no sympify of the kernel's strings.
"""

from __future__ import annotations

import ast
import asyncio
import functools
import inspect
import io
import json
import logging
import os
import secrets
import signal
import subprocess
import sys
import tempfile
import time
import tokenize
from dataclasses import dataclass, field
from pathlib import Path
from queue import Empty

import nbformat
import numpy as np
from jupyter_client.asynchronous import AsyncKernelClient
from jupyter_client.kernelspec import KernelSpec, KernelSpecManager
from jupyter_client.manager import AsyncKernelManager
from jupyter_client.provisioning import LocalProvisioner
from nbclient import NotebookClient
from nbclient.exceptions import CellTimeoutError, DeadKernelError
from traitlets import Dict, default

from ..checker import coerce as _coerce
from ..checker import probes as _probes
from ..checker import stale
from ..checker import tolerances as _tolerances
from ..checker import vocabulary as _vocabulary
from ..checker.core import dependencies
from ..checker.exercises import Exercise, of_notebook
from . import logs, pristine
from .cgroup import KernelGroup
from .exports import printable
from .files import (  # noqa: F401 - the readers' old home: still importable from here
    MAX_COPIED_FILE,
    SCRATCH_PREFIX,
    copy_data_files,
    read_regular,
    remove_stale_scratch,
    remove_tree,
)
from .limits import MAX_FILE_BYTES, KernelLimits
from .parent import Parent, ParentGone, _ns_pid, in_sandbox
from .sandbox import MAX_PROCESSES, SOCKETS, reachable, sandbox_argv

log = logging.getLogger(__name__)

#: Largest JSON payload accepted from a kernel (bytes).
MAX_PAYLOAD = 8_000_000
#: Output kept from the extraction cell; student cells keep none.
_MAX_KEPT_OUTPUT = MAX_PAYLOAD + 1_000_000
#: Bytes of output, display and widget (comm) messages one kernel may send the grader: past it the
#: kernel is stopped in that cell (a flood costs the grader at most this much decoding).
OUTPUT_BUDGET = 64 * 1024 * 1024


def json_size(value) -> int:
    """About how many bytes ``value`` (a decoded JSON message) took on the wire, without building
    its text again: a string counts its length (four bytes a character unless it is ASCII), any
    other scalar 8 bytes; nested lists and dicts are walked without recursion.

    >>> json_size({"text": "abc", "n": [1, 2.5, None]})
    39
    """
    total, stack = 0, [value]
    while stack:
        item = stack.pop()
        if isinstance(item, str):
            total += len(item) if item.isascii() else 4 * len(item)
        elif isinstance(item, dict):
            total += 2 * len(item)
            stack.extend(item.keys())
            stack.extend(item.values())
        elif isinstance(item, (list, tuple)):
            total += len(item)
            stack.extend(item)
        else:
            total += 8
    return total


class OutputBudgetExceeded(Exception):
    """A kernel sent more than :data:`OUTPUT_BUDGET` bytes of messages."""

# Code run inside the kernel, loaded afresh by each extraction cell into a namespace of its own
# (never bound in the student's globals, so nothing waiting for it can replace it): the vocabulary,
# tolerances, coerce, probes and pristine modules' own sources (self-contained), so a student who patched
# orientlab in the kernel changes only their own data.  The reading is written in the vocabulary's
# words (MISSING, TAMPERED: names its source defined in the same namespace) by an encoder of its
# own, not by ``json`` (which the kernel may have changed), with the names of any watched object
# that differs from the grader's (TAMPERED: flagged for review).
_EXTRACT = r'''
def _text(s):
    out = []
    for ch in str.__str__(s):
        o = ord(ch)
        if 32 <= o < 127 and ch not in '"\\':
            out.append(ch)
        elif o > 0xFFFF:
            o -= 0x10000
            out.append("\\u%04x\\u%04x" % (0xD800 + (o >> 10), 0xDC00 + (o & 0x3FF)))
        else:
            out.append("\\u%04x" % o)
    return '"' + "".join(out) + '"'


def _encode(obj, depth=0):
    if depth > 400:
        return "null"
    if obj is None or obj is True or obj is False:
        return {None: "null", True: "true", False: "false"}[obj]
    if isinstance(obj, bool):
        return "true" if obj else "false"
    if isinstance(obj, int):
        return int.__repr__(obj)
    if isinstance(obj, float):
        if obj != obj:
            return "NaN"
        if obj in (float("inf"), float("-inf")):
            return "Infinity" if obj > 0 else "-Infinity"
        return float.__repr__(obj)
    if isinstance(obj, str):
        return _text(obj)
    if isinstance(obj, (list, tuple)):
        return "[" + ",".join(_encode(x, depth + 1) for x in obj) + "]"
    if isinstance(obj, dict):
        return "{" + ",".join(_text(str(k)) + ":" + _encode(v, depth + 1) for k, v in obj.items()) + "}"
    return "null"


def extract(user_ns, item, nonce):
    import builtins
    if item["variable"] not in user_ns:
        reading = {MISSING: True}
    else:
        reading = read_answer(user_ns[item["variable"]], item["kind"], item.get("probes", []),
                              item["seconds"], item["total"], item.get("depends"))
    tampered = changed(item.get("pristine", {}))
    if tampered:
        reading[TAMPERED] = tampered
    builtins.print(nonce + _encode(reading) + nonce)
'''


def _lean(source: str) -> str:
    """``source`` without its comments and the text of its docstrings, line for line (a line number
    in the kernel is the file's, so a message quoting one reads as in ``check()``)."""
    lines = source.split("\n")
    for node in ast.walk(ast.parse(source)):
        body = getattr(node, "body", None)
        first = body[0] if isinstance(body, list) and body else None
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) \
                and isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
                and isinstance(first.value.value, str):
            start, end = first.lineno - 1, first.end_lineno - 1
            lines[start] = lines[start][:first.col_offset] + '""'
            lines[start + 1:end + 1] = [""] * (end - start)
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type == tokenize.COMMENT:
            row, col = token.start
            lines[row - 1] = lines[row - 1][:col].rstrip()
    return "\n".join(lines)


@functools.cache
def kernel_sources() -> tuple[str, ...]:
    """The sources executed (each on its own) in the kernel to read answers back, without their
    docstrings and comments (:func:`_lean`): an extraction cell must stay under pyzmq's zero-copy
    threshold (64 KiB), above which sending it needs a thread that a kernel at its process limit
    (a fork bomb) cannot start, and the grader receives a message whose signature does not match.

    Made once per grading process, before its first kernel starts (:func:`run_notebook`): parsed
    again for every extraction cell, Python 3.11's ``ast.parse`` sometimes failed after a kernel
    was stopped for flooding ("SystemError: AST constructor recursion depth mismatch"), and the
    student's answers before the flood were lost with it."""
    modules = (_vocabulary, _tolerances, _coerce, _probes, pristine)
    return (*(_lean(inspect.getsource(m)) for m in modules), _EXTRACT)


def _probe_json(a):
    if isinstance(a, np.ndarray):
        return a.tolist()
    return float(a) if isinstance(a, (int, float, np.floating)) else a


def extraction_spec(exercises: list[Exercise], call_seconds: float,
                    secret: bytes | None = None) -> list[dict]:
    """What the extraction cells ask for: variables, kinds and (for functions) the inputs,
    the hidden ones from ``secret`` included, and the fingerprints of the grader's own objects
    that the reading relies on."""
    spec = []
    prints = pristine.fingerprints()
    for ex in exercises:
        item = {"id": ex.id, "variable": ex.variable, "kind": ex.kind, "seconds": call_seconds,
                "total": _probes.ANSWER_TIME_LIMIT, "pristine": prints}
        if ex.answer_kind.called:
            item["probes"] = [[_probe_json(a) for a in p.args] for p in ex.all_probes(secret)]
            item["total"] = _probes.calls_budget(len(item["probes"]))     # check()'s rule
            item["depends"] = dependencies(ex)
        spec.append(item)
    return spec


def extraction_code(item: dict, nonce: str) -> str:
    """A cell that loads the reading code afresh and prints one answer as JSON between two copies
    of ``nonce``; ``item`` is written as a Python literal (no ``json`` of the kernel's reads it)."""
    return (f"(lambda _ns: [__import__('builtins').exec(_s, _ns) for _s in {kernel_sources()!r}] "
            f"and None or _ns['extract'](globals(), {item!r}, {nonce!r}))"
            "({'__name__': '_orientlab_extract'})")


class _ThisPython(KernelSpecManager):
    """Every kernel is ipykernel on the grader's own interpreter.

    Not the ``python3`` kernelspec a user may have installed elsewhere (another Python without
    orientlab would grade every submission zero), and not whatever the submission's metadata names.
    """

    def get_kernel_spec(self, kernel_name, *args, **kwargs):
        return KernelSpec(argv=[sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                          display_name="orientlab grader", language="python", resource_dir="")


class _GraderClient(AsyncKernelClient):
    """The grader's kernel client: ready as soon as the kernel has answered and IOPub is connected
    (jupyter_client then waits for 0.2 s of IOPub silence, a fifth of a forked kernel's start).
    Messages sent before are drained; a cell's own messages are told apart by their parent id."""

    async def _async_wait_for_ready(self, timeout=None):
        deadline = time.monotonic() + (timeout if timeout is not None else 60)
        while True:
            self.kernel_info()
            try:
                msg = await self.shell_channel.get_msg(timeout=1)
            except Empty:
                msg = None
            if msg is not None and msg["msg_type"] == "kernel_info_reply":
                try:                        # IOPub connected: the reply's status arrives on it
                    await self.iopub_channel.get_msg(timeout=0.2)
                except Empty:
                    pass
                else:
                    self._handle_kernel_info_reply(msg)
                    break
            if not await self._async_is_alive():
                raise RuntimeError("Kernel died before replying to kernel_info")
            if time.monotonic() > deadline:
                raise RuntimeError(f"Kernel didn't respond in {timeout:.0f} seconds")
        while True:
            try:
                await self.iopub_channel.get_msg(timeout=0.01)
            except Empty:
                break

    wait_for_ready = _async_wait_for_ready


class _ForkedProcess:
    """A kernel forked by the student's :class:`~orientlab.grading.parent.Parent`, as much of a
    ``Popen`` as jupyter_client's provisioner uses."""

    stdin = stdout = stderr = None

    def __init__(self, parent: Parent, pid: int):
        self.parent, self.pid = parent, pid
        self.returncode = None

    def poll(self):
        if self.returncode is None:
            self.returncode = self.parent.poll(self.pid)
        return self.returncode

    def wait(self, timeout=None):
        end = time.monotonic() + (timeout if timeout is not None else 3600)
        while self.poll() is None and time.monotonic() < end:
            time.sleep(0.05)
        return self.returncode

    def send_signal(self, signum):
        self.parent.signal(self.pid, signum)

    def kill(self):
        self.parent.signal(self.pid, signal.SIGKILL)

    def terminate(self):
        self.parent.signal(self.pid, signal.SIGTERM)


class _ForkedProvisioner(LocalProvisioner):
    """Launches the kernel by asking the student's parent to fork it (in ``folder``)."""

    grading_parent = None
    folder = None

    async def launch_kernel(self, cmd, **kwargs):
        pid = self.grading_parent.start(self.folder, self.parent.connection_file)
        self.process = _ForkedProcess(self.grading_parent, pid)
        self.pid, self.pgid = pid, None
        return self.connection_info


class _GraderKernelManager(AsyncKernelManager):
    #: Set per session for a sandboxed kernel: (scratch folder, socket folder, memory MB).
    sandbox_spec = None
    #: Set per session for a kernel run as an unprivileged uid (no sandbox; Gradescope).
    run_as = None
    #: Set per session for a kernel forked by the student's parent: (parent, files folder).
    forked = None
    #: A sandboxed kernel's ipc path prefix as the kernel sees it (in its socket tmpfs): what its
    #: connection file says; ``ip`` is the same place as the grader reaches it (``/proc/<pid>/root``).
    inner_ip = None

    def write_connection_file(self, **kwargs):
        """The connection file, with the kernel's own view of its socket folder."""
        super().write_connection_file(**kwargs)
        if self.inner_ip is not None:
            with open(self.connection_file) as f:
                info = json.load(f)
            info["ip"] = self.inner_ip
            with open(self.connection_file, "w") as f:
                json.dump(info, f)

    def _reconcile_connection_info(self, info):
        if self.inner_ip is None:         # the file says the kernel's view: it stays as written
            super()._reconcile_connection_info(info)

    async def _async_launch_kernel(self, kernel_cmd, **kw):
        await super()._async_launch_kernel(kernel_cmd, **kw)
        if self.sandbox_spec is not None and self.forked is None:
            # the grader reaches the kernel's sockets through its process's root, once it runs
            deadline = time.monotonic() + 30
            while (pid := _kernel_host_pid(self)) is None:
                if time.monotonic() > deadline or self.provisioner.process.poll() is not None:
                    raise RuntimeError("the kernel's sandbox did not start")
                await asyncio.sleep(0.02)
            self.ip = reachable(pid, self.inner_ip)

    @default("client_factory")
    def _client_factory_default(self):
        return _GraderClient

    @default("kernel_spec_manager")
    def _kernel_spec_manager_default(self):
        return _ThisPython(data_dir=self.data_dir)

    async def _async_pre_start_kernel(self, **kw):
        if self.forked is not None and self.provisioner is None:
            self.kernel_id = self.kernel_id or kw.pop("kernel_id", secrets.token_hex(16))
            self.provisioner = _ForkedProvisioner(kernel_id=self.kernel_id, kernel_spec=self.kernel_spec,
                                                  parent=self)
            self.provisioner.grading_parent, self.provisioner.folder = self.forked
        return await super()._async_pre_start_kernel(**kw)

    def format_kernel_cmd(self, extra_arguments=None):
        cmd = super().format_kernel_cmd(extra_arguments)
        if self.run_as is not None:            # the connection file is written by now
            os.chown(self.connection_file, self.run_as, self.run_as)
        if self.sandbox_spec is None:
            return cmd
        scratch, sockets, memory_mb = self.sandbox_spec
        return sandbox_argv(cmd, scratch=scratch, sockets=sockets, memory_mb=memory_mb,
                            file_bytes=MAX_FILE_BYTES)


class _QuietClient(NotebookClient):
    """A NotebookClient that keeps no output of student cells (printing megabytes is harmless),
    only, in ``cell_errors``, what each cell raised (``"SyntaxError: ..."``, short).  Nothing a
    kernel sends is stored beyond the cell it answers: no widget state, no comm, no display ids
    (400 comm messages of 4 MB cost the grader nothing)."""

    keep_output = False
    #: cell index -> "ExcType: message" that cell raised
    cell_errors = Dict()
    store_widget_state = False
    record_timing = False
    _kept = 0

    _received = 0
    #: The kernel's process as the grader sees it (resolved once it runs), for :meth:`_waited`.
    kernel_host_pid = None
    #: Monotonic time past which no cell runs on (the notebook's deadline).
    notebook_deadline = None

    def _waited(self) -> float:
        """Seconds the kernel's process has waited for a CPU so far (0 where not known)."""
        if self.kernel_host_pid is None:
            try:
                self.kernel_host_pid = _kernel_host_pid(self.km) or 0
            except Exception:  # noqa: BLE001 - not known: the limit is wall-clock, as nbclient's
                self.kernel_host_pid = 0
        return _probes.run_delay(self.kernel_host_pid) if self.kernel_host_pid else 0.0

    async def _async_poll_for_reply(self, msg_id, cell, timeout, task_poll_output_msg,
                                    task_poll_kernel_alive):
        """nbclient's wait for a cell's reply, with the cell's time limit counted in the kernel's
        own time: the time its process waited, runnable, for a CPU (a machine busy with other
        kernels, where no control group shares it out) is added to the limit, at most
        ``MAX_WAIT_FACTOR`` times the limit.  A cell that loops still stops, at most that much
        later; on an idle machine nothing changes."""
        if timeout is None:
            return await super()._async_poll_for_reply(msg_id, cell, timeout, task_poll_output_msg,
                                                       task_poll_kernel_alive)
        start, before = time.monotonic(), self._waited()
        most = _probes.MAX_WAIT_FACTOR * timeout
        while True:
            deadline = start + timeout + min(most, max(0.0, self._waited() - before))
            if self.notebook_deadline is not None:
                deadline = min(deadline, max(self.notebook_deadline, start + timeout))
            left = deadline - time.monotonic()
            if left <= 0:
                task_poll_kernel_alive.cancel()
                await self._async_check_alive()
                raise CellTimeoutError.error_from_timeout_and_cell("Cell execution timed out", timeout, cell)
            try:
                msg = await self.kc.shell_channel.get_msg(timeout=min(left, 0.5))
            except Empty:
                continue
            if msg["parent_header"].get("msg_id") == msg_id:
                try:
                    await asyncio.wait_for(task_poll_output_msg, self.iopub_timeout)
                except (asyncio.TimeoutError, Empty):
                    pass
                task_poll_kernel_alive.cancel()
                return msg

    def _count(self, msg) -> None:
        """Add a message's size to what this kernel sent; OutputBudgetExceeded past the budget."""
        buffers = sum(len(b) for b in msg.get("buffers") or [])
        self._received += buffers + json_size(msg.get("content") or {})
        if self._received > OUTPUT_BUDGET:
            self._stop_listening()
            raise OutputBudgetExceeded(f"more than {OUTPUT_BUDGET // 2**20} MB of output")

    def _stop_listening(self) -> None:
        """Close the kernel's output channel at once: what a flooding kernel sent before it is
        stopped would otherwise pile up in the grader's receive queue until the kernel is gone
        (a 300 MB flood cost the grader 220 MB)."""
        if self.kc is not None:
            self.kc.iopub_channel.close()

    def handle_comm_msg(self, outs, msg, cell_index):
        self._count(msg)
        return None

    async def _async_poll_kernel_alive(self) -> None:
        if self.kc is not None:           # gone once a flooding kernel's cell was stopped
            await super()._async_poll_kernel_alive()

    def _update_display_id(self, display_id, msg):
        return None

    def output(self, outs, msg, display_id, cell_index):
        self._count(msg)
        if not self.keep_output:
            content = msg.get("content", {})
            if msg.get("header", {}).get("msg_type") == "error":
                self.cell_errors[cell_index] = printable(
                    f"{str(content.get('ename', 'Error'))[:60]}: {str(content.get('evalue', ''))[:150]}", 220)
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
    #: What the instructor should know that costs the student nothing (a forked kernel that died
    #: before it answered, and how): logged by the grader, never a reason.
    notes: list[str] = field(default_factory=list)


def _limits(memory_mb: int, run_as: int | None = None):
    """The kernel's preexec: its limits (:meth:`KernelLimits.rlimits`; the process count only with
    ``run_as``), then (with ``run_as``) an unprivileged uid and gid."""
    limits = KernelLimits(memory_mb=int(memory_mb or 0), processes=MAX_PROCESSES, file_bytes=MAX_FILE_BYTES)
    pairs = limits.rlimits(own_uid=run_as is not None, sandboxed=False)

    def apply():
        import resource

        for which, value in pairs:
            resource.setrlimit(which, (value, value))
        if run_as is not None:
            os.setgroups([])
            os.setgid(run_as)
            os.setuid(run_as)
    return apply


def kill_user(uid: int) -> int:
    """SIGKILL every process of ``uid`` (until none is left, at most ~2 s); how many there were.
    Only where that uid is the grader's alone (Gradescope's container)."""
    killed = set()
    for _ in range(40):
        pids = []
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                with open(f"/proc/{entry}/status") as f:
                    uids = next(line for line in f if line.startswith("Uid:")).split()[1:]
            except (OSError, StopIteration):
                continue
            if str(uid) in uids:
                pids.append(int(entry))
        if not pids:
            break
        for pid in pids:
            try:
                os.kill(pid, signal.SIGKILL)
                killed.add(pid)
            except OSError:
                pass
        time.sleep(0.05)
    return len(killed)


def _unprivileged_folder(path: Path, uid: int) -> None:
    """Give ``path`` (recursively) to ``uid``, and let it pass through the folders above it up
    to the scratch folder (mkdtemp makes them 0700)."""
    for parent in [path, *path.parents]:
        if parent.name.startswith("orientlab-grade-"):
            parent.chmod(0o711)
            break
        if parent != path:
            parent.chmod(0o711)
    for root, dirs, files in os.walk(path):
        os.chown(root, uid, uid)
        for name in dirs + files:
            os.chown(os.path.join(root, name), uid, uid, follow_symlinks=False)


#: The grader's environment variables an unprivileged kernel (``run_as``) gets; nothing else (a
#: Gradescope token in the environment must not reach a student's code).
RUN_AS_ENV = ("PATH", "LANG", "LC_ALL", "TZ", "PYTHONPATH", "VIRTUAL_ENV")


def _kernel_env(unprivileged: bool = False) -> dict:
    env = ({k: os.environ[k] for k in RUN_AS_ENV if k in os.environ} if unprivileged else
           {k: v for k, v in os.environ.items() if not k.startswith(("ORIENTLAB_", "JPY_"))})
    env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1",
               MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1", PYTHONSAFEPATH="1")
    return env


@dataclass
class _Session:
    got: dict = field(default_factory=dict)   # exercise id -> data read back
    failed_cell: int | None = None            # a student cell that timed out or killed the kernel
    failed_item: str | None = None            # an exercise whose reading-back hung or crashed
    reason: str | None = None
    errors: dict = field(default_factory=dict)  # cell index -> "ExcType: message" it raised
    parent_gone: bool = False                 # the student's parent could not fork the kernel
    start_failed: bool = False                # the kernel died before it answered (no cell ran)


def _is_boot(pid: int) -> bool:
    """Whether ``pid`` is the Python of a sandbox of its own (the boot, then the kernel)."""
    with open(f"/proc/{pid}/cmdline", "rb") as f:
        return f.read().split(b"\0")[1:3] == [b"-m", b"orientlab.grading.boot"]


def _kernel_host_pid(km) -> int | None:
    """The pid (in the grader's pid namespace) of the process a session's kernel runs in: the
    launched process itself, or inside its sandbox the boot's process (a sandbox of its own) or
    the parent's fork (by its pid in the sandbox); None if it cannot be found."""
    provisioner = getattr(km, "provisioner", None)
    process = getattr(provisioner, "process", None)
    if process is None:
        return None
    if isinstance(process, _ForkedProcess):
        return in_sandbox(process.parent.proc.pid, lambda pid: _ns_pid(pid) == process.pid)
    if km.sandbox_spec is None:
        return process.pid
    return in_sandbox(process.pid, _is_boot)


#: Longest ipc socket path (a Unix socket's path has at most 107 bytes on Linux).
MAX_SOCKET_PATH = 100


def socket_folder(preferred: Path, longest: str) -> Path:
    """The folder for a kernel's ipc sockets: ``preferred`` (made, mode 0700), or a new folder
    under /tmp where ``preferred / longest`` would be longer than a socket path may be (a long
    TMPDIR)."""
    if len(str(preferred / longest)) <= MAX_SOCKET_PATH:
        preferred.mkdir(mode=0o700, exist_ok=True)
        return preferred
    return Path(tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-", dir="/tmp"))


def _kernel_manager(workdir: Path, sandboxed: bool, memory_mb: int,
                    run_as: int | None = None) -> _GraderKernelManager:
    """A kernel manager for one session; sandboxed kernels talk over ipc sockets in a private
    folder next to the scratch copy (TCP does not cross the sandbox's network namespace); a
    kernel run as an unprivileged uid gets its connection file in a folder of its own."""
    if not sandboxed:
        if run_as is None:
            return _GraderKernelManager(kernel_name="python3")
        conn = workdir.parent / "connection"
        conn.mkdir(mode=0o700)
        os.chown(conn, run_as, run_as)
        km = _GraderKernelManager(kernel_name="python3", connection_file=str(conn / "kernel.json"))
        km.run_as = run_as
        return km
    sockets = socket_folder(workdir.parent / "sockets", "kernel.json")
    if sockets != workdir.parent / "sockets":
        (workdir.parent / "sockets-at").write_text(str(sockets))      # removed with the scratch
    km = _GraderKernelManager(kernel_name="python3", transport="ipc", ip=f"{SOCKETS}/k",
                              connection_file=str(sockets / "kernel.json"))
    km.inner_ip = f"{SOCKETS}/k"              # ``ip`` becomes the grader's way there once it runs
    km.sandbox_spec = (workdir, sockets, memory_mb)
    return km


def _client(nb, km, cell_timeout, workdir: Path) -> _QuietClient:
    """The client of one session: errors allowed, no interrupt on a timeout (the run stops
    there), the kernel shut down at once when the session ends."""
    return _QuietClient(nb, km=km, timeout=max(1, int(cell_timeout)), kernel_name="python3",
                        allow_errors=True, interrupt_on_timeout=False, startup_timeout=60,
                        shutdown_kernel="immediate", resources={"metadata": {"path": str(workdir)}})


def _forked_session(nb, cells, pending, workdir: Path, parent: Parent, *, cell_timeout,
                    deadline, notes: list | None = None) -> _Session | None:
    """One kernel forked by the student's parent, then every process it left killed; None if the
    parent could not fork it, or the kernel it forked died before answering (no student code had
    run): the parent is then given up (``notes`` told how the kernel ended) and the caller starts
    a kernel of its own."""
    token = secrets.token_hex(8)
    km = _GraderKernelManager(kernel_name="python3", transport="ipc",
                              ip=reachable(parent.host_pid, f"{SOCKETS}/k-{token}"),
                              connection_file=str(parent.sockets / f"kernel-{token}.json"))
    km.inner_ip = f"{SOCKETS}/k-{token}"
    km.forked = (parent, workdir)
    client = _client(nb, km, cell_timeout, workdir)
    out = _Session()
    try:
        out = _run_session(client, nb, cells, pending, out, {}, cell_timeout, deadline)
    finally:
        parent.stop()
    logs.forked_kernel_ended(out, parent)
    if out.start_failed and not out.got and out.failed_cell is None:
        if notes is not None:
            notes.append(f"a kernel forked by the student's parent died before it answered "
                         f"({printable(parent.death(), 1800)}); the notebook ran in a sandbox of its own")
        parent.kill()       # died before any student code ran: not the student's doing
        return None
    return None if out.parent_gone else out


def _session(nb, cells: list[int], pending: list[dict], workdir: Path, *, cell_timeout, deadline,
             memory_mb, sandboxed=False, run_as=None, parent: Parent | None = None,
             notes: list | None = None) -> _Session:
    """One fresh kernel: run ``cells`` of ``nb``, then read back each pending answer.  Sandboxed,
    the kernel is a fork of the student's ``parent`` while it lives, else a sandbox of its own.
    With ``run_as`` (no sandbox) the kernel runs as that uid in its own control group where one
    can be made, its folder given to it, and every process of that uid is killed afterwards."""
    if sandboxed and parent is not None and parent.alive:
        out = _forked_session(nb, cells, pending, workdir, parent, cell_timeout=cell_timeout,
                              deadline=deadline, notes=notes)
        if out is not None:
            return out
    if run_as is not None:
        _unprivileged_folder(workdir, run_as)
    km = _kernel_manager(workdir, sandboxed, memory_mb, run_as)
    client = _client(nb, km, cell_timeout, workdir)
    out = _Session()
    launch = {"cwd": str(workdir), "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    group = None
    if sandboxed:
        group = KernelGroup(MAX_PROCESSES, memory_mb)
        launch.update(env={}, preexec_fn=group.enter)
    elif run_as is not None:
        group = KernelGroup(MAX_PROCESSES, memory_mb)
        limits = _limits(memory_mb, run_as)

        def enter():
            group.enter()
            limits()
        home = {"HOME": str(workdir), "IPYTHONDIR": str(workdir / ".ipython"),
                "MPLCONFIGDIR": str(workdir / ".matplotlib"), "JUPYTER_CONFIG_DIR": str(workdir / ".jupyter")}
        launch.update(env={**_kernel_env(unprivileged=True), **home}, preexec_fn=enter)
    else:
        launch.update(env=_kernel_env(), preexec_fn=_limits(memory_mb))
    kept = None
    if logs.keeps_stderr():             # -v: what the kernel says on its standard error, to log
        kept = open(workdir.parent / logs.OWN_KERNEL_STDERR, "wb")   # noqa: SIM115 - closed below
        launch["stderr"] = kept
    try:
        out = _run_session(client, nb, cells, pending, out, launch, cell_timeout, deadline)
        return out
    finally:
        if group is not None:
            group.close()
        if run_as is not None:
            kill_user(run_as)
        if kept is not None:
            kept.close()
            logs.own_kernel_ended(out, kept.name)


def _run_session(client, nb, cells, pending, out, launch, cell_timeout, deadline) -> _Session:
    try:
        with client.setup_kernel(cleanup_kc=True, **launch):   # shut it down: we own it
            for index in cells:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    out.failed_cell, out.reason = index, "notebook timeout"
                    return out
                client.timeout = max(1, int(min(cell_timeout, remaining)))
                client.notebook_deadline = deadline
                try:
                    client.execute_cell(nb.cells[index], index)
                except CellTimeoutError:
                    limit = "notebook timeout" if remaining < cell_timeout else "cell timeout"
                    out.failed_cell, out.reason = index, f"{limit} in cell {index}"
                    return out
                except DeadKernelError:
                    out.failed_cell, out.reason = index, f"kernel died in cell {index}"
                    return out
                except OutputBudgetExceeded as exc:
                    out.failed_cell, out.reason = index, f"{exc} in cell {index}: the kernel was stopped"
                    return out
                except Exception as exc:  # noqa: BLE001 - a malformed message costs only this run
                    out.failed_cell = index
                    out.reason = (f"the kernel sent a message the grader could not read in cell {index} "
                                  f"({type(exc).__name__})")
                    return out
                nb.cells[index].outputs = []
            out.errors = dict(client.cell_errors)
            client.keep_output = True
            for item in pending:
                nonce = "@@" + secrets.token_hex(16) + "@@"
                cell = nbformat.v4.new_code_cell(extraction_code(item, nonce))
                budget = 10 + item["total"] + item["seconds"]
                if not _execute_extra(client, nb, cell, budget):
                    out.failed_item = item["id"]
                    out.reason = f"reading `{item['variable']}` back did not finish"
                    return out
                data = _parse(cell.outputs, nonce)
                out.got[item["id"]] = data if data is not None else {
                    _vocabulary.INVALID: "the answer could not be read back from the kernel"}
    except DeadKernelError:
        out.reason = out.reason or "kernel died"
    except ParentGone as exc:
        out.parent_gone, out.reason = True, f"kernel could not start ({exc})"
    except RuntimeError as exc:  # the kernel failed to start (e.g. memory limit too small)
        out.start_failed, out.reason = True, f"kernel could not start ({exc})"
    except Exception as exc:  # noqa: BLE001 - a kernel's malformed messages cost only its notebook
        out.reason = (f"the kernel sent a message the grader could not read ({type(exc).__name__}); "
                      "it was stopped")
    return out


def _execute_extra(client, nb, cell, seconds) -> bool:
    """Execute a grader cell after the notebook's cells; False if it hung, the kernel died or
    flooded the grader."""
    nb.cells.append(cell)
    client.timeout = max(5, int(seconds))
    try:
        client.execute_cell(cell, len(nb.cells) - 1)
        return True
    except (CellTimeoutError, DeadKernelError, OutputBudgetExceeded):
        return False
    finally:
        nb.cells.pop()


def _parse(outputs, nonce) -> dict | None:
    """The reading (its JSON form) an extraction cell printed between two copies of ``nonce``,
    or None; judging checks its form (:class:`orientlab.checker.reading.Reading`)."""
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream"
                   and o.get("name") == "stdout")
    parts = text.split(nonce)
    if len(parts) != 3 or len(parts[1]) > MAX_PAYLOAD:
        return None
    try:
        data = json.loads(parts[1])
    except (ValueError, RecursionError):
        return None
    return data if type(data) is dict else None


#: Files beside a notebook that its kernel gets, by notebook (an assignment's data files).  None of
#: this workbook's notebooks reads a file, so a kernel starts in an empty folder: a ``helpers.py``
#: handed in beside the notebook is not importable, a ``json.py`` shadows nothing, and a folder of
#: 100,000 files costs nothing to grade.  A course that adds data files lists them here.
DATA_FILES: dict[str, tuple[str, ...]] = {}
def run_notebook(nb, folder: Path, exercises: list[Exercise], *, cell_timeout: float, timeout: float,
                 memory_mb: int, call_seconds: float = _probes.CALL_TIME_LIMIT, secret: bytes | None = None,
                 sandboxed: bool = False, notebook_name: str = "", run_as: int | None = None,
                 parent: Parent | None = None) -> RunReport:
    """Execute a submitted notebook (already read) in a scratch copy of its student's folder and
    read back its answers.

    When the kernel dies, a cell times out or the notebook runs out of time, the notebook is
    run again in a fresh kernel up to the cell before the failure, so the answers given
    before it still count; one deadline (``timeout``) covers all the runs.  An answer whose
    reading-back hangs (a function that ignores its time limit) costs only that exercise.
    The reasons are reported.  Sandboxed, with the student's ``parent``, each kernel is a fork of
    it (:mod:`orientlab.grading.parent`).
    """
    start = time.monotonic()
    deadline = start + timeout
    report = RunReport()
    log.debug("running %d cells, %d exercises (sandbox: %s, forked: %s)", len(nb.cells),
              len(exercises), sandboxed, parent is not None)
    cells = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    for c in nb.cells:
        if c.cell_type == "code":
            c.outputs, c.execution_count = [], None
    pending = extraction_spec(exercises, call_seconds, secret)
    kernel_sources()                   # made here, outside any kernel session (see its docstring)
    payload: dict = {}
    cell_errors: dict[int, str] = {}
    failures: dict[int, int] = {}
    stopped: dict[int, str] = {}       # cell index -> why the run stopped there
    forked = parent is not None and parent.alive and sandboxed
    scratch = Path(tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-",
                                    dir=parent.folder if forked else None))
    try:
        for run in range(len(pending) + 4):
            if not pending:
                break
            if time.monotonic() >= deadline:
                report.reasons.append("notebook timeout")
                break
            workdir = scratch / f"run{run}" / "work"
            workdir.parent.mkdir(parents=True)
            copy_data_files(folder, workdir, DATA_FILES.get(notebook_name, ()))
            s = _session(nb, cells, pending, workdir, cell_timeout=cell_timeout,
                         deadline=deadline, memory_mb=memory_mb, sandboxed=sandboxed, run_as=run_as,
                         parent=parent if forked else None, notes=report.notes)
            payload.update(s.got)
            cell_errors.update(s.errors)
            if s.reason:
                report.reasons.append(s.reason)
                log.info("run %d stopped: %s", run, printable(s.reason, 300))
            if s.failed_item is not None:
                item = next(p for p in pending if p["id"] == s.failed_item)
                payload[s.failed_item] = unfinished_reading(item)
            elif s.failed_cell is not None:
                # keep the answers given before the failure: run only the cells before it; if the
                # same cell fails again (the kernel died after it), leave that cell out as well
                stopped.setdefault(s.failed_cell, s.reason or "it failed")
                failures[s.failed_cell] = failures.get(s.failed_cell, 0) + 1
                cells = [i for i in cells if i < s.failed_cell]
                if failures[s.failed_cell] > 1 and cells:
                    cells = cells[:-1]
            elif not s.got:
                break       # the kernel could not start, or died reading answers back
            pending = [p for p in pending if p["id"] not in payload]
        _name_failed_cells(nb, payload, exercises, cell_errors, stopped)
        report.payload = payload
    finally:
        for moved in scratch.glob("run*/sockets-at"):
            remove_tree(Path(moved.read_text()))
        remove_tree(scratch)
    report.seconds = time.monotonic() - start
    return report


def unfinished_reading(item: dict) -> dict:
    """The reading of the answer ``item`` asked for when reading it back did not finish: every
    call on its probes timed out (a function), or it could not be read (a value)."""
    if "probes" not in item:
        return {_vocabulary.INVALID: "reading the answer back did not finish"}
    return {_vocabulary.RECORDS: [{_vocabulary.TIMEOUT: "reading the answer back did not finish"}]
            * len(item["probes"])}


def _name_failed_cells(nb, payload: dict, exercises, cell_errors: dict, stopped: dict | None = None) -> None:
    """For an answer left undefined, why (in its reading): the cell that defines it and what it
    raised, or the cell where the run stopped before reaching it (a timeout, a dead kernel)."""
    for ex in exercises:
        reading = payload.get(ex.id)
        if type(reading) is not dict or not reading.get(_vocabulary.MISSING):
            continue
        defining = [i for i in range(len(nb.cells)) if nb.cells[i].cell_type == "code"
                    and stale.defines(nb.cells[i].source, ex.variable)]
        raised = [i for i in defining if i in cell_errors]
        before = [k for k in (stopped or {}) if defining and k <= defining[-1]]
        if raised:
            why = f"cell {raised[-1]} raised {cell_errors[raised[-1]]}"
        elif before:
            why = f"the run stopped at cell {min(before)} ({stopped[min(before)]})"
        else:
            continue
        reading[_vocabulary.CELL_ERROR] = why


def notebook_exercises(notebook: str) -> list[Exercise]:
    """The registered exercises of one notebook (by its stem)."""
    return of_notebook(notebook)
