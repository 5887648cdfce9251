"""Benchmark: every row of issue 17's target table in one run, with the default settings a user gets.

Run from the project root:  python benchmarks/bench_speed.py [--big] [--repeats 3] [--no-tests]

The overhead rows are measured here: the main command (whole process, figures and cross-checks on), the
2/pi K = 15 solver beside a naive single IPOPT start (one start, no continuation; both timed alike, in this
process, by their `solver.seconds` and by the wall time of the whole `optimise` call), `animate`, the
N = 6, 64^4 sweep against its own grid time, and the test suite. The solver rows (N = 10/64 K = 32,
efficiency, least power, frontier) are printed by benchmarks/bench_solver_speed.py, run from here when it
exists. Each row carries the 1-minute load: timings on a busy machine are inflated.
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

ROOT = Path(__file__).resolve().parent.parent
MAIN = "problems/two-over-pi-K15.toml"
SWEEP = "benchmarks/problems/sweep-N6-64.toml"


def load() -> str:
    """The 1-minute load average."""
    path = Path("/proc/loadavg")
    return path.read_text().split()[0] if path.exists() else "?"


def run(*args: str) -> tuple[subprocess.CompletedProcess[str], float]:
    """``optimise-stroke ARGS`` in a fresh process: the completed process and its wall time."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "optstroke.cli", *args], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"optimise-stroke {' '.join(args)}: exit {proc.returncode}: {proc.stderr.strip()}")
    return proc, wall


def solve(problem: str, *flags: str) -> tuple[dict[str, Any], float]:
    """``solve PROBLEM --json FLAGS`` into a scratch folder: result.json and the whole command's wall time."""
    with tempfile.TemporaryDirectory() as tmp:
        proc, wall = run("solve", problem, "--out", str(Path(tmp) / "o"), "--json", *flags)
    return json.loads(proc.stdout), wall


def solver_runs(problem: str, repeats: int) -> dict[str, dict[str, list[float]]]:
    """The default solver and a naive single IPOPT start (one start, no continuation), in this process.

    Each is called once to warm up (imports, CasADi's IPOPT plugin), then ``repeats`` times, alternating. Returns per
    solver the ``solver.seconds`` (the solver's own time, builds excluded), the wall time of the whole ``optimise``
    call (builds included) and the value.
    """
    from optstroke.io.problem import load_problem
    from optstroke.optimise.dispatch import optimise

    p = load_problem(ROOT / problem)
    default = p.require_optimise()
    naive = dataclasses.replace(default, method="ipopt", starts=1, continuation=False, ladder=None)
    runs: dict[str, dict[str, list[float]]] = {}
    for name, settings in (("solver", default), ("naive", naive)):
        optimise(p.swimmer, settings, workers=1)
        runs[name] = {"seconds": [], "wall": [], "value": []}
    for _ in range(repeats):
        for name, settings in (("solver", default), ("naive", naive)):
            t0 = time.perf_counter()
            result = optimise(p.swimmer, settings, workers=1)
            runs[name]["wall"].append(time.perf_counter() - t0)
            runs[name]["seconds"].append(result.seconds)
            runs[name]["value"].append(float(result.value))
    return runs


def verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


def row(work: str, target: str, measured: str, note: str) -> None:
    print(f"| {work} | {target} | {measured} | {note} | {load()} |", flush=True)


