"""Benchmark: the certified upper bound of `solve --certify` (issue 13), with the project's own code.

Run from the project root:  python benchmarks/bench_certify.py

Targets (issue 13): each under 60 s with gap <= 1 %; this script times the targets that reach it
(three equal spheres: velocity under amplitude 1 and rate 4/pi at K = 1 and 3, efficiency under
amplitude 1 at K = 1), three times each, and prints the median. `reproduce certificates` has all
targets, including those that miss the 1 % gap within 60 s.

Budget (issue 26, item 7): the whole `solve --certify` (solve_problem, as the command runs it) of N = 3, K = 15,
efficiency (it ran 366 s on a 60 s budget and ended at a gap of 24 000 %: now the all-K supremum closes it at
once), and of two problems whose bound must come from the search, on budgets of 5 and 20 s: the wall time of the
whole run against the solve plus the budget (one LP may run to the deadline; HiGHS stops it there).
"""

from __future__ import annotations

import math
import statistics
import time

from optstroke.app.solve import solve_problem
from optstroke.io.problem import problem_from_dict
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


BUDGET_CASES = [
    ("N = 3 efficiency K = 15, budget 60 s", [1.0, 1.0, 1.0], [1.0, 1.0], "efficiency", 15, None, 60.0),
    ("N = 3 efficiency K = 15, budget 5 s, no supremum", [1.0, 1.0, 1.0], [1.0, 1.0], "efficiency", 15, None, 5.0),
    ("N = 4 efficiency K = 3, budget 20 s", [1.0, 0.8, 1.2, 1.0], [1.0, 1.1, 0.9], "efficiency", 3, None, 20.0),
    ("N = 4 velocity K = 6, budget 20 s", [1.0, 0.8, 1.2, 1.0], [1.0, 1.1, 0.9], "velocity", 6, 1.3, 20.0),
]


def budget() -> None:
    """The whole `solve --certify` against its budget."""
    for label, radii, arms, objective, k, rate, seconds in BUDGET_CASES:
        table = {"objective": objective, "harmonics": k, "amplitude": 1.0, "certify": True, "certify_seconds": seconds}
        if rate is not None:
            table["rate"] = rate
        problem = problem_from_dict({"swimmer": {"radii": radii, "arms": arms}, "optimise": table})
        t0 = time.perf_counter()
        if "no supremum" in label:  # the search alone, as before the supremum was held
            settings = problem.require_optimise()
            best = optimise(problem.swimmer, settings)
            solved = time.perf_counter() - t0
            cert = certify(problem.swimmer, settings, best.value, best.extra.get("collocation_value")).to_dict()
        else:
            data, _ = solve_problem(problem, cross_check=False)
            cert = data["certificate"]
            solved = data["seconds_total"] - cert["seconds"]
        whole = time.perf_counter() - t0
        print(
            f"{label}: whole run {whole:.1f} s (solve {solved:.1f} s + certificate {cert['seconds']:.1f} s; budget"
            f" {seconds:g} s, over it by {max(0.0, whole - solved - seconds):.2f} s), gap {100 * cert['gap']:.3g} %,"
            f" closed by {cert['closed_by']}, {cert['nodes']} node LPs, stopped by {cert['stopped_by']}"
        )


if __name__ == "__main__":
    main()
    budget()
