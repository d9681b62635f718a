"""The parts every exercise is made of, and factories for the mistakes that recur.

An :class:`Exercise` names its notebook, the answer variable the notebook assigns, its points
and answer kind, the reference, the public inputs a function answer is called on (random and
edge cases, fixed by a seed so the student's check and the grader agree), a ``draw`` of one
random input (the grader draws hidden inputs with it from the course secret), the
misconceptions it recognises and its hints.

A :class:`Diagnosis` recognises a misconception in one of three ways:

* ``repair``: undo the mistake on the student's output (transpose it, degrees to radians,
  reorder a scalar-last quaternion, normalise an axis); if every repaired output is right, that
  was the mistake.  Repairs are judged with the same rotation-aware equivalence as answers, so
  they name a mistake at edge inputs too (at gimbal lock any valid roll/yaw pair is accepted);
* ``variant``: the output a student with that misconception would give (reversed order, half
  angle, ...), compared with the student's output rotation-aware;
* ``test``: a predicate on the outputs (NaN at gimbal lock, det = -1, ...); with ``where``
  (probe tags) it explains only the wrong outputs at those probes, so two such mistakes (NaN at
  the identity *and* wrong at pi) are named together.

Each diagnosis has two hint levels, shown on successive wrong attempts in the notebook (notebook 00
promises "a hint follows, then a stronger one"): ``hint`` says where to look, ``stronger_hint``
names the formula or the line to change.  Neither prints the reference answer.

Each diagnosis has a ``key`` (a short tag: the gradebook, Gradescope's tags) and a ``label``: the
mistake in plain words, as the class report names it.  Two diagnoses share a label when they are
the same misconception (signs of the sines swapped in R_x and in the factors of R_rpy); they get
different labels when they only share a key ("transpose" is R^T x in one exercise and the sign of
Rodrigues' sin term in another).  The labels used by several exercises are defined once below,
and so are the labels of what the checker says when it names no mistake (:data:`UNNAMED`).

Probes carry ``tags`` ("exact lock", "near lock", "pi", "identity", "non-unit") that tests and
diagnoses read instead of matching label text.

**Probe classes.**  A public probe with a ``redraw`` is one instance of a class of inputs (a random
rotation, pitch within 1e-k of the lock, an angle 1e-k from pi, ...); ``redraw(rng)`` is a fresh,
jittered input of the same class.  The grader's hidden inputs are such redraws from the course
secret, and keep the class's tags, so a method right on the public inputs is right on the hidden
ones, and a mistake is named at grading by the same tags as in the notebook.  The tolerance is the
class's too (:attr:`Probe.tol`): inputs tagged :data:`NEAR_SINGULAR` are judged to
:data:`orientlab.checker.kinds.CONDITIONED`.
"""

from __future__ import annotations

import hashlib
import hmac
import zlib
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from orientlab.quaternion import quat_normalize
from orientlab.so3 import random_rotations

from ..kinds import decade
from ..tolerances import CONDITIONED, LOW_PRECISION, ORTHONORMAL, UNIT

#: How many hidden inputs the grader adds to each function exercise.
HIDDEN_PROBES = 6
#: The tag of inputs near a singularity of the map the answer computes (judged to CONDITIONED).
NEAR_SINGULAR = "near singular"
#: Half-width, in decades, of the jitter of a hidden input's distance from a singular input.
JITTER_DECADES = 0.25


@dataclass(frozen=True)
class Probe:
    """One input a function answer is called on, with a label a student may read.

    ``redraw(rng)`` gives a fresh input of the same class (see the module docstring) and ``kind``
    names the class in words for a hidden input's label (the label by default)."""

    label: str
    args: tuple
    tags: frozenset = frozenset()
    redraw: Callable | None = None
    kind: str = ""

    @property
    def tol(self) -> float | None:
        """This input's tolerance, or None for the output's own."""
        return CONDITIONED if NEAR_SINGULAR in self.tags else None

    def hidden(self, rng) -> Probe:
        """A hidden grading input of this probe's class, with its tags."""
        return Probe(f"a hidden grading input ({self.kind or self.label})", tuple(self.redraw(rng)),
                     self.tags | {"hidden"}, kind=self.kind)


