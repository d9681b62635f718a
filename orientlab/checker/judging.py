"""Judging an answer read as data: its Reading against the reference, and a wrong answer's
diagnosis (the second half of the one judging path, :mod:`orientlab.checker.core`).

The Reading is compared with the reference in the checker's own process, rotation-aware
(:mod:`orientlab.checker.kinds`), by the judge of the exercise's answer kind
(:mod:`orientlab.checker.answers`), and a wrong answer is diagnosed by undoing the known mistakes
on it (:mod:`orientlab.checker.exercises.base`).  Never raises because of the reading.
"""

from __future__ import annotations

import dataclasses
import re
import warnings

import numpy as np

from .exercises import Exercise
from .kinds import decade, output_of, plain
from .reading import CallRecord, RecordError, call_records, reading_of
from .result import Result, result
from .tolerances import LOW_PRECISION, SAME_NUMBERS
from .vocabulary import (
    DIED,
    INVALID,
    MISSING,
    NOT_ATTEMPTED,
    OK,
    READER_TEXT,
    SKIPPED,
    TIMEOUT,
    UNFINISHED,
)


def _subject(ex) -> str:
    return ex.answer_kind.subject(ex)


def _quiet(fn, *args):
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        return fn(*args)


def _reference_outputs(ex: Exercise, probes) -> list:
    shape = output_of(ex).shape
    return [plain(_quiet(ex.reference, *p.args)).reshape(shape) for p in probes]


def _variant_outputs(diag, probes):
    try:
        return [plain(_quiet(diag.variant, *p.args)) for p in probes]
    except Exception:  # noqa: BLE001 - a variant undefined at an edge input
        return None


# --- diagnosing ---------------------------------------------------------------------------

def _repaired(diag, outputs, probes) -> list | None:
    """The outputs with ``diag``'s mistake undone, or None where the repair is undefined."""
    try:
        return [np.asarray(_quiet(diag.repair, o, *p.args), float).reshape(o.shape)
                for o, p in zip(outputs, probes, strict=True)]
    except Exception:  # noqa: BLE001 - a repair undefined on these outputs
        return None


def _covered(ex, diag, outputs, probes, refs, wrong) -> set | None:
    """The indices of the wrong outputs that ``diag`` accounts for, or None if it does not apply."""
    out = output_of(ex)
    bad = {i for i, w in enumerate(wrong) if w}
    if diag.raw:
        return None
    if diag.test is not None:
        try:
            present = bool(diag.test(outputs, probes, wrong))
        except Exception:  # noqa: BLE001 - a test undefined on these outputs
            return None
        if not present:
            return None
        return {i for i in bad if probes[i].tags & diag.where} if diag.where else bad
    if diag.repair is not None:
        repaired = _repaired(diag, outputs, probes)
        if repaired is None:
            return None
        fixed = {i for i in bad if out.same(repaired[i], refs[i], probes[i].tol)}
        return fixed if fixed == bad else None
    variants = _variant_outputs(diag, probes)
    if variants is None:
        return None
    variants = [v.reshape(r.shape) for v, r in zip(variants, refs, strict=True)]
    if all(out.same(v, r, p.tol) for v, r, p in zip(variants, refs, probes, strict=True)):
        return None           # the variant is right on every input: it says nothing
    if all(out.same(o, v, p.tol) or np.allclose(o, v, atol=SAME_NUMBERS, equal_nan=True)
           for o, v, p in zip(outputs, variants, probes, strict=True)):
        return bad
    return None


def _single(ex, outputs, probes, refs, wrong):
    """The one diagnosis that explains every wrong output, or None."""
    bad = {i for i, w in enumerate(wrong) if w}
    for diag in ex.diagnoses:
        if _covered(ex, diag, outputs, probes, refs, wrong) == bad:
            return diag
    return None


