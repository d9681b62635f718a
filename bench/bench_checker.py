"""Time of one ``orientlab.check`` call per exercise (correct and wrong answers), and the worst
case over hostile answers, in the notebook path (``check``) and the grader path (``judge`` on
the data a kernel sends back, hidden inputs included).

    .venv/bin/python bench/bench_checker.py

The grader path is timed with sympy's cache cleared first: the grader's process never built the
student's expression (in the notebook the kernel did, so ``check`` starts with it cached).  The
hostile answers include a correct sympy entry of about 17,000 nodes (a sum of sin^2 + cos^2
terms that sympy cannot simplify within the proof's budget).
"""

import os
import statistics
import time

import numpy as np
import sympy as sp
from sympy.core.cache import clear_cache

import orientlab as ol
from orientlab import symbolic as S
from orientlab.checker import REGISTRY, reset_attempts
from orientlab.checker.core import judge
from orientlab.checker.probes import read_answer

SECRET = b"bench-secret-bench-secret-bench-secret"


def median_ms(exercise_id, answer, repeat=9):
    times = []
    for _ in range(repeat):
        reset_attempts()
        t = time.perf_counter()
        ol.check(exercise_id, answer)
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def grader_s(ex, answer):
    probes = ex.all_probes(SECRET)
    clear_cache()
    t = time.perf_counter()
    item = read_answer(answer, ex.kind, [p.args for p in probes])
    judge(ex, item, probes=probes, secret=SECRET)
    return time.perf_counter() - t


def _loop(*a):
    while True:
        pass


def _str_loop(*a):
    class E(Exception):
        def __str__(self):
            while True:
                pass
    raise E


def _big_correct_entry(terms=1400):
    """R_x with 1 + sum(sin(k θ)^2 + cos(k θ)^2) - terms in its entry (1, 1): correct, about
    17,000 nodes (near the reader's limit of 20,000)."""
    th = S.theta
    extra = sp.Add(*[sp.sin(k * th) ** 2 + sp.cos(k * th) ** 2 for k in range(1, terms + 1)]) - terms
    M = S.rot_x().copy()
    M[0, 0] += extra
    return M


HOSTILE = {
    "composition.compose": [_loop, _str_loop, lambda *a: os._exit(1),
                            lambda *a: [[[[[]] * 20] * 20] * 20] * 20],
    "principal.rot_x": [S.rot_x() + (sp.sin(40 * S.theta) - 2 * sp.sin(20 * S.theta)
                                     * sp.cos(20 * S.theta)) * sp.ones(3, 3),
                        sp.Matrix(3, 3, lambda i, j: sp.Pow(10, 10**8, evaluate=False)),
                        _big_correct_entry()],
}
NAMES = {"composition.compose": ["a loop", "a looping __str__", "os._exit", "a list bomb"],
         "principal.rot_x": ["slow to prove (correct)", "a huge power", "17,000 nodes (correct)"]}


def main():
    print(f"| {'exercise':28} | {'kind':8} | {'correct':>9} | {'wrong':>9} |")
    print(f"|{'-' * 30}|{'-' * 10}|{'-' * 11}|{'-' * 11}|")
    all_times = []
    for ex in REGISTRY.values():
        ok = ex.reference() if ex.kind == "sympy" else ex.reference
        wrong = next((d.variant for d in ex.diagnoses if d.variant is not None), None)
        bad = (wrong() if ex.kind == "sympy" else wrong) if wrong else np.zeros((3, 3))
        a, b = median_ms(ex.id, ok), median_ms(ex.id, bad)
        all_times += [a, b]
        print(f"| {ex.id:28} | {ex.kind:8} | {a:6.1f} ms | {b:6.1f} ms |")
    print(f"\nmedian check (all exercises, correct and wrong): {statistics.median(all_times):.1f} ms")
    worst_nb = worst_gr = (0.0, "")
    print(f"\n| {'hostile answer':40} | {'check()':>8} | {'grader':>8} |")
    print(f"|{'-' * 42}|{'-' * 10}|{'-' * 10}|")
    for ex_id, answers in HOSTILE.items():
        ex = REGISTRY[ex_id]
        for name, answer in zip(NAMES[ex_id], answers, strict=True):
            reset_attempts()
            t = time.perf_counter()
            ol.check(ex_id, answer)
            nb = time.perf_counter() - t
            gr = grader_s(ex, answer)
            print(f"| {ex_id + ': ' + name:40} | {nb:6.2f} s | {gr:6.2f} s |")
            worst_nb, worst_gr = max(worst_nb, (nb, name)), max(worst_gr, (gr, name))
    print(f"\nworst case over hostile answers: {worst_nb[0]:.2f} s in check() ({worst_nb[1]}), "
          f"{worst_gr[0]:.2f} s in the grader's read + judge ({worst_gr[1]})")
    print(f"load average (1, 5, 15 min) at the end: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
