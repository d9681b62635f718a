"""Answer kinds as objects: how an answer of each kind is read, judged and spoken of.

``Exercise.kind`` names one (:data:`orientlab.checker.vocabulary.ANSWER_KINDS`), and
``Exercise.answer_kind`` is its object, from :data:`ANSWER_KINDS`:

========  ====================================  ========================  ========================
kind      read as (``probes.read_answer``)      judged by                 a message calls it
========  ====================================  ========================  ========================
sympy     a tree of allowlisted nodes           ``judge_tree``            "your matrix"
value     one call record: its numbers          ``judge_records``         "your <output>": matrix,
                                                (typed tolerance)         vector, quaternion...
function  a call record per input it is called  ``judge_records``         "your function"
          on (the exercise's probes)
========  ====================================  ========================  ========================

The reading itself runs where the checker may not be (a grading kernel), so it is chosen there
by the kind's name; everything on the judging side asks the kind object.
"""

from __future__ import annotations

from .judging import delegated, judge_records
from .kinds import OUTPUTS, Output
from .symbolic_judge import judge_tree
from .tolerances import TYPED
from .vocabulary import FUNCTION, RECORDS, SYMPY, TREE, VALUE


class AnswerKind:
    """One kind of answer: its name, the reading outcome it is judged from, its judge and its
    words."""

    #: The kind's name (``Exercise.kind``).
    name = ""
    #: The reading outcome an answer of this kind is judged from (another is "could not be read").
    judged_from = ""
    #: Whether the answer is called on the exercise's inputs (its probes).
    called = False
    #: What the student does to attempt it: "assign" a value, "define" a function.
    verb = "assign"

    def output(self, ex) -> Output:
        """The exercise's output kind (:data:`~orientlab.checker.kinds.OUTPUTS`), with the
        tolerance this kind of answer is judged to."""
        return OUTPUTS[ex.output]

    def returns(self, ex) -> str:
        """What the answer is, in one word, for ``Exercise.summary``."""
        return ex.output

    def subject(self, ex) -> str:
        """The answer as a message names it ("your function")."""
        raise NotImplementedError

    def judge(self, ex, reading, *, probes, attempt: int, secret):
        """The Result of a reading whose outcome is :attr:`judged_from`."""
        raise NotImplementedError


class SympyAnswer(AnswerKind):
    """A 3x3 sympy Matrix in the exercise's symbols."""

    name = SYMPY
    judged_from = TREE

    def returns(self, ex) -> str:
        return SYMPY

    def subject(self, ex) -> str:
        return "your matrix"

    def judge(self, ex, reading, *, probes, attempt, secret):
        return judge_tree(ex, reading.tree, attempt, reading.from_list, secret)


class _NumericAnswer(AnswerKind):
    """An answer judged by its numbers: its call records (a value is read as one call)."""

    judged_from = RECORDS

    def judge(self, ex, reading, *, probes, attempt, secret):
        res = judge_records(ex, reading.records, probes, attempt, reading.with_reference)
        return delegated(res, reading.orientlab_calls)


class ValueAnswer(_NumericAnswer):
    """Numbers typed or computed in a cell, judged to the typed tolerance."""

    name = VALUE

    def output(self, ex) -> Output:
        return OUTPUTS[ex.output].with_tol(TYPED)

    def subject(self, ex) -> str:
        return f"your {OUTPUTS[ex.output].noun}"

    def wrong_kind(self, ex, probe) -> str:
        """The start of "... is the wrong kind of value" (a value has one input: itself)."""
        return "This"

    def right(self, ex, probes, same) -> str:
        """What a correct answer is told."""
        return f"This is the {OUTPUTS[ex.output].noun} asked for."

    def wrong(self, ex, probes, same) -> str:
        """What a wrong answer no diagnosis names is told."""
        return f"Not yet: this is not {ex.expects}."


class FunctionAnswer(_NumericAnswer):
    """A function the checker calls on the exercise's inputs."""

    name = FUNCTION
    called = True
    verb = "define"

    def subject(self, ex) -> str:
        return "your function"

    def wrong_kind(self, ex, probe) -> str:
        return f"For {probe.label} {self.subject(ex)}"

    def right(self, ex, probes, same) -> str:
        hidden = sum("hidden" in p.tags for p in probes)
        off = sum(not s for s in same)
        if off:
            return (f"Right on all {len(probes) - hidden} test inputs, including the edge cases, and "
                    f"slightly off on {off} of {hidden} hidden grading inputs: your points stand, "
                    "and the instructor will look at it.")
        return (f"Right on all {len(probes)} test inputs, including the edge cases"
                + (f" and {hidden} hidden grading inputs." if hidden else "."))

    def wrong(self, ex, probes, same) -> str:
        bad = [p.label for s, p in zip(same, probes, strict=True) if not s]
        return (f"Wrong for {len(bad)} of {len(probes)} test inputs, for example {bad[0]}; "
                f"right for {len(probes) - len(bad)}.")


#: Every answer kind, by name.
ANSWER_KINDS = {kind.name: kind for kind in (SympyAnswer(), ValueAnswer(), FunctionAnswer())}
