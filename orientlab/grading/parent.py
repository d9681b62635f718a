"""One pre-imported parent per student: the kernel of each of the student's notebooks is a fork
of it, not a new Python that imports numpy, sympy and matplotlib again.

The boundary that matters is between students.  Each student gets one bubblewrap sandbox (the
same as a kernel's: :func:`orientlab.grading.sandbox.parent_argv`), in which this module, started
from the read-only venv before any student code, imports what every notebook imports
(:data:`PRELOAD`) and then waits for the grader's commands on its stdin, one JSON object a line,
answering each on its stdout:

* ``{"op": "start", "folder": REL, "connection": PATH}``: stop what is left of the previous
  notebook, empty the writable folders (the working folder, ``/tmp``, ``/dev/shm``), copy the
  files of ``/submission/REL`` into the working folder, then fork: the child becomes a kernel
  on the connection file ``PATH`` (``{"pid": N}``);
* ``{"op": "poll"}``: the kernel's exit status, or null while it runs;
* ``{"op": "signal", "signal": S}``: send a signal to the kernel;
* ``{"op": "stop"}``: kill every process in the sandbox but this one (``kill(-1)`` in the
  sandbox's pid namespace), however many a kernel left;
* ``{"op": "death"}``: the last kernel's exit status and the end of its standard error
  (:data:`KERNEL_STDERR`), for the grader to say why a kernel died before it answered.

The child closes the command pipe before anything of the submission runs, and the parent is not
dumpable (no process of the sandbox may trace it or open its ``/proc`` files), so a kernel can
kill the parent (its student's remaining notebooks then get a kernel of their own, as without a
parent; :class:`Parent` in the grader) but cannot command it or change what the next kernel
starts from.  Each kernel starts from the parent's state (copy-on-write), in emptied folders, with
the parent's environment: nothing of notebook A is visible to notebook B.
"""

from __future__ import annotations

import json
import os
import re
import select
import signal
import subprocess
import tempfile
import time
from pathlib import Path

#: What the parent imports before the first fork (each kernel then finds them imported): the
#: libraries, what a kernel imports as it starts, and what the workbook's own setup and cells
#: import in (nearly) every notebook; sympy's ``init_printing`` (the setup cell) imports IPython's
#: terminal shell, a fifth of a second in each kernel.
PRELOAD = ("numpy", "numpy.random", "sympy", "sympy.combinatorics", "sympy.tensor.tensor",
           "matplotlib", "matplotlib.pyplot", "matplotlib.backends.backend_agg", "mpl_toolkits.mplot3d",
           "orientlab", "orientlab.plot", "orientlab.symbolic",
           "ipykernel.kernelapp", "ipykernel.ipkernel", "ipykernel.debugger", "ipykernel.zmqshell",
           "IPython.core.interactiveshell", "IPython.core.completer", "IPython.core.debugger",
           "IPython.core.oinspect", "IPython.extensions.storemagic", "IPython.terminal.interactiveshell",
           "tornado.platform.asyncio", "psutil", "xml.dom.minidom", "jedi", "ipywidgets", "sqlite3")
# Not ``orientlab.notebook``: importing it in a kernel sets that kernel up (its figures, the stale
# answer watch), which an import in the parent (no kernel yet) would skip.
#: How long the grader waits for the parent's answer to a command (seconds); a parent that does
#: not answer (stopped by a signal, say) is given up, its student's notebooks go on without it.
ANSWER_SECONDS = 15.0
#: Processes of the sandbox that are not the kernel's (bubblewrap outside and as pid 1, the parent):
#: the student's control group allows these on top of the kernel's own limit.
OWN_PROCESSES = 3
#: How long the parent may take to start and import :data:`PRELOAD` (seconds).
START_SECONDS = 60.0

_PR_SET_DUMPABLE = 4


def _set_dumpable(on: bool) -> None:
    import ctypes

    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_DUMPABLE, int(on), 0, 0, 0)
    except (OSError, AttributeError):
        pass


# --- inside the sandbox -------------------------------------------------------------------------

def _others() -> list[int]:
    """The processes of the sandbox other than its init (pid 1) and this one."""
    me = os.getpid()
    return [int(p) for p in os.listdir("/proc") if p.isdigit() and int(p) not in (1, me)]


