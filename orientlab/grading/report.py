"""``orientlab report``: what the class got wrong, read from the gradebook.

The gradebook keeps, per student and exercise, the status and the mistake the checker named (its
``diagnosis``: ``transpose``, ``reversed order``, ``degrees``, two joined by ``+`` when both were
found).  This module counts them and writes, into one folder:

- ``index.html``: a self-contained page (figures inlined as PNG data, no external request) with,
  per exercise, the score distribution, the share correct / incorrect / invalid / not attempted and
  the named mistakes with counts, most frequent first, each with the checker's explanation and the
  notebook section that teaches it; across the class, the mistakes ranked by how many *students*
  made them in any exercise; per notebook, where students stopped; the submissions flagged for
  review;
- the same figures as PNG files;
- ``summary.md``: the class-level findings for an LMS announcement (never a student's name).

Class-level figures never show names; ``anonymous=True`` replaces them everywhere (the review list
is the only place they appear).
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import html
import io
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path

from ..checker.exercises import REGISTRY
from . import gradebook
from .exports import printable, split_reason, write_atomic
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

#: What the checker says when it names no misconception: wrong in a way it has no name for, or the
#: code failed. Counted per exercise, never ranked as a misconception.
OTHER = {
    "unknown": "wrong, no named mistake",
    "exception": "raised an exception",
    "timeout": "did not finish in time",
    "died": "crashed the check",
    "nan": "returned NaN or inf",
    "low precision": "right only to about 1e-4 (float32 or rounding)",
    "unfinished dependency": "calls a function that is not finished",
    "dependency": "right, but calls a wrong answer of another exercise (counted there)",
}


class ReportError(RuntimeError):
    """The report cannot be made (no gradebook, an empty one, an unwritable folder)."""


def mistakes(diagnosis: str) -> list[str]:
    """The mistakes in one diagnosis: ``"degrees+no lock branch"`` -> both."""
    return [part for part in (diagnosis or "").split("+") if part]


def explanation(exercise_id: str, key: str) -> str:
    """The checker's plain-words explanation of ``key`` in that exercise ('' if it has none)."""
    ex = REGISTRY.get(exercise_id)
    for diag in (ex.diagnoses if ex else ()):
        if diag.key == key:
            return diag.message
    return OTHER.get(key, "")


def is_misconception(exercise_id: str, key: str) -> bool:
    ex = REGISTRY.get(exercise_id)
    return bool(ex) and any(d.key == key for d in ex.diagnoses)


def where_taught(exercise_id: str) -> str:
    ex = REGISTRY[exercise_id]
    return f"{ex.notebook} § {ex.section}" if ex.section else ex.notebook


@dataclass
class ExerciseCounts:
    id: str
    points: float
    status: Counter = field(default_factory=Counter)
    scores: Counter = field(default_factory=Counter)
    mistakes: Counter = field(default_factory=Counter)      # named misconceptions
    other: Counter = field(default_factory=Counter)         # OTHER keys

    @property
    def total(self) -> int:
        return sum(self.status.values())


@dataclass
class ClassCounts:
    students: list[str]
    exercises: dict[str, ExerciseCounts]
    #: misconception -> exercise -> the students who made it there
    habits: dict[str, dict[str, set]]
    #: notebook -> where each student stopped ("before <exercise>", "attempted all", "not submitted")
    stopped: dict[str, Counter]
    #: (student, notebook, reason) of every submission flagged for review
    flagged: list[tuple[str, str, str]]
    #: student -> total points
    totals: dict[str, float]

    def ranked_habits(self) -> list[tuple[str, set, dict]]:
        """(misconception, the students who made it in any exercise, exercise -> count), most
        students first."""
        rows = [(key, set().union(*by_ex.values()), {e: len(s) for e, s in by_ex.items()})
                for key, by_ex in self.habits.items()]
        return sorted(rows, key=lambda r: (-len(r[1]), r[0]))