def _diagnose(ex, outputs, probes, refs, wrong):
    """(key, message, diagnosis or the two diagnoses) for the mistake(s) that explain the
    outputs, or None.

    One mistake first; then two: a repair and whatever explains the rest (degrees *and* no
    gimbal-lock branch), or two mistakes at different edges (NaN at the identity *and* wrong
    at pi), named together.
    """
    diag = _single(ex, outputs, probes, refs, wrong)
    if diag is not None:
        return diag.key, diag.message, diag
    out = output_of(ex)
    bad = {i for i, w in enumerate(wrong) if w}

    def two(first, second):
        return (f"{first.key}+{second.key}", f"Two mistakes. {first.message} And: {second.message}",
                (first, second))

    for first in ex.diagnoses:
        if first.repair is None:
            continue
        repaired = _repaired(first, outputs, probes)
        if repaired is None:
            continue
        still = [not out.same(r, ref, p.tol) for r, ref, p in zip(repaired, refs, probes, strict=True)]
        if still == list(wrong):
            continue
        second = _single(ex, repaired, probes, refs, still)
        if second is not None and second.key != first.key:
            return two(first, second)
    local = [(d, _covered(ex, d, outputs, probes, refs, wrong)) for d in ex.diagnoses if d.where]
    local = [(d, c) for d, c in local if c]
    for i, (d1, c1) in enumerate(local):
        for d2, c2 in local[i + 1:]:
            if d1.key != d2.key and c1 | c2 == bad:
                return two(d1, d2)
    return None


def _raw_diagnosis(ex, records, probes):
    """A diagnosis whose wrong answer has another shape (R * x for R @ x), or None."""
    for diag in ex.diagnoses:
        if not diag.raw:
            continue
        variants = _variant_outputs(diag, probes)
        if variants is None:
            continue
        if any(r.outcome != OK for r in records):
            return None
        try:
            got = [np.array(r.value, dtype=float) for r in records]
        except (ValueError, TypeError):
            return None
        if all(g.shape == v.shape and np.allclose(g, v, atol=SAME_NUMBERS)
               for g, v in zip(got, variants, strict=True)):
            return diag
    return None


# --- judging --------------------------------------------------------------------------------

def not_attempted(ex) -> Result:
    return result(ex, "not-attempted", f"Not attempted yet: {ex.answer_kind.verb} {ex.expects} "
                  f"(`{ex.variable}`) in place of `...`.")


def _hidden_safe(text: str, probe) -> str:
    """``text`` (what an answer raised or returned) as it may be shown for ``probe``: for a
    hidden grading input only the exception's type and the answer's own line, never its message,
    which could quote the input (a table of hidden inputs from one feedback file)."""
    if "hidden" not in probe.tags:
        return text
    name = re.match(r"[A-Za-z_][\w.]*", text)
    line = re.search(r"\(line \d+\)$", text)
    return " ".join(filter(None, [name.group(0) if name else "an error", line and line.group(0)]))


def _error_result(ex, record: CallRecord, probe, attempt):
    """The verdict on a call that did not return (raised, ran out of time, died)."""
    text = record.text[:300]
    if record.outcome not in READER_TEXT:
        text = _hidden_safe(text, probe)
    if record.outcome in (TIMEOUT, SKIPPED):
        return result(ex, "incorrect", f"{_subject(ex).capitalize()} did not finish for "
                      f"{probe.label} ({text}).", "timeout", attempt=attempt)
    if record.outcome == DIED:
        return result(ex, "incorrect", f"For {probe.label} {text}.", "died", attempt=attempt)
    if record.outcome == UNFINISHED and "hidden" not in probe.tags:
        uses = ", ".join(f"`{v}`" for v in ex.depends_on)
        which = f"{uses}, which it calls," if uses else "a function it calls"
        return result(ex, "incorrect", f"{_subject(ex).capitalize()} uses {which} but that is not "
                      f"finished yet: it still returns `...` ({text}). Finish and check it first.",
                      "unfinished dependency", attempt=attempt)
    return result(ex, "incorrect", f"{_subject(ex).capitalize()} raised {text} for {probe.label}.",
                  "exception", attempt=attempt)


