"""The course secret: the seed of the hidden grading inputs.

``orientlab release`` and ``orientlab grade`` create it when it does not exist (32 random bytes,
hex, mode 0600) and read it otherwise.  It never goes into a release, the package or a feedback
file: students see only the public inputs, so a table of public outputs, or an answer that
detects the checker's inputs, scores nothing on the hidden ones.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import secrets
from pathlib import Path

#: Where the instructor's secret lives unless --secret says otherwise.
DEFAULT_SECRET = "course.secret"


class SecretError(RuntimeError):
    """The secret file exists but cannot be used."""


def load_or_create(path) -> tuple[bytes, bool]:
    """``(secret, created)``: the secret in ``path``, made first if the file does not exist."""
    p = Path(path)
    if not p.exists():
        p.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(p, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w") as f:
            f.write(secrets.token_hex(32) + "\n")
        created = True
    else:
        created = False
    try:
        text = p.read_text().strip()
    except (OSError, UnicodeDecodeError) as exc:
        raise SecretError(f"cannot read the course secret {p}: {exc}") from None
    if len(text) < 32:
        raise SecretError(f"the course secret {p} is too short ({len(text)} characters; expected the "
                          "64 hex digits orientlab made). Delete it to make a new one.")
    return text.encode(), created


def submission_key(secret: bytes, content: bytes) -> bytes:
    """The seed of one submission's hidden inputs: an HMAC of its content under the course
    secret.  The same file always gets the same inputs (a re-run gives the same grade); any other
    file gets others, so hidden inputs learned from one submission are no use in the next."""
    digest = hashlib.sha256(content).digest()
    return hmac.new(secret, b"orientlab-submission:" + digest, hashlib.sha256).hexdigest().encode()
