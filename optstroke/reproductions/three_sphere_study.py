"""``reproduce three-sphere-limits``: K-optima of three-sphere swimmers against the supremum over every K.

Velocity against the actuator rate, efficiency for three swimmers, and the gap against K
(docs/three-sphere-limits.md). The optima are ``solve``'s with default settings; the supremum is closed-form.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.app.solve import solve_problem
from optstroke.app.supremum import stroke_value, supremum_of
from optstroke.io.output import markdown_table, staged_output_dir, write_summary
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.core.limits import continuous_scale
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke
from optstroke.version import __version__

CRITICAL = 4 / math.pi
#: Rates ``r / A`` (both arms) of the velocity optima; the supremum curve is drawn on a dense grid.
RATES = (0.6, 1.0, CRITICAL, 2.0, 2.8)
VELOCITY_K = 31  # default ladder 1, 3, 7, 15, 31
EFFICIENCY_K = 15  # default ladder 1, 3, 7, 15
#: (label, radii, arms, amplitudes) of the efficiency swimmers.
EFFICIENCY_SWIMMERS = (
    ("equal", (1.0, 1.0, 1.0), (1.0, 1.0), (1.0, 1.0)),
    ("unequal A", (0.5, 1.5, 1.0), (1.4, 0.6), (1.0, 0.4)),
    ("unequal B", (1.6, 0.6, 0.8), (0.7, 1.3), (0.5, 1.0)),
)
#: (label, radii, arms, amplitudes, rates) of velocity cases beside the equal swimmer's rate scan.
VELOCITY_EXTRA = (("unequal A at r = 4A/pi", (0.5, 1.5, 1.0), (1.4, 0.6), (1.0, 0.4), (4 / math.pi, 1.6 / math.pi)),)
GAPS = (0.01, 0.001)


def problem_dict(
    radii: Any, arms: Any, objective: str, k: int, amp: Any, rate: Any = None, starts: int | None = None
) -> dict[str, Any]:
    """The problem of one optimum: default solver settings (``starts`` only for cheap tests), leading order."""
    optimise: dict[str, Any] = {"objective": objective, "harmonics": k, "amplitude": list(amp)}
    if starts is not None:
        optimise["starts"] = starts
    if rate is not None:
        optimise["rate"] = list(rate)
    return {
        "title": f"three-sphere-limits: {objective}, radii {list(radii)}, arms {list(arms)}, K = {k}",
        "swimmer": {"radii": list(radii), "arms": list(arms)},
        "optimise": optimise,
    }


def ladder_values(swimmer: Swimmer, objective: str, data: dict[str, Any], result: Any) -> list[dict[str, Any]]:
    """Value of the optimum at each K of the continuation ladder, scaled so that the limits hold at every time."""
    rows = []
    strokes: dict[int, FourierStroke] = result.extra["rung_strokes"]
    for k in sorted(strokes):
        stroke = strokes[k]
        if k == data["settings"]["harmonics"] and data["stroke"] is not None:
            stroke = result.stroke  # the reported optimum itself
        stroke = stroke.scaled(continuous_scale(stroke, result.limits))
        rows.append({"harmonics": k, "value": stroke_value(swimmer, objective, stroke), "stroke": stroke})
    return rows


def gap_fit(ks: list[int], gaps: list[float]) -> dict[str, Any]:
    """Power law ``gap ~ C K^-q`` through the last three K, and the K it predicts for each gap in :data:`GAPS`."""
    if len(ks) < 2:
        none = {f"k_for_{t:g}{tail}": None for t in GAPS for tail in ("", "_extrapolated")}
        return {"exponent": None, "prefactor": None, **none}
    k = np.log(np.asarray(ks[-3:], float))
    g = np.log(np.maximum(np.asarray(gaps[-3:], float), 1e-300))
    q, c = np.polyfit(k, g, 1)
    out: dict[str, Any] = {"exponent": float(-q), "prefactor": float(np.exp(c))}
    for target in GAPS:
        reached = [kk for kk, gg in zip(ks, gaps, strict=True) if gg <= target]
        out[f"k_for_{target:g}"] = reached[0] if reached else None
        out[f"k_for_{target:g}_extrapolated"] = (
            None if reached or q > -1e-3 else float(np.exp((math.log(target) - c) / q))
        )
    return out


def run_case(
    label: str, radii: Any, arms: Any, objective: str, k: int, amp: Any, rate: Any = None, starts: int | None = None
) -> dict[str, Any]:
    """Solve one problem (defaults), the supremum and the ladder's ratios to it."""
    raw = problem_dict(radii, arms, objective, k, amp, rate, starts)
    problem = problem_from_dict(raw, source=f"three-sphere-limits: {label}")
    data, result = solve_problem(problem, cross_check=False)
    sup = supremum_of(problem.swimmer, objective, result.limits)
    assert sup is not None and sup.value is not None
    rows = ladder_values(problem.swimmer, objective, data, result)
    ks = [r["harmonics"] for r in rows]
    gaps = [1.0 - r["value"] / sup.value for r in rows]
    return {
        "label": label,
        "objective": objective,
        "problem": raw,
        "status": data["status"],
        "solver_seconds": data["solver"]["seconds"],
        "seconds_total": data["seconds_total"],
        "supremum": sup.to_dict(data["value"]),
        "optima": [{"harmonics": r["harmonics"], "value": r["value"], "ratio": r["value"] / sup.value} for r in rows],
        "fit": gap_fit(ks, gaps),
        "curve": sup.curve,
        "strokes": {r["harmonics"]: r["stroke"] for r in rows},
        "data": data,
    }