def _right_with_references(ex, out, records, probes, refs) -> bool:
    """Whether the answer is right once the answers it calls are the references (``records``:
    its call records so)."""
    try:
        records = call_records(records)
    except RecordError:
        return False
    if len(records) != len(probes):
        return False
    try:
        outputs = [out.read(r.value) for r in records if r.outcome == OK]
    except Exception:  # noqa: BLE001 - whatever came back
        return False
    return len(outputs) == len(probes) and all(
        out.same(o, r, p.tol) for o, r, p in zip(outputs, refs, probes, strict=True))


def _dependency_result(ex, attempt) -> Result:
    deps = ", ".join(f"`{v}`" for v in ex.depends_on)
    return result(ex, "incorrect", f"Your {deps} is not right yet; `{ex.variable}` uses it, and with a "
                  f"correct {deps} it would be correct. Fix and check {deps} first.", "dependency",
                  attempt=attempt)


def _hidden_only(out, outputs, refs, probes, same) -> str | None:
    """Why to review an answer right on every public input and off, by less than LOW_PRECISION,
    only on hidden ones (a threshold between two public inputs, say); None otherwise.  Such an
    answer keeps its points: the public checks said correct, and a verdict is a promise."""
    off = [(o, r, p) for o, r, p, s in zip(outputs, refs, probes, same, strict=True) if not s]
    if not off or any("hidden" not in p.tags or not out.same(o, r, LOW_PRECISION) for o, r, p in off):
        return None
    kinds = ", ".join(dict.fromkeys(p.kind or p.label for _, _, p in off))
    worst = max(float(np.abs(o - r).max()) for o, r, _ in off)
    return (f"right on every public input, off by up to {worst:.1e} on {len(off)} hidden input(s) "
            f"({kinds}): the points stand")


def judge_records(ex: Exercise, records, probes=None, attempt: int = 0,
                  with_reference=None) -> Result:
    """Judge a function (or value) answer from its call records, one per probe (CallRecords or
    their JSON forms; ``with_reference``: its records with the answers it calls replaced by the
    references)."""
    probes = ex.all_probes() if probes is None else probes
    out = output_of(ex)
    try:
        records = call_records(records)
    except RecordError:
        records = None
    if records is None or len(records) != len(probes):
        return result(ex, "invalid", "The answer's outputs could not be read.")
    if any(r.outcome == NOT_ATTEMPTED for r in records):
        return not_attempted(ex)
    outputs = []
    for r, p in zip(records, probes, strict=True):
        if r.outcome == INVALID:
            what = "" if "hidden" in p.tags else f": {r.text[:300]}"
            return result(ex, "invalid", f"For {p.label} {_subject(ex)} returned something "
                          f"that is not {out.what}{what}.")
        if r.outcome != OK:
            return _error_result(ex, r, p, attempt)
        try:
            outputs.append(out.read(r.value))
        except Exception as exc:  # noqa: BLE001 - AnswerError, or numbers numpy cannot take
            diag = _raw_diagnosis(ex, records, probes)
            if diag is not None:
                return result(ex, "incorrect", diag.message, diag.key, attempt=attempt, diag=diag)
            extra = ""
            if ex.output == "vector" and "(4,)" in str(exc):
                extra = " Return the vector part of q p q* (three numbers), not the whole quaternion."
            why = "" if "hidden" in p.tags else f": {exc}"
            return result(ex, "invalid", f"{ex.answer_kind.wrong_kind(ex, p)} is the wrong "
                          f"kind of value{why}.{extra}")
    refs = _reference_outputs(ex, probes)
    if ex.accept is not None:
        same = [bool(np.isfinite(o).all()) and bool(ex.accept(o)) for o in outputs]
    else:
        same = [out.same(o, ref, p.tol) for o, ref, p in zip(outputs, refs, probes, strict=True)]
    review = _hidden_only(out, outputs, refs, probes, same)
    if all(same) or review:
        notes = []
        if ex.notes_if_negated and any(np.abs(o - ref).max() > out.tol
                                       for o, ref in zip(outputs, refs, strict=True)):
            notes.append(ex.notes_if_negated)
        return result(ex, "correct", ex.answer_kind.right(ex, probes, same), notes=notes,
                      review=review)
    if with_reference is not None and _right_with_references(ex, out, with_reference, probes, refs):
        return _dependency_result(ex, attempt)
    wrong = [not s for s in same]
    found = _diagnose(ex, outputs, probes, refs, wrong)
    if found is not None:
        key, message, diag = found
        return result(ex, "incorrect", message, key, attempt=attempt, diag=diag)
    nan = [p.label for o, p in zip(outputs, probes, strict=True) if not np.isfinite(o).all()]
    if nan:
        return result(ex, "incorrect", f"{_subject(ex).capitalize()} returned NaN or inf for {nan[0]}.",
                      "nan", attempt=attempt)
    if ex.accept is None and all(out.same(o, ref, LOW_PRECISION)
                                 for o, ref in zip(outputs, refs, strict=True)):
        return result(ex, "incorrect", f"Nearly: the results are right to about {decade(LOW_PRECISION)} "
                      f"but not to {decade(out.tol)}. Is something computed in float32, or rounded? Use "
                      "float64 (numpy's default) and keep every digit.", "low precision", attempt=attempt)
    return result(ex, "incorrect", ex.answer_kind.wrong(ex, probes, same), "unknown",
                  attempt=attempt)


