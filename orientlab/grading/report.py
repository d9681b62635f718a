"""``orientlab report``: what the class got wrong, read from the gradebook.

The gradebook keeps, per student and exercise, the status, the message the student was shown and
the mistake the checker named (its ``diagnosis`` key, two joined by ``+`` when both were found).
Each mistake is reported under its plain-words label, defined with the checker's diagnosis
(:mod:`orientlab.checker.exercises.base`), so one key that is two misconceptions in two exercises
("transpose": R^T x, or the sign of Rodrigues' sin term) is two mistakes here, and one
misconception in two exercises (the signs of the sines in R_x and in the factors of R_rpy) is
one.  This module counts them and writes, into one folder:

- ``index.html``: a self-contained page (figures inlined as PNG data, no external request) that
  reads on a phone and in print: the mistakes ranked by how many *students* made them in any
  exercise; optionally the same side by side with another run (``--compare``); per exercise, the
  score distribution, the share correct / incorrect / invalid / not attempted and the mistakes
  with counts, each with every explanation the students were shown and the notebook section that
  teaches it; per notebook, where students stopped; per student, a sortable table of every
  exercise's status and mistake, and per mistake the students to invite to office hours; the
  submissions flagged for review;
- the same figures as PNG files;
- ``summary.md``: the class-level findings for an LMS announcement (never a student's name);
- ``lms-canvas.csv`` and ``lms-moodle.csv``: the grades to import (:mod:`.lms`).

``anonymous=True`` leaves out the per-student table, the invitations and the LMS files, and
replaces names in the review list with pseudonyms keyed by the course secret.
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import html
import io
import re
import sqlite3
import textwrap
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from string import Template

from ..checker.exercises import REGISTRY, of_notebook
from ..checker.exercises.base import UNNAMED, diagnoses_named
from . import gradebook, lms
from .exports import STATUS_ICONS, export, graded_exercises, printable, write_atomic
from .grade import notebooks
from .options import DEFAULTS
from .secret import DEFAULT_SECRET, SecretError, load_or_create

DEFAULT_DB = DEFAULTS["db"]
DEFAULT_OUT = "report"

STATUSES = ("correct", "incorrect", "invalid", "not-attempted")
STATUS_WORDS = {"correct": "correct", "incorrect": "incorrect", "invalid": "invalid",
                "not-attempted": "not attempted"}
#: Okabe-Ito colours (distinguishable with every common colour-vision deficiency) and hatches, so
#: a grey-scale print still tells the four apart.
STATUS_STYLE = {"correct": ("#009E73", ""), "incorrect": ("#D55E00", "//"),
                "invalid": ("#E69F00", "xx"), "not-attempted": ("#BBBBBB", "..")}
#: How a cell of the per-student table starts, so status reads without colour.
NOT_SUBMITTED = "not submitted"
STATUS_MARK = {**STATUS_ICONS, NOT_SUBMITTED: "–"}


class ReportError(RuntimeError):
    """The report cannot be made (no gradebook, an empty one, an unwritable folder)."""


def plural(k: float, word: str) -> str:
    """``1 point``, ``2 points``, ``0.5 points``."""
    return f"{k:g} {word}" + ("" if k == 1 else "s")


def where_taught(exercise_id: str) -> str:
    ex = REGISTRY[exercise_id]
    return f"{ex.notebook} § {ex.section}" if ex.section else ex.notebook


#: exercise id -> its place in the workbook: every table lists exercises in this order.
ORDER = {ex_id: i for i, ex_id in enumerate(REGISTRY)}


def in_order(exercise_ids) -> list[str]:
    return sorted(exercise_ids, key=lambda e: ORDER.get(e, len(ORDER)))


# --- counting -----------------------------------------------------------------------------------


@dataclass(frozen=True)
class Answer:
    """One student's answer to one exercise, as the per-student table shows it."""

    status: str                  # a status of STATUSES, or NOT_SUBMITTED
    mistakes: tuple = ()         # the named mistakes' labels (or what the checker said instead)

    @property
    def text(self) -> str:
        words = "; ".join(self.mistakes) if self.mistakes else STATUS_WORDS.get(self.status, self.status)
        return f"{STATUS_MARK[self.status]} {words}"


@dataclass
class ExerciseCounts:
    id: str
    points: float
    status: Counter = field(default_factory=Counter)
    scores: Counter = field(default_factory=Counter)
    mistakes: Counter = field(default_factory=Counter)      # label -> answers
    told: dict = field(default_factory=lambda: defaultdict(Counter))  # label -> message -> answers
    other: Counter = field(default_factory=Counter)         # UNNAMED key -> answers

    @property
    def total(self) -> int:
        return sum(self.status.values())