def three_sphere_limits(
    problems: Path,
    out: Path,
    force: bool,
    rates: tuple[float, ...] = RATES,
    velocity_k: int = VELOCITY_K,
    efficiency_k: int = EFFICIENCY_K,
    swimmers: tuple[Any, ...] = EFFICIENCY_SWIMMERS,
    extra: tuple[Any, ...] = VELOCITY_EXTRA,
    starts: int | None = None,
) -> dict[str, Any]:
    """Run every case; write result.json, README.md and the figures (``problems`` is not used: built here).

    The keywords are for cheap tests of this logic; ``reproduce`` uses the defaults.
    """
    del problems
    equal = ((1.0, 1.0, 1.0), (1.0, 1.0))
    velocity = [run_case(f"rate {r:.4g} A", *equal, "velocity", velocity_k, (1, 1), (r, r), starts) for r in rates]
    velocity += [run_case(lb, rd, ar, "velocity", velocity_k, amp, rt, starts) for lb, rd, ar, amp, rt in extra]
    efficiency = [run_case(lb, rd, ar, "efficiency", efficiency_k, amp, None, starts) for lb, rd, ar, amp in swimmers]
    dense = np.linspace(0.2, 3.0, 141)
    from optstroke.physics.line.three_sphere_limits import velocity_supremum

    curve = [float(velocity_supremum(Swimmer.equal(3), np.ones(2), np.full(2, r)).value or 0.0) for r in dense]
    cases = velocity + efficiency
    summary = {
        "version": __version__,
        "problem": "built in optstroke/reproductions/three_sphere_study.py (RATES, EFFICIENCY_SWIMMERS)",
        "status": "optimal" if all(c["status"] == "optimal" for c in cases) else "see cases",
        "derivation": "docs/three-sphere-limits.md",
        "supremum_curve": {"rate_over_amplitude": dense.tolist(), "velocity_supremum": curve},
        "cases": [{k: v for k, v in c.items() if k not in ("curve", "strokes", "data")} for c in cases],
        "seconds_total": sum(c["seconds_total"] for c in cases),
    }
    md = readme(summary, velocity, efficiency)
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        from optstroke.reproductions.three_sphere_figures import efficiency_figure, gap_figure, velocity_figure

        scan = [c for c in velocity if c["label"].startswith("rate ")]  # the equal swimmer's rate scan
        velocity_figure(stage / "velocity-vs-rate.png", scan, dense, curve)
        efficiency_figure(stage / "efficiency-vs-K.png", efficiency)
        gap_figure(stage / "gap-vs-K.png", velocity, efficiency)
    return summary


def _round(values: list[float]) -> list[float]:
    return [round(float(v), 4) for v in values]


def _q(fit: dict[str, Any]) -> str:
    return "-" if fit["exponent"] is None else f"{fit['exponent']:.2f}"


def _k_text(fit: dict[str, Any], target: float) -> str:
    k = fit[f"k_for_{target:g}"]
    if k is not None or fit["exponent"] is None:
        return "-" if k is None else f"{k}"
    guess = fit[f"k_for_{target:g}_extrapolated"]
    return "-" if guess is None else f"~{guess:.0f} (extrapolated)"


