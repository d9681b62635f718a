"""The limits a grading kernel gets, pinned as they reach it: one :class:`KernelLimits` gives them
to the sandbox's environment, the boot (and the pre-imported parent) and the preexec of a kernel
without a sandbox, and each of these is checked by what a process started there reads back from
``/proc/self/limits``; the tests marked ``kernel`` read them with ``resource.getrlimit`` inside
real grading kernels (forked by a student's parent, in a sandbox of its own, unsandboxed)."""

import os
import resource
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
from helpers import CELL_TIMEOUT, NB, source

from orientlab.checker import REGISTRY
from orientlab.grading import kernel, sandbox
from orientlab.grading.limits import KernelLimits

MB = 1024 * 1024
#: What a kernel sandboxed with ``--memory 2048`` gets (soft, hard), by rlimit: today's values.
SANDBOXED = {"RLIMIT_AS": (2048 * MB, 2048 * MB), "RLIMIT_NPROC": (64, 64), "RLIMIT_CORE": (0, 0),
             "RLIMIT_FSIZE": (512 * MB, 512 * MB), "RLIMIT_MSGQUEUE": (0, 0)}
#: ``/proc/self/limits``' name of each.
PROC_NAMES = {"RLIMIT_AS": "Max address space", "RLIMIT_NPROC": "Max processes",
              "RLIMIT_CORE": "Max core file size", "RLIMIT_FSIZE": "Max file size",
              "RLIMIT_MSGQUEUE": "Max msgqueue size"}


def _own(name):
    return resource.getrlimit(getattr(resource, name))


def unsandboxed(run_as=False) -> dict:
    """What a kernel without a sandbox gets: no message queue limit, and the process count only as
    an unprivileged uid of its own; the rest as in the sandbox."""
    want = dict(SANDBOXED)
    want["RLIMIT_MSGQUEUE"] = _own("RLIMIT_MSGQUEUE")
    if not run_as:
        want["RLIMIT_NPROC"] = _own("RLIMIT_NPROC")
    return want


def _read_limits(text: str) -> dict:
    """``/proc/self/limits`` as {rlimit name: (soft, hard)} (``unlimited`` as RLIM_INFINITY)."""
    rows = {line[:26].strip(): line[26:].split()[:2] for line in text.splitlines()[1:]}
    value = lambda v: resource.RLIM_INFINITY if v == "unlimited" else int(v)  # noqa: E731
    return {name: tuple(map(value, rows[PROC_NAMES[name]])) for name in PROC_NAMES}


def test_the_limits_are_todays():
    assert KernelLimits() == KernelLimits(memory_mb=0, processes=64, file_bytes=512 * MB)
    assert kernel.MAX_FILE_BYTES == 512 * MB and sandbox.MAX_PROCESSES == 64
    names = {getattr(resource, n): n for n in SANDBOXED}
    sandboxed = KernelLimits(2048).rlimits(own_uid=True, sandboxed=True)
    assert {names[r]: (v, v) for r, v in sandboxed} == SANDBOXED
    plain = KernelLimits(2048).rlimits(own_uid=False, sandboxed=False)
    assert {names[r] for r, _ in plain} == {"RLIMIT_AS", "RLIMIT_CORE", "RLIMIT_FSIZE"}
    assert resource.RLIMIT_AS not in dict(KernelLimits(0).rlimits(own_uid=True, sandboxed=True))


@pytest.mark.skipif(sandbox.bwrap() is None, reason=f"needs bubblewrap: {sandbox.INSTALL_HINT}")
@pytest.mark.parametrize("which", ["kernel", "parent"])
def test_the_sandbox_hands_the_boot_todays_limits(which):
    folders = dict(scratch=Path("/tmp"), sockets=Path("/tmp"), memory_mb=2048,
                   file_bytes=kernel.MAX_FILE_BYTES)
    argv = (sandbox.sandbox_argv(["python", "-m", "ipykernel_launcher", "-f", "k.json"], **folders)
            if which == "kernel" else sandbox.parent_argv(**folders))
    env = {argv[i + 1]: argv[i + 2] for i, a in enumerate(argv) if a == "--setenv"}
    assert {k: v for k, v in env.items() if k.startswith("ORIENTLAB_BOOT_")} == {
        "ORIENTLAB_BOOT_MEMORY_MB": "2048", "ORIENTLAB_BOOT_NPROC": "64",
        "ORIENTLAB_BOOT_FSIZE": str(512 * MB)}


