"""Benchmark: `optimise-stroke sweep` for N = 5 at 128 points per axis (2.1 million strokes).

Run from the project root:  python benchmarks/bench_sweep.py

Target (issue 4): v, p and e of all strokes in at most 5 s on a 2-core machine, memory at most 1 GB.
Target (issue 10): `--workers 2` never slower than one process.
Prints the grid-evaluation time reported by the sweep (median of 5 runs, the two settings
interleaved so that both see the same machine load), the whole command's wall time, the peak
resident memory of the command, how many processes evaluated the grid and why, and the load.
"""

from __future__ import annotations

import json
import os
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


def main(repeats: int = 5) -> None:
    load = os.getloadavg()[0]
    runs: dict[int, list[tuple[dict, float, float]]] = {1: [], 2: []}
    for _ in range(repeats):
        for workers in runs:
            runs[workers].append(run_once(workers))
    for workers, rs in runs.items():
        grid = statistics.median(r[0]["seconds"] for r in rs)
        wall = statistics.median(r[1] for r in rs)
        peak = max(r[2] for r in rs)
        points = rs[0][0]["grid_points"]
        used = sorted({r[0]["workers_used"] for r in rs})
        verdict = "ok" if grid <= 5.0 and peak <= 1024 else "OVER"
        print(
            f"workers {workers}: {points} strokes, v/p/e grid {grid:.3f} s (median of {repeats}), whole command"
            f" {wall:.2f} s, peak memory {peak:.0f} MB; target <= 5 s and <= 1 GB: {verdict}"
        )
        each = [round(r[0]["seconds"], 3) for r in rs]
        print(f"  processes used {used}: {rs[-1][0]['workers_note']}; grid seconds of each run {each}")
    one = statistics.median(r[0]["seconds"] for r in runs[1])
    two = statistics.median(r[0]["seconds"] for r in runs[2])
    print(
        f"--workers 2 / one process: {two / one:.2f} (target <= 1); load average {load:.1f} before,"
        f" {os.getloadavg()[0]:.1f} after, on {os.cpu_count()} cores"
    )


if __name__ == "__main__":
    main()