def count(conn) -> ClassCounts:
    """Everything the report shows, counted from the gradebook (no names are dropped here)."""
    rows = gradebook.all_results(conn)
    students = gradebook.students(conn)
    graded = gradebook.graded_notebooks(conn)           # the assignment's notebooks only
    exercises = {ex.id: ExerciseCounts(ex.id, float(ex.points)) for ex in REGISTRY.values()
                 if ex.notebook in graded}
    habits: dict[str, dict[str, set]] = defaultdict(lambda: defaultdict(set))
    by_submission: dict[tuple, dict] = defaultdict(dict)
    submission_status: dict[tuple, str] = {}
    flagged = {}
    totals = dict.fromkeys(students, 0.0)
    for r in rows:
        ex = exercises.get(r["exercise_id"])
        if ex is None:                                  # an exercise since removed from the workbook
            continue
        ex.status[r["status"]] += 1
        ex.scores[r["score"]] += 1
        totals[r["student"]] = totals.get(r["student"], 0.0) + r["score"]
        if r["status"] == "incorrect":
            for key in mistakes(r["diagnosis"]):
                if is_misconception(ex.id, key):
                    ex.mistakes[key] += 1
                    habits[key][ex.id].add(r["student"])
                else:
                    ex.other[key] += 1
        sub = (r["student"], r["notebook"])
        by_submission[sub][r["exercise_id"]] = r["status"]
        if sub not in submission_status:                # once per submission, not per exercise
            submission_status[sub] = r["submission_status"]
            review = split_reason(r["reason"])[1]
            if review:
                flagged[sub] = "; ".join(review)
    stopped: dict[str, Counter] = {}
    for nb in (n for n in notebooks() if n in graded):
        order = [ex.id for ex in REGISTRY.values() if ex.notebook == nb]
        c = Counter()
        for student in students:
            statuses = by_submission.get((student, nb))
            if not statuses or submission_status.get((student, nb)) == "missing":
                c["not submitted"] += 1
                continue
            first = next((e for e in order if statuses.get(e, "not-attempted") == "not-attempted"), None)
            c["attempted every exercise" if first is None else f"stopped before {first}"] += 1
        stopped[nb] = c
    return ClassCounts(students, exercises, {k: dict(v) for k, v in habits.items()}, stopped,
                       [(s, nb, why) for (s, nb), why in sorted(flagged.items())], totals)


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


# --- figures ---------------------------------------------------------------------------------


def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight", facecolor="white")
    return buf.getvalue()


def figures(counts: ClassCounts) -> dict[str, tuple[bytes, str]]:
    """name -> (PNG, alt text): counts only, never a name. Drawn with matplotlib's Figure (no
    pyplot, no backend or display needed)."""
    from matplotlib.figure import Figure

    out = {}
    exs = [e for e in counts.exercises.values() if e.total]
    n = len(counts.students)

    fig = Figure(figsize=(7.5, 0.34 * len(exs) + 1.6))
    ax = fig.subplots()
    left = [0.0] * len(exs)
    for status in STATUSES:
        colour, hatch = STATUS_STYLE[status]
        shares = [100 * e.status[status] / e.total for e in exs]
        ax.barh([e.id for e in exs], shares, left=left, color=colour, hatch=hatch, edgecolor="black",
                linewidth=0.4, label=STATUS_WORDS[status])
        left = [a + b for a, b in zip(left, shares, strict=True)]
    ax.invert_yaxis()
    ax.set_xlim(0, 100)
    ax.set_xlabel(f"% of the class ({n} students)")
    ax.set_title("Each exercise: correct, incorrect, invalid, not attempted")
    ax.legend(ncol=4, loc="lower center", bbox_to_anchor=(0.5, 1.06), frameon=False)
    alt = "Bar chart, share of the class per exercise: " + "; ".join(
        f"{e.id} " + ", ".join(f"{_pct(e.status[s], e.total)} {STATUS_WORDS[s]}" for s in STATUSES)
        for e in exs) + "."
    out["status"] = (_png(fig), alt)

    ranked = counts.ranked_habits()
    if ranked:
        fig = Figure(figsize=(7.5, 0.34 * len(ranked) + 1.0))
        ax = fig.subplots()
        ax.barh([k for k, _, _ in ranked], [len(s) for _, s, _ in ranked], color="#0072B2",
                edgecolor="black", linewidth=0.4)
        for i, (_, s, _) in enumerate(ranked):
            ax.text(len(s), i, f" {len(s)} ({_pct(len(s), n)})", va="center")
        ax.invert_yaxis()
        ax.set_xlim(0, max(len(s) for _, s, _ in ranked) * 1.3)
        ax.set_xlabel(f"students who made the mistake in at least one exercise (of {n})")
        ax.set_title("The class's mistakes, by students")
        alt = "Bar chart, students per mistake: " + "; ".join(
            f"{k} {len(s)} of {n}" for k, s, _ in ranked) + "."
        out["mistakes"] = (_png(fig), alt)

    fig = Figure(figsize=(7.5, 2.6))
    ax = fig.subplots()
    maximum = sum(e.points for e in counts.exercises.values())
    totals = Counter(counts.totals.values())
    ax.bar(list(totals), list(totals.values()), width=0.8, color="#56B4E9", edgecolor="black",
           linewidth=0.4)
    ax.set_xlim(-0.5, maximum + 0.5)
    ax.set_xlabel(f"total points (of {maximum:g})")
    ax.set_ylabel("students")
    ax.set_title("Total scores")
    alt = f"Bar chart of total scores (of {maximum:g} points): " + "; ".join(
        f"{k} students with {t:g} points" for t, k in sorted(totals.items())) + "."
    out["totals"] = (_png(fig), alt)
    return out