@dataclass
class ClassCounts:
    students: list[str]
    exercises: dict[str, ExerciseCounts]
    #: mistake label -> exercise -> the students who made it there
    habits: dict[str, dict[str, set]]
    #: notebook -> [(where the students stopped, how many)], in exercise order
    stopped: dict[str, list[tuple[str, int]]]
    #: (student, notebook, reason) of every submission flagged for review
    flagged: list[tuple[str, str, str]]
    #: student -> total points
    totals: dict[str, float]
    #: student -> exercise -> Answer
    answers: dict[str, dict[str, Answer]] = field(default_factory=dict)

    @property
    def maximum(self) -> float:
        return sum(e.points for e in self.exercises.values())

    @property
    def notebooks(self) -> list[str]:
        return list(dict.fromkeys(REGISTRY[e].notebook for e in self.exercises))

    def ranked_habits(self) -> list[tuple[str, set, dict]]:
        """(mistake label, the students who made it in any exercise, exercise -> students there,
        in exercise order), most students first."""
        rows = [(label, set().union(*by_ex.values()),
                 {e: len(by_ex[e]) for e in in_order(by_ex)}) for label, by_ex in self.habits.items()]
        return sorted(rows, key=lambda r: (-len(r[1]), r[0]))

    def possible(self) -> set[str]:
        """The labels of every mistake the graded exercises can name (a mistake no exercise of this
        run could show is 'not graded', not 0)."""
        return {d.label for e in self.exercises for d in REGISTRY[e].diagnoses}


def _tally(ex: ExerciseCounts, row: dict, habits) -> Answer:
    """Count one result into ``ex`` (and ``habits``); the answer as the student table shows it."""
    ex.status[row["status"]] += 1
    ex.scores[row["score"]] += 1
    if row["submission_status"] == "missing":
        return Answer(NOT_SUBMITTED)
    if row["status"] != "incorrect":
        return Answer(row["status"])
    named = diagnoses_named(REGISTRY[ex.id], row["diagnosis"], row["message"])
    for label in dict.fromkeys(d.label for d in named):
        ex.mistakes[label] += 1
        ex.told[label][printable(row["message"], 2000)] += 1
        habits[label][ex.id].add(row["student"])
    keys = {d.key for d in named}
    others = [k for k in (row["diagnosis"] or "unknown").split("+") if k and k not in keys]
    for key in others:
        ex.other[key] += 1
    labels = [d.label for d in named] + [UNNAMED.get(k, k) for k in others]
    return Answer("incorrect", tuple(dict.fromkeys(labels)))


def _stopped(students, graded, answers, missing) -> dict[str, list[tuple[str, int]]]:
    """Per notebook: not submitted, stopped before each exercise (in order), attempted all."""
    out = {}
    for nb in (n for n in notebooks() if n in graded):
        order = [ex.id for ex in of_notebook(nb)]
        c = Counter()
        for student in students:
            if (student, nb) in missing or not any(e in answers.get(student, {}) for e in order):
                c[NOT_SUBMITTED] += 1
                continue
            mine = answers[student]
            first = next((e for e in order if mine.get(e, Answer("not-attempted")).status
                          == "not-attempted"), None)
            c["attempted every exercise" if first is None else f"stopped before {first}"] += 1
        rows = [NOT_SUBMITTED, *(f"stopped before {e}" for e in order), "attempted every exercise"]
        out[nb] = [(what, c[what]) for what in rows if c[what]]
    return out


def results(conn) -> list[dict]:
    """Every result with its student, notebook, submission status and reasons to review, and the
    message the student was shown (``gradebook.all_results`` has no message)."""
    rows = conn.execute(
        "SELECT s.student, s.notebook, s.status, s.review, r.exercise, r.score, r.status, r.diagnosis,"
        " r.message FROM results r JOIN submissions s ON s.id = r.submission_id"
        " ORDER BY s.student, s.notebook, r.exercise").fetchall()
    keys = ("student", "notebook", "submission_status", "review", "exercise_id", "score", "status",
            "diagnosis", "message")
    return [dict(zip(keys, r, strict=True)) for r in rows]


def count(conn) -> ClassCounts:
    """Everything the report shows, counted from the gradebook (no names are dropped here)."""
    students = gradebook.students(conn)
    graded = gradebook.graded_notebooks(conn)           # the assignment's notebooks only
    exercises = {ex.id: ExerciseCounts(ex.id, float(ex.points)) for ex in graded_exercises(conn)}
    habits: dict[str, dict[str, set]] = defaultdict(lambda: defaultdict(set))
    answers: dict[str, dict[str, Answer]] = defaultdict(dict)
    missing, flagged, seen = set(), {}, set()
    totals = dict.fromkeys(students, 0.0)
    for r in results(conn):
        ex = exercises.get(r["exercise_id"])
        if ex is None:                                  # an exercise since removed from the workbook
            continue
        totals[r["student"]] = totals.get(r["student"], 0.0) + r["score"]
        answers[r["student"]][ex.id] = _tally(ex, r, habits)
        sub = (r["student"], r["notebook"])
        if sub not in seen:                             # once per submission, not per exercise
            seen.add(sub)
            if r["submission_status"] == "missing":
                missing.add(sub)
            review = gradebook.parts(r["review"])
            if review:
                flagged[sub] = "; ".join(review)
    return ClassCounts(students, exercises, {k: dict(v) for k, v in habits.items()},
                       _stopped(students, graded, answers, missing),
                       [(s, nb, why) for (s, nb), why in sorted(flagged.items())], totals,
                       {s: dict(a) for s, a in answers.items()})


def pseudonyms(students: list[str], key: bytes) -> dict[str, str]:
    """A pseudonym per student ("student 07"), stable for a course: numbered in the order of an
    HMAC of the names under the course secret ``key``, so the roster alone does not say who is
    who (an unsalted hash would)."""
    order = sorted(students, key=lambda s: hmac.new(key, s.encode("utf-8", "surrogateescape"),
                                                    hashlib.sha256).hexdigest())
    width = len(str(len(order)))
    return {s: f"student {i + 1:0{width}d}" for i, s in enumerate(order)}


