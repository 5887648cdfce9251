"""Benchmark: the issue-11 targets with default settings, measured with `optimise-stroke` commands.

Run from the project root:  python benchmarks/bench_issue11.py [--big] [--repeats 3]

Every problem file leaves `starts` (and every other solver setting) at its default. Solver
time is `solver.seconds` of result.json (wall time of the solves); "command" is the wall
time of the whole command. `--big` adds N = 64, K = 32 (about a minute). The table is
printed in the README's form.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

TWO_OVER_PI = 2 / math.pi


def solve(problem: str, *flags: str) -> tuple[dict[str, Any], float]:
    """Run `solve` once; the result.json and the wall time of the whole command."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "optstroke.cli", "solve", problem, "--out", str(Path(tmp) / "o"), "--json", *flags],
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{problem}: exit {proc.returncode}: {proc.stderr.strip()}")
    return json.loads(proc.stdout), wall


def reproduce_two_over_pi() -> tuple[float, str]:
    """Wall time of `reproduce two-over-pi` into a scratch results folder, and the K = 25 ratio."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run(
            [sys.executable, "-m", "optstroke.cli", "reproduce", "two-over-pi", "--results", tmp],
            capture_output=True,
            text=True,
            check=True,
        )
        wall = time.perf_counter() - t0
        rows = json.loads((Path(tmp) / "two-over-pi" / "result.json").read_text())["rows"]
    return wall, f"K = {rows[-1]['harmonics']}: correlation {rows[-1]['ratio_to_two_over_pi']:.5f} x 2/pi"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--big", action="store_true", help="also N = 64, K = 32 (about a minute)")
    parser.add_argument("--repeats", type=int, default=1, help="runs per problem; the median is shown")
    args = parser.parse_args()

    def correlation(d: dict[str, Any]) -> str:
        return f"correlation {d['value'] * 18 / 7 / TWO_OVER_PI:.5f} x 2/pi (target >= 0.985)"

    rows = [
        ("N = 10, K = 8, velocity, amplitude 1, rate 4/pi", "problems/ten-sphere-velocity-K8.toml", 1.0, None),
        ("2/pi, N = 3, K = 15", "problems/two-over-pi-K15.toml", 1.0, correlation),
        ("N = 10, K = 8, efficiency, amplitude 1", "benchmarks/problems/ten-sphere-efficiency-K8.toml", 2.0, None),
        ("N = 40, K = 8, velocity", "benchmarks/problems/forty-sphere-velocity-K8.toml", 10.0, None),
        ("N = 10, K = 32, velocity", "benchmarks/problems/ten-sphere-velocity-K32.toml", 10.0, None),
    ]
    if args.big:
        rows.append(("N = 64, K = 32, velocity", "benchmarks/problems/sixty-four-sphere-velocity-K32.toml", 60.0, None))
    rows.append(("`solve --model rpy`, N = 5, K = 5", "problems/rpy-five-sphere-K5.toml", 3.0, None))

    print("| problem | target solver time | solver s | command s | method | value | status |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for label, problem, target, describe in rows:
        runs = [solve(problem, "--no-figures") for _ in range(args.repeats)]
        solver = statistics.median(d["solver"]["seconds"] for d, _ in runs)
        wall = statistics.median(w for _, w in runs)
        d = runs[0][0]
        note = f"{d['value']:.8g}" + (f", {describe(d)}" if describe else "")
        verdict = "met" if solver <= target else "MISSED"
        print(
            f"| {label} | <= {target:g} s | {solver:.2f} ({verdict}) | {wall:.2f} | {d['solver'].get('method', '-')}"
            f" | {note} | {d['status']} |"
        )
    wall, note = reproduce_two_over_pi()
    print(
        f"| `reproduce two-over-pi` (K up to 25), whole command | <= 10 s | - | {wall:.2f} "
        f"({'met' if wall <= 10 else 'MISSED'}) | - | {note} | - |"
    )

    print()
    print("Command overhead on the 2/pi problem (whole command minus solver.seconds; target <= 0.7 s):")
    for flags in ((), ("--no-figures",), ("--no-figures", "--no-cross-check")):
        overhead = []
        for _ in range(max(args.repeats, 1)):
            d, w = solve("problems/two-over-pi-K15.toml", *flags)
            overhead.append(w - d["solver"]["seconds"])
        o = statistics.median(overhead)
        print(f"  solve {' '.join(flags) or '(default flags)':32s} {o:.2f} s {'met' if o <= 0.7 else 'MISSED'}")


if __name__ == "__main__":
    main()
