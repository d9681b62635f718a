"""The grader's safe file handling: read a submitted file without following it, copy an
assignment's data files into a kernel's folder, and remove the scratch folders of grading runs
(whatever a kernel left in them, and those of a run that was killed).

Nothing here runs student code; :mod:`orientlab.grading.kernel` and :mod:`orientlab.grading.grade`
use it (and :mod:`orientlab.grading.kernel` still offers each name, for scripts that import it
from there).
"""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import tempfile
from pathlib import Path

from .cgroup import alive

#: Largest data file copied into the kernel's folder (bytes); larger ones are left out.
MAX_COPIED_FILE = 20 * 1024 * 1024


def read_regular(path: Path, limit: int) -> bytes:
    """The bytes of ``path`` if it is a regular file (never following a symlink) of at most
    ``limit`` bytes; OSError with a short reason otherwise.  What is read is what is hashed and
    graded: the file is read once."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    try:
        fd = os.open(path, flags)
    except OSError as exc:
        if os.path.islink(path):
            raise OSError("a symlink, not a file") from None
        raise OSError(exc.strerror or "cannot be opened") from None
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode):
            raise OSError("not a regular file")
        if st.st_size > limit:
            raise OSError(f"larger than {limit // 1_000_000} MB")
        data = f.read(limit + 1)
    if len(data) > limit:
        raise OSError(f"larger than {limit // 1_000_000} MB")
    return data


def copy_data_files(src: Path, dst: Path, names) -> list[str]:
    """Copy the files ``names`` of a student's folder (regular files only, never through a
    symlink, each at most MAX_COPIED_FILE) into ``dst``; returns the names left out."""
    left_out = []
    dst.mkdir(parents=True, exist_ok=True)
    for name in names:
        try:
            (dst / name).write_bytes(read_regular(src / name, MAX_COPIED_FILE))
        except OSError:
            left_out.append(name)
    return left_out


#: The scratch folders of grading runs are ``<TMPDIR>/orientlab-grade-<pid of the grader>-*``.
SCRATCH_PREFIX = "orientlab-grade-"


def remove_tree(path: Path) -> None:
    """Remove ``path`` whatever a kernel left in it (``rm -rf`` where the tree is too deep for
    shutil's recursion)."""
    try:
        shutil.rmtree(path, ignore_errors=True)
    except RecursionError:
        subprocess.run(["rm", "-rf", "--one-file-system", "--", str(path)], check=False,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def remove_stale_scratch(tmp: Path | None = None) -> int:
    """Remove the scratch folders of grading runs that were killed (their grader process is
    gone); how many there were."""
    tmp = Path(tmp or tempfile.gettempdir())
    removed = 0
    for entry in [*tmp.glob(f"{SCRATCH_PREFIX}*"), *Path("/tmp").glob(f"{SCRATCH_PREFIX}*")]:
        pid = entry.name[len(SCRATCH_PREFIX):].split("-")[0]
        if pid.isdigit() and entry.is_dir() and not entry.is_symlink() and not alive(int(pid)):
            remove_tree(entry)
            removed += 1
    return removed
