"""Time of one ``orientlab.check`` call per exercise (correct and wrong answers), and the worst
case over hostile answers, in the notebook path (``check``) and the grader path (``judge`` on
the data a kernel sends back, hidden inputs included).

    .venv/bin/python bench/bench_checker.py
"""

import os
import statistics
import time

import numpy as np
import sympy as sp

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


HOSTILE = {
    "composition.compose": [_loop, _str_loop, lambda *a: os._exit(1),
                            lambda *a: [[[[[]] * 20] * 20] * 20] * 20],
    "principal.rot_x": [S.rot_x() + (sp.sin(40 * S.theta) - 2 * sp.sin(20 * S.theta)
                                     * sp.cos(20 * S.theta)) * sp.ones(3, 3),
                        sp.Matrix(3, 3, lambda i, j: sp.Pow(10, 10**8, evaluate=False))],
}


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
    worst_nb = worst_gr = 0.0
    for ex_id, answers in HOSTILE.items():
        ex = REGISTRY[ex_id]
        for answer in answers:
            t = time.perf_counter()
            ol.check(ex_id, answer)
            worst_nb = max(worst_nb, time.perf_counter() - t)
            worst_gr = max(worst_gr, grader_s(ex, answer))
    print(f"worst case over hostile answers: {worst_nb:.2f} s in check(), {worst_gr:.2f} s in the "
          "grader's read + judge")


if __name__ == "__main__":
    main()
