"""Benchmark: the tree-swimmer physics (issue 18) with the project's own code.

Run from the project root:  python benchmarks/bench_tree.py

For the tetrahedral four-sphere swimmer (hub + 4 arms) and a six-sphere star (hub + 6 arms), K = 1 and 5, it
prints the median of three runs of: the leading-order forms (connection, curvature by complex step, power
matrix), the finite-amplitude mean twist and power on RPY (default Magnus steps), and the finite-amplitude
gradient in every Fourier coefficient (complex step, default steps).
"""

from __future__ import annotations

import statistics
import time

import numpy as np

from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.curvature import tree_forms
from optstroke.physics.tree.exact import tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.sensitivity import tree_exact_gradient

TETRA = [[0.9428, 0.0, -0.3333], [-0.4714, -0.8165, -0.3333], [-0.4714, 0.8165, -0.3333], [0.0, 0.0, 1.0]]
STAR = [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]]


def swimmers() -> dict[str, TreeSwimmer]:
    return {
        "tetrahedral (4 spheres, hub)": TreeSwimmer((0.0,) + (1.0,) * 4, (1.0,) * 4, (0,) * 4, TETRA, 0.05, 0.05),
        "star (6 spheres, hub)": TreeSwimmer((0.0,) + (1.0,) * 6, (1.0,) * 6, (0,) * 6, STAR, 0.05, 0.05),
    }


def median_seconds(f, *args, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f(*args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    rng = np.random.default_rng(0)
    print(f"{'swimmer':30s} {'K':>2s} {'forms s':>8s} {'exact s':>8s} {'gradient s':>10s} {'coefficients':>12s}")
    for name, tree in swimmers().items():
        for k in (1, 5):
            stroke = FourierStroke(0.3 * rng.normal(size=(tree.n_arms, k)), 0.3 * rng.normal(size=(tree.n_arms, k)))
            forms = median_seconds(tree_forms, tree, "rpy")
            exact = median_seconds(tree_exact, tree, stroke, "rpy")
            grad = median_seconds(tree_exact_gradient, tree, stroke, "rpy", repeats=1)
            print(f"{name:30s} {k:2d} {forms:8.3f} {exact:8.3f} {grad:10.2f} {2 * tree.n_arms * k:12d}")


if __name__ == "__main__":
    main()