@dataclass(frozen=True)
class Diagnosis:
    """A misconception and what to tell the student about it (see the module docstring)."""

    key: str
    message: str
    variant: Callable | None = None
    repair: Callable | None = None     # (output, *probe.args) -> the output without the mistake
    test: Callable | None = None       # (outputs, probes, wrong) -> bool
    raw: bool = False                  # variant compared with a result of the wrong shape
    where: frozenset = frozenset()     # test: the probe tags whose wrong outputs it explains
    hint: str = ""                     # the first hint: where to look
    label: str = ""                    # the mistake in plain words (the class report's name for it)
    stronger_hint: str = ""            # the second: the formula, or the line to change


@dataclass(frozen=True)
class Exercise:
    id: str
    notebook: str
    variable: str
    points: float
    kind: str                    # "sympy", "function" or "value" (a numeric answer): answer_kind
    expects: str                 # what the answer must be, in words
    reference: Callable          # sympy: () -> Matrix; function: (*args) -> output
    output: str = "matrix"       # see checker.kinds.OUTPUTS
    symbols: tuple = ()          # sympy exercises: the symbol names allowed
    unit_quaternion: bool = False
    probes: Callable | None = None      # () -> the public probes
    draw: Callable | None = None        # (rng) -> args of one random input (hidden inputs)
    diagnoses: tuple = ()
    hints: tuple = ()                # for a mistake no diagnosis names: a hint, then a stronger one
    notes_if_negated: str = ""
    accept: Callable | None = None   # value exercises: any answer with accept(output) is correct
    depends_on: tuple = ()           # answer variables of other exercises this one calls
    section: str = ""                # the notebook section that teaches it
    #: orientlab's functions that *are* the answer (``S.rot_x``, ``ol.rpy_from_matrix``): the grader
    #: flags a submission that binds them, a release may not display what they return
    reference_calls: tuple = ()

    @property
    def answer_kind(self):
        """The object of this exercise's kind (:mod:`orientlab.checker.answers`): how its answer
        is read, judged and named."""
        from ..answers import ANSWER_KINDS  # the kinds' judges import the registry: not at load

        return ANSWER_KINDS[self.kind]

    @property
    def check_cell(self) -> str:
        """The source of this exercise's check cell: ``check("principal.rot_x", R_x)``."""
        return f'check("{self.id}", {self.variable})'

    @property
    def reference_names(self) -> tuple:
        """The function names of :attr:`reference_calls` (``rot_x`` for ``S.rot_x``)."""
        return tuple(name.split(".")[-1] for name in self.reference_calls)

    def summary(self) -> dict:
        """The public description: id, notebook, variable, points, kind (sympy, function or
        value), what it returns (sympy, matrix, vector, quaternion, rpy, axis-angle) and what it
        expects, in words."""
        return {"id": self.id, "notebook": self.notebook, "variable": self.variable,
                "points": self.points, "kind": self.kind,
                "returns": self.answer_kind.returns(self), "expects": self.expects}

    def all_probes(self, secret: bytes | None = None) -> list[Probe]:
        """The public probes, plus, when grading, hidden ones drawn from ``secret``: fresh inputs
        of the public probes' classes (each class at most once while there are classes left)."""
        probes = list(self.probes()) if self.probes else []
        if not secret:
            return probes
        classes = [p for p in probes if p.redraw is not None]
        if self.draw is not None:
            classes.append(Probe("a random input", (), redraw=self.draw, kind="a random input"))
        if not classes:
            return probes
        rng = secret_rng(secret, self.id)
        order = []
        while len(order) < HIDDEN_PROBES:
            order += list(rng.permutation(len(classes)))
        return probes + [classes[i].hidden(rng) for i in order[:HIDDEN_PROBES]]


