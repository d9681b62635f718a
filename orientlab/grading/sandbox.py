"""The sandbox every grading kernel runs in: bubblewrap (``bwrap``), one per student, in which the
pre-imported parent forks each notebook's kernel (``parent_argv``, :mod:`orientlab.grading.parent`);
where the parent cannot serve, one per notebook (``sandbox_argv``).

What the kernel gets:

* its own user, pid, network, ipc, uts and cgroup namespaces (``--unshare-all``), uid and gid
  65534 inside, all capabilities dropped, no further user namespaces, a new session (no
  terminal to write to), and it dies with the grader (``--die-with-parent``);
* no network at all: the kernel talks to the grader over **ipc** sockets in a private tmpfs of
  the sandbox (:data:`SOCKETS`, 1 MB where bubblewrap has ``--size``), which the grader reaches
  through ``/proc/<pid>/root`` of a process of the sandbox (TCP on 127.0.0.1 does not cross
  ``--unshare-net``); the grader's folder of connection files is bound read-only;
* read-only: ``/usr`` (and the ``/bin``, ``/lib`` links), the Python installation, the virtual
  environment and the ``orientlab`` package, and the sandbox's own root and ``/dev``; nothing else
  of the machine: no home, no instructor files, no other submissions, no gradebook;
* not the checker: its folder is the inert stand-in's (:mod:`orientlab.grading.inert`), so its
  registry, references and reading code cannot be imported, found loaded or read by path, and a
  check cell does nothing (the grader sends its own reading code with each extraction cell);
* writable: a private tmpfs (size-limited where bubblewrap has ``--size``) for ``/tmp``, one
  for ``/dev/shm``, one for the sockets and one for the working folder ``/home/student``, into
  which :mod:`orientlab.grading.boot` copies the assignment's data files from the scratch folder
  (bound read-only) before the kernel starts;
  the working folder is not on ``sys.path`` (a file written there shadows no module);
* limits set inside the namespace by the boot: processes (``RLIMIT_NPROC``), address space per
  process (``RLIMIT_AS``), file size, no core dumps, no POSIX message queues
  (:class:`~orientlab.grading.limits.KernelLimits`); an environment
  reduced to what a kernel needs
  (a fresh ``IPYTHONDIR``, so no startup files; no ``JPY_PARENT_PID``, which inside a pid
  namespace would make ipykernel exit).

Memory, processes and CPU of all the sandbox's processes together are limited by its control
group where the grader may create one (:mod:`orientlab.grading.cgroup`); elsewhere only per
process (docs/threat-model.md).
"""

from __future__ import annotations

import functools
import logging
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

# MAX_PROCESSES: the sandboxed uid's processes inside its namespace, also read from here
from .limits import MAX_FILE_BYTES, MAX_PROCESSES, KernelLimits  # noqa: F401

#: Where the student's folder is inside the sandbox.
WORKDIR = "/home/student"
#: Where the read-only scratch copy is bound inside the sandbox.
SOURCE = "/submission"
#: Size of each private tmpfs (/tmp and the working folder), bytes.
TMPFS_BYTES = 256 * 1024 * 1024
#: The kernel's ipc socket folder inside the sandbox: a private tmpfs of its own, reached by the
#: grader through ``/proc/<pid>/root`` (:func:`reachable`), never a folder of the grader's disk.
SOCKETS = "/run/orientlab"
#: Its size (bytes): sockets take none, so this bounds only what a kernel writes there.
SOCKET_BYTES = 1024 * 1024
#: The unprivileged uid and gid inside the sandbox.
NOBODY = 65534

INSTALL_HINT = "sudo apt-get update && sudo apt-get install -y bubblewrap"

log = logging.getLogger(__name__)


class SandboxUnavailable(RuntimeError):
    """bubblewrap is missing or cannot create namespaces here."""


#: Options of newer bubblewraps used where the installed one has them, with what is lost
#: without them (Ubuntu 22.04, Gradescope's image, ships 0.6.1, which has neither).
OPTIONAL = {
    "--size": "no size limit on the private /tmp and working folder (bubblewrap 0.7.0 adds "
              "--size; the memory limit of the kernel's control group still counts their pages)",
    "--disable-userns": "the kernel may create nested user namespaces, in which it is still uid "
                        "65534 with no capability over anything outside (bubblewrap 0.8.0 adds "
                        "--disable-userns)",
}


def bwrap() -> str | None:
    """The bubblewrap to use: ``$ORIENTLAB_BWRAP`` if set (e.g. an older build to test against),
    else ``bwrap`` on the PATH; None if there is none."""
    chosen = os.environ.get("ORIENTLAB_BWRAP")
    if chosen:
        return chosen if os.path.isfile(chosen) and os.access(chosen, os.X_OK) else None
    return shutil.which("bwrap")