def _pct(n: int, total: int) -> str:
    return f"{100 * n / total:.0f}%" if total else "0%"


# --- figures: sized to stay legible at a phone's width (about 360 px) --------------------------

#: Inches wide, laid out inside that width: at 12 pt the text is about 13 px high when a figure
#: fills a 390 px phone, and every figure is shown at the same scale.
FIG_WIDTH = 4.6
FIG_RC = {"font.size": 12, "figure.titlesize": 13, "figure.titleweight": "bold", "legend.fontsize": 11,
          "axes.spines.top": False, "axes.spines.right": False, "hatch.linewidth": 0.6}


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=150, bbox_inches="tight", pad_inches=0.05, facecolor="white")
    return buf.getvalue()


def _wrap(text: str, width: int = 24) -> str:
    return textwrap.fill(text, width, break_long_words=False)


def _tick(exercise_id: str) -> str:
    """An exercise id on two lines (``euler.`` / ``rpy_from_matrix``): narrow enough for a phone."""
    return exercise_id.replace(".", ".\n", 1)


def _new_figure(height: float):
    """A Figure laid out within FIG_WIDTH, with a canvas (text can be measured before saving)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(FIG_WIDTH, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _freeze(fig) -> None:
    """Lay the figure out now and keep that layout (so text added next can be measured)."""
    fig.canvas.draw()
    fig.set_layout_engine("none")


def _label_segments(ax, bars, counts: list[int], word: str, small: list[list[str]]) -> None:
    """Each segment's count inside it where it fits; the others go to ``small``, written under the
    bar's end."""
    renderer = ax.figure.canvas.get_renderer()
    for i, (bar, k) in enumerate(zip(bars, counts, strict=True)):
        if not k:
            continue
        text = ax.text(bar.get_x() + bar.get_width() / 2, bar.get_y() + bar.get_height() / 2, str(k),
                       ha="center", va="center", fontsize=11,
                       bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.85})
        room = ax.transData.transform((bar.get_width(), 0))[0] - ax.transData.transform((0, 0))[0]
        if text.get_window_extent(renderer).width > room - 2:
            text.remove()
            small[i].append(f"{k} {word}")


def status_figure(counts: ClassCounts):
    exs = [e for e in counts.exercises.values() if e.total]
    fig = _new_figure(0.62 * len(exs) + 1.9)
    ax = fig.subplots()
    left = [0.0] * len(exs)
    stacks = []
    for status in STATUSES:
        colour, hatch = STATUS_STYLE[status]
        shares = [100 * e.status[status] / e.total for e in exs]
        stacks.append(ax.barh([_tick(e.id) for e in exs], shares, left=left, height=0.55, color=colour,
                              hatch=hatch, edgecolor="black", linewidth=0.4, label=STATUS_WORDS[status]))
        left = [a + b for a, b in zip(left, shares, strict=True)]
    ax.set_ylim(len(exs) - 0.5, -0.5)                  # first exercise on top, no blank rows
    ax.set_xlim(0, 100)
    ax.set_xlabel(f"% of the class ({plural(len(counts.students), 'student')});\nin the bars: students")
    fig.suptitle("Each exercise, by status")
    fig.legend(ncol=2, loc="outside lower center", frameon=False)
    _freeze(fig)
    small: list[list[str]] = [[] for _ in exs]
    for status, bars in zip(STATUSES, stacks, strict=True):
        _label_segments(ax, bars, [e.status[status] for e in exs], STATUS_WORDS[status], small)
    for i, more in enumerate(small):
        if more:
            ax.text(100, i + 0.3, ", ".join(more), ha="right", va="top", fontsize=10)
    alt = "Bar chart, share of the class per exercise: " + "; ".join(
        f"{e.id} " + ", ".join(f"{e.status[s]} {STATUS_WORDS[s]} ({_pct(e.status[s], e.total)})"
                               for s in STATUSES) for e in exs) + "."
    return fig, alt


def mistakes_figure(counts: ClassCounts):
    ranked = counts.ranked_habits()
    n = len(counts.students)
    labels = [_wrap(k) for k, _, _ in ranked]
    fig = _new_figure(sum(0.3 + 0.21 * lab.count("\n") for lab in labels) + 1.2)
    ax = fig.subplots()
    bars = ax.barh(range(len(ranked)), [len(s) for _, s, _ in ranked], color="#0072B2",
                   edgecolor="black", linewidth=0.4)
    ax.bar_label(bars, [f"{len(s)} ({_pct(len(s), n)})" for _, s, _ in ranked], padding=3)
    ax.set_yticks(range(len(ranked)), labels)
    ax.set_ylim(len(ranked) - 0.5, -0.5)               # most students on top
    ax.set_xlim(0, max(len(s) for _, s, _ in ranked) * 1.5)
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.set_xlabel(f"students who made it in any\nexercise (of {n})")
    fig.suptitle("The class's mistakes, by students")
    alt = "Bar chart, students per mistake: " + "; ".join(
        f"{k}: {len(s)} of {n}" for k, s, _ in ranked) + "."
    return fig, alt


