"""The typed record between reading and judging (orientlab.checker.reading): its JSON form round
trips, what is not a reading is refused with a clear error, and the outcome of a call is a field
the reader writes, not a prefix of a message."""

from __future__ import annotations

import ast
import inspect
import json

import numpy as np
import pytest

from orientlab.checker import REGISTRY, vocabulary
from orientlab.checker.core import judge
from orientlab.checker.probes import read_answer, run_probes
from orientlab.checker.reading import CallRecord, Reading, RecordError, reading_of
from orientlab.checker.vocabulary import (
    DIED,
    ERROR,
    INVALID,
    MISSING,
    NOT_ATTEMPTED,
    OK,
    RECORDS,
    SKIPPED,
    TIMEOUT,
    TREE,
    UNFINISHED,
)

READINGS = [
    Reading(MISSING),
    Reading(MISSING, why="cell 3 raised SyntaxError: invalid syntax (line 1)"),
    Reading(NOT_ATTEMPTED, tampered=("json:dumps",)),
    Reading(INVALID, why="a str cannot be called"),
    Reading(TREE, tree=["Matrix", 1, 1, ["Symbol", "theta"]], from_list=True),
    Reading(RECORDS, records=(CallRecord(OK, value=[[1.0, 0.0], [0.0, float("inf")]]),
                              CallRecord(ERROR, text="ValueError: no (line 2)"),
                              CallRecord(UNFINISHED, text="TypeError: 'ellipsis' (line 1)"),
                              CallRecord(TIMEOUT, text="took longer than 2 s"),
                              CallRecord(SKIPPED, text="skipped after a timeout"),
                              CallRecord(DIED, text="your function ended the process"),
                              CallRecord(NOT_ATTEMPTED), CallRecord(INVALID, text="shape")),
            with_reference=(CallRecord(OK, value=1.0),), orientlab_calls=("orientlab.so3.hat",),
            tampered=("builtins:print",)),
]


@pytest.mark.parametrize("reading", READINGS, ids=lambda r: r.outcome)
def test_a_reading_comes_back_from_its_json_form_unchanged(reading):
    wire = json.loads(json.dumps(reading.to_dict(), allow_nan=True))
    assert Reading.from_dict(wire) == reading
    assert reading_of(wire) == reading and reading_of(reading) is reading


def test_every_call_outcome_round_trips_and_is_its_one_key():
    for outcome in vocabulary.CALL_OUTCOMES:
        record = CallRecord(outcome, value=[1.0] if outcome == OK else None,
                            text="" if outcome in (OK, NOT_ATTEMPTED) else "what happened")
        assert list(record.to_dict()) == [outcome]
        assert CallRecord.from_dict(record.to_dict()) == record


def test_an_unknown_outcome_is_a_clear_error():
    with pytest.raises(RecordError, match="unknown call outcome 'exploded'.*ok, error"):
        CallRecord.from_dict({"exploded": "boom"})
    with pytest.raises(RecordError, match="unknown reading outcome 'guessed'"):
        Reading("guessed")
    with pytest.raises(RecordError, match="one key, its outcome"):
        CallRecord.from_dict({OK: 1.0, ERROR: "and raised"})
    with pytest.raises(RecordError, match="unknown key 'surprise' in a reading"):
        Reading.from_dict({RECORDS: [], "surprise": 1})
    with pytest.raises(RecordError, match="one of the outcomes missing, not_attempted"):
        Reading.from_dict({})


def test_what_is_not_a_reading_is_judged_unreadable_not_raised():
    ex = REGISTRY["composition.compose"]
    for junk in ([], {"records": "x"}, {"records": [{"exploded": 1}]}, {"tampered": "not a list"}):
        r = judge(ex, junk)
        assert r.status == "invalid" and "could not be read" in r.message, (junk, r)


def test_the_reader_writes_what_the_record_reads():
    """read_answer's JSON is a Reading's form exactly: from_dict then to_dict gives it back."""
    def slow_then_fine(A, B):
        if A[0, 0] > 0.999:
            while True:
                pass
        return A @ B

    args = [(np.eye(3), np.eye(3)), (np.diag([-1.0, -1.0, 1.0]), np.eye(3))]
    for answer in (lambda A, B: A @ B, lambda A, B: 1 / 0, slow_then_fine, lambda A, B: ...,
                   lambda A, B: "text", 42):
        wire = read_answer(answer, "function", args, seconds=0.3, total=2)
        assert Reading.from_dict(wire).to_dict() == wire