@functools.lru_cache(maxsize=8)
def options(exe: str) -> frozenset:
    """The :data:`OPTIONAL` options that this bubblewrap has (read from its ``--help``)."""
    try:
        out = subprocess.run([exe, "--help"], capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return frozenset()
    text = out.stdout + out.stderr
    return frozenset(o for o in OPTIONAL if re.search(rf"^\s*{re.escape(o)}\b", text, re.M))


def missing_options(exe: str | None = None) -> list[str]:
    """What this bubblewrap's sandbox lacks (one sentence per missing optional option)."""
    exe = exe or bwrap()
    return [] if exe is None else [why for o, why in OPTIONAL.items() if o not in options(exe)]


def _isolation(exe: str) -> list[str]:
    """The namespace and privilege options of every sandbox (and of the probe)."""
    args = [exe, "--unshare-all", "--unshare-user", "--uid", str(NOBODY), "--gid", str(NOBODY)]
    if "--disable-userns" in options(exe):
        args.append("--disable-userns")
    return [*args, "--cap-drop", "ALL", "--die-with-parent", "--new-session", "--clearenv"]


def _tmpfs(exe: str, path: str, size: int = TMPFS_BYTES) -> list[str]:
    limit = ["--size", str(size)] if "--size" in options(exe) else []
    return [*limit, "--tmpfs", path]


def reachable(pid: int, inner: str) -> str:
    """The path by which the grader reaches ``inner``, a path inside the sandbox of the process
    ``pid`` (a process of the grader's pid namespace): through that process's root."""
    return f"/proc/{int(pid)}/root{inner}"


def sandbox_problem() -> str | None:
    """Why bubblewrap cannot make a sandbox on this machine (not installed, namespaces refused,
    an option it does not take, its socket folder out of the grader's reach), or None when it
    can: one trial run of a sandbox with every option a kernel's sandbox gets, whose socket folder
    the grader must reach as it reaches a kernel's (:func:`reachable`)."""
    import time

    from .parent import in_sandbox

    exe = bwrap()
    if exe is None:
        return f"bubblewrap (bwrap) is not installed; install it with: {INSTALL_HINT}"
    argv = [*_isolation(exe), *_system_binds(), "--proc", "/proc", "--dev", "/dev",
            *_tmpfs(exe, "/tmp"), *_tmpfs(exe, WORKDIR), *_tmpfs(exe, SOCKETS, SOCKET_BYTES),
            "--remount-ro", "/", "--remount-ro", "/dev",
            "--chdir", WORKDIR, "--", "/bin/sh", "-c", "read line"]
    try:
        probe = subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                                 stderr=subprocess.PIPE, text=True)
    except OSError as exc:
        return f"{exe} could not be run ({exc})"
    reached = None
    try:
        deadline = time.monotonic() + 60
        while reached is None and probe.poll() is None and time.monotonic() < deadline:
            shell = in_sandbox(probe.pid, lambda pid: os.path.basename(os.readlink(f"/proc/{pid}/exe"))
                               in ("sh", "dash", "bash"))
            if shell is not None:
                reached = os.path.isdir(reachable(shell, SOCKETS))
            else:
                time.sleep(0.02)
        _, err = probe.communicate(input="\n", timeout=60)
    except (OSError, subprocess.SubprocessError) as exc:
        probe.kill()
        return f"{exe} could not be run ({exc})"
    if probe.returncode != 0:
        return err.strip() or f"exit {probe.returncode}"
    if not reached:
        return ("the grader cannot reach a sandbox's socket folder through /proc/<pid>/root "
                "(a security module or a /proc mount option forbids it)")
    return None


def _python_roots() -> list[str]:
    """The folders the kernel's Python needs: its installation, the venv, the orientlab package."""
    import orientlab

    roots = {os.path.realpath(sys.base_prefix), os.path.realpath(sys.prefix),
             os.path.realpath(sys.exec_prefix), str(Path(orientlab.__file__).resolve().parent)}
    out = []
    for r in sorted(roots, key=len):
        if not any(r == o or r.startswith(o + os.sep) for o in out):
            out.append(r)
    return out


#: What ``orientlab.checker`` is in every grading sandbox (:mod:`orientlab.grading.inert`).
INERT_CHECKER = str(Path(__file__).resolve().parent / "inert")


def checker_folders(roots: list[str]) -> list[str]:
    """Every folder of the checker the sandbox's bound ``roots`` hold: that of the grader's own
    orientlab, and any other copy on the path (an installed one beside a checkout, say)."""
    import orientlab

    found = {Path(orientlab.__file__).resolve().parent / "checker"}
    for entry in sys.path:
        candidate = Path(entry or ".") / "orientlab" / "checker"
        if candidate.is_dir():
            found.add(candidate.resolve())
    return sorted(str(c) for c in found if c.is_dir() and str(c) != INERT_CHECKER
                  and any(str(c).startswith(root + os.sep) for root in roots))