def totals_figure(counts: ClassCounts):
    fig = _new_figure(3.0)
    ax = fig.subplots()
    maximum = counts.maximum
    totals = Counter(counts.totals.values())
    bars = ax.bar(list(totals), list(totals.values()), width=0.8 if maximum > 3 else 0.4,
                  color="#56B4E9", edgecolor="black", linewidth=0.4)
    ax.bar_label(bars, padding=2)
    ax.set_xlim(-0.6, maximum + 0.6)
    ax.set_ylim(0, max(totals.values()) * 1.2)
    ax.xaxis.get_major_locator().set_params(integer=True)
    ax.yaxis.get_major_locator().set_params(integer=True)
    ax.set_xlabel(f"total points (of {maximum:g})")
    ax.set_ylabel("students")
    fig.suptitle("Total scores")
    alt = f"Bar chart of total scores (of {plural(maximum, 'point')}): " + "; ".join(
        f"{plural(k, 'student')} with {plural(t, 'point')}" for t, k in sorted(totals.items())) + "."
    return fig, alt


def figures(counts: ClassCounts) -> dict[str, tuple[bytes, str]]:
    """name -> (PNG, alt text): counts only, never a name. Drawn with matplotlib's Figure (no
    pyplot, no backend or display needed)."""
    import matplotlib

    out = {}
    with matplotlib.rc_context(FIG_RC):
        makers = {"status": status_figure, "totals": totals_figure}
        if counts.habits:
            makers["mistakes"] = mistakes_figure
        for name, make in makers.items():
            fig, alt = make(counts)
            out[name] = (_png(fig), alt)
    return out


# --- the page: templates (string.Template) that escape every value unless it is Markup ---------

CSS = """
*,*::before,*::after{box-sizing:border-box}html{-webkit-text-size-adjust:100%}
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"Liberation Sans",sans-serif;max-width:60rem;
margin:0 auto;padding:.75rem 1rem 2rem;color:#1a1a1a;background:#fff;line-height:1.45;
overflow-wrap:break-word}
h1{font-size:1.55rem;line-height:1.2;margin:.5rem 0}h2{font-size:1.25rem;margin:2rem 0 .5rem;
border-bottom:2px solid #ddd}h3{font-size:1.05rem;margin:1.5rem 0 .25rem}
nav ul{list-style:none;padding:0;margin:.5rem 0;display:flex;flex-wrap:wrap;gap:.25rem 1rem}
.scroll{overflow-x:auto;margin:.5rem 0 1rem;max-width:100%}
table{border-collapse:collapse;width:100%}
th,td{border:1px solid #999;padding:.25rem .45rem;text-align:left;vertical-align:top}
thead th{background:#eee}td.n,th.n{text-align:right;white-space:nowrap}
figure{margin:1rem 0;flex:1 1 20rem;max-width:30rem}img{display:block;width:100%;height:auto}
.figures{display:flex;flex-wrap:wrap;gap:0 2rem;align-items:flex-start}
code{background:#f3f3f3;padding:0 .2em}.muted{color:#555}
ul.told{margin:0;padding-left:1.1rem}ul.told li{margin:.15rem 0}
table.students{width:auto;font-size:.9rem}
table.students td,table.students th{min-width:6.5rem;max-width:12rem}
table.students td.n,table.students th[data-type]{min-width:0}
table.stopped{width:auto;min-width:min(100%,24rem)}
table.students th:first-child,table.students td:first-child{position:sticky;left:0;
background:#fff;min-width:0;z-index:1;box-shadow:1px 0 0 #999}
table.students thead th:first-child{background:#eee}
td.correct{background:#e8f5ee}td.incorrect{background:#fdeee6}td.invalid{background:#fdf3dc}
th button{font:inherit;font-weight:bold;color:inherit;background:none;border:0;padding:0;
cursor:pointer;text-align:left}
th[aria-sort=ascending] button::after{content:" \\25B2"}
th[aria-sort=descending] button::after{content:" \\25BC"}
@media screen and (max-width:40rem){
table.stack thead{position:absolute;width:1px;height:1px;overflow:hidden;clip:rect(0 0 0 0)}
table.stack,table.stack tbody,table.stack tr,table.stack th,table.stack td{display:block;width:auto}
table.stack tr{border:1px solid #999;margin:0 0 .6rem;padding:.35rem .6rem}
table.stack th,table.stack td{border:0;padding:.1rem 0;text-align:left}
table.stack td[data-label]::before{content:attr(data-label) ": ";font-weight:bold;color:#555}
table.stack td.n{white-space:normal}}
.print-only{display:none}ul.by-student{padding-left:1rem;font-size:9pt}
@media print{body{max-width:none;padding:0;font-size:10pt}nav{display:none}.scroll{overflow:visible}
.student-table,.screen-only{display:none}.print-only{display:block}
figure{max-width:24rem}h2,h3{break-after:avoid}tr,figure{break-inside:avoid}
th button::after{content:none!important}}
"""

