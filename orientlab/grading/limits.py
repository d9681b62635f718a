"""The resource limits of a grading kernel, written once: :class:`KernelLimits`.

Three places give a kernel its limits, all from this class: the sandbox's environment hands them
to the boot (:func:`orientlab.grading.sandbox.kernel_env`, :meth:`KernelLimits.environment`), the
boot and the pre-imported parent set them inside the sandbox before any student code
(:func:`orientlab.grading.boot.apply_limits`, :meth:`KernelLimits.from_environment`), and a
kernel without a sandbox gets them in its preexec (``orientlab.grading.kernel._limits``).
What holds for all the kernel's processes together (the control groups) is in
:mod:`orientlab.grading.cgroup`.
"""

from __future__ import annotations

import os
import resource
from dataclasses import dataclass

#: Largest file a kernel may write (bytes): a submission cannot fill the disk with one file.
MAX_FILE_BYTES = 512 * 1024 * 1024
#: Processes the kernel's uid may have (the sandbox's 65534 inside its namespace, or ``--run-as``).
MAX_PROCESSES = 64

#: The variables of the sandbox's environment that carry the limits to the boot (which removes them).
_ENVIRONMENT = {"memory_mb": "ORIENTLAB_BOOT_MEMORY_MB", "processes": "ORIENTLAB_BOOT_NPROC",
                "file_bytes": "ORIENTLAB_BOOT_FSIZE"}


@dataclass(frozen=True)
class KernelLimits:
    """What one grading kernel may use, per process: ``memory_mb`` of address space (0: no limit),
    ``processes`` for its uid, files of at most ``file_bytes``; never a core dump."""

    memory_mb: int = 0
    processes: int = MAX_PROCESSES
    file_bytes: int = MAX_FILE_BYTES

    def rlimits(self, *, own_uid: bool, sandboxed: bool) -> list[tuple[int, int]]:
        """The ``(resource, value)`` pairs to set, soft and hard alike: address space (where there is
        a memory limit), no core dumps, file size; the process count only where the kernel runs as
        a uid of its own (``own_uid``: the count is per uid, and the grader's own uid has other
        processes); in the sandbox (``sandboxed``) also no POSIX message queues, which outlive a
        kernel unseen.

        >>> import resource
        >>> dict(KernelLimits(256).rlimits(own_uid=False, sandboxed=False))[resource.RLIMIT_AS]
        268435456
        """
        pairs = [(resource.RLIMIT_AS, int(self.memory_mb) * 1024 * 1024)] if self.memory_mb else []
        if own_uid:
            pairs.append((resource.RLIMIT_NPROC, int(self.processes)))
        pairs += [(resource.RLIMIT_CORE, 0), (resource.RLIMIT_FSIZE, int(self.file_bytes))]
        if sandboxed:
            pairs.append((resource.RLIMIT_MSGQUEUE, 0))
        return pairs

    def environment(self) -> dict[str, str]:
        """The limits as the sandbox's environment hands them to the boot."""
        return {_ENVIRONMENT["memory_mb"]: str(int(self.memory_mb or 0)),
                _ENVIRONMENT["processes"]: str(int(self.processes)),
                _ENVIRONMENT["file_bytes"]: str(int(self.file_bytes))}

    @classmethod
    def from_environment(cls, environ=None) -> KernelLimits:
        """The limits :meth:`environment` put in ``environ`` (by default ``os.environ``), removed
        from it; a variable that is not there gives the default."""
        environ = os.environ if environ is None else environ
        default = cls()
        return cls(memory_mb=int(environ.pop(_ENVIRONMENT["memory_mb"], "0") or 0),
                   processes=int(environ.pop(_ENVIRONMENT["processes"], str(default.processes))),
                   file_bytes=int(environ.pop(_ENVIRONMENT["file_bytes"], str(default.file_bytes))))