def secret_rng(secret: bytes, name: str) -> np.random.Generator:
    """A generator that only the holder of ``secret`` can predict."""
    digest = hmac.new(secret, name.encode(), hashlib.sha256).digest()
    return np.random.default_rng(int.from_bytes(digest[:16], "little"))


def public_rng(name):
    """A generator seeded by the name, so the student's check and the grader see the same inputs."""
    return np.random.default_rng(zlib.crc32(name.encode()))


def rotations(name, n=6):
    rng = public_rng(name)
    return [random_rotations(rng=rng) for _ in range(n)]


def unit_quats(name, n):
    rng = public_rng(name)
    return [quat_normalize(rng.standard_normal(4)) for _ in range(n)]


def axes(name, lengths):
    """Random axes of the given lengths."""
    rng = public_rng(name)
    v = rng.standard_normal((len(lengths), 3))
    return list(v / np.linalg.norm(v, axis=1, keepdims=True) * np.array(lengths)[:, None])


def draw_rotation(rng):
    return random_rotations(rng=rng)


def draw_rotation_where(rng, ok):
    """A random rotation R with ok(R) (rejection sampling)."""
    while True:
        R = random_rotations(rng=rng)
        if ok(R):
            return R


def draw_axis(rng):
    v = rng.standard_normal(3)
    return v / np.linalg.norm(v) * rng.choice([1.0, rng.uniform(0.2, 4.0)])


def tagged(*tags) -> frozenset:
    return frozenset(tags)


def jittered(rng, distance: float) -> float:
    """``distance`` (from a singular input) moved by up to JITTER_DECADES decades either way."""
    return float(distance * 10.0 ** rng.uniform(-JITTER_DECADES, JITTER_DECADES))


#: Distances from a singular input that the public probes cover: every half decade 10^-0.5 ..
#: 1e-12, where standard methods lose precision, switch branch or take a shortcut.
DECADES = tuple(10.0 ** (-k / 2) for k in range(1, 25))
#: Random inputs keep this far (rad) from a singular input: nearer ones are the classes above
#: (10^-0.5 jittered by JITTER_DECADES is 0.56), so a random input never needs their tags.
AWAY = 0.6


# --- predicates on outputs shared by several exercises (Diagnosis.test) --------------------------

def wrong_at(tag):
    """Some output is wrong at a probe tagged ``tag``."""
    def test(outputs, probes, wrong):
        return any(w and tag in p.tags for w, p in zip(wrong, probes, strict=True))
    return test


def nan_at(*tags):
    """Some output is NaN or inf at a probe with one of ``tags``."""
    def test(outputs, probes, wrong):
        return any(not np.isfinite(o).all() and p.tags & set(tags)
                   for o, p in zip(outputs, probes, strict=True))
    return test


def orthonormal(M) -> bool:
    """``M`` is finite and orthonormal (to :data:`~orientlab.checker.tolerances.ORTHONORMAL`)."""
    return bool(np.isfinite(M).all()) and np.abs(M.T @ M - np.eye(3)).max() <= ORTHONORMAL


def unit(v) -> bool:
    """``v`` has norm 1 (to :data:`~orientlab.checker.tolerances.UNIT`)."""
    return abs(np.linalg.norm(v) - 1) <= UNIT


def not_orthonormal(outputs, probes, wrong):
    """Some (finite) output matrix is not orthonormal."""
    return any(np.isfinite(o).all() and not orthonormal(o) for o in outputs)


# --- the mistakes in plain words: labels several exercises share ------------------------------

SINES_SWAPPED = "signs of the sines swapped: the rotation by -θ"
NOT_ORTHONORMAL = "not orthonormal, so not a rotation"
ENTRYWISE_PRODUCT = "entry-by-entry * where a product belongs"
FIXED_AXES = "fixed axes for moving ones (Rx Ry Rz order)"
ROLL_YAW_SWAPPED = "roll and yaw swapped"
RETURNS_DEGREES = "returns degrees, not radians"
READS_DEGREES = "reads the angle as degrees"
AXIS_NOT_NORMALISED = "axis not normalised"
SCALAR_LAST = "scalar last [x, y, z, w], not first"
Q_STAR_P_Q = "q* p q: rotates the other way"

