"""``reproduce certificates``: certified upper bounds and gaps for the targets of issue 13.

Each target is solved by ``solve`` (IPOPT, defaults) and then certified by the branch-and-bound
of :mod:`optstroke.optimise.certify.branch_and_bound` (docs/certificates.md); the table lists bound, gap, nodes and
time, and ``gap.png`` shows the gap closing against the number of node LPs.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from optstroke.app.solve import solve_problem
from optstroke.io.output import markdown_table, staged_output_dir, write_summary
from optstroke.io.problem import problem_from_dict
from optstroke.version import __version__

RATE = 4 / math.pi

# (label, N, objective, K, rate or None)
TARGETS: list[tuple[str, int, str, int, float | None]] = [
    ("N=3 velocity K=1", 3, "velocity", 1, RATE),
    ("N=3 velocity K=3", 3, "velocity", 3, RATE),
    ("N=3 velocity K=5", 3, "velocity", 5, RATE),
    ("N=3 efficiency K=1", 3, "efficiency", 1, None),
    ("N=3 efficiency K=3", 3, "efficiency", 3, None),
    ("N=4 velocity K=1", 4, "velocity", 1, RATE),
    ("N=4 velocity K=3", 4, "velocity", 3, RATE),
    ("N=5 velocity K=1", 5, "velocity", 1, RATE),
    ("N=5 velocity K=3", 5, "velocity", 3, RATE),
]
TARGET_GAP = 0.01
BUDGET_SECONDS = 60.0


def target_problem(n: int, objective: str, k: int, rate: float | None) -> dict[str, Any]:
    """The problem dictionary of one target: N equal spheres, amplitude 1, optional rate, certify on."""
    optimise: dict[str, Any] = {
        "objective": objective,
        "harmonics": k,
        "amplitude": 1.0,
        "certify": True,
        "certify_gap": TARGET_GAP,
        "certify_seconds": BUDGET_SECONDS,
    }
    if rate is not None:
        optimise["rate"] = rate
    return {
        "title": f"certificate target: {n} equal spheres, {objective}, K = {k}",
        "swimmer": {"radii": [1.0] * n, "arms": [1.0] * (n - 1)},
        "optimise": optimise,
    }


def certificates_status(rows: list[dict[str, Any]]) -> str:
    """``optimal`` when every solve is optimal and every target gap was reached; else the status that says why."""
    solves = {r["status"] for r in rows}
    if solves != {"optimal"}:
        return sorted(solves - {"optimal"})[0]
    return "optimal" if all(r["target_reached"] for r in rows) else "not_converged"


def certificates(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Solve and certify every target; write result.json, README.md and gap.png."""
    from optstroke.io.plots.figures import pyplot

    rows: list[dict[str, Any]] = []
    runs: list[dict[str, Any]] = []
    for label, n, objective, k, rate in TARGETS:
        raw = target_problem(n, objective, k, rate)
        data, _ = solve_problem(problem_from_dict(raw, source=f"certificates: {label}"), cross_check=False)
        cert = data["certificate"]
        rows.append(
            {
                "target": label,
                "spheres": n,
                "objective": objective,
                "harmonics": k,
                "rate": rate,
                "status": data["status"],
                "lower_bound": data["value"],
                "upper_bound": cert.get("upper_bound"),
                "gap": cert.get("gap"),
                "target_reached": cert.get("target_reached", False),
                "nodes": cert.get("nodes"),
                "seconds": cert.get("seconds"),
                "stopped_by": cert.get("stopped_by"),
                "solver_seconds": data["solver"]["seconds"],
                "all_k_upper_bound": cert.get("all_k_upper_bound"),
                "tighter_bound": cert.get("tighter_bound"),
            }
        )
        runs.append({"problem": raw, "status": data["status"], "certificate": cert, "value": data["value"]})
    table = [
        [
            r["target"],
            f"{r['lower_bound']:.6f}",
            "-" if r["upper_bound"] is None else f"{r['upper_bound']:.6f}",
            "-" if r["gap"] is None else f"{100 * r['gap']:.2f} %",
            "yes" if r["target_reached"] else "**no**",
            str(r["nodes"]),
            f"{r['seconds']:.1f}",
            str(r["stopped_by"]),
            "-" if r["all_k_upper_bound"] is None else f"{r['all_k_upper_bound']:.6f} ({r['tighter_bound']})",
        ]
        for r in rows
    ]
    summary = {
        "version": __version__,
        "problem": "built in optstroke/reproductions/certificates.py (TARGETS)",
        # the solves are optimal, but the reproduction asks for certificates: it is optimal only when every
        # target gap was reached, and not_converged (the branch-and-bound hit its budget) otherwise
        "status": certificates_status(rows),
        "solves_status": "optimal" if all(r["status"] == "optimal" for r in rows) else "see rows",
        "targets": len(rows),
        "targets_reached": sum(bool(r["target_reached"]) for r in rows),
        "target_gap": TARGET_GAP,
        "budget_seconds": BUDGET_SECONDS,
        "rows": rows,
        "runs": runs,
        "seconds_total": sum(r["seconds"] + r["solver_seconds"] for r in rows),
    }
    missed = [r["target"] for r in rows if not r["target_reached"]]
    md = [
        "# Certified upper bounds (issue 13)",
        "",
        "Equal spheres and arms; velocity under `|lt| <= 1` and `|d lt/d tau| <= 4/pi`, efficiency under",
        "`|lt| <= 1`. `L` is the value of the stroke `solve` reports (the limits hold on the fine grid); `U`",
        "is the certified global upper bound of `solve --certify` for the same K: no K-harmonic stroke that",
        "meets the limits on the collocation points does better (argument: `docs/certificates.md`).",
        f"Gap `(U - L) / L`; target {100 * TARGET_GAP:g} %, budget {BUDGET_SECONDS:g} s of branch-and-bound",
        "per target.",
        "",
        markdown_table(
            ["target", "L", "U", "gap", "target reached", "node LPs", "seconds", "stopped by", "all-K bound (tighter)"],
            table,
        ),
        "",
        f"Status **{summary['status']}**: {summary['targets_reached']} of {len(rows)} targets reached. "
        "Targets **not** reached within the budget: " + (", ".join(missed) if missed else "none") + ".",
        "Their `U` is still a valid bound; only the gap is larger than asked.",
        "For N = 3 the last column is the supremum over every K (`docs/three-sphere-limits.md`), also an upper",
        "bound for this K, and which of the two bounds is tighter (`supremum` or `k_harmonic`).",
        "",
        "Times were measured on the project's 2-core machine while other jobs shared it; they vary by a",
        "factor of 2 or more from run to run.",
        "",
        f"Regenerated by `optimise-stroke reproduce certificates` (optstroke {__version__}).",
        "",
        "![gap against nodes](gap.png)",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(8.5, 4.5))
        for run, row in zip(runs, rows, strict=True):
            hist = run["certificate"].get("history") or []
            if not hist:
                continue
            lower = row["lower_bound"]
            nodes = [max(h[0], 1) for h in hist]
            gaps = [max((h[1] - lower) / lower, 1e-5) for h in hist]
            ax.plot(nodes, gaps, "o-", ms=3, label=f"{row['target']} ({100 * row['gap']:.3g} %)")
        ax.axhline(TARGET_GAP, color="k", ls="--", lw=1, label="1 % target")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("node LPs solved")
        ax.set_ylabel("certified gap (U - L) / L")
        ax.set_title(
            "Certified gap closing with branch-and-bound nodes\n"
            r"equal spheres; velocity: $|\tilde l|\leq 1$, $|d\tilde l/d\tau|\leq 4/\pi$;"
            r" efficiency: $|\tilde l|\leq 1$",
            fontsize=10,
        )
        ax.grid(alpha=0.3, which="both")
        ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), fontsize=8)
        fig.tight_layout()
        fig.savefig(stage / "gap.png", dpi=120)
        plt.close(fig)
    return summary
