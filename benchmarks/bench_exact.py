"""Benchmark: finite-amplitude models (issue 5), measured with the project's own code and commands.

Run from the project root:  python benchmarks/bench_exact.py

Targets:
  * exact velocity of an N = 10 swimmer with 1024 samples: <= 20 ms (each model);
  * `optimise-stroke solve --model rpy` for N = 5, K = 5 (problems/rpy-five-sphere-K5.toml): <= 30 s.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from optstroke import FourierStroke, Swimmer
from optstroke.physics.line.exact import MODELS, exact


def main() -> None:
    rng = np.random.default_rng(0)
    swimmer = Swimmer.equal(10, 0.1, 0.1)
    stroke = FourierStroke(0.3 * rng.normal(size=(9, 3)), 0.3 * rng.normal(size=(9, 3)))
    for model in MODELS:
        exact(swimmer, stroke, model, 1024)
        t0 = time.perf_counter()
        for _ in range(50):
            exact(swimmer, stroke, model, 1024)
        ms = (time.perf_counter() - t0) / 50 * 1e3
        print(f"exact {model:8s} N = 10, 1024 samples: {ms:6.2f} ms per evaluation (target <= 20 ms)")
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "optstroke.cli",
                "solve",
                "problems/rpy-five-sphere-K5.toml",
                "--out",
                str(Path(tmp) / "o"),
                "--json",
                "--no-cross-check",
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        wall = time.perf_counter() - t0
    data = json.loads(proc.stdout)
    print(
        f"solve --model rpy N = 5, K = 5: solver {data['solver']['seconds']:.1f} s (leading-order start "
        f"{data['leading_order_comparison']['seconds']:.1f} s), whole command {wall:.1f} s (target <= 30 s);"
        f" value {data['value']:.5f}, status {data['status']}"
    )


if __name__ == "__main__":
    main()
