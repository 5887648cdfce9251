"""Benchmark: the certified upper bound of `solve --certify` (issue 13), with the project's own code.

Run from the project root:  python benchmarks/bench_certify.py

Targets (issue 13): each under 60 s with gap <= 1 %; this script times the targets that reach it
(three equal spheres: velocity under amplitude 1 and rate 4/pi at K = 1 and 3, efficiency under
amplitude 1 at K = 1), three times each, and prints the median. `reproduce certificates` has all
targets, including those that miss the 1 % gap within 60 s.
"""

from __future__ import annotations

import math
import statistics
import time

from optstroke.optimise.certify.branch_and_bound import certify
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.dispatch import optimise
from optstroke.physics.line.swimmer import Swimmer

CASES = [
    ("velocity", 1, (4 / math.pi,) * 2),
    ("velocity", 3, (4 / math.pi,) * 2),
    ("efficiency", 1, None),
]


def main() -> None:
    swimmer = Swimmer.equal(3)
    for objective, k, rate in CASES:
        settings = OptimiseSettings(objective=objective, harmonics=k, amplitude=(1.0, 1.0), rate=rate, certify=True)
        best = optimise(swimmer, settings)
        runs = []
        for _ in range(3):
            t0 = time.perf_counter()
            cert = certify(swimmer, settings, best.value, best.extra.get("collocation_value"))
            runs.append((time.perf_counter() - t0, cert))
        seconds = statistics.median(r[0] for r in runs)
        cert = runs[-1][1]
        print(
            f"N = 3 {objective:10s} K = {k}: gap {100 * cert.gap:.2f} % (target reached: {cert.target_reached}),"
            f" {cert.nodes} node LPs, median {seconds:.2f} s (target <= 60 s)"
        )


if __name__ == "__main__":
    main()
