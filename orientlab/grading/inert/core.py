"""The checker's entry points in a grading sandbox: they judge nothing and cost nothing."""


def check(exercise_id=None, answer=None, *args, **kwargs):
    """In a grading kernel a check cell does nothing: the grader reads the answer itself."""
    return None


def quiet_check(exercise_id=None, answer=None, *args, **kwargs):
    """No verdict here (falsy): :func:`orientlab.notebook.reveal` shows its note."""
    return None


def exercises():
    """The registry is not in a grading sandbox."""
    return []


def reset_attempts():
    """Nothing to forget."""
    return None


__all__ = ["check", "exercises", "quiet_check", "reset_attempts"]