def stop_all(rounds: int = 200, reaped: dict | None = None) -> int:
    """SIGKILL every other process of the sandbox until none is left; how many rounds it took.
    ``reaped`` (pid -> exit status) receives the children it collected."""
    for n in range(rounds):
        try:
            os.kill(-1, signal.SIGKILL)
        except OSError:
            pass
        while True:
            try:
                pid, code = os.waitpid(-1, os.WNOHANG)
            except ChildProcessError:
                break
            if pid == 0:
                break
            if reaped is not None:
                reaped[pid] = os.waitstatus_to_exitcode(code)
        if not _others():
            return n
        time.sleep(0.005)
    return rounds


def _quiet(argv: list[str]) -> None:
    subprocess.run(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL, check=False)


def _open_up(path: str) -> None:
    """Give every folder under ``path`` (``path`` first, never through a symlink) mode 0700."""
    os.chmod(path, 0o700)
    for root, dirs, _files in os.walk(path):          # top-down: each folder opened before entered
        for d in dirs:
            full = os.path.join(root, d)
            if not os.path.islink(full):
                try:
                    os.chmod(full, 0o700)
                except OSError:
                    pass


def _mount_points() -> set[str]:
    """The mount points of this (the sandbox's) mount namespace."""
    try:
        with open("/proc/self/mountinfo", encoding="utf-8", errors="replace") as f:
            fields = [line.split() for line in f]
    except OSError:
        return set()
    unescape = lambda p: re.sub(r"\\([0-7]{3})", lambda m: chr(int(m.group(1), 8)), p)  # noqa: E731
    return {unescape(f[4]) for f in fields if len(f) > 4}


def empty(folder: str, keep: set[str] | None = None) -> None:
    """Remove everything inside ``folder`` (which stays), whatever modes a kernel gave it; never
    what is mounted in it (``keep``: the mount points), such as the socket folder bound from the
    grader (a TMPDIR under /tmp puts it in the sandbox's /tmp): the grader's connection file there
    is the next kernel's."""
    import shutil

    keep = _mount_points() if keep is None else keep
    try:
        os.chmod(folder, 0o755)
        names = os.listdir(folder)
    except OSError:
        return
    for name in names:
        path = os.path.join(folder, name)
        if path in keep:
            continue
        if any(m.startswith(path + os.sep) for m in keep) and not os.path.islink(path):
            empty(path, keep)           # the folders leading to a mount point stay, emptied
            continue
        try:
            if os.path.isdir(path) and not os.path.islink(path):
                _open_up(path)
                shutil.rmtree(path, ignore_errors=True)
            else:
                os.unlink(path)
        except Exception:  # noqa: BLE001 - RecursionError, odd modes: the fallback below
            pass
        if os.path.lexists(path):       # too deep for shutil, or modes it could not undo
            _quiet(["chmod", "-R", "u+rwx", path])
            _quiet(["rm", "-rf", "--", path])


#: ``/proc/sysvipc`` table -> the libc call and argument count that removes one of its objects.
_IPC_TABLES = {"shm": ("shmctl", 3), "msg": ("msgctl", 3), "sem": ("semctl", 4)}
_IPC_RMID = 0


def remove_ipc() -> int:
    """Remove every System V shared-memory segment, message queue and semaphore set of the
    sandbox's ipc namespace (a kernel's processes are gone, these would stay); how many."""
    import ctypes

    libc = ctypes.CDLL(None, use_errno=True)
    removed = 0
    for table, (call, nargs) in _IPC_TABLES.items():
        try:
            with open(f"/proc/sysvipc/{table}") as f:
                rows = f.read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            fields = row.split()
            if len(fields) < 2 or not fields[1].isdigit():
                continue
            args = [int(fields[1]), _IPC_RMID] if nargs == 3 else [int(fields[1]), 0, _IPC_RMID]
            removed += getattr(libc, call)(*args, None) == 0
    return removed


#: Where a forked kernel's own standard error goes (in the sandbox's /tmp, emptied before each
#: fork): what a kernel that dies before it answers said, for :meth:`Parent.death`.
KERNEL_STDERR = "/tmp/.orientlab-kernel-stderr"
#: How much of its end is told.
STDERR_TAIL = 1500


