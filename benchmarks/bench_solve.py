"""Benchmark: solver time of the issue-3 targets, measured with `optimise-stroke solve`.

Run from the project root:  python benchmarks/bench_solve.py

Targets (issue 3):
  * the 2/pi problem at K = 15 (problems/two-over-pi-K15.toml), within 1.5 % of 2/pi: <= 1 s solver time;
  * N = 10, K = 8, velocity under amplitude and rate bounds (problems/ten-sphere-velocity-K8.toml): <= 2 s.
"""

from __future__ import annotations

import json
import math
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

REPEATS = 3


def solve(problem: str) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "optstroke.cli",
                "solve",
                problem,
                "--out",
                str(Path(tmp) / "out"),
                "--json",
                "--no-cross-check",
            ],
            capture_output=True,
            text=True,
            check=True,
        )
    return json.loads(proc.stdout)


def main() -> None:
    print(f"{'problem':40s} {'solver s (median of 3)':>24s} {'total s':>9s}  result")
    for problem, limit, describe in [
        (
            "problems/two-over-pi-K15.toml",
            1.0,
            lambda d: f"correlation/(2/pi) = {d['value'] * 18 / 7 / (2 / math.pi):.5f}",
        ),
        ("problems/ten-sphere-velocity-K8.toml", 2.0, lambda d: f"v = {d['value']:.6f}"),
    ]:
        runs = [solve(problem) for _ in range(REPEATS)]
        solver = statistics.median(r["solver"]["seconds"] for r in runs)
        total = statistics.median(r["seconds_total"] for r in runs)
        verdict = "ok" if solver <= limit else "OVER"
        print(
            f"{problem:40s} {solver:24.3f} {total:9.3f}  {describe(runs[0])}, status {runs[0]['status']},"
            f" target <= {limit} s: {verdict}"
        )


if __name__ == "__main__":
    main()
