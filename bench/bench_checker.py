"""Median time of one ``orientlab.check`` call per exercise, with a correct and a wrong answer.

    .venv/bin/python bench/bench_checker.py
"""

import statistics
import time

import numpy as np

import orientlab as ol
from orientlab.checker import REGISTRY, reset_attempts


def median_ms(exercise_id, answer, repeat=15):
    times = []
    for _ in range(repeat):
        reset_attempts()
        t = time.perf_counter()
        ol.check(exercise_id, answer)
        times.append(time.perf_counter() - t)
    return 1e3 * statistics.median(times)


def main():
    print(f"| {'exercise':28} | {'kind':8} | {'correct':>9} | {'wrong':>9} |")
    print(f"|{'-' * 30}|{'-' * 10}|{'-' * 11}|{'-' * 11}|")
    numeric = []
    for ex in REGISTRY.values():
        ok = ex.reference() if ex.kind == "sympy" else ex.reference
        wrong = next(d.variant for d in ex.diagnoses if d.variant is not None) \
            if any(d.variant for d in ex.diagnoses) else (lambda *a: np.zeros((3, 3)))
        bad = wrong() if ex.kind == "sympy" else wrong
        a, b = median_ms(ex.id, ok), median_ms(ex.id, bad)
        if ex.kind == "function":
            numeric += [a, b]
        print(f"| {ex.id:28} | {ex.kind:8} | {a:6.1f} ms | {b:6.1f} ms |")
    print(f"\nmedian over numeric (function) answers: {statistics.median(numeric):.1f} ms")


if __name__ == "__main__":
    main()
