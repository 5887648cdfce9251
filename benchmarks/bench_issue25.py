"""Benchmark of issue 25 item 4: the tree's finite-amplitude optimum, and the line commands beside today's code.

Run from the project root:

    python benchmarks/bench_issue25.py --base /tmp/base [--repeats 5] [--only tree|line] [--base-tree-runs 1]

`--base` is a source tree of the code to compare with (today's main), e.g. made by
`git worktree add /tmp/base <commit>` or `git archive <commit> | tar -x -C /tmp/base`. Every row runs a whole
command with default settings (figures and cross-checks on) in a fresh process, `PYTHONPATH` set to the tree it
measures, and reports the median wall time, the median user + sys CPU time of the command (its worker processes
included) and the 1-minute load average before and after. Rows:

- the tetrahedral four-sphere swimmer's RPY-optimal rotation about z at K = 3, rate 4/pi
  (`problems/tetrahedral-rotation-rpy-K3.toml`): target <= 5 s; today's code is run `--base-tree-runs` times;
- the ten-sphere tripod at K = 4 on RPY (`problems/ten-sphere-tripod.toml`): target <= 60 s (today's code refuses
  more than six spheres);
- line commands: this code and `--base` alternately, `--repeats` runs each; target: the median within 1.10 x
  today's.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent

TREE_ROWS = [
    ("tetrahedral four-sphere, RPY rotation about z, K = 3", "problems/tetrahedral-rotation-rpy-K3.toml", 5.0),
    ("ten-sphere tripod, RPY rotation about z, K = 4", "problems/ten-sphere-tripod.toml", 60.0),
]
LINE_ROWS = [
    ("main command, 2/pi K = 15", ["solve", "problems/two-over-pi-K15.toml"]),
    ("N = 10, K = 8, velocity", ["solve", "problems/ten-sphere-velocity-K8.toml"]),
    ("N = 10, K = 8, efficiency", ["solve", "benchmarks/problems/ten-sphere-efficiency-K8.toml"]),
    ("N = 3, K = 15, efficiency", ["solve", "benchmarks/problems/three-sphere-efficiency-K15.toml"]),
    ("four unequal, K = 7, least power", ["solve", "benchmarks/problems/four-unequal-power-K7.toml"]),
    ("N = 5, K = 5, rpy (finite amplitude)", ["solve", "problems/rpy-five-sphere-K5.toml"]),
    ("co-design, four spheres, K = 1", ["solve", "problems/co-design-N4.toml"]),
    ("N = 10, K = 32, velocity", ["solve", "benchmarks/problems/ten-sphere-velocity-K32.toml"]),
    ("evaluate, three-sphere harmonic", ["evaluate", "problems/three-sphere-harmonic.toml"]),
]


def run(code: Path, args: list[str]) -> tuple[float, float, dict[str, Any] | None]:
    """One whole command of the code in ``code``: wall seconds, user + sys CPU seconds, result.json (of a solve)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        argv = [sys.executable, "-m", "optstroke.cli", args[0], str(ROOT / args[1])]
        if args[0] == "solve":
            argv += ["--out", str(out)]
        env = {**os.environ, "PYTHONPATH": str(code)}
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        t0 = time.perf_counter()
        proc = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=tmp)
        wall = time.perf_counter() - t0
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        if proc.returncode != 0:
            raise SystemExit(f"{' '.join(args)} ({code}): exit {proc.returncode}: {proc.stderr.strip()[-400:]}")
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        data = json.loads((out / "result.json").read_text()) if args[0] == "solve" else None
    return wall, cpu, data


def load() -> float:
    return os.getloadavg()[0]


def measure(code: Path, args: list[str], repeats: int) -> dict[str, Any]:
    """Median wall and CPU of ``repeats`` runs, the load before and after, the last result."""
    start = load()
    runs = [run(code, args) for _ in range(repeats)]
    return {
        "wall": statistics.median(r[0] for r in runs),
        "cpu": statistics.median(r[1] for r in runs),
        "walls": [r[0] for r in runs],
        "load": (start, load()),
        "data": runs[-1][2],
    }