def _child(connection: str, workdir: str) -> None:
    """In the forked child: let go of the parent's pipes, then become the kernel."""
    from . import boot

    try:
        null = os.open(os.devnull, os.O_RDWR)
        for fd in (0, 1):
            os.dup2(null, fd)
        try:
            os.dup2(os.open(KERNEL_STDERR, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | os.O_NOFOLLOW, 0o600), 2)
        except OSError:
            os.dup2(null, 2)
        os.closerange(3, 1 << 16)
        _set_dumpable(True)
        boot.become_kernel(["-f", connection], workdir)
    except BaseException:  # noqa: BLE001 - said on its standard error, for Parent.death
        import traceback

        traceback.print_exc()
        os._exit(1)
    finally:
        os._exit(0)


def _copy(src: str, dst: str) -> None:
    import shutil

    shutil.copytree(src, dst, symlinks=True, dirs_exist_ok=True)


def serve(commands, answers, source: str, workdir: str) -> None:
    """Answer the grader's commands (see the module's docstring) until its pipe closes."""
    kernel: int | None = None
    status: int | None = None

    def say(obj):
        answers.write((json.dumps(obj) + "\n").encode())
        answers.flush()

    say({"ready": True, "pid": os.getpid()})
    for line in commands:
        try:
            msg = json.loads(line)
            op = msg["op"]
        except (ValueError, KeyError, TypeError):
            say({"error": "not a command"})
            continue
        try:
            kernel, status = _command(op, msg, kernel, status, say, source, workdir)
        except Exception as exc:  # noqa: BLE001 - say so; the grader decides
            say({"error": f"{type(exc).__name__}: {exc}"[:300]})


def stderr_words(text: str) -> str:
    """The end of what a kernel wrote to its standard error, as one line: its non-empty lines
    joined by " | ", the last :data:`STDERR_TAIL` characters."""
    return " | ".join(line.strip() for line in text.splitlines() if line.strip())[-STDERR_TAIL:]


def _stderr_tail() -> str:
    try:
        with open(KERNEL_STDERR, "rb") as f:
            f.seek(max(0, os.fstat(f.fileno()).st_size - STDERR_TAIL))
            return f.read(STDERR_TAIL).decode("utf-8", "replace")
    except OSError:
        return ""


def _command(op, msg, kernel, status, say, source, workdir):
    """Carry out one command; the kernel's pid and exit status after it."""
    if op == "start":
        rel = os.path.normpath(str(msg["folder"]))
        if rel.startswith(("/", "..")):
            say({"error": "folder outside the submission"})
            return kernel, status
        stop_all()
        if _others():
            say({"error": "processes of the last kernel could not be stopped"})
            return kernel, status
        remove_ipc()
        from .sandbox import SOCKETS

        for folder in (workdir, "/tmp", "/dev/shm", SOCKETS):
            empty(folder)
        _copy(os.path.join(source, rel), workdir)
        pid = os.fork()
        if pid == 0:
            _child(str(msg["connection"]), workdir)
        say({"pid": pid})
        return pid, None
    if op == "poll":
        if kernel is not None and status is None:
            try:
                done, code = os.waitpid(kernel, os.WNOHANG)
            except ChildProcessError:
                done, code = kernel, 0
            if done:
                status = os.waitstatus_to_exitcode(code) if code else 0
        say({"exit": status if kernel is not None else 0})
    elif op == "signal":
        if kernel is not None and status is None:
            try:
                os.kill(kernel, int(msg["signal"]))
            except (OSError, ValueError):
                pass
        say({})
    elif op == "stop":
        reaped: dict = {}
        rounds = stop_all(reaped=reaped)
        if kernel is not None and status is None:
            status = reaped.get(kernel, -signal.SIGKILL)
        say({"rounds": rounds})
    elif op == "death":
        say({"exit": status, "stderr": _stderr_tail()})
    else:
        say({"error": f"unknown command {op!r}"})
    return kernel, status


def warm_up() -> None:
    """Draw (and close) one labelled figure, so that each kernel finds what matplotlib builds on
    its first 3D figure with text already built: the font lookups and the mathtext grammar.  No
    figure and no file is left open (the fonts and the parsed labels that hold them are let go);
    nothing of it is written anywhere."""
    try:
        import gc

        import matplotlib.pyplot as plt
        import numpy as np
        from matplotlib import font_manager
        from matplotlib.textpath import text_to_path

        from orientlab import plot, rot_z

        try:
            plot.draw_frames([np.eye(3), rot_z(0.5)], labels=["w", "b"])
        finally:
            plt.close("all")
        # the fonts it opened (and the layouts holding them) go: a forked kernel closes every
        # descriptor it inherits, and a cached font would then read from whatever file or socket
        # the kernel opened under the same number (a cell that draws text hung or crashed)
        font_manager._get_font.cache_clear()
        text_to_path.mathtext_parser._parse_cached.cache_clear()
        gc.collect()
    except Exception:  # noqa: BLE001 - a kernel then builds it itself
        pass


