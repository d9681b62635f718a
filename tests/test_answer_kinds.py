"""Answer kinds are objects (orientlab.checker.answers): each exercise's kind has one, and a
message names the answer by what it is (a value that is a quaternion is "your quaternion")."""

from __future__ import annotations

import numpy as np

from orientlab.checker import REGISTRY, vocabulary
from orientlab.checker.answers import ANSWER_KINDS, FunctionAnswer, SympyAnswer, ValueAnswer
from orientlab.checker.core import judge
from orientlab.checker.exercises import Exercise, Probe


def test_every_kind_has_its_object_and_every_exercise_a_kind():
    assert tuple(ANSWER_KINDS) == vocabulary.ANSWER_KINDS
    for ex in REGISTRY.values():
        kind = ex.answer_kind
        assert kind is ANSWER_KINDS[ex.kind] and kind.name == ex.kind
        assert kind.called == (ex.kind == "function")
    assert isinstance(REGISTRY["principal.rot_x"].answer_kind, SympyAnswer)
    assert isinstance(REGISTRY["so3.reflection"].answer_kind, ValueAnswer)
    assert isinstance(REGISTRY["composition.compose"].answer_kind, FunctionAnswer)


def test_a_typed_matrix_is_your_matrix_and_a_function_your_function():
    assert REGISTRY["intro.identity"].answer_kind.subject(REGISTRY["intro.identity"]) == "your matrix"
    ex = REGISTRY["composition.compose"]
    assert ex.answer_kind.subject(ex) == "your function"
    assert judge(REGISTRY["intro.identity"], {"records": [{"ok": np.eye(3).tolist()}]}).message == \
        "This is the matrix asked for."


def _typed_quaternion() -> Exercise:
    return Exercise(id="test.q", notebook="test", variable="q", points=1, kind="value",
                    expects="the quaternion of no rotation", reference=lambda: np.array([1.0, 0, 0, 0]),
                    output="quaternion", probes=lambda: [Probe("your quaternion", ())])


def test_a_typed_quaternion_is_not_called_a_matrix():
    ex = _typed_quaternion()
    assert ex.answer_kind.subject(ex) == "your quaternion"
    right = judge(ex, {"records": [{"ok": [1.0, 0.0, 0.0, 0.0]}]})
    assert right.status == "correct" and right.message == "This is the quaternion asked for."
    wrong = judge(ex, {"records": [{"ok": [0.0, 1.0, 0.0, 0.0]}]})
    assert wrong.status == "incorrect" and "matrix" not in wrong.message


def test_a_reading_of_another_kind_is_not_judged():
    """A tree for a function exercise, records for a sympy one: the answer could not be read."""
    tree = {"tree": ["Matrix", 1, 1, ["Integer", "1"]], "from_list": False}
    assert judge(REGISTRY["composition.compose"], tree).message == "The answer could not be read."
    records = {"records": [{"ok": np.eye(3).tolist()}]}
    assert judge(REGISTRY["principal.rot_x"], records).message == "The answer could not be read."
