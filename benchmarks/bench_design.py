"""Benchmark: co-design and frontier wall time, measured with the project's own commands.

Run from the project root:  python benchmarks/bench_design.py

* ``optimise-stroke solve problems/co-design-N4.toml`` (four spheres, K = 1, velocity, radii and
  arms free; the homogeneous optimum, 3 geometry starts and the fixed-geometry check);
* ``optimise-stroke frontier problems/frontier-N4.toml`` (21 points, K = 5).
"""

from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPEATS = 3


def run(args: list[str]) -> tuple[float, dict]:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "optstroke.cli", *args, "--out", str(Path(tmp) / "out"), "--json"],
            capture_output=True,
            text=True,
            check=True,
        )
        return time.perf_counter() - t0, json.loads(proc.stdout)


def main() -> None:
    print(f"{'command':58s} {'wall s (median of 3)':>21s}  result")
    cases = [
        (["solve", "problems/co-design-N4.toml", "--no-cross-check"], lambda d: f"gain x{d['design']['gain']:.4f}"),
        (["frontier", "problems/frontier-N4.toml"], lambda d: f"v up to {d['frontier']['max_velocity']:.5f}"),
    ]
    for args, describe in cases:
        runs = [run(args) for _ in range(REPEATS)]
        wall = statistics.median(r[0] for r in runs)
        print(f"{' '.join(args):58s} {wall:21.2f}  {describe(runs[-1][1])}")


if __name__ == "__main__":
    main()