def main() -> None:
    import importlib

    from . import boot
    from .sandbox import SOURCE, WORKDIR

    boot.apply_limits()
    _set_dumpable(False)
    # the pipes to the grader on descriptors of their own (not inherited by anything it runs);
    # 0 and 1 are /dev/null, so neither a stray print nor a program started here reaches them
    commands, answers = os.fdopen(os.dup(0), "rb", buffering=0), os.fdopen(os.dup(1), "wb")
    null = os.open(os.devnull, os.O_RDWR)
    os.dup2(null, 0)
    os.dup2(null, 1)
    for name in PRELOAD:
        try:
            importlib.import_module(name)
        except Exception:  # noqa: BLE001 - a kernel that needs it imports it (and says why not)
            pass
    warm_up()
    if len(os.listdir("/proc/self/task")) != 1:     # a fork would copy a lock some thread holds
        answers.write(b'{"error": "the parent has threads after its imports"}\n')
        return
    serve(commands, answers, SOURCE, WORKDIR)


# --- in the grader ------------------------------------------------------------------------------

def _process_table() -> dict[int, int]:
    """pid -> parent pid of every process the grader can see."""
    table = {}
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat", "rb") as f:
                    table[int(entry)] = int(f.read().rsplit(b")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
    return table


def in_sandbox(root: int, wanted) -> int | None:
    """The first process below ``root`` (the sandbox's bubblewrap) for which ``wanted(pid)`` is
    true, by its pid in the grader's pid namespace; None if there is none."""
    table = _process_table()
    todo = [root]
    while todo:
        above = todo.pop(0)
        for pid in sorted(p for p, pp in table.items() if pp == above):
            try:
                if wanted(pid):
                    return pid
            except OSError:
                pass
            todo.append(pid)
    return None


def _ns_pid(pid: int) -> int | None:
    """``pid``'s pid in its own (the sandbox's) pid namespace."""
    with open(f"/proc/{pid}/status") as f:
        nspid = next((line.split()[1:] for line in f if line.startswith("NSpid:")), [])
    return int(nspid[-1]) if nspid else None


class ParentGone(RuntimeError):
    """The student's parent did not start, did not answer, or died."""


class Parent:
    """The grader's handle on one student's sandboxed parent: :meth:`start` forks a kernel, the
    other methods are those of a process (for jupyter_client's provisioner, ``kernel._Forked``).

    ``folder`` is where the grader puts each notebook's files (bound read-only in the sandbox);
    ``sockets`` the folder of the kernels' connection files (bound read-only: the ipc sockets
    are in the sandbox's own socket tmpfs, reached through :attr:`host_pid`'s root)."""

    def __init__(self, memory_mb: int, file_bytes: int, max_processes: int, wait: bool = True):
        """Start the parent's sandbox; with ``wait``, wait until it has imported :data:`PRELOAD`
        (else :meth:`wait_ready` does, later)."""
        from .cgroup import KernelGroup
        from .files import SCRATCH_PREFIX
        from .kernel import socket_folder
        from .sandbox import parent_argv

        self.scratch = Path(tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-"))
        self.folder = self.scratch / "runs"
        self.folder.mkdir()
        self.sockets = socket_folder(self.scratch / "sockets", "k-0123456789abcdef-65535")
        self.group = KernelGroup(max_processes + OWN_PROCESSES, memory_mb)
        self.proc = None
        self.alive = False
        self.host_pid: int | None = None          # the parent's pid in the grader's pid namespace
        self.kernel_pid: int | None = None        # the kernel forked last
        self._started = time.monotonic()
        try:
            self.proc = subprocess.Popen(
                parent_argv(scratch=self.folder, sockets=self.sockets, memory_mb=memory_mb,
                            file_bytes=file_bytes),
                stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env={},
                preexec_fn=self.group.enter, cwd="/")
            self._started = time.monotonic()
        except Exception:
            self.close()
            raise
        if wait:
            self.wait_ready()

    def wait_ready(self) -> None:
        """Wait (at most :data:`START_SECONDS` from the start) until the parent has imported
        everything; ParentGone (and the sandbox removed) if it does not."""
        if self.alive:
            return
        try:
            ready = self._read(max(0.1, self._started + START_SECONDS - time.monotonic()))
            if not ready.get("ready"):
                raise ParentGone(ready.get("error", "the parent did not start"))
            self.host_pid = in_sandbox(self.proc.pid, lambda pid: _ns_pid(pid) == ready.get("pid"))
            if self.host_pid is None:
                raise ParentGone("the parent's process could not be found")
            self.alive = True
        except Exception:
            self.close()
            raise

    def _read(self, seconds: float) -> dict:
        out = self.proc.stdout
        ready, _, _ = select.select([out], [], [], seconds)
        line = out.readline() if ready else b""
        if not line:
            self.kill()
            raise ParentGone("the parent did not answer" if not ready else "the parent died")
        try:
            answer = json.loads(line)
        except ValueError:
            answer = None
        if type(answer) is not dict:
            self.kill()
            raise ParentGone("the parent answered nonsense")
        return answer

    def ask(self, **command) -> dict:
        if not self.alive:
            raise ParentGone("the parent is gone")
        try:
            self.proc.stdin.write((json.dumps(command) + "\n").encode())
            self.proc.stdin.flush()
        except OSError:
            self.kill()
            raise ParentGone("the parent died") from None
        return self._read(ANSWER_SECONDS)

    def start(self, folder: Path, connection: str) -> int:
        """Fork a kernel in the notebook's files ``folder`` (inside :attr:`folder`); its pid."""
        answer = self.ask(op="start", folder=str(Path(folder).relative_to(self.folder)),
                          connection=connection)
        if "pid" not in answer:
            self.kill()
            raise ParentGone(answer.get("error", "no kernel"))
        self.kernel_pid = int(answer["pid"])
        return self.kernel_pid

    def poll(self, pid: int) -> int | None:
        """The exit status of the kernel ``pid``, None while it runs (a kernel before the last
        one forked is gone)."""
        if pid != self.kernel_pid:
            return -signal.SIGKILL
        try:
            answer = self.ask(op="poll")
        except ParentGone:
            return -signal.SIGKILL
        return answer["exit"] if "exit" in answer else -signal.SIGKILL

    def signal(self, pid: int, signum: int) -> None:
        """Send ``signum`` to the kernel ``pid`` (SIGKILL: to all its processes) if it is the last
        one forked."""
        if pid != self.kernel_pid:
            return
        if signum == signal.SIGKILL:
            self.stop()
            return
        try:
            self.ask(op="signal", signal=int(signum))
        except ParentGone:
            pass

    def death(self) -> str:
        """How the last kernel ended, in words: its exit status and the end of what it wrote to
        its standard error (for the instructor: why a kernel died before it answered)."""
        try:
            answer = self.ask(op="death")
        except ParentGone as exc:
            return f"unknown: {exc}"
        code = answer.get("exit")
        if type(code) is not int:
            how = "still running"
        elif code < 0:
            try:
                how = f"killed by {signal.Signals(-code).name}"
            except ValueError:
                how = f"killed by signal {-code}"
        else:
            how = f"exit status {code}"
        tail = stderr_words(str(answer.get("stderr", "")))
        return f"{how}; its standard error: {tail}" if tail else f"{how}; nothing on its standard error"

    def stop(self) -> None:
        """Kill every process of the last kernel; remove its sockets and connection file (the
        parent is given up where that fails: a kernel may have changed the folder's mode)."""
        from .files import remove_tree

        try:
            self.ask(op="stop")
        except ParentGone:
            pass
        try:
            os.chmod(self.sockets, 0o700)
            for entry in self.sockets.iterdir():
                if entry.is_dir() and not entry.is_symlink():
                    remove_tree(entry)
                else:
                    entry.unlink()
        except OSError:
            self.kill()

    def kill(self) -> None:
        """Kill the sandbox and everything in it (its folders stay until :meth:`close`)."""
        self.alive = False
        if self.proc is not None:
            for stream in (self.proc.stdin, self.proc.stdout):
                try:
                    stream.close()
                except OSError:
                    pass
            self.proc.kill()
            self.proc.wait()
        self.group.close()

    def close(self) -> None:
        """Kill the sandbox and everything in it; remove its folders."""
        from .files import remove_tree

        self.kill()
        remove_tree(self.sockets)
        remove_tree(self.scratch)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


if __name__ == "__main__":
    main()