def test_the_outcome_is_a_field_not_a_prefix_of_the_message():
    """An exception whose type is named like an outcome is an error, and what a call ran past
    its limit is a timeout, whatever the text says."""
    class timeout(Exception):  # noqa: N801 - named like the outcome on purpose
        pass

    def raises_timeout(A, B):
        raise timeout("took longer than 2 s")

    [record] = run_probes(raises_timeout, [(np.eye(3), np.eye(3))])
    assert list(record) == [ERROR] and record[ERROR].startswith("timeout: took longer")
    verdict = judge(REGISTRY["summary.inverse"], {RECORDS: [record] * 7})
    assert verdict.diagnosis == "exception" and "raised timeout" in verdict.message

    def loops(A, B):
        while True:
            pass

    records = run_probes(loops, [(np.eye(3), np.eye(3))] * 2, seconds=0.2, total=5)
    assert [list(r) for r in records] == [[TIMEOUT], [SKIPPED]]


def test_a_call_on_an_unfinished_answer_is_recorded_unfinished():
    def unfinished(A):
        return ...

    def uses_unfinished(A, B):
        return unfinished(A).T @ B

    [record] = run_probes(uses_unfinished, [(np.eye(3), np.eye(3))])
    assert list(record) == [UNFINISHED], record


def test_the_vocabulary_imports_nothing_so_it_runs_in_a_grading_kernel():
    tree = ast.parse(inspect.getsource(vocabulary))
    assert not [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert set(vocabulary.READING_OUTCOMES) <= set(vocabulary.READING_KEYS)
    assert set(vocabulary.READER_TEXT) <= set(vocabulary.CALL_OUTCOMES)


def test_the_kernels_reading_code_runs_on_its_own_and_writes_readings_the_record_reads(capsys):
    """The sources a grading kernel executes (no orientlab.checker there) define the reader, and
    what their extraction prints is a Reading's JSON form."""
    from orientlab.grading import kernel

    ns = {"__name__": "_orientlab_extract"}
    for source in kernel.kernel_sources():
        exec(source, ns)  # noqa: S102 - the grader's own sources, as the kernel runs them
    [item] = kernel.extraction_spec([REGISTRY["summary.inverse"]], 2.0)
    for user_ns in ({}, {"inverse": lambda R: R.T}):
        ns["extract"](user_ns, item, "@@")
        printed = capsys.readouterr().out.strip().strip("@")
        reading = Reading.from_dict(json.loads(printed))
        assert reading.outcome == (MISSING if not user_ns else RECORDS)
        if user_ns:
            assert judge(REGISTRY["summary.inverse"], reading).status == "correct"


def test_the_tolerances_import_nothing_so_they_run_in_a_grading_kernel():
    from orientlab.checker import tolerances

    tree = ast.parse(inspect.getsource(tolerances))
    assert not [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]


def test_the_kernel_gets_the_reading_code_line_for_line_and_under_pyzmqs_copy_threshold():
    """What the kernel executes is each module's source without docstrings and comments, every
    line where the file has it (a line number in a message reads as in check()); every
    extraction cell, hidden inputs included, stays under 64 KiB (pyzmq sends a larger message
    with a thread, which a kernel at its process limit cannot start)."""
    from orientlab.checker import coerce, probes, tolerances
    from orientlab.grading import kernel, pristine

    modules = (vocabulary, tolerances, coerce, probes, pristine)
    for module, sent in zip(modules, kernel.kernel_sources(), strict=False):
        lines, kept = inspect.getsource(module).split("\n"), sent.split("\n")
        assert len(kept) == len(lines)
        code = [i for i, line in enumerate(kept) if line.strip() not in ("", '""')]
        assert len(code) > 5 and all(lines[i].startswith(kept[i]) for i in code), module.__name__
        assert sum(kept[i] == lines[i] for i in code) > 0.8 * len(code), module.__name__
    for ex in REGISTRY.values():
        [item] = kernel.extraction_spec([ex], 2.0, b"k" * 32)
        cell = kernel.extraction_code(item, "@@" + "0" * 32 + "@@")
        assert len(json.dumps(cell)) < 65536 - 1024, ex.id