#: Click a column's heading to sort by it (again to reverse); plain DOM, no framework.
SCRIPT = """
document.querySelectorAll("table.sortable").forEach(function (table) {
  var heads = table.tHead.rows[0].cells;
  Array.prototype.forEach.call(heads, function (th, col) {
    var button = th.querySelector("button");
    if (!button) return;
    button.addEventListener("click", function () {
      var up = th.getAttribute("aria-sort") !== "ascending";
      Array.prototype.forEach.call(heads, function (h) { h.removeAttribute("aria-sort"); });
      th.setAttribute("aria-sort", up ? "ascending" : "descending");
      var numeric = th.getAttribute("data-type") === "number";
      var body = table.tBodies[0];
      var rows = Array.prototype.slice.call(body.rows);
      function key(row) {
        var cell = row.cells[col];
        var k = cell.getAttribute("data-sort") || cell.textContent;
        return numeric ? parseFloat(k) : k;
      }
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        var c = numeric ? x - y : x.localeCompare(y);
        return up ? c : -c;
      });
      rows.forEach(function (row) { body.appendChild(row); });
    });
  });
});
"""


class Markup(str):
    """HTML already made (a rendered fragment, the page's CSS and script): a template puts it in as
    it is; every other value is escaped."""


def escape(value) -> Markup:
    """A value as HTML text: printable, on one line, at most 2000 characters, escaped (Markup as
    it is)."""
    return value if isinstance(value, Markup) else Markup(html.escape(printable(value, 2000)))


def render(template: str, **values) -> Markup:
    """``template`` (:class:`string.Template`: ``$name``) with every value escaped but Markup."""
    return Markup(Template(template).substitute({k: escape(v) for k, v in values.items()}))


def join(fragments, sep: str = "") -> Markup:
    """The fragments, each escaped but Markup, with the HTML ``sep`` between them."""
    return Markup(sep.join(escape(f) for f in fragments))


# The page's templates (``string.Template``; every value is escaped unless it is Markup).
PAGE = """<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>\
<meta name='viewport' content='width=device-width, initial-scale=1'>\
<title>orientlab report: what the class got wrong</title><style>$css</style></head><body>
<h1>What the class got wrong</h1>
<p>$students, $exercises ($notebooks; $points). Each mistake is the one the checker named for that \
answer; its explanations are what the students were told.</p>
$sections
<script>$script</script></body></html>"""
TABLE = ("<div class='scroll'><table class='$cls'><thead><tr>$head</tr></thead><tbody>$rows</tbody>"
         "</table></div>")
FIGURE = "<figure><img src='data:image/png;base64,$data' alt='$alt'></figure>"
SECTION = "<section><h2 id='$id'>$title</h2>$body</section>"
HABITS_INTRO = ("<p>A student who makes one mistake in three exercises counts once: these are the habits "
                "to re-explain.</p>")
EXERCISE = ("<h3 id='$id'>$ex: <code>$variable</code>, $points <span class='muted'>($where)</span></h3>"
            "<p>$shares.<br>Scores: $scores.</p>$mistakes")
STOPPED_INTRO = ("<p>Per notebook, the first exercise each student did not attempt, in the order of the "
                 "notebook.</p>")
STUDENTS = ("<p class='screen-only'>Each exercise's status and, when wrong, the mistake. Click a heading "
            "to sort by it.</p><p class='print-only'>Each student's total and every exercise not correct."
            "</p><div class='scroll student-table'><table class='students sortable'><thead><tr>"
            "<th scope='col'><button type='button'>student</button></th><th scope='col' "
            "data-type='number'><button type='button'>total<br>(of $maximum)</button></th>$heads</tr>"
            "</thead><tbody>$rows</tbody></table></div><ul class='by-student print-only'>$on_paper</ul>")
STUDENT_HEAD = "<th scope='col' data-exercise='$id'><button type='button'>$ex</button></th>"
STUDENT_ROW = "<tr><th scope='row'>$student</th><td class='n'>$total</td>$cells</tr>"
STUDENT_CELL = "<td class='$status' data-sort='$rank $text'>$text</td>"
ON_PAPER = "<li data-student='$student'><b>$student</b>, $total of $points: $missed</li>"
INVITATIONS_INTRO = "<p>Per mistake, the students who made it in any exercise.</p>"
COMPARE = ("<ul>$runs</ul><p>Students who made each mistake in any exercise, and their share of each "
           "run's class; the difference is in percentage points. \u201cnot graded\u201d: that run graded "
           "no exercise where the mistake can show.</p>$table")
COMPARE_RUN = "<li><b>$run</b>: $name, $students, $notebooks</li>"
REVIEW_INTRO = "<p>The score stands; the grader found signs of forgery in the source.</p>"


def _ex(exercise_id: str) -> Markup:
    """An exercise id as code, breakable after its dot on a narrow screen."""
    return render("<code>$id</code>", id=join(exercise_id.split("."), ".<wbr>"))


def _cell(content, cls: str = "") -> tuple:
    return content, cls


def _table(head: list[str], rows: list[list], cls: str = "stack") -> Markup:
    """A table in its own horizontal scroller (the page itself never scrolls sideways); with
    ``stack``, each row becomes a block on a narrow screen, every cell named by its column.
    ``head``: plain text; ``rows``: cells as text, Markup or ``(either, class)``, the first the
    row's heading."""
    body = []
    for row in rows:
        cells = []
        for i, (h, cell) in enumerate(zip(head, row, strict=True)):
            content, c = cell if isinstance(cell, tuple) else (cell, "")
            klass = render(" class='$c'", c=c) if c else ""
            cells.append(render("<th scope='row'$klass>$content</th>", klass=klass, content=content)
                         if i == 0 else render("<td$klass data-label='$h'>$content</td>", klass=klass,
                                               h=h, content=content))
        body.append(render("<tr>$cells</tr>", cells=join(cells)))
    return render(TABLE, cls=cls, head=join(render("<th scope='col'>$h</th>", h=h) for h in head),
                  rows=join(body))


