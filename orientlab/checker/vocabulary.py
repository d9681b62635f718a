"""The words of what reading an answer produces and judging consumes, written once.

Reading turns a student's answer into plain data (:mod:`orientlab.checker.probes`, in the
student's kernel or in a grading kernel); judging (:mod:`orientlab.checker.core`) turns that data
into a Result.  What passes between them is JSON, typed on the judging side by
:mod:`orientlab.checker.reading`.  Its terms:

reading
    What was read of one answer: a dict with one *reading outcome* key (below), the value it
    carries, and the extra keys of that outcome.  The Reading, in :mod:`.reading`.
call record
    What one call of a function answer gave (a value answer is read as one call): a dict with
    exactly one key, its *call outcome*, whose value is the result or what happened.  The
    CallRecord, in :mod:`.reading`.
answer kind
    How an answer is read and judged: :data:`SYMPY`, :data:`VALUE` or :data:`FUNCTION`
    (``Exercise.kind``).

The outcomes of a reading, most decisive first:

* :data:`MISSING` (true): the answer variable is not defined in the notebook (grading only),
  with :data:`CELL_ERROR`, why, when the cell that defines it raised or the run stopped before it;
* :data:`NOT_ATTEMPTED` (true): the answer is still ``...``;
* :data:`INVALID`: the answer could not be read; the value says why;
* :data:`TREE`: a sympy answer as a tree of plain data (``coerce.to_tree``), with
  :data:`FROM_LIST` (true when it was given as nested lists, read as rows);
* :data:`RECORDS`: a value or function answer, one call record per input, with
  :data:`WITH_REFERENCE` (the records again with the answers it calls replaced by their
  references) and :data:`ORIENTLAB_CALLS` (orientlab's implementation functions it called).

Any reading from a grading kernel may also carry :data:`TAMPERED`: the names of the objects the
reading relies on that the kernel had changed.

The outcomes of a call: :data:`OK` (the value: the result as nested floats), :data:`ERROR` (the
call raised: ``"ExcType: message (line N)"``), :data:`UNFINISHED` (it raised because a value it
used was ``...``: an answer it calls is not finished), :data:`TIMEOUT` (it ran past its time
limit), :data:`SKIPPED` (not called, after a timeout), :data:`DIED` (it ended the reading's
process), :data:`NOT_ATTEMPTED` (it returned ``...``) and :data:`INVALID` (its result could not be
read as numbers).

Standard library only, and nothing imported: this source also runs in a grading kernel, before
the reading code (:func:`orientlab.grading.kernel.kernel_sources`).
"""

# --- answer kinds (``Exercise.kind``) -------------------------------------------------------
#: A sympy expression (a 3x3 Matrix in the exercise's symbols).
SYMPY = "sympy"
#: Numbers typed or computed in a cell (e.g. a reflection matrix).
VALUE = "value"
#: A function the checker calls on its inputs.
FUNCTION = "function"
#: Every answer kind.
ANSWER_KINDS = (SYMPY, VALUE, FUNCTION)

# --- a reading: its outcome keys and their extra keys ---------------------------------------
MISSING = "missing"
CELL_ERROR = "cell_error"
NOT_ATTEMPTED = "not_attempted"
INVALID = "invalid"
TREE = "tree"
FROM_LIST = "from_list"
RECORDS = "records"
WITH_REFERENCE = "with_reference"
ORIENTLAB_CALLS = "orientlab_calls"
TAMPERED = "tampered"
#: The outcomes of a reading, in the order they decide (the first key present wins).
READING_OUTCOMES = (MISSING, NOT_ATTEMPTED, INVALID, TREE, RECORDS)
#: Every key a reading may have.
READING_KEYS = (*READING_OUTCOMES, CELL_ERROR, FROM_LIST, WITH_REFERENCE, ORIENTLAB_CALLS, TAMPERED)

# --- a call record: its one key is its outcome ----------------------------------------------
OK = "ok"
ERROR = "error"
UNFINISHED = "unfinished"
TIMEOUT = "timeout"
SKIPPED = "skipped"
DIED = "died"
#: The outcomes of one call (NOT_ATTEMPTED and INVALID are the reading's words too).
CALL_OUTCOMES = (OK, ERROR, UNFINISHED, TIMEOUT, SKIPPED, DIED, NOT_ATTEMPTED, INVALID)
#: The outcomes whose text the reader wrote, never the answer (shown as it is for a hidden grading
#: input too: it cannot quote the input).
READER_TEXT = (TIMEOUT, SKIPPED, DIED)