def test_the_boot_sets_the_limits_the_sandbox_hands_it_and_removes_them():
    """What the boot (and the parent, which calls the same function) sets from the sandbox's
    environment, read by a program it then becomes."""
    env = {k: v for k, v in sandbox.kernel_env(KernelLimits(memory_mb=2048)).items()
           if k.startswith("ORIENTLAB_BOOT_")}
    code = ("import os\nfrom orientlab.grading import boot\nboot.apply_limits()\n"
            "assert not [k for k in os.environ if k.startswith('ORIENTLAB_BOOT_')]\n"
            "os.execv('/bin/cat', ['cat', '/proc/self/limits'])")
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True,
                         text=True, check=True)
    assert _read_limits(out.stdout) == SANDBOXED


def test_without_the_sandbox_the_preexec_sets_todays_limits():
    out = subprocess.run(["/bin/cat", "/proc/self/limits"], preexec_fn=kernel._limits(2048),
                         capture_output=True, text=True, check=True)
    assert _read_limits(out.stdout) == unsandboxed()


@pytest.mark.skipif(os.geteuid() != 0, reason="runs a process as uid 65534: needs root")
def test_run_as_also_limits_the_processes_of_the_uid():
    out = subprocess.run(["/bin/sh", "-c", "id -u; cat /proc/self/limits"],
                         preexec_fn=kernel._limits(2048, 65534), capture_output=True, text=True,
                         check=True, cwd="/")
    uid, limits = out.stdout.split("\n", 1)
    assert uid == "65534"
    assert _read_limits(limits) == unsandboxed(run_as=True)


#: The answer cell of the notebook graded below: R_x is right only where the kernel's limits are
#: those wanted (else the cell says which are not, in the error the grader records).
LIMITS_CELL = '''
import resource
_want = {want!r}
_off = {{k: resource.getrlimit(getattr(resource, k)) for k in _want}}
_off = {{k: v for k, v in _off.items() if v != tuple(_want[k])}}
if _off:
    raise ValueError(repr(_off))
R_x = S.rot_x()
'''


def _graded_with(want: dict, tmp_path, **how) -> dict:
    cells = [next(c.source for c in source(NB).cells if c.cell_type == "code"), LIMITS_CELL.format(want=want)]
    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(c) for c in cells])
    report = kernel.run_notebook(nb, tmp_path, [REGISTRY["principal.rot_x"]], cell_timeout=CELL_TIMEOUT,
                                 timeout=180, memory_mb=2048, notebook_name=NB, **how)
    assert not report.reasons, report.reasons
    return report.payload["principal.rot_x"]


needs_bwrap = pytest.mark.skipif(sandbox.bwrap() is None, reason=f"needs bubblewrap: {sandbox.INSTALL_HINT}")


@pytest.mark.kernel
@needs_bwrap
def test_a_kernel_forked_by_the_students_parent_has_todays_limits(tmp_path):
    from orientlab.grading.parent import Parent

    with Parent(2048, kernel.MAX_FILE_BYTES, sandbox.MAX_PROCESSES) as parent:
        item = _graded_with(SANDBOXED, tmp_path, sandboxed=True, parent=parent)
    assert not item.get("missing"), item


@pytest.mark.kernel
@needs_bwrap
def test_a_kernel_in_a_sandbox_of_its_own_has_todays_limits(tmp_path):
    item = _graded_with(SANDBOXED, tmp_path, sandboxed=True)
    assert not item.get("missing"), item


@pytest.mark.kernel
def test_a_kernel_without_a_sandbox_has_todays_limits(tmp_path):
    item = _graded_with(unsandboxed(), tmp_path, sandboxed=False)
    assert not item.get("missing"), item
