"""Benchmark: how the velocity solve scales with N and K (one start, no continuation, one worker).

Run from the project root:  python benchmarks/bench_scaling.py [--quick]

Equal spheres, velocity under amplitude 1 and rate 4/pi, default collocation (max(16 K, 128)
points). Each row is one start from the same seed: the sequential-LP ascent, the fine-grid
refinement and the IPOPT cross-check, as `solve` runs them (`solver.seconds`). The exponents
are least-squares fits of log(seconds) against log(N) at K = 8 and against log(K) at N = 10,
over the rows with N >= 10 or K >= 8 (the small rows are dominated by fixed costs).
``--quick`` stops at N = 40 and K = 32.
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from optstroke import Swimmer
from optstroke.optimise import OptimiseSettings, optimise


def solve_once(n: int, k: int) -> tuple[float, float, int, str]:
    """Solver seconds, value, LPs plus IPOPT iterations, and the method of one start."""
    settings = OptimiseSettings(
        objective="velocity",
        harmonics=k,
        amplitude=(1.0,) * (n - 1),
        rate=(4 / math.pi,) * (n - 1),
        starts=1,
        continuation=False,
    )
    r = optimise(Swimmer.equal(n), settings, workers=1)
    return r.seconds, r.value, r.iterations, r.method


def fit(xs: list[int], ts: list[float]) -> float:
    """Exponent of ``t ~ x^a`` by least squares in log-log."""
    return float(np.polyfit(np.log(xs), np.log(ts), 1)[0])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="stop at N = 40 and K = 32")
    args = parser.parse_args()
    ns = [3, 5, 10, 20, 40] + ([] if args.quick else [64])
    ks = [1, 2, 4, 8, 16, 32] + ([] if args.quick else [64])
    print("| N | K | collocation points | solver s | LPs + IPOPT iterations | method | v |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    by_n, by_k = {}, {}
    cases = [(n, 8) for n in ns] + [(10, k) for k in ks if k != 8]
    t_all = time.perf_counter()
    for n, k in cases:
        seconds, value, iterations, method = solve_once(n, k)
        if k == 8:
            by_n[n] = seconds
        if n == 10:
            by_k[k] = seconds
        print(f"| {n} | {k} | {max(16 * k, 128)} | {seconds:.2f} | {iterations} | {method} | {value:.6g} |", flush=True)
    big_n = [n for n in sorted(by_n) if n >= 10]
    big_k = [k for k in sorted(by_k) if k >= 8]
    a_n = fit(big_n, [by_n[n] for n in big_n])
    a_k = fit(big_k, [by_k[k] for k in big_k])
    print()
    print(
        f"fitted: seconds ~ N^{a_n:.2f} (K = 8, N = {big_n[0]}..{big_n[-1]}),"
        f" seconds ~ K^{a_k:.2f} (N = 10, K = {big_k[0]}..{big_k[-1]})"
    )
    n_top = max(by_n)
    corner = by_n[n_top] * (64 / n_top) ** a_n * (64 / 8) ** a_k
    print(
        f"extrapolated one start at N = 64, K = 64: about {corner:.0f} s;"
        f" whole table {time.perf_counter() - t_all:.0f} s"
    )


if __name__ == "__main__":
    main()