def delegated(res: Result, calls: tuple) -> Result:
    """``res`` with a note (and a reason to review) when the answer called orientlab's own
    implementation while it was checked."""
    if not calls:
        return res
    names = ", ".join(f"`{str(c).removeprefix('orientlab.')}`" for c in calls[:5])
    note = (f"Your function calls orientlab's own {names}: the exercise is to write it yourself "
            "(graded work that calls it is shown to the instructor).")
    why = f"calls orientlab's own {', '.join(str(c).removeprefix('orientlab.') for c in calls[:5])}"
    return dataclasses.replace(res, notes=(*res.notes, note),
                               review=", ".join(filter(None, [res.review, why])))


def _tampered(res: Result, names: tuple) -> Result:
    """``res`` with a reason to review when the grading kernel had changed objects the reading
    of answers relies on (``json.dumps``, ``print``...: names the grader sent fingerprints of)."""
    if not names:
        return res
    why = "the kernel had changed " + ", ".join(str(n)[:60] for n in names[:6]) + \
        " before its answers were read"
    return dataclasses.replace(res, review=", ".join(filter(None, [res.review, why])))


def judge(ex: Exercise, reading, *, probes=None, attempt: int = 0,
          secret: bytes | None = None) -> Result:
    """The verdict on one answer's Reading (or its JSON form, as ``read_answer`` gives it, here or
    in a kernel).

    ``probes`` are the inputs a function answer was called on (the public ones by default);
    ``secret`` adds the hidden sympy sample points.  Never raises because of ``reading``.
    """
    try:
        try:
            reading = reading_of(reading)
        except RecordError:
            return result(ex, "invalid", "The answer could not be read.")
        if reading.outcome == MISSING:
            if reading.why:
                return result(ex, "invalid", f"`{ex.variable}` is not defined: {reading.why}, "
                              "so it never ran. Fix that cell.")
            return result(ex, "not-attempted", f"`{ex.variable}` is not defined in the notebook.")
        if reading.outcome == NOT_ATTEMPTED:
            return not_attempted(ex)
        if reading.outcome == INVALID:
            return result(ex, "invalid", f"Expected {ex.expects}: {reading.why[:300]}.")
        kind = ex.answer_kind
        if reading.outcome != kind.judged_from:
            return result(ex, "invalid", "The answer could not be read.")
        res = kind.judge(ex, reading, probes=probes, attempt=attempt, secret=secret)
        return _tampered(res, reading.tampered)
    except KeyboardInterrupt:
        raise
    except BaseException as exc:  # noqa: BLE001 - whatever the data, only this exercise is lost
        return result(ex, "invalid", f"The answer could not be judged ({type(exc).__name__}); "
                      f"expected {ex.expects}.")