def _section(id: str, title: str, *body) -> Markup:
    return render(SECTION, id=id, title=title, body=join(body))


def _figure(figs: dict, name: str) -> Markup:
    if name not in figs:
        return Markup()
    png, alt = figs[name]
    return render(FIGURE, data=Markup(base64.b64encode(png).decode("ascii")), alt=Markup(html.escape(alt)))


def _habits_section(counts: ClassCounts, figs: dict) -> Markup:
    n = len(counts.students)
    title = "Across the class: mistakes by students"
    ranked = counts.ranked_habits()
    if not ranked:
        return _section("habits", title, Markup(HABITS_INTRO), _figure(figs, "mistakes"),
                        Markup("<p>No named mistakes.</p>"))
    rows = [[label, _cell(f"{len(who)} ({_pct(len(who), n)})", "n"),
             join((render("$ex ($k)", ex=_ex(e), k=k) for e, k in by_ex.items()), ", "),
             join(dict.fromkeys(escape(where_taught(e)) for e in by_ex), "; ")]
            for label, who, by_ex in ranked]
    return _section("habits", title, Markup(HABITS_INTRO), _figure(figs, "mistakes"),
                    _table(["mistake", "students", "in exercises (students)", "taught in"], rows))


def _told(told: Counter) -> Markup:
    """Every explanation the students were shown for one mistake, with how many saw it."""
    items = join(render("<li>$message <span class='muted'>($k)</span></li>", message=message,
                        k=plural(k, "answer")) for message, k in told.most_common())
    return render("<ul class='told'>$items</ul>", items=items)


def _exercise_section(e: ExerciseCounts) -> Markup:
    ex = REGISTRY[e.id]
    shares = ", ".join(f"{STATUS_WORDS[s]} {e.status[s]} ({_pct(e.status[s], e.total)})" for s in STATUSES)
    scores = ", ".join(f"{plural(score, 'point')}: {k}" for score, k in sorted(e.scores.items()))
    mistakes = Markup()
    if e.mistakes or e.other:
        rows = [[label, _cell(f"{k} ({_pct(k, e.total)})", "n"), _told(e.told[label])]
                for label, k in e.mistakes.most_common()]
        rows += [[_cell(UNNAMED.get(key, key), "muted"), _cell(f"{k} ({_pct(k, e.total)})", "n"),
                  _cell("no named mistake", "muted")] for key, k in e.other.most_common()]
        mistakes = _table(["mistake", "answers", "what the checker told them"], rows)
    return render(EXERCISE, id=e.id, ex=_ex(e.id), variable=ex.variable, points=plural(e.points, "point"),
                  where=where_taught(e.id), shares=shares, scores=scores, mistakes=mistakes)


def _exercises_section(counts: ClassCounts, figs: dict) -> Markup:
    return _section("exercises", "Per exercise", Markup("<div class='figures'>"), _figure(figs, "status"),
                    _figure(figs, "totals"), Markup("</div>"),
                    *(_exercise_section(e) for e in counts.exercises.values() if e.total))


def _stopped_section(counts: ClassCounts) -> Markup:
    parts = [Markup(STOPPED_INTRO)]
    for nb, outcomes in counts.stopped.items():
        rows = [[render("stopped before $ex", ex=_ex(what.removeprefix("stopped before ")))
                 if what.startswith("stopped before ") else what, _cell(str(k), "n")]
                for what, k in outcomes]
        parts += [render("<h3>$nb</h3>", nb=nb), _table(["where", "students"], rows, cls="stopped")]
    return _section("stopped", "Where students stopped", *parts)


def _students_section(counts: ClassCounts) -> Markup:
    ids = list(counts.exercises)
    rank = {s: i for i, s in enumerate([*STATUSES, NOT_SUBMITTED])}
    rows = []
    for s in counts.students:
        mine = counts.answers.get(s, {})
        answers = [mine.get(e, Answer(NOT_SUBMITTED)) for e in ids]
        cells = join(render(STUDENT_CELL, status=a.status, rank=rank[a.status], text=a.text) for a in answers)
        rows.append(render(STUDENT_ROW, student=s, total=f"{counts.totals.get(s, 0):g}", cells=cells))
    heads = join(render(STUDENT_HEAD, id=e, ex=_ex(e)) for e in ids)
    return _section("students", "Per student", render(STUDENTS, maximum=f"{counts.maximum:g}", heads=heads,
                                                      rows=join(rows), on_paper=_students_in_print(counts)))


def _students_in_print(counts: ClassCounts) -> Markup:
    """The per-student table as a list for paper (too wide for a page): each student's total and
    every exercise not correct."""
    items = []
    for s in counts.students:
        mine = counts.answers.get(s, {})
        missed = join((render("$ex $text", ex=_ex(e), text=a.text) for e in counts.exercises
                       if (a := mine.get(e, Answer(NOT_SUBMITTED))).status != "correct"), "; ")
        items.append(render(ON_PAPER, student=s, total=f"{counts.totals.get(s, 0):g}",
                            points=plural(counts.maximum, "point"), missed=missed or "all correct"))
    return join(items)


