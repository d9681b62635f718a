"""The student's entry point: ``check(exercise_id, answer)`` in a notebook, the first half of the
one judging path (:mod:`orientlab.checker.core`) run in the student's kernel, then the judge."""

from __future__ import annotations

from . import stale
from .attempts import count_wrong, this_attempt
from .exercises import REGISTRY, Exercise, dependencies
from .expect import enforce
from .judging import judge
from .probes import read_answer
from .reading import Reading
from .result import Result, result
from .vocabulary import INVALID


def _exercise(exercise_id) -> Exercise:
    if type(exercise_id) is not str or exercise_id not in REGISTRY:
        known = ", ".join(REGISTRY)
        raise ValueError(f"Unknown exercise id {exercise_id!r}; the exercises are: {known}")
    return REGISTRY[exercise_id]


def _read_and_judge(ex: Exercise, answer, attempt: int = 0) -> Result:
    """Read ``answer`` here on the public inputs, then judge it: the notebook half of the path.
    An answer whose defining cell last raised is not judged (it is an older value)."""
    why = stale.failed(ex.variable)
    if why:
        return result(ex, "invalid", f"`{ex.variable}` still holds an older value: the last run of the "
                      f"cell that defines it failed ({why}). Fix that cell, run it, then this check.")
    probes = ex.all_probes()
    try:
        reading = read_answer(answer, ex.kind, [p.args for p in probes], depends=dependencies(ex))
    except Exception as exc:  # noqa: BLE001 - e.g. no process could be forked
        reading = Reading(INVALID, why=f"the answer could not be read ({type(exc).__name__})")
    return judge(ex, reading, probes=probes, attempt=attempt)


def check(exercise_id: str, answer) -> Result:
    """Check a student's answer to one exercise.

    Parameters
    ----------
    exercise_id : str
        One of the ids listed by :func:`orientlab.exercises`, e.g. ``"principal.rot_x"``.
    answer : object
        The answer variable (a sympy Matrix, a function, ...), passed explicitly.

    Returns
    -------
    Result
        ``status`` correct / incorrect / not-attempted / invalid, ``score``,
        ``max_score`` and a ``message`` naming the mistake.  Never raises because of
        the answer; an unknown ``exercise_id`` is a ValueError listing the valid ids.

    Notes
    -----
    The answer is read in a child process with a time limit (a function answer's calls get
    2 s each and 0.25 s per call in all, the same rule as at grading): whatever it does, the
    notebook's kernel goes on.  Output the answer prints
    while it is checked is not shown.

    For CI only: with the environment variable ``ORIENTLAB_EXPECT`` set to a status
    (``correct`` for the source notebooks, ``not-attempted`` for the release), a check
    whose status differs raises AssertionError, so nbval fails the notebook.

    Examples
    --------
    >>> import orientlab
    >>> orientlab.check("principal.rot_x", ...).status
    'not-attempted'
    """
    ex = _exercise(exercise_id)
    attempt = this_attempt(ex.id)
    res = _read_and_judge(ex, answer, attempt)
    if res.status == "incorrect":
        count_wrong(ex.id, attempt)
    enforce(ex, res)
    return res


def quiet_check(exercise_id: str, answer) -> Result:
    """:func:`check` without counting an attempt or honouring ``ORIENTLAB_EXPECT``."""
    return _read_and_judge(_exercise(exercise_id), answer)


def exercises() -> list[dict]:
    """The registry: one dict per exercise with id, notebook, variable, points, kind, expects."""
    return [ex.summary() for ex in REGISTRY.values()]