def readme(summary: dict[str, Any], velocity: list[dict[str, Any]], efficiency: list[dict[str, Any]]) -> list[str]:
    """README.md lines, every number from the cases."""
    vk = sorted({o["harmonics"] for c in velocity for o in c["optima"]})
    ek = sorted({o["harmonics"] for c in efficiency for o in c["optima"]})

    def row(c: dict[str, Any], ks: list[int], first: str) -> list[str]:
        ratios = {o["harmonics"]: o["ratio"] for o in c["optima"]}
        return [first, f"{c['supremum']['value']:.6f}", c["supremum"]["summary"]] + [
            "-" if k not in ratios else f"{ratios[k]:.4f}" for k in ks
        ]

    def velocity_case(c: dict[str, Any]) -> str:
        if c["label"].startswith("rate "):
            return f"{c['problem']['optimise']['rate'][0]:.4f}"
        o = c["problem"]["optimise"]
        sw = c["problem"]["swimmer"]
        return f"{c['label']}: radii {sw['radii']}, arms {sw['arms']}, A {o['amplitude']}, r {_round(o['rate'])}"

    vrows = [row(c, vk, velocity_case(c)) for c in velocity]
    erows = []
    for c in efficiency:
        sw = c["problem"]["swimmer"]
        name = f"{c['label']}: radii {sw['radii']}, arms {sw['arms']}, A {c['problem']['optimise']['amplitude']}"
        erows.append(row(c, ek, name))
    grows = [
        [
            f"{c['objective']}, {c['label']}",
            _q(c["fit"]),
            _k_text(c["fit"], 0.01),
            _k_text(c["fit"], 0.001),
        ]
        for c in velocity + efficiency
    ]
    slowest = max(velocity + efficiency, key=lambda c: c["seconds_total"])
    return [
        "# Three spheres: K-optima against the supremum over every K (issue 19)",
        "",
        "Leading-order model. The supremum is the best value over *all* periodic strokes under the same",
        "limits, in closed form ([docs/three-sphere-limits.md](../../docs/three-sphere-limits.md)); no stroke",
        "of any K that meets the limits at every time exceeds it. The K-optima are those of `solve` with",
        "default settings (continuation ladder; each rung's stroke scaled until the limits hold at every time).",
        "",
        "## Velocity against the actuator rate",
        "",
        "Three equal spheres, equal arms; `|lt_alpha| <= A = 1`, `|d lt_alpha/d tau| <= r` on both arms (and one",
        "unequal swimmer with per-arm limits at `r_alpha = 4 A_alpha/pi`, where the supremum is `W_12 2 A_1 A_2/pi`).",
        f"Critical rate `4A/pi = {CRITICAL:.4f}`: below it the optimal loop is the box clipped by the diamond",
        "`|lt_1| + |lt_2| <= c r` (both actuators at full speed on the diagonals), at it the square, above it",
        "the loop runs round more than once. Ratio of the K-optimum to the supremum:",
        "",
        markdown_table(["r / A", "supremum v", "optimal loop"] + [f"K = {k}" for k in vk], vrows),
        "",
        "![velocity against rate](velocity-vs-rate.png)",
        "",
        "## Efficiency under amplitude limits",
        "",
        "The supremum is `rho W_12^2 r^2 / det G` with `r` the Cheeger radius of the amplitude box in the",
        "power metric. Ratio of the K-optimum to it:",
        "",
        markdown_table(["swimmer", "supremum e", "optimal loop"] + [f"K = {k}" for k in ek], erows),
        "",
        "![efficiency against K](efficiency-vs-K.png)",
        "",
        "## How fast the K-optimum approaches the supremum",
        "",
        "Gap `1 - value / supremum`; `q` is the slope of `log gap` against `log K` through the last three K,",
        "and the K needed for a 1 % and a 0.1 % gap is the first K of the ladder that reached it, or the",
        "power law's prediction (marked extrapolated). Loops run more than once (rates above `4A/pi`) need",
        "proportionally more harmonics.",
        "",
        markdown_table(["case", "q", "K for 1 %", "K for 0.1 %"], grows),
        "",
        "![gap against K](gap-vs-K.png)",
        "",
        f"Regenerated by `optimise-stroke reproduce three-sphere-limits` (optstroke {__version__}); status"
        f" {summary['status']}; {summary['seconds_total']:.0f} s in all, the slowest case ({slowest['label']})"
        f" {slowest['seconds_total']:.0f} s, on the shared 2-core machine.",
    ]