def _invitations_section(counts: ClassCounts) -> Markup:
    ranked = counts.ranked_habits()
    title = "Who to invite to office hours"
    if not ranked:
        return _section("invitations", title, Markup(INVITATIONS_INTRO),
                        Markup("<p>Nobody: no named mistakes.</p>"))
    rows = [[label, join((_ex(e) for e in by_ex), ", "), _cell(str(len(who)), "n"),
             join(sorted(who), ", ")] for label, who, by_ex in ranked]
    return _section("invitations", title, Markup(INVITATIONS_INTRO),
                    _table(["mistake", "in exercises", "students", "who"], rows, cls="stack invitations"))


def compare_rows(a: ClassCounts, b: ClassCounts) -> list[tuple[str, int | None, int | None]]:
    """(mistake label, students in a, students in b) for every mistake either run shows; None
    where that run graded no exercise that can show it.  Most students (of a, then b) first."""
    ha = {label: len(who) for label, who, _ in a.ranked_habits()}
    hb = {label: len(who) for label, who, _ in b.ranked_habits()}
    pa, pb = a.possible(), b.possible()
    rows = [(label, ha.get(label, 0) if label in pa else None, hb.get(label, 0) if label in pb else None)
            for label in set(ha) | set(hb)]
    return sorted(rows, key=lambda r: (-(r[1] or 0), -(r[2] or 0), r[0]))


def _share(k: int | None, n: int) -> Markup:
    return Markup("<span class='muted'>not graded</span>") if k is None else escape(f"{k} ({_pct(k, n)})")


def _compare_section(a: ClassCounts, b: ClassCounts, names: tuple[str, str]) -> Markup:
    na, nb = len(a.students), len(b.students)
    rows = []
    for label, ka, kb in compare_rows(a, b):
        diff = "" if ka is None or kb is None else f"{100 * ka / na - 100 * kb / nb:+.0f}"
        rows.append([label, _cell(_share(ka, na), "n"), _cell(_share(kb, nb), "n"), _cell(diff, "n")])
    runs = join(render(COMPARE_RUN, run=run, name=name, students=plural(len(c.students), "student"),
                       notebooks=", ".join(c.notebooks))
                for run, name, c in zip("AB", names, (a, b), strict=True))
    head = ["mistake", f"A: students (of {na})", f"B: students (of {nb})", "A − B (% points)"]
    return _section("compare", "Side by side with another run",
                    render(COMPARE, runs=runs, table=_table(head, rows, cls="stack compare")))


def _review_section(counts: ClassCounts, names: dict[str, str], anonymous: bool) -> Markup:
    title = "Flagged for review"
    if not counts.flagged:
        return _section("review", title, Markup("<p>None.</p>"))
    rows = []
    for student, nb, why in counts.flagged:
        if anonymous:             # a copy's reason names the other students
            for other in counts.students:
                why = why.replace(repr(other), names[other])
        rows.append([names[student], nb, why])
    return _section("review", title, Markup(REVIEW_INTRO),
                    _table(["student", "notebook", "why"], rows, cls="stack review"))


def _nav(anonymous: bool, compared: bool) -> Markup:
    links = [("habits", "mistakes"), ("compare", "side by side"), ("exercises", "per exercise"),
             ("stopped", "where students stopped"), ("students", "per student"),
             ("invitations", "office hours"), ("review", "flagged")]
    shown = [(a, t) for a, t in links if (compared or a != "compare")
             and not (anonymous and a in ("students", "invitations"))]
    return render("<nav><ul>$items</ul></nav>",
                  items=join(render("<li><a href='#$a'>$t</a></li>", a=a, t=t) for a, t in shown))


def html_page(counts: ClassCounts, figs: dict, anonymous: bytes | None = None,
              compare: tuple[ClassCounts, tuple[str, str]] | None = None) -> str:
    """The page; ``anonymous`` (the course secret) leaves out every name, ``compare`` is another
    run's counts and the two runs' names."""
    names = pseudonyms(counts.students, anonymous) if anonymous else {s: s for s in counts.students}
    graded = sum(1 for e in counts.exercises.values() if e.total)
    sections = [_nav(bool(anonymous), compare is not None), _habits_section(counts, figs)]
    if compare is not None:
        sections.append(_compare_section(counts, compare[0], compare[1]))
    sections += [_exercises_section(counts, figs), _stopped_section(counts)]
    if not anonymous:
        sections += [_students_section(counts), _invitations_section(counts)]
    sections.append(_review_section(counts, names, bool(anonymous)))
    return str(render(PAGE, css=Markup(CSS), script=Markup(SCRIPT), students=plural(len(counts.students),
                      "student"), exercises=plural(graded, "exercise"), notebooks=", ".join(counts.notebooks),
                      points=plural(counts.maximum, "point"), sections=join(sections, "\n")))


def _md(text: str) -> str:
    """Text for Markdown: ``*`` and ``_`` escaped outside `code` spans (q* p q, R_ab)."""
    parts = str(text).split("`")
    return "`".join(re.sub(r"([*_\\])", r"\\\1", part) if i % 2 == 0 else part
                    for i, part in enumerate(parts))


