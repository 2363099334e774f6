"""Timings of the Python package (not a test: no assertion on time).

    python python/benches/bench_qdd.py [MODEL]

1. A batched ``qdd`` of 1000 states (default ``soft_capture_2joint``): the median per-call
   time of repeated calls, per state; compare with the native loop,
   ``cargo run --release -p kanegen-python --example native_batch``.
2. The native right-hand side: the median time of one ``rhs(t, y)`` call from Python, and
   of ``solve_ivp`` per evaluation, next to a Python-level right-hand side that calls
   ``Bound.qdd`` (what one writes without ``rhs``).
"""

from __future__ import annotations

import statistics
import sys
import time
from typing import Callable, List

import numpy as np
from scipy.integrate import solve_ivp

import kanegen


def median_time(f: Callable[[], object], repeat: int, number: int) -> float:
    times: List[float] = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            f()
        times.append((time.perf_counter() - start) / number)
    return statistics.median(times)


def main() -> None:
    name = sys.argv[1] if len(sys.argv) > 1 else "soft_capture_2joint"
    m = kanegen.load(name)
    b = m.bind()
    nq, n = len(m.coordinates), len(m.speeds)
    rng = np.random.default_rng(1)
    q = rng.uniform(-0.1, 0.1, (1000, nq))
    u = rng.uniform(-0.1, 0.1, (1000, n))
    per_call = median_time(lambda: b.qdd(0.0, q, u), repeat=200, number=1)
    print(f"{name}: batched qdd of 1000 states, median of 200 calls: {per_call * 1e6:.1f} us per call, {per_call / 1000 * 1e9:.1f} ns per state")
    one_q, one_u = q[0].copy(), u[0].copy()
    single = median_time(lambda: b.qdd(0.0, one_q, one_u), repeat=50, number=200)
    print(f"{name}: qdd of one state from Python: {single * 1e9:.0f} ns per call")

    rhs = b.rhs()
    y = np.concatenate([one_q, one_u])
    call = median_time(lambda: rhs(0.0, y), repeat=50, number=200)
    print(f"{name}: rhs(t, y) from Python: {call * 1e9:.0f} ns per call")

    def python_rhs(t: float, y: np.ndarray) -> np.ndarray:
        return np.concatenate([y[n:], b.qdd(t, y[:nq], y[nq:])])

    y0 = np.concatenate([np.zeros(nq), np.full(n, 0.05)])
    for label, f in [("native rhs", rhs), ("Python rhs over Bound.qdd", python_rhs)]:
        runs = []
        for _ in range(5):
            start = time.perf_counter()
            sol = solve_ivp(f, (0.0, 5.0), y0, method="RK45", rtol=1e-8, atol=1e-10)
            runs.append((time.perf_counter() - start) / sol.nfev)
        print(f"{name}: solve_ivp RK45 with the {label}: {statistics.median(runs) * 1e6:.2f} us per evaluation ({sol.nfev} evaluations)")


if __name__ == "__main__":
    main()
