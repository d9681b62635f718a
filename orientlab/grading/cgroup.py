"""A control group per grading kernel, where the grader may create one: a limit on the number of
processes and on the memory of *all* the kernel's processes together.

``RLIMIT_NPROC`` does not bind processes whose uid outside their user namespace is root (the
usual case when an instructor's container grades as root), and ``RLIMIT_AS`` is per process, so
neither alone stops a fork bomb or a kernel that spreads its memory over many processes.  The
pids and memory controllers do.  cgroup v2 (a ``pids.max`` / ``memory.max`` pair) and cgroup v1
(``pids.max`` / ``memory.limit_in_bytes``) are both used where writable; where neither is, the
per-process limits are all that hold (README, threat model).
"""

from __future__ import annotations

import os
import secrets
import signal
import time
from pathlib import Path

ROOT = Path("/sys/fs/cgroup")


def _v2_root() -> Path | None:
    for base in (ROOT, ROOT / "unified"):
        if (base / "cgroup.controllers").exists():
            ctrl = (base / "cgroup.controllers").read_text().split()
            if "pids" in ctrl and os.access(base, os.W_OK):
                return base
    return None


class KernelGroup:
    """The groups one kernel runs in; ``enter`` (in the child, before exec) joins them."""

    def __init__(self, max_processes: int, memory_mb: int):
        self.dirs: list[Path] = []
        name = f"orientlab-{os.getpid()}-{secrets.token_hex(4)}"
        v1 = {"pids": ("pids.max", str(max_processes))}
        if memory_mb:
            v1["memory"] = ("memory.limit_in_bytes", str(memory_mb * 1024 * 1024))
        for controller, (knob, value) in v1.items():
            base = ROOT / controller
            if base.is_dir() and (base / "tasks").exists() and os.access(base, os.W_OK):
                self._make(base / name, {knob: value})
        if not self.dirs:
            base = _v2_root()
            if base is not None:
                knobs = {"pids.max": str(max_processes)}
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
