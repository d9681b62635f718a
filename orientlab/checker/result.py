"""The outcome of one check: what the student sees under a check cell."""

from __future__ import annotations

import html
import re
from dataclasses import dataclass, field

STATUSES = ("correct", "incorrect", "not-attempted", "invalid")

#: The mark of each status, so that it reads without colour (the check cell, the feedback, the
#: class report's tables).
STATUS_ICONS = {"correct": "\u2714", "incorrect": "\u2718", "not-attempted": "\u25cb", "invalid": "?"}

_STYLE = {status: (bg, fg, f"{STATUS_ICONS[status]} {words}") for status, (bg, fg, words) in {
    "correct": ("#e6f4ea", "#1e7e34", "Correct"),
    "incorrect": ("#fdecea", "#b02a37", "Not yet"),
    "not-attempted": ("#f1f3f5", "#495057", "Not attempted"),
    "invalid": ("#fff4e5", "#a15c00", "Cannot read the answer"),
}.items()}


def _inline_code(text: str) -> str:
    """HTML of a message: escaped, with `code` spans shown as code instead of literal backticks."""
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(text))


@dataclass(frozen=True)
class Result:
    """The checker's verdict on one answer.

    Attributes
    ----------
    exercise_id : str
    status : {"correct", "incorrect", "not-attempted", "invalid"}
    score, max_score : float
    message : str
        What is right or wrong, in plain words; never the reference answer.
    diagnosis : str or None
        The key of the misconception recognised (e.g. ``"transpose"``), if any.
    notes : tuple of str
        Extra remarks that do not change the verdict (e.g. on the double cover).
    review : str or None
        Why a person should look at this answer although the verdict stands (grading only: right
        on every public input, off by a little on a hidden one).

    ``bool(result)`` is True only when the answer is correct.
    """

    exercise_id: str
    status: str
    score: float
    max_score: float
    message: str
    diagnosis: str | None = None
    notes: tuple = field(default_factory=tuple)
    review: str | None = None

    def __post_init__(self):
        if self.status not in STATUSES:
            raise ValueError(f"status must be one of {STATUSES}, got {self.status!r}")

    def __bool__(self) -> bool:
        return self.status == "correct"

    def _text(self) -> str:
        lines = [self.message, *self.notes]
        return "\n".join(line for line in lines if line)

    def __str__(self) -> str:
        head = _STYLE[self.status][2]
        return f"{head} [{self.exercise_id}] {self.score:g}/{self.max_score:g}\n{self._text()}"

    __repr__ = __str__

    def _repr_html_(self) -> str:
        bg, fg, head = _STYLE[self.status]
        body = "".join(f"<p style='margin:0.3em 0'>{_inline_code(line)}</p>"
                       for line in (self.message, *self.notes) if line)
        return (
            f"<div class='orientlab-result' role='status' style='background:{bg};color:#1a1a1a;"
            f"border-left:4px solid {fg};padding:0.5em 0.8em;margin:0.3em 0;font-family:sans-serif'>"
            f"<b style='color:{fg}'>{head}</b> "
            f"<span style='color:#444'>{html.escape(self.exercise_id)} &middot; "
            f"{self.score:g}/{self.max_score:g} points</span>{body}</div>"
        )

    def to_dict(self) -> dict:
        """Plain data (for the gradebook and feedback files)."""
        return {
            "exercise_id": self.exercise_id,
            "status": self.status,
            "score": self.score,
            "max_score": self.max_score,
            "message": self.message,
            "diagnosis": self.diagnosis,
            "notes": list(self.notes),
            "review": self.review,
        }


def hint_for(ex, attempt: int, diag=None) -> str:
    """The hint under a wrong answer: none at the first wrong attempt, the first level at the
    second, the stronger level from the third on (notebook 00: "a hint follows, then a stronger
    one").  For a named mistake (``diag``, or a tuple of the two named together) its own two
    levels; otherwise the exercise's hints in turn."""
    if attempt < 2:
        return ""
    strong = attempt >= 3
    named = tuple(d for d in (diag if isinstance(diag, tuple) else (diag,)) if d is not None and d.hint)
    if named:
        texts = [(d.stronger_hint or d.hint) if strong else d.hint for d in named]
    elif ex.hints:
        texts = [ex.hints[min(attempt - 2, len(ex.hints) - 1)]]
    else:
        return ""
    return ("Stronger hint: " if strong else "Hint: ") + " And: ".join(texts)


def result(ex, status, message, diagnosis=None, notes=(), attempt=0, diag=None, review=None) -> Result:
    """A Result for exercise ``ex``: full points when correct, the hint appended when incorrect."""
    score = float(ex.points) if status == "correct" else 0.0
    notes = tuple(notes)
    if status == "incorrect":
        hint = hint_for(ex, attempt, diag)
        if hint:
            notes = notes + (hint,)
    return Result(ex.id, status, score, float(ex.points), message, diagnosis, notes, review)