def main_command(repeats: int) -> None:
    """The main command, whole process, figures and cross-checks on (and off, for reference)."""
    on = [solve(MAIN) for _ in range(repeats)]
    off = [solve(MAIN, "--no-figures", "--no-cross-check") for _ in range(repeats)]
    wall = statistics.median(w for _, w in on)
    bare = statistics.median(w for _, w in off)
    solver = statistics.median(d["solver"]["seconds"] for d, _ in on)
    check = on[0][0].get("cross_checks", {}).get("block_ascent", {})
    row(
        f"main command (`solve {MAIN}`), whole process",
        "<= 1.5 s",
        f"{wall:.2f} s ({verdict(wall <= 1.5)})",
        f"solver {solver:.2f} s; without figures and cross-check {bare:.2f} s; block ascent agrees ="
        f" {check.get('agrees')}",
    )
    runs = solver_runs(MAIN, max(repeats, 5))
    med = {name: {key: statistics.median(v) for key, v in run.items()} for name, run in runs.items()}
    ratio = med["solver"]["seconds"] / med["naive"]["seconds"]
    row(
        "2/pi K = 15, solver, against a naive single IPOPT start",
        "<= 0.3x",
        f"{ratio:.2f}x ({verdict(ratio <= 0.3)})",
        f"solver.seconds {med['solver']['seconds']:.3f} s, v = {med['solver']['value']:.10g}; naive IPOPT"
        f" {med['naive']['seconds']:.3f} s, v = {med['naive']['value']:.10g} (both in this process, medians of"
        f" {len(runs['naive']['wall'])}); whole optimise() calls, builds included:"
        f" {med['solver']['wall']:.3f} s against {med['naive']['wall']:.3f} s"
        f" = {med['solver']['wall'] / med['naive']['wall']:.2f}x; the main command's solver.seconds {solver:.3f} s",
    )


def animate(repeats: int) -> None:
    """``animate`` of the main command's result (120 frames, 3 periods)."""
    with tempfile.TemporaryDirectory() as tmp:
        run("solve", MAIN, "--out", f"{tmp}/o", "--no-figures", "--no-cross-check")
        walls = []
        for i in range(repeats):
            _, wall = run("animate", f"{tmp}/o/result.json", "--out", f"{tmp}/a{i}.gif")
            walls.append(wall)
    wall = statistics.median(walls)
    row("`animate`, one GIF (3 periods, 120 frames)", "<= 3 s", f"{wall:.2f} s ({verdict(wall <= 3)})", "-")


def sweep(repeats: int) -> None:
    """The N = 6, 64^4 sweep: the whole command against the grid time it reports."""
    runs = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as tmp:
            proc, wall = run("sweep", SWEEP, "--out", f"{tmp}/o", "--json")
            size = sum(f.stat().st_size for f in Path(tmp, "o").iterdir())
            runs.append((json.loads(proc.stdout), wall, size))
    data, _, size = runs[0]
    wall = statistics.median(w for _, w, _ in runs)
    grid = statistics.median(d["seconds"] for d, _, _ in runs)
    row(
        "sweep N = 6, 64^4 strokes, whole command",
        "<= 2x its grid time",
        f"{wall / grid:.2f}x ({verdict(wall <= 2 * grid)})",
        f"{wall:.2f} s, grid {grid:.2f} s; {size / 1e6:.0f} MB written ({data['output']['dtype']},"
        f" csv {data['output']['csv']})",
    )


def tests() -> None:
    """The whole test suite, as the README runs it."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "pytest", "-x"], cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    lines = proc.stdout.strip().splitlines() or ["?"]
    last = next((line for line in reversed(lines) if " passed" in line or " failed" in line), lines[-1])
    row("test suite (`python -m pytest`)", "<= 90 s", f"{wall:.1f} s ({verdict(wall <= 90)})", last.strip("= "))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--big", action="store_true", help="also N = 64, K = 32 (passed to bench_solver_speed.py)")
    parser.add_argument("--repeats", type=int, default=3, help="runs per row; the median is shown")
    parser.add_argument("--no-tests", action="store_true", help="leave out the test-suite row")
    args = parser.parse_args()
    print("| work | target | measured | details | load |")
    print("| --- | --- | --- | --- | --- |")
    main_command(args.repeats)
    animate(args.repeats)
    sweep(args.repeats)
    if not args.no_tests:
        tests()
    solver_rows = ROOT / "benchmarks" / "bench_solver_speed.py"
    if solver_rows.exists():
        print("\nSolver rows (benchmarks/bench_solver_speed.py):\n", flush=True)
        extra = ["--big"] if args.big else []
        subprocess.run([sys.executable, str(solver_rows), *extra], cwd=ROOT, check=True)
    else:
        print("\n(benchmarks/bench_solver_speed.py, the solver rows, is not in this checkout)")


if __name__ == "__main__":
    main()