def markdown_summary(counts: ClassCounts, top: int = 5) -> str:
    """The class-level findings for an announcement: counts and explanations, never a name."""
    n = len(counts.students)
    lines = [f"# What the class got wrong ({plural(n, 'student')})", ""]
    ranked = counts.ranked_habits()[:top]
    if ranked:
        lines += ["## The most common mistakes", ""]
        for label, who, by_ex in ranked:
            first = max(by_ex, key=lambda e: (by_ex[e], -ORDER[e]))
            told = counts.exercises[first].told[label].most_common(1)[0][0]
            where = ", ".join(f"`{e}` ({k})" for e, k in by_ex.items())
            lines.append(f"- **{_md(label)}**: {len(who)} of {n} students ({_pct(len(who), n)}), in "
                         f"{where}. {_md(told)} (See {_md(where_taught(first))}.)")
        lines.append("")
    lines += ["## Per exercise", "", "| exercise | correct | incorrect | invalid | not attempted | "
              "most common mistake |", "|---|---|---|---|---|---|"]
    for e in counts.exercises.values():
        if not e.total:
            continue
        common = e.mistakes.most_common(1)
        mistake = f"{_md(common[0][0])} ({common[0][1]})" if common else ""
        lines.append(f"| `{e.id}` | " + " | ".join(f"{e.status[s]} ({_pct(e.status[s], e.total)})"
                                                   for s in STATUSES) + f" | {mistake} |")
    return "\n".join(lines) + "\n"


# --- reading gradebooks and writing the folder --------------------------------------------------

TABLES = {"students", "submissions", "results"}


def read_counts(db, flag: str = "") -> ClassCounts:
    """The counts of the gradebook at ``db`` (given as ``flag``, e.g. ``--compare``); ReportError
    saying what is wrong with the file otherwise (missing, not SQLite, SQLite without a
    gradebook's tables, no students)."""
    db = Path(db)
    said = f"{flag} {db}" if flag else str(db)
    if not db.is_file():
        if flag:
            raise ReportError(f"{flag}: no gradebook at {db}")
        raise ReportError(f"no gradebook at {db}: run `orientlab grade SUBMISSIONS` first (or pass --db)")
    expected = "expected the SQLite gradebook that `orientlab grade` writes"
    try:
        ro = sqlite3.connect(db.resolve().as_uri() + "?mode=ro", uri=True)
        try:
            tables = {r[0] for r in ro.execute("SELECT name FROM sqlite_master WHERE type = 'table'")}
        finally:
            ro.close()
    except sqlite3.Error as exc:
        raise ReportError(f"{said} is not a gradebook ({exc}): {expected}") from None
    if not TABLES <= tables:
        raise ReportError(f"{said} is not a gradebook (no table {', '.join(sorted(TABLES - tables))}): "
                          f"{expected}")
    try:
        conn = gradebook.connect(db)
        try:
            counts = count(conn)
        finally:
            conn.close()
    except sqlite3.Error as exc:
        raise ReportError(f"cannot read the gradebook {said}: {exc}") from None
    if not counts.students:
        raise ReportError(f"the gradebook {said} has no students yet: run `orientlab grade` first")
    return counts


def _key(secret) -> bytes:
    if not Path(secret).is_file():
        raise ReportError(f"--anonymous needs the course secret (the pseudonyms are keyed by it); "
                          f"there is none at {secret}: pass --secret FILE, the one you grade with")
    try:
        return load_or_create(secret)[0]
    except (SecretError, OSError) as exc:
        raise ReportError(str(exc)) from None


def _run_names(db: Path, other: Path) -> tuple[str, str]:
    """How the page calls the two runs: their file names, or their paths if those are the same."""
    return (db.name, other.name) if db.name != other.name else (str(db), str(other))


def main(db=DEFAULT_DB, out=DEFAULT_OUT, anonymous: bool = False, secret=DEFAULT_SECRET,
         compare=None, assignment: str | None = None) -> list[Path]:
    """Write the report into ``out``; returns the files written, ``index.html`` first.

    ``anonymous``: no names (pseudonyms keyed by the course secret in ``secret``; no per-student
    table, invitations or LMS files).  ``compare``: another gradebook, put side by side per
    mistake.  ``assignment``: the grade column's name in the LMS files.  Raises ReportError."""
    key = _key(secret) if anonymous else None
    counts = read_counts(db)
    other = None
    if compare is not None:
        other = (read_counts(compare, "--compare"), _run_names(Path(db), Path(compare)))
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f"cannot write the report into {out}: {exc.strerror or exc}") from None
    figs = figures(counts)
    write_atomic(out / "index.html", html_page(counts, figs, key, other))
    write_atomic(out / "summary.md", markdown_summary(counts))
    written = [out / "index.html", out / "summary.md"]
    for name, (png, _) in figs.items():
        write_atomic(out / f"{name}.png", png)
        written.append(out / f"{name}.png")
    if not anonymous:
        conn = gradebook.connect(db)
        try:
            for name, file in lms.FILES.items():
                export(name, conn, out / file, assignment=assignment)
                written.append(out / file)
        finally:
            conn.close()
    return written
