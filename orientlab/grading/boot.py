"""Inside a grading sandbox: copy the submission into the private working folder, set the limits,
then become the kernel (``python -m orientlab.grading.boot SRC DST -- -f CONNECTION_FILE``).

Runs as uid 65534 in the sandbox's own namespaces, before any student code; see
:mod:`orientlab.grading.sandbox`.  The pre-imported parent (:mod:`orientlab.grading.parent`) sets
the same limits and becomes each kernel the same way, in a forked child.
"""

from __future__ import annotations

import os
import resource
import shutil
import sys

from .limits import KernelLimits


def _limit(which, value):
    try:
        resource.setrlimit(which, (value, value))
    except (ValueError, OSError):
        soft, hard = resource.getrlimit(which)
        resource.setrlimit(which, (min(value, hard) if hard >= 0 else value, hard))


def apply_limits() -> None:
    """The limits the sandbox's environment names (``ORIENTLAB_BOOT_*``, removed from it:
    :meth:`KernelLimits.from_environment`): address space per process, processes, file size; no
    core dumps, no POSIX message queues (:meth:`KernelLimits.rlimits`). Each is lowered to the hard
    limit the sandbox already has where it cannot be set."""
    for which, value in KernelLimits.from_environment().rlimits(own_uid=True, sandboxed=True):
        _limit(which, value)


def become_kernel(kernel_args: list[str], workdir: str) -> None:
    """Start ipykernel in ``workdir`` with ``kernel_args`` (``-f CONNECTION_FILE``); returns when
    the kernel exits."""
    os.chdir(workdir)
    # neither the working folder nor ``-m``'s current folder is on the path: a ``getopt.py``
    # written there shadows nothing (PYTHONSAFEPATH does this on 3.11+, IPython's ignore_cwd too)
    sys.path[:] = [p for p in sys.path if p not in ("", ".", workdir, os.getcwd())]
    # no input history: nothing to keep, and its saving thread is one more a fork bomb can starve
    sys.argv = ["ipykernel_launcher", *kernel_args, "--IPKernelApp.ignore_cwd=True",
                "--HistoryManager.enabled=False"]
    from ipykernel import kernelapp

    kernelapp.launch_new_instance()


def main(argv: list[str]) -> None:
    src, dst, sep, *kernel_args = argv
    if sep != "--":
        raise SystemExit("usage: python -m orientlab.grading.boot SRC DST -- KERNEL ARGS")
    shutil.copytree(src, dst, symlinks=True, dirs_exist_ok=True)
    apply_limits()
    become_kernel(kernel_args, dst)


if __name__ == "__main__":
    main(sys.argv[1:])
