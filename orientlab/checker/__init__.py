"""The student-side checker: ``check(exercise_id, answer)`` and the exercise registry."""

from .core import check, exercises, reset_attempts
from .exercises import REGISTRY
from .result import Result

__all__ = ["check", "exercises", "reset_attempts", "Result", "REGISTRY"]