def _system_binds() -> list[str]:
    args = ["--ro-bind", "/usr", "/usr"]
    for name in ("/bin", "/sbin", "/lib", "/lib32", "/lib64", "/libx32"):
        if os.path.islink(name):
            args += ["--symlink", os.readlink(name), name]
        elif os.path.isdir(name):
            args += ["--ro-bind", name, name]
    for name in ("/etc/ld.so.cache", "/etc/localtime", "/etc/fonts", "/etc/alternatives",
                 "/etc/matplotlibrc"):
        args += ["--ro-bind-try", name, name]
    return args


def kernel_env(limits: KernelLimits) -> dict:
    """The whole environment of a sandboxed kernel, its ``limits`` for the boot included.
    ``PYTHONPATH`` names the folder of the grader's own orientlab (bound read-only), so the kernel
    imports the same one, not another the venv may point to."""
    import orientlab

    return {
        "PYTHONPATH": str(Path(orientlab.__file__).resolve().parents[1]),
        "PATH": "/usr/local/bin:/usr/bin:/bin", "HOME": WORKDIR, "LANG": "C.UTF-8",
        "TMPDIR": "/tmp", "MPLBACKEND": "Agg", "MPLCONFIGDIR": "/tmp/matplotlib",
        "IPYTHONDIR": "/tmp/ipython", "JUPYTER_CONFIG_DIR": "/tmp/jupyter",
        "JUPYTER_DATA_DIR": "/tmp/jupyter-data", "PYTHONDONTWRITEBYTECODE": "1", "PYTHONSAFEPATH": "1",
        "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
        **limits.environment(),
    }


def _sandbox(exe: str, *, scratch: Path, sockets: Path, limits: KernelLimits) -> list[str]:
    """The bubblewrap options of a grading sandbox (everything before its command)."""
    args = _isolation(exe)
    for key, value in kernel_env(limits).items():
        args += ["--setenv", key, value]
    args += _system_binds()
    # the private tmpfs first: a Python or a venv under /tmp (a fresh clone there) is bound on top
    args += ["--proc", "/proc", "--dev", "/dev", *_tmpfs(exe, "/dev/shm"), *_tmpfs(exe, "/tmp"),
             *_tmpfs(exe, WORKDIR), *_tmpfs(exe, SOCKETS, SOCKET_BYTES)]
    roots = _python_roots()
    for root in roots:
        args += ["--ro-bind", root, root]
    # the checker's registry, references and reading code are not in the sandbox: its folder is
    # the inert stand-in's (``import orientlab`` works, ``check`` does nothing)
    for folder in checker_folders(roots):
        args += ["--ro-bind", INERT_CHECKER, folder]
    # the sandbox's own root and /dev read-only (non-recursive: /tmp, /dev/shm, the working folder
    # and the socket folder stay writable), so nothing is left in /, /etc, /home or /dev; the
    # grader's folder of connection files read-only (the kernel writes nothing to the grader's disk)
    return [*args, "--ro-bind", str(scratch), SOURCE, "--ro-bind", str(sockets), str(sockets),
            "--remount-ro", "/", "--remount-ro", "/dev", "--chdir", WORKDIR]


def _exe() -> str:
    exe = bwrap()
    if exe is None:
        raise SandboxUnavailable(f"bubblewrap (bwrap) is not installed; install it with: {INSTALL_HINT}")
    return exe


def sandbox_argv(kernel_argv: list[str], *, scratch: Path, sockets: Path, memory_mb: int,
                 file_bytes: int = MAX_FILE_BYTES) -> list[str]:
    """``kernel_argv`` (``python -m ipykernel_launcher -f CONN``) wrapped in bubblewrap."""
    exe = _exe()
    args = _sandbox(exe, scratch=scratch, sockets=sockets,
                    limits=KernelLimits(memory_mb=memory_mb, file_bytes=file_bytes))
    python, rest = kernel_argv[0], kernel_argv[1:]
    if rest[:2] == ["-m", "ipykernel_launcher"]:
        rest = rest[2:]
    argv = [*args, "--", python, "-m", "orientlab.grading.boot", SOURCE, WORKDIR, "--", *rest]
    log.debug("a kernel's sandbox of its own: %s", shlex.join(argv))
    return argv


def parent_argv(*, scratch: Path, sockets: Path, memory_mb: int,
                file_bytes: int = MAX_FILE_BYTES) -> list[str]:
    """One student's sandbox, the same as a kernel's, running the pre-imported parent
    (:mod:`orientlab.grading.parent`) that forks a kernel per notebook."""
    exe = _exe()
    args = _sandbox(exe, scratch=scratch, sockets=sockets,
                    limits=KernelLimits(memory_mb=memory_mb, file_bytes=file_bytes))
    argv = [*args, "--", os.path.abspath(sys.executable), "-m", "orientlab.grading.parent"]
    log.debug("a student's sandbox: %s", shlex.join(argv))
    return argv
