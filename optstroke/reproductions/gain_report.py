"""Reproduction ``gain-vs-N``: the paper's Discussion item 4, the gain of non-harmonic strokes as N grows."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.app.problems import RATE_FOR_SQUARE
from optstroke.io.output import markdown_table, staged_output_dir, write_summary
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.core import objectives
from optstroke.reproductions.claims import method_text, rung_rows
from optstroke.version import __version__

#: The N values and harmonics of ``reproduce gain-vs-N``.
GAIN_N = tuple(range(3, 17))
GAIN_K = (1, 3, 5, 9)


def gain_vs_n_report(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Gain of K-harmonic over harmonic (K = 1) strokes for N equal spheres, velocity and efficiency."""
    from optstroke.io.plots.figures import pyplot
    from optstroke.optimise.dispatch import optimise

    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    for objective in ("velocity", "efficiency"):
        for n in GAIN_N:
            optimise_table: dict[str, Any] = {
                "objective": objective,
                "harmonics": GAIN_K[-1],
                "ladder": list(GAIN_K),
                "amplitude": 1.0,
                "starts": 2,
                "seed": 0,
            }
            if objectives.named(objective).grows_with_harmonics:  # bounded by an actuator speed limit
                optimise_table["rate"] = RATE_FOR_SQUARE
            problem = problem_from_dict(
                {
                    "title": f"gain vs N: N = {n}, {objective}",
                    "swimmer": {"radii": [1.0] * n, "arms": [1.0] * (n - 1)},
                    "optimise": optimise_table,
                }
            )
            t1 = time.perf_counter()
            result = optimise(problem.swimmer, problem.require_optimise())
            rungs = {r["harmonics"]: r for r in rung_rows(problem.swimmer, problem.require_optimise(), result)}
            values = {k: rungs[k]["value"] for k in GAIN_K}
            accuracy = {k: rungs[k]["relative_accuracy"] for k in GAIN_K}
            base = values[1]
            rows.append(
                {
                    "N": n,
                    "objective": objective,
                    "values": {str(k): values[k] for k in GAIN_K},
                    "relative_accuracy": {str(k): accuracy[k] for k in GAIN_K},
                    "collocation_values": {str(k): rungs[k]["collocation_value"] for k in GAIN_K},
                    "gain": {str(k): values[k] / base - 1 for k in GAIN_K},
                    # the gain v_K / v_1 - 1 is uncertain by the relative accuracies of both values
                    "gain_accuracy": {str(k): values[k] / base * (accuracy[k] + accuracy[1]) for k in GAIN_K},
                    "peak_amplitude_ratio": max(r["peak_amplitude_ratio"] for r in rungs.values()),
                    "method": result.method,
                    "status": str(result.status),
                    "seconds": time.perf_counter() - t1,
                }
            )
    verdict = gain_verdict(rows)
    seconds = time.perf_counter() - t0
    statuses = {r["status"] for r in rows}
    summary = {
        "version": __version__,
        "problem": "N equal spheres; velocity: amplitude 1, rate 4/pi; efficiency: amplitude 1; ladder K = 1, 3, 5, 9",
        "status": "optimal" if statuses == {"optimal"} else "mixed: " + ", ".join(sorted(statuses)),
        "N": list(GAIN_N),
        "harmonics": list(GAIN_K),
        "rows": rows,
        "verdict": verdict,
        "seconds_total": seconds,
    }
    table = [
        [str(r["N"]), r["objective"], f"{r['values']['1']:.6f}"]
        + [f"{100 * r['gain'][str(k)]:+.2f} %" for k in GAIN_K[1:]]
        + [r["status"]]
        for r in rows
    ]
    md = [
        "# Does the gain of non-harmonic strokes grow with N? (paper, Discussion item 4)",
        "",
        "N equal spheres and arms. Velocity: `|lt| <= 1` and `|d lt/d tau| <= 4/pi` (the rate of the",
        "2/pi square loop; the best harmonic stroke, rate 1, is unaffected). Efficiency: `|lt| <= 1` only",
        "(well posed: running a loop k times leaves `e` unchanged). Gain = optimum at K / optimum at K = 1",
        f"- 1 (percent); solver: {method_text({r['method'] for r in rows})}, with continuation K = 1, 3, 5, 9",
        "(each K warm-started from the lower one, 2 starts per rung); every stroke is scaled to hold its",
        "limits at every time (exact peaks); the values and gains are those of the strokes found, exact to",
        "rounding. Whether they are the optima at K: each value is bracketed by the collocation optimum at",
        "that K (an upper bound if the solver found it; the bracket is at least the solver's agreement",
        "tolerance), so a gain is uncertain by the brackets of both its values (`gain_accuracy` in",
        "result.json). The verdicts below use these brackets as their tolerances.",
        "",
        markdown_table(["N", "objective", "K = 1 value"] + [f"gain K = {k}" for k in GAIN_K[1:]] + ["status"], table),
        "",
        "## Verdict",
        "",
        *verdict["lines"],
        "",
        f"N = {GAIN_N[0]}..{GAIN_N[-1]}, every N. The optima are the best of 2 starts per rung of the",
        "ladder (local optima; the continuation makes the value non-decreasing in K).",
        "",
        f"Regenerated by `optimise-stroke reproduce gain-vs-N` (optstroke {__version__}); total {seconds:.1f} s.",
        "",
        "![gain](gain.png)",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        plt = pyplot()
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
        for ax, objective in zip(axes, ("velocity", "efficiency"), strict=True):
            sel = [r for r in rows if r["objective"] == objective]
            for k in GAIN_K[1:]:
                ax.plot([r["N"] for r in sel], [100 * r["gain"][str(k)] for r in sel], "o-", label=f"K = {k}")
            limits = "amplitude 1" + (", rate 4/pi" if objectives.named(objective).grows_with_harmonics else "")
            ax.set_title(f"{objective} ({limits})", fontsize=9)
            ax.set_xlabel("number of spheres N (equal spheres and arms)")
            ax.set_ylabel(f"{objective}: gain over K = 1 (%)")
            ax.grid(alpha=0.3)
        handles, labels = axes[0].get_legend_handles_labels()
        fig.legend(handles, labels, ncol=len(labels), loc="upper center", bbox_to_anchor=(0.5, 0.93), fontsize=8)
        fig.suptitle(
            "leading order: gain of the best K-harmonic stroke over the best harmonic (K = 1) one", fontsize=10
        )
        fig.tight_layout(rect=(0, 0, 1, 0.88))
        fig.savefig(stage / "gain.png", dpi=120)
        plt.close(fig)
    return summary


def gain_verdict(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Whether the gain increases with N, for each objective and K, read from the rows.

    Tolerances are the rows' own accuracies (``gain_accuracy``, in the same units as the gain): a step
    from one N to the next is a rise when it exceeds the accuracies of both gains, a fall when it is
    below minus them, and within the accuracy otherwise. Nothing is fitted to the data.
    """
    lines, verdict = [], {}
    for objective in ("velocity", "efficiency"):
        sel = sorted((r for r in rows if r["objective"] == objective), key=lambda r: r["N"])
        if not sel:
            continue
        for k in GAIN_K[1:]:
            gains = 100 * np.array([r["gain"][str(k)] for r in sel])  # percent
            acc = 100 * np.array([r["gain_accuracy"][str(k)] for r in sel])
            steps = np.diff(gains)
            step_tol = acc[1:] + acc[:-1]
            falls = int(np.sum(steps < -step_tol))
            flat = int(np.sum(np.abs(steps) <= step_tol))
            i0 = max(0, len(gains) - 5)  # the last four steps of N
            tail = float(gains[-1] - gains[i0])
            tail_tol = float(acc[-1] + acc[i0])
            head = float(gains[min(4, len(gains) - 1)] - gains[0])
            grows = bool(gains[-1] - gains[0] > acc[-1] + acc[0] and falls == 0)
            undecided = bool(falls == 0 and not grows)  # no fall, but no rise beyond the accuracy either
            still = bool(tail > tail_tol)
            verdict[f"{objective}-K{k}"] = {
                "increases_with_N": grows,
                "undecided": undecided,
                "falls": falls,
                "steps_within_accuracy": flat,
                "steps": len(steps),
                "largest_dip_points": float(max(0.0, -steps.min())) if len(steps) else 0.0,
                "first": gains[0] / 100,
                "last": gains[-1] / 100,
                "first_four_steps_points": head,
                "last_four_steps_points": tail,
                "last_four_steps_tolerance_points": tail_tol,
                "still_growing": still,
            }
            if falls:
                trend = f"falls beyond the accuracy at {falls} of {len(steps)} steps of N"
            elif flat:
                trend = (
                    f"rises at {len(steps) - flat} of {len(steps)} steps of N and is flat within the accuracy at {flat}"
                )
            else:
                trend = "rises beyond the accuracy at every step of N"
            tail_text = (
                f"the last four steps add {tail:+.2f} points (accuracy {tail_tol:.2f};"
                f" the first four added {head:+.2f})"
            )
            lines.append(
                f"- {objective}, K = {k}: from {gains[0]:+.2f} % (N = {sel[0]['N']}) to {gains[-1]:+.2f} %"
                f" (N = {sel[-1]['N']}); it {trend}; {tail_text}."
            )
    holds = {
        o: all(v["increases_with_N"] for key, v in verdict.items() if key.startswith(o))
        for o in ("velocity", "efficiency")
        if any(key.startswith(o) for key in verdict)
    }
    summary = []
    for o, ok in holds.items():
        cases = {key: v for key, v in verdict.items() if key.startswith(o)}
        growing = [key.split("-K")[1] for key, v in cases.items() if v["still_growing"]]
        stopped = [key.split("-K")[1] for key, v in cases.items() if not v["still_growing"]]
        if not ok and any(v["falls"] for v in cases.values()):
            summary.append(
                f"- **{o}: the claim does not hold** over the N computed: the gain falls beyond the accuracy."
            )
        elif not ok:
            open_k = [key.split("-K")[1] for key, v in cases.items() if v["undecided"]]
            summary.append(
                f"- **{o}: cannot be told from these optima**: at K = {', '.join(open_k)} the gain neither rises nor"
                " falls by more than the accuracy of the values (the brackets of the collocation bounds)."
            )
        elif not stopped:
            summary.append(
                f"- **{o}: the claim holds**: the gain grows with N at every K, and over the last four steps of N"
                " it still grows by more than the accuracy."
            )
        else:
            text = (
                f"- **{o}: the claim holds over the N computed**, but at K = {', '.join(stopped)} the last four steps"
                " of N add no more than the accuracy of the gains"
            )
            if growing:
                text += f" (at K = {', '.join(growing)} the gain still grows beyond it)"
            summary.append(text + ": whether it grows further cannot be told from these optima.")
    return {"lines": [*summary, *lines], "by_case": verdict, "holds": holds}


__all__ = ["GAIN_K", "GAIN_N", "gain_verdict", "gain_vs_n_report"]
