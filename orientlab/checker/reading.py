"""The typed record between reading and judging: a :class:`Reading` of one answer, made of a
:class:`CallRecord` per call of a function answer.

The reader (:mod:`orientlab.checker.probes`) writes plain JSON, because it runs where the checker
may not be (a forked child, a grading kernel); the judge (:mod:`orientlab.checker.core`) takes it
in here, once, with :meth:`Reading.from_dict`, and reads fields from then on.  The words, keys and
outcomes are :mod:`orientlab.checker.vocabulary`'s.  What is not a reading or a call record is
:class:`RecordError`, with a message saying what was expected (the judge: "could not be read").
"""

from __future__ import annotations

from dataclasses import dataclass

from .vocabulary import (
    CALL_OUTCOMES,
    CELL_ERROR,
    FROM_LIST,
    INVALID,
    MISSING,
    NOT_ATTEMPTED,
    OK,
    ORIENTLAB_CALLS,
    READING_KEYS,
    READING_OUTCOMES,
    RECORDS,
    TAMPERED,
    TREE,
    WITH_REFERENCE,
)


class RecordError(ValueError):
    """Data that is not a reading or a call record (the message says what was expected)."""


def _listed(words) -> str:
    return ", ".join(words)


def _known(outcome, outcomes, of: str) -> None:
    """Raise RecordError unless ``outcome`` is one of ``outcomes`` (the outcomes ``of`` what)."""
    if outcome not in outcomes:
        raise RecordError(f"unknown {of} outcome {outcome!r}: the outcome of a {of} is one of "
                          f"{_listed(outcomes)}")


@dataclass(frozen=True)
class CallRecord:
    """What one call of a function answer gave: its ``outcome`` (a call outcome of
    :mod:`.vocabulary`), the ``value`` it returned (:data:`OK`: nested floats) or, for the other
    outcomes but :data:`NOT_ATTEMPTED`, the ``text`` of what happened."""

    outcome: str
    value: object = None
    text: str = ""

    def __post_init__(self):
        _known(self.outcome, CALL_OUTCOMES, "call")

    @classmethod
    def from_dict(cls, data) -> CallRecord:
        """The record of ``{outcome: value or text}``, its JSON form."""
        if type(data) is not dict or len(data) != 1:
            raise RecordError("a call record is a dict of one key, its outcome "
                              f"({_listed(CALL_OUTCOMES)})")
        ((outcome, carried),) = data.items()
        if outcome == OK:
            return cls(OK, value=carried)
        if outcome == NOT_ATTEMPTED:
            return cls(NOT_ATTEMPTED)
        return cls(outcome, text=str(carried))

    def to_dict(self) -> dict:
        """The JSON form: ``{outcome: value or text}``."""
        if self.outcome == OK:
            return {OK: self.value}
        if self.outcome == NOT_ATTEMPTED:
            return {NOT_ATTEMPTED: True}
        return {self.outcome: self.text}


def _records(data) -> tuple[CallRecord, ...]:
    if type(data) is not list:
        raise RecordError(f"the {RECORDS} of a reading are a list of call records")
    return tuple(CallRecord.from_dict(r) for r in data)


def _names(data) -> tuple[str, ...]:
    if data is None:
        return ()
    if type(data) is not list:
        raise RecordError("a list of names was expected")
    return tuple(str(n) for n in data)


@dataclass(frozen=True)
class Reading:
    """What was read of one answer (the terms: :mod:`.vocabulary`).

    ``outcome`` is one of :data:`~.vocabulary.READING_OUTCOMES`; ``why`` says why it is
    :data:`INVALID` or :data:`MISSING` (the cell that raised; may be empty); a :data:`TREE` has
    ``tree`` and ``from_list``; :data:`RECORDS` have ``records`` (one :class:`CallRecord` per
    input), ``with_reference`` (or None) and ``orientlab_calls``.  ``tampered``: what a grading
    kernel had changed before reading it.
    """

    outcome: str
    why: str = ""
    tree: object = None
    from_list: bool = False
    records: tuple[CallRecord, ...] = ()
    with_reference: tuple[CallRecord, ...] | None = None
    orientlab_calls: tuple[str, ...] = ()
    tampered: tuple[str, ...] = ()

    def __post_init__(self):
        _known(self.outcome, READING_OUTCOMES, "reading")

    @classmethod
    def from_dict(cls, data) -> Reading:
        """The reading of its JSON form: the first outcome key of
        :data:`~.vocabulary.READING_OUTCOMES` present decides (MISSING and NOT_ATTEMPTED when
        true), the others' extra keys are read with it."""
        if type(data) is not dict:
            raise RecordError("a reading is a dict")
        unknown = [k for k in data if k not in READING_KEYS]
        if unknown:
            raise RecordError(f"unknown key {str(unknown[0])[:40]!r} in a reading: its keys are "
                              f"{_listed(READING_KEYS)}")
        tampered = _names(data.get(TAMPERED))
        if data.get(MISSING):
            return cls(MISSING, why=str(data.get(CELL_ERROR) or ""), tampered=tampered)
        if data.get(NOT_ATTEMPTED):
            return cls(NOT_ATTEMPTED, tampered=tampered)
        if INVALID in data:
            return cls(INVALID, why=str(data[INVALID]), tampered=tampered)
        if TREE in data:
            return cls(TREE, tree=data[TREE], from_list=bool(data.get(FROM_LIST)), tampered=tampered)
        if RECORDS in data:
            fixed = data.get(WITH_REFERENCE)
            return cls(RECORDS, records=_records(data[RECORDS]),
                       with_reference=None if fixed is None else _records(fixed),
                       orientlab_calls=_names(data.get(ORIENTLAB_CALLS)), tampered=tampered)
        raise RecordError(f"a reading has one of the outcomes {_listed(READING_OUTCOMES)}")

    def to_dict(self) -> dict:
        """The JSON form (what :meth:`from_dict` reads back to this reading)."""
        out: dict = {}
        if self.outcome == MISSING:
            out[MISSING] = True
            if self.why:
                out[CELL_ERROR] = self.why
        elif self.outcome == NOT_ATTEMPTED:
            out[NOT_ATTEMPTED] = True
        elif self.outcome == INVALID:
            out[INVALID] = self.why
        elif self.outcome == TREE:
            out[TREE], out[FROM_LIST] = self.tree, self.from_list
        else:
            out[RECORDS] = [r.to_dict() for r in self.records]
            if self.with_reference is not None:
                out[WITH_REFERENCE] = [r.to_dict() for r in self.with_reference]
            if self.orientlab_calls:
                out[ORIENTLAB_CALLS] = list(self.orientlab_calls)
        if self.tampered:
            out[TAMPERED] = list(self.tampered)
        return out


def reading_of(data) -> Reading:
    """``data`` as a Reading: a Reading as it is, its JSON form read (RecordError otherwise)."""
    return data if isinstance(data, Reading) else Reading.from_dict(data)


def call_records(data) -> tuple[CallRecord, ...]:
    """A sequence of call records (CallRecords or their JSON forms) as CallRecords."""
    if type(data) not in (list, tuple):
        raise RecordError("call records come as a list")
    return tuple(r if isinstance(r, CallRecord) else CallRecord.from_dict(r) for r in data)