# --- the page ----------------------------------------------------------------------------------

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",Roboto,"Liberation Sans",sans-serif;max-width:60rem;
margin:2rem auto;padding:0 1rem;color:#1a1a1a;background:#fff;line-height:1.45}
h1,h2,h3{line-height:1.2}table{border-collapse:collapse;margin:.5rem 0 1rem;width:100%}
th,td{border:1px solid #999;padding:.25rem .5rem;text-align:left;vertical-align:top}
th{background:#eee}td.n{text-align:right;white-space:nowrap}img{max-width:100%}
.muted{color:#555}code{background:#f3f3f3;padding:0 .2em}
@media print{body{margin:0;max-width:none}section{break-inside:avoid}}
"""


def _e(text) -> str:
    return html.escape(printable(text, 2000))


def html_page(counts: ClassCounts, figs: dict, anonymous: bytes | None = None) -> str:
    n = len(counts.students)
    names = pseudonyms(counts.students, anonymous) if anonymous else {s: s for s in counts.students}
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             f"<meta name='viewport' content='width=device-width, initial-scale=1'>"
             f"<title>orientlab report: what the class got wrong</title><style>{CSS}</style></head><body>",
             "<h1>What the class got wrong</h1>",
             f"<p>{n} students, {sum(1 for e in counts.exercises.values() if e.total)} exercises. "
             "Each mistake is the one the checker named for that answer; its explanation is what the "
             "student was told.</p>"]

    def figure(name):
        if name in figs:
            png, alt = figs[name]
            data = base64.b64encode(png).decode("ascii")
            parts.append(f"<figure><img src='data:image/png;base64,{data}' alt='{html.escape(alt)}'>"
                         "</figure>")

    parts.append("<section><h2 id='habits'>Across the class: mistakes by students</h2>"
                 "<p>A student who transposes in three exercises counts once: these are habits to "
                 "re-explain.</p>")
    figure("mistakes")
    ranked = counts.ranked_habits()
    if ranked:
        parts.append("<table><thead><tr><th scope='col'>mistake</th><th scope='col'>students</th>"
                     "<th scope='col'>in exercises (students)</th><th scope='col'>taught in</th></tr>"
                     "</thead><tbody>")
        for key, who, by_ex in ranked:
            where = ", ".join(f"<code>{_e(e)}</code> ({k})" for e, k in sorted(by_ex.items(),
                                                                               key=lambda kv: -kv[1]))
            taught = "; ".join(sorted({_e(where_taught(e)) for e in by_ex}))
            parts.append(f"<tr><th scope='row'>{_e(key)}</th><td class='n'>{len(who)} "
                         f"({_pct(len(who), n)})</td><td>{where}</td><td>{taught}</td></tr>")
        parts.append("</tbody></table>")
    else:
        parts.append("<p>No named mistakes.</p>")
    parts.append("</section>")

    parts.append("<section><h2 id='exercises'>Per exercise</h2>")
    figure("status")
    figure("totals")
    for e in counts.exercises.values():
        if not e.total:
            continue
        ex = REGISTRY[e.id]
        parts.append(f"<h3 id='{_e(e.id)}'><code>{_e(e.id)}</code>: <code>{_e(ex.variable)}</code>, "
                     f"{e.points:g} points <span class='muted'>({_e(where_taught(e.id))})</span></h3>")
        shares = ", ".join(f"{STATUS_WORDS[s]} {e.status[s]} ({_pct(e.status[s], e.total)})"
                           for s in STATUSES)
        scores = ", ".join(f"{score:g} points: {k}" for score, k in sorted(e.scores.items()))
        parts.append(f"<p>{shares}.<br>Scores: {scores}.</p>")
        if e.mistakes or e.other:
            parts.append("<table><thead><tr><th scope='col'>mistake</th><th scope='col'>answers</th>"
                         "<th scope='col'>what the checker told them</th></tr></thead><tbody>")
            for key, k in e.mistakes.most_common():
                parts.append(f"<tr><th scope='row'>{_e(key)}</th><td class='n'>{k} ({_pct(k, e.total)})"
                             f"</td><td>{_e(explanation(e.id, key))}</td></tr>")
            for key, k in e.other.most_common():
                parts.append(f"<tr><th scope='row' class='muted'>{_e(OTHER.get(key, key))}</th>"
                             f"<td class='n'>{k} ({_pct(k, e.total)})</td><td class='muted'>no named "
                             "mistake</td></tr>")
            parts.append("</tbody></table>")
    parts.append("</section>")

    parts.append("<section><h2 id='stopped'>Where students stopped</h2><table><thead><tr>"
                 "<th scope='col'>notebook</th><th scope='col'>students</th></tr></thead><tbody>")
    for nb, c in counts.stopped.items():
        cells = "; ".join(f"{_e(what)}: {k}" for what, k in sorted(c.items(), key=lambda kv: -kv[1]))
        parts.append(f"<tr><th scope='row'>{_e(nb)}</th><td>{cells}</td></tr>")
    parts.append("</tbody></table></section>")

    parts.append("<section><h2 id='review'>Flagged for review</h2>")
    if counts.flagged:
        parts.append("<p>The score stands; the grader found signs of forgery in the source.</p><table>"
                     "<thead><tr><th scope='col'>student</th><th scope='col'>notebook</th>"
                     "<th scope='col'>why</th></tr></thead><tbody>")
        for student, nb, why in counts.flagged:
            if anonymous:             # a copy's reason names the other students
                for other in counts.students:
                    why = why.replace(repr(other), names[other])
            parts.append(f"<tr><td>{_e(names[student])}</td><td>{_e(nb)}</td><td>{_e(why)}</td></tr>")
        parts.append("</tbody></table>")
    else:
        parts.append("<p>None.</p>")
    parts.append("</section></body></html>")
    return "\n".join(parts)


def markdown_summary(counts: ClassCounts, top: int = 5) -> str:
    """The class-level findings for an announcement: counts and explanations, never a name."""
    n = len(counts.students)
    lines = [f"# What the class got wrong ({n} students)", ""]
    ranked = counts.ranked_habits()[:top]
    if ranked:
        lines += ["## The most common mistakes", ""]
        for key, who, by_ex in ranked:
            first = max(by_ex, key=lambda e: (by_ex[e], e))
            where = ", ".join(f"`{e}` ({k})" for e, k in sorted(by_ex.items(), key=lambda kv: -kv[1]))
            lines.append(f"- **{key}**: {len(who)} of {n} students ({_pct(len(who), n)}), in {where}. "
                         f"{explanation(first, key)} (See {where_taught(first)}.)")
        lines.append("")
    lines += ["## Per exercise", "", "| exercise | correct | incorrect | invalid | not attempted | "
              "most common mistake |", "|---|---|---|---|---|---|"]
    for e in counts.exercises.values():
        if not e.total:
            continue
        common = e.mistakes.most_common(1)
        mistake = f"{common[0][0]} ({common[0][1]})" if common else ""
        lines.append(f"| `{e.id}` | " + " | ".join(f"{e.status[s]} ({_pct(e.status[s], e.total)})"
                                                   for s in STATUSES) + f" | {mistake} |")
    return "\n".join(lines) + "\n"


def main(db=DEFAULT_DB, out=DEFAULT_OUT, anonymous: bool = False, secret=DEFAULT_SECRET) -> list[Path]:
    """Write the report into ``out``; returns the files written (``anonymous``: pseudonyms keyed
    by the course secret in ``secret``). Raises ReportError."""
    db = Path(db)
    key = None
    if anonymous:
        if not Path(secret).is_file():
            raise ReportError(f"--anonymous needs the course secret (the pseudonyms are keyed by it); "
                              f"there is none at {secret}: pass --secret FILE, the one you grade with")
        try:
            key, _ = load_or_create(secret)
        except (SecretError, OSError) as exc:
            raise ReportError(str(exc)) from None
    if not db.is_file():
        raise ReportError(f"no gradebook at {db}: run `orientlab grade SUBMISSIONS` first "
                          "(or pass --db)")
    try:
        conn = gradebook.connect(db)
        counts = count(conn)
        conn.close()
    except Exception as exc:  # noqa: BLE001 - a file that is not a gradebook
        raise ReportError(f"cannot read the gradebook {db}: {exc}") from None
    if not counts.students:
        raise ReportError(f"the gradebook {db} has no students yet: run `orientlab grade` first")
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ReportError(f"cannot write the report into {out}: {exc.strerror or exc}") from None
    figs = figures(counts)
    written = []
    for name, (png, _) in figs.items():
        write_atomic(out / f"{name}.png", png)
        written.append(out / f"{name}.png")
    write_atomic(out / "index.html", html_page(counts, figs, key))
    write_atomic(out / "summary.md", markdown_summary(counts))
    return [*written, out / "index.html", out / "summary.md"]
