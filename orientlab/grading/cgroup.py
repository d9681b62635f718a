"""The control groups the grader creates where it may (root with a writable ``/sys/fs/cgroup``):
one per student's sandbox (the pre-imported parent and the kernels it forks,
:class:`orientlab.grading.parent.Parent`), and one per kernel that runs without it (a sandbox of
its own, or ``--run-as``); each limits the number of processes, the memory and the CPU (one core)
of *all* its processes together.

``RLIMIT_NPROC`` does not bind processes whose uid outside their user namespace is root (the
usual case when an instructor's container grades as root), and ``RLIMIT_AS`` is per process, so
neither alone stops a fork bomb or a kernel that spreads its memory over many processes.  The
pids and memory controllers do; the cpu controller keeps a kernel's many busy processes from
starving the kernel of another student beside it (``--jobs 2``).  cgroup v2 (``pids.max``,
``memory.max``, ``cpu.max``) and cgroup v1 (``pids.max``, ``memory.limit_in_bytes``,
``cpu.cfs_quota_us``) are both used where writable; where neither is, the per-process limits are
all that hold (docs/threat-model.md).  Groups a killed run left behind are removed by the next
(:func:`remove_stale`).
"""

from __future__ import annotations

import os
import secrets
import signal
import time
from pathlib import Path

ROOT = Path("/sys/fs/cgroup")
#: Each group, all its processes together, gets at most one CPU (a quota of one period per
#: period): a kernel with 56 busy processes cannot take the CPU from the student beside it.
CPU_PERIOD_US = 100_000


def _v2_root() -> Path | None:
    for base in (ROOT, ROOT / "unified"):
        if (base / "cgroup.controllers").exists():
            ctrl = (base / "cgroup.controllers").read_text().split()
            if "pids" in ctrl and os.access(base, os.W_OK):
                return base
    return None


class KernelGroup:
    """The groups one sandbox (a student's parent and its kernels) or one kernel runs in;
    ``enter`` (in the child, before exec) joins them."""

    def __init__(self, max_processes: int, memory_mb: int):
        self.dirs: list[Path] = []
        name = f"orientlab-{os.getpid()}-{secrets.token_hex(4)}"
        v1 = {"pids": ("pids.max", str(max_processes)), "cpu": ("cpu.cfs_quota_us", str(CPU_PERIOD_US))}
        if memory_mb:
            v1["memory"] = ("memory.limit_in_bytes", str(memory_mb * 1024 * 1024))
        for controller, (knob, value) in v1.items():
            base = ROOT / controller
            if base.is_dir() and (base / "tasks").exists() and os.access(base, os.W_OK):
                self._make(base / name, {knob: value})
        if not self.dirs:
            base = _v2_root()
            if base is not None:
                knobs = {"pids.max": str(max_processes), "cpu.max": f"{CPU_PERIOD_US} {CPU_PERIOD_US}"}
                if memory_mb:
                    knobs["memory.max"] = str(memory_mb * 1024 * 1024)
                self._make(base / name, knobs)
        self.limits = [d.parent.name if d.parent != ROOT else "v2" for d in self.dirs]

    def _make(self, path: Path, knobs: dict) -> None:
        try:
            path.mkdir()
        except OSError:
            return
        try:
            for knob, value in knobs.items():
                if (path / knob).exists():
                    (path / knob).write_text(value)
        except OSError:
            path.rmdir()
            return
        self.dirs.append(path)

    def enter(self) -> None:
        """Join the groups (call in the kernel's process before it starts anything)."""
        pid = str(os.getpid())
        for d in self.dirs:
            (d / "cgroup.procs").write_text(pid)

    def close(self) -> None:
        """Kill whatever is left in the groups and remove them."""
        for d in self.dirs:
            _empty_and_remove(d)


def _empty_and_remove(d: Path) -> None:
    """SIGKILL every process in the group ``d`` (until none is left, at most ~1 s), then remove it."""
    for _ in range(20):
        try:
            pids = [int(p) for p in (d / "cgroup.procs").read_text().split()]
        except OSError:
            break
        if not pids:
            break
        for p in pids:
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass
        time.sleep(0.05)
    try:
        d.rmdir()
    except OSError:
        pass


#: What is not bounded for a kernel without each controller (said by ``orientlab grade``).
WITHOUT = {
    "pids": "the number of a kernel's processes (RLIMIT_NPROC holds only where the grader is not root)",
    "memory": "the memory of a kernel's processes together (each process has its own --memory limit)",
    "cpu": "a kernel's share of the CPU (a kernel with many busy processes slows the one beside it)",
}


def unbounded(memory_mb: int) -> list[str]:
    """What the kernels' control groups cannot bound here (one phrase per missing controller)."""
    group = KernelGroup(64, memory_mb or 1024)        # limits of a probe group: any will do
    try:
        have = set()
        for d in group.dirs:
            if d.parent != ROOT and d.parent.name in WITHOUT:
                have.add(d.parent.name)
            else:
                have |= {c for c, knob in (("pids", "pids.max"), ("memory", "memory.max"),
                                           ("cpu", "cpu.max")) if (d / knob).exists()}
    finally:
        group.close()
    return [why for c, why in WITHOUT.items() if c not in have]



def remove_stale() -> int:
    """Kill what is left in, and remove, the groups of grading runs that were killed (their grader
    process is gone); how many there were."""
    removed = 0
    bases = [ROOT / c for c in ("pids", "memory", "cpu")] + [b for b in (_v2_root(),) if b]
    for base in bases:
        for d in base.glob("orientlab-*") if base.is_dir() else ():
            pid = d.name.split("-")[1] if d.name.count("-") >= 2 else ""
            if not pid.isdigit() or alive(int(pid)):
                continue
            _empty_and_remove(d)
            removed += not d.exists()
    return removed


def alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True
