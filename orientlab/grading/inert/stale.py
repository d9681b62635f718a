"""The stale-answer watch of a check cell: nothing to watch where check() judges nothing."""


def watch(shell=None, variables=()):
    """No hooks in a grading kernel (the grader names a failed answer cell itself)."""
    return None
