"""No check makes a Result in a grading sandbox."""


class Result:
    """The checker's verdict: never made in a grading kernel (``check`` returns None there)."""