#: What the checker says when it names no misconception (keys from ``checker.core``), in plain
#: words: counted per exercise, never ranked as a habit.
def in_degrees(M, names):
    """``M`` with each angle symbol of ``names`` read as degrees (θ -> θ pi / 180)."""
    import sympy as sp

    from orientlab import symbolic as S
    return M.subs({getattr(S, n): getattr(S, n) * sp.pi / 180 for n in names}, simultaneous=True)


#: A sympy answer whose angles are converted to radians although they are radians already.
RADIANS_AGAIN = "angles converted with pi/180 (they are radians already)"

UNNAMED = {
    "unknown": "wrong, no named mistake",
    "exception": "raised an exception",
    "timeout": "did not finish in time",
    "died": "crashed the check",
    "nan": "returned NaN or inf",
    "low precision": f"right only to about {decade(LOW_PRECISION)} (float32 or rounding)",
    "unfinished dependency": "calls a function that is not finished",
    "dependency": "right, but calls a wrong answer of another exercise (counted there)",
}


def diagnoses_named(ex: Exercise, diagnosis: str, message: str) -> list[Diagnosis]:
    """The diagnoses of ``ex`` behind a recorded verdict: ``diagnosis`` is its key, or two joined
    by ``+``; ``message`` what the student was shown, which tells apart two diagnoses of one key
    (one factor transposed, or the whole product).  Keys that are not ``ex``'s misconceptions
    (``unknown``, ``exception``, ...) are left out; for a message this version of the checker
    does not write, the first diagnosis of that key stands."""
    found = []
    for key in filter(None, (diagnosis or "").split("+")):
        same_key = [d for d in ex.diagnoses if d.key == key]
        if same_key:
            found.append(next((d for d in same_key if d.message in (message or "")), same_key[0]))
    return found


# --- factories for the recurring mistakes ----------------------------------------------------

def transposed_output(message, hint="", label="", stronger_hint=""):
    """The student's matrix is the transpose of the answer (R_ba for R_ab)."""
    return Diagnosis("transpose", message, repair=lambda o, *a: o.T, hint=hint, label=label,
                     stronger_hint=stronger_hint)


def degrees_output(message="Your angles are in degrees; the workbook works in radians.",
                   which=slice(None)):
    """The student's angles (``which`` entries of the output) are in degrees."""
    def repair(o, *args):
        o = o.copy()
        o[which] = np.deg2rad(o[which])
        return o
    return Diagnosis("degrees", message, repair=repair,
                     hint="np.arctan2 and friends return radians; do not convert.",
                     stronger_hint="Remove the np.degrees / np.rad2deg (or the * 180 / pi) from the "
                                   "angles you return.",
                     label=RETURNS_DEGREES)


def degrees_input(reference, message="Your function treats the angle as degrees; angles are in "
                  "radians."):
    """The student's function converts its (radian) angle input as if it were degrees."""
    return Diagnosis("degrees", message, variant=lambda axis, angle: reference(axis, np.deg2rad(angle)),
                     hint="np.sin and np.cos take radians: the angle needs no conversion.",
                     stronger_hint="Remove the np.radians / np.deg2rad (or the * pi / 180) applied to "
                                   "the angle: use the angle as it is given.",
                     label=READS_DEGREES)


def scalar_last_output(message):
    """The student's quaternion is scalar-last [x, y, z, w]."""
    return Diagnosis("scalar-last", message, repair=lambda o, *a: np.r_[o[3], o[:3]],
                     hint="Scalar first: q = [q0, q1, q2, q3] with q0 = cos(φ/2).",
                     stronger_hint="Put the real part first in the array you return: "
                                   "[cos(φ/2), then the three entries of sin(φ/2) v], not the "
                                   "vector part first.",
                     label=SCALAR_LAST)


def reversed_order(message, variant, hint="", label="", stronger_hint=""):
    return Diagnosis("reversed order", message, variant=variant, hint=hint, label=label,
                     stronger_hint=stronger_hint)
