"""How often each exercise was answered wrong in this kernel: the level of the next hint
(:func:`orientlab.checker.result.hint_for`)."""

from __future__ import annotations

_attempts: dict[str, int] = {}


def reset_attempts() -> None:
    """Forget how often each exercise was tried (hints start again from the first)."""
    _attempts.clear()


def this_attempt(exercise_id: str) -> int:
    """The number of the attempt being checked now: 1 after no wrong one."""
    return _attempts.get(exercise_id, 0) + 1


def count_wrong(exercise_id: str, attempt: int) -> None:
    """Remember that ``attempt`` was wrong: the next one gets the next hint."""
    _attempts[exercise_id] = attempt