def value_text(data: dict[str, Any] | None) -> str:
    if data is None:
        return "-"
    return f"{data['value']:.10g} ({data['status']}, solver {data['solver']['seconds']:.2f} s)"


def tree_rows(base: Path | None, base_runs: int, repeats: int) -> list[str]:
    lines = [
        "| work | target | wall s (median) | user+sys s | load | value | today's code |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, path, target in TREE_ROWS:
        new = measure(ROOT, ["solve", path], repeats)
        today = "-"
        if base is not None and base_runs > 0 and "tetrahedral" in path:
            old = measure(base, ["solve", path], base_runs)
            today = (
                f"{old['wall']:.1f} s wall, {old['cpu']:.1f} s user+sys, load {old['load'][0]:.1f}-"
                f"{old['load'][1]:.1f}, value {value_text(old['data'])}"
            )
        elif "ten-sphere" in path:
            today = "refused (N <= 6)"
        verdict = "met" if new["wall"] <= target else "**missed**"
        runs = ", ".join(f"{w:.2f}" for w in new["walls"])
        lines.append(
            f"| {name} (`solve {path}`) | <= {target:g} s | {new['wall']:.2f} ({verdict}; runs {runs}) |"
            f" {new['cpu']:.2f} | {new['load'][0]:.1f}-{new['load'][1]:.1f} | {value_text(new['data'])} | {today} |"
        )
        print(lines[-1], flush=True)
    return lines


def line_rows(base: Path | None, repeats: int) -> list[str]:
    lines = [
        "| command | today wall s | new wall s | new / today | today user+sys s | new user+sys s | load | same value |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, args in LINE_ROWS:
        start = load()
        new_runs, old_runs = [], []
        for _ in range(repeats):  # alternately, so that both see the same machine
            if base is not None:
                old_runs.append(run(base, args))
            new_runs.append(run(ROOT, args))
        new_wall, new_cpu = statistics.median(r[0] for r in new_runs), statistics.median(r[1] for r in new_runs)
        if base is None:
            lines.append(f"| {name} | - | {new_wall:.2f} | - | - | {new_cpu:.2f} | {start:.1f}-{load():.1f} | - |")
        else:
            old_wall, old_cpu = statistics.median(r[0] for r in old_runs), statistics.median(r[1] for r in old_runs)
            ratio = new_wall / old_wall
            new_data, old_data = new_runs[-1][2], old_runs[-1][2]
            same = "-" if new_data is None else str(new_data["value"] == old_data["value"])
            verdict = "" if ratio <= 1.10 else " **slower**"
            lines.append(
                f"| {name} (`{' '.join(args)}`) | {old_wall:.2f} | {new_wall:.2f} | {ratio:.2f}{verdict} |"
                f" {old_cpu:.2f} | {new_cpu:.2f} | {start:.1f}-{load():.1f} | {same} |"
            )
        print(lines[-1], flush=True)
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--base", type=Path, help="source tree of today's code (for the comparison)")
    parser.add_argument("--repeats", type=int, default=5, help="runs per command; medians are shown")
    parser.add_argument("--base-tree-runs", type=int, default=1, help="runs of today's code on the tetrahedral row")
    parser.add_argument("--only", choices=["tree", "line"], help="only the tree rows or only the line rows")
    args = parser.parse_args()
    base = args.base.resolve() if args.base else None
    print(f"optstroke at {ROOT}; today's code at {base}; {os.cpu_count()} cores; load {load():.2f}", flush=True)
    if args.only != "line":
        tree_rows(base, args.base_tree_runs, args.repeats)
    if args.only != "tree":
        print(flush=True)
        line_rows(base, args.repeats)


if __name__ == "__main__":
    main()
