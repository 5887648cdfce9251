"""Benchmark: `optimise-stroke sweep` for N = 5 at 128 points per axis (2.1 million strokes).

Run from the project root:  python benchmarks/bench_sweep.py

Target (issue 4): v, p and e of all strokes in at most 5 s on a 2-core machine, memory at most 1 GB.
Prints the grid-evaluation time reported by the sweep (median of 3 runs), the whole command's wall
time, and the peak resident memory of the command.
"""

from __future__ import annotations

import json
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PROBLEM = "problems/sweep-N5-128.toml"


def run_once(workers: int) -> tuple[dict, float, float]:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "optstroke.cli",
                "sweep",
                PROBLEM,
                "--out",
                str(Path(tmp) / "o"),
                "--json",
                "--workers",
                str(workers),
            ],
            capture_output=True,
            text=True,
            check=True,
        )
        wall = time.perf_counter() - t0
    # largest resident set of any finished child so far (the sweep command is the largest)
    peak_mb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    return json.loads(proc.stdout), wall, peak_mb


def main() -> None:
    for workers in (1, 2):
        runs = [run_once(workers) for _ in range(3)]
        grid = statistics.median(r[0]["seconds"] for r in runs)
        wall = statistics.median(r[1] for r in runs)
        peak = max(r[2] for r in runs)
        points = runs[0][0]["grid_points"]
        verdict = "ok" if grid <= 5.0 and peak <= 1024 else "OVER"
        print(
            f"workers {workers}: {points} strokes, v/p/e grid {grid:.3f} s (median of 3), whole command {wall:.2f} s,"
            f" peak memory {peak:.0f} MB; target <= 5 s and <= 1 GB: {verdict}"
        )


if __name__ == "__main__":
    main()
