"""Seconds from `git clone` to the JupyterLab URL of `make lab`, as a newcomer on a new machine
meets them: a fresh clone, no package caches (UV_NO_CACHE, PIP_NO_CACHE_DIR), with uv (the
default) and with plain pip (INSTALLER=pip).

    python3 bench/time_to_lab.py            # both installers, one run each
    python3 bench/time_to_lab.py pip        # one of them

Needs the network (PyPI); prints one line per installer.
"""

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def time_to_url(installer: str) -> float:
    work = Path(tempfile.mkdtemp(prefix=f"orientlab-lab-{installer}-"))
    env = {**os.environ, "UV_NO_CACHE": "1", "PIP_NO_CACHE_DIR": "1"}
    start = time.monotonic()
    try:
        subprocess.run(["git", "clone", "-q", str(ROOT), str(work / "orientlab")], check=True)
        proc = subprocess.Popen(["make", "lab", f"INSTALLER={installer}",
                                 f"LAB_ARGS=--port={free_port()} --ip=127.0.0.1"],
                                cwd=work / "orientlab", env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, text=True, start_new_session=True)
        try:
            for line in proc.stdout:
                if re.search(r"http://\S+/lab\?token=", line):
                    return time.monotonic() - start
            raise RuntimeError(f"make lab ended without printing the URL (exit {proc.wait()})")
        finally:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(30)
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    for installer in sys.argv[1:] or ["uv", "pip"]:
        print(f"{installer}: {time_to_url(installer):.0f} s from git clone to the JupyterLab URL")
