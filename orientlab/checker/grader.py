"""The grader's entry into the checker: judge what a grading kernel read back, exercise by
exercise, with the same judge as a notebook's ``check()``."""

from __future__ import annotations

from .judging import judge
from .probes import CallTimeout, time_limit
from .result import result

#: Seconds the grader spends judging one exercise (sympy proofs of hostile expressions).
JUDGE_SECONDS = 30


def judge_payload(exercises, payload, reason: str, secret: bytes | None = None) -> list[dict]:
    """Results (as dicts) of a notebook's exercises from what the grading kernel read back
    (``payload``: exercise id -> the JSON form of its Reading).

    The grader's entry into the same :func:`judge` as a notebook's ``check()``, on the public and
    the hidden inputs.  Whatever the payload holds, each exercise costs at most
    :data:`JUDGE_SECONDS` and only itself; an exercise missing from it is "invalid", with
    ``reason`` (why the notebook did not finish) as the message.
    """
    out = []
    for ex in exercises:
        reading = payload.get(ex.id) if isinstance(payload, dict) else None
        if type(reading) is not dict:
            why = reason or "the answer could not be read back"
            out.append(result(ex, "invalid", f"Not graded: {why}.").to_dict())
            continue
        try:
            with time_limit(JUDGE_SECONDS):
                res = judge(ex, reading, probes=ex.all_probes(secret), secret=secret).to_dict()
        except (Exception, CallTimeout) as exc:  # noqa: BLE001, B030 - costs only this exercise
            res = result(ex, "invalid", f"The answer could not be judged ({type(exc).__name__}).").to_dict()
        out.append(res)
    return out
