"""Benchmark: the solver targets of issue 17 (items 2-5), each beside a naive single IPOPT start.

Run from the project root:  python benchmarks/bench_solver_speed.py [--big] [--repeats 1]

Every problem leaves the solver settings at their defaults. "command s" is the wall time of the
whole `optimise-stroke` process (figures off), "solver s" is `solver.seconds` of result.json, and
"refinement s" the top rung's `refine_seconds` (the semi-infinite ascent and peak rows of the
rung's best point). The naive row is one IPOPT start without continuation (`method = "ipopt"`,
`starts = 1`, `continuation = false`), timed in this process, up to 400 coefficients unless `--all-naive`
(one IPOPT start at N = 10, K = 32 takes minutes). The least-power row is compared with
the velocity solve of the same swimmer and limits (target <= 1.5x). `--big` adds N = 64, K = 32.
The machine's load is printed with every row: timings on a busy machine are inflated.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROWS = [
    ("N = 10, K = 32, velocity", "benchmarks/problems/ten-sphere-velocity-K32.toml", 10.0),
    ("N = 10, K = 8, efficiency", "benchmarks/problems/ten-sphere-efficiency-K8.toml", 2.0),
    ("N = 3, K = 15, efficiency", "benchmarks/problems/three-sphere-efficiency-K15.toml", 2.0),
    ("four unequal spheres, K = 7, velocity", "benchmarks/problems/four-unequal-velocity-K7.toml", None),
    ("same, least power for v = 0.25", "benchmarks/problems/four-unequal-power-K7.toml", None),
]
BIG = ("N = 64, K = 32, velocity", "benchmarks/problems/sixty-four-sphere-velocity-K32.toml", 60.0)


def load() -> str:
    """The 1-minute load average."""
    return Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").exists() else "?"


def command(*args: str) -> tuple[dict[str, Any], float]:
    """Run `optimise-stroke ARGS --out TMP --json`: result.json and the wall time of the whole process."""
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, "-m", "optstroke.cli", *args, "--out", str(Path(tmp) / "o"), "--json"],
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - t0
    if proc.returncode not in (0, 3):
        raise SystemExit(f"{' '.join(args)}: exit {proc.returncode}: {proc.stderr.strip()}")
    return json.loads(proc.stdout), wall


def naive(problem: str) -> tuple[float, float]:
    """Solver seconds and value of one IPOPT start without continuation, in this process."""
    from optstroke.io.problem import load_problem
    from optstroke.optimise import optimise

    p = load_problem(problem)
    s = dataclasses.replace(p.require_optimise(), method="ipopt", starts=1, continuation=False, ladder=None)
    t0 = time.perf_counter()
    r = optimise(p.swimmer, s, workers=1)
    return time.perf_counter() - t0, r.value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--big", action="store_true", help="also N = 64, K = 32")
    parser.add_argument("--repeats", type=int, default=1, help="runs per problem; the median is shown")
    parser.add_argument("--no-naive", action="store_true", help="skip the naive IPOPT rows")
    parser.add_argument(
        "--all-naive", action="store_true", help="also the naive IPOPT start above 400 coefficients (minutes at K = 32)"
    )
    args = parser.parse_args()
    rows = ROWS + ([BIG] if args.big else [])
    print("| problem | target | command s | solver s | refinement s | value | status | naive IPOPT s (value) | load |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    velocity_wall = None
    for label, problem, target in rows:
        runs = [command("solve", problem, "--no-figures") for _ in range(args.repeats)]
        wall = statistics.median(w for _, w in runs)
        d = runs[0][0]
        solver = statistics.median(r["solver"]["seconds"] for r, _ in runs)
        top = (d["solver"].get("ladder") or [{}])[-1]
        refine = top.get("refine_seconds")
        if label.startswith("four unequal"):
            velocity_wall = wall
        if target is None and label.startswith("same") and velocity_wall:
            goal = (
                f"<= 1.5x velocity ({wall / velocity_wall:.2f}x, {'met' if wall <= 1.5 * velocity_wall else 'MISSED'})"
            )
        elif target is None:
            goal = "-"
        else:
            goal = f"<= {target:g} s ({'met' if wall <= target else 'MISSED'})"
        objective = d.get("problem", {}).get("optimise", {}).get("objective", "")
        base = "-"
        coefficients = 2 * len((d.get("stroke") or {}).get("cos", [])) * int(d.get("settings", {}).get("harmonics", 0))
        if not args.no_naive and objective != "power" and (args.all_naive or coefficients <= 400):
            seconds, value = naive(problem)
            base = f"{seconds:.2f} ({value:.8g})"
        value = d.get("value")
        print(
            f"| {label} | {goal} | {wall:.2f} | {solver:.2f} | {'-' if refine is None else f'{refine:.2f}'}"
            f" | {'-' if value is None else f'{value:.8g}'} | {d['status']} | {base} | {load()} |",
            flush=True,
        )
    d, wall = command("frontier", "benchmarks/problems/four-unequal-velocity-K7.toml", "--points", "21")
    print(
        f"| frontier, four unequal spheres, K = 7, 21 points | <= 10 s ({'met' if wall <= 10 else 'MISSED'})"
        f" | {wall:.2f} | - | - | top v {d.get('frontier', d).get('max_velocity', '-')} | - | - | {load()} |"
    )


if __name__ == "__main__":
    main()
