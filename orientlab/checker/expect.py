"""For CI only: with ``ORIENTLAB_EXPECT`` set to a status (``correct`` for the source notebooks,
``not-attempted`` for the release), a check whose status differs raises AssertionError, so
nbval fails the notebook."""

from __future__ import annotations

import os

#: The environment variable that names the status every check must have.
VARIABLE = "ORIENTLAB_EXPECT"


def enforce(ex, res) -> None:
    """Raise AssertionError if :data:`VARIABLE` is set and ``res`` (of exercise ``ex``) has
    another status."""
    expected = os.environ.get(VARIABLE)
    if expected and res.status != expected:
        raise AssertionError(f"{VARIABLE}={expected}: {ex.id} is {res.status}: {res.message}")
