"""Judging answers: one path from an answer to a Result, the same in a notebook and in the grader.

1. **Read** (:func:`orientlab.checker.probes.read_answer`): the answer becomes plain data.  A
   function answer is called on the exercise's inputs, a sympy answer is walked into a tree,
   a value into nested floats; all of it in a forked child with a time limit the answer cannot
   disable.  In a notebook this runs in the student's kernel; when grading it runs in the
   submission's sandboxed kernel, which sends the same data back as JSON.
2. **Judge** (:func:`judge`): the plain data is compared with the reference in the checker's
   own process, rotation-aware (:mod:`orientlab.checker.kinds`), and a wrong answer is
   diagnosed by undoing the known mistakes on it (:mod:`orientlab.checker.exercises.base`).

:func:`check` is read + judge on the public inputs; ``orientlab grade`` is read (in the kernel)
+ judge on the public and the hidden inputs.  The message is the same for the same answer.

The work is done in modules with one job each; this module is the one judging path's name, and
every public name instructors' scripts and tests import from here stays importable from here:
:mod:`.judging` (judge a Reading), :mod:`.student` (``check``, ``quiet_check``, ``exercises``),
:mod:`.grader` (``judge_payload``), :mod:`.attempts` (the attempt counter behind the hints),
:mod:`.expect` (the CI hook, ``ORIENTLAB_EXPECT``).
"""

from __future__ import annotations

from .attempts import reset_attempts
from .exercises import dependencies
from .grader import JUDGE_SECONDS, judge_payload
from .judging import delegated, judge, judge_records, not_attempted
from .student import check, exercises, quiet_check
from .symbolic_judge import judge_tree

__all__ = ["JUDGE_SECONDS", "check", "delegated", "dependencies", "exercises", "judge", "judge_payload",
           "judge_records", "judge_tree", "not_attempted", "quiet_check", "reset_attempts"]
