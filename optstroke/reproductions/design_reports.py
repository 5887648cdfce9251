"""Reproductions of the co-design issue: optimal geometries and the speed-power frontier.

* ``co-design``: the best radii and arms with the stroke (physics notes, "Geometry co-design"),
  against the homogeneous swimmer with the same limits;
* ``frontier-N4``: least power for each velocity of four equal spheres (physics notes,
  "Structure that makes optimisation easy": the exact eigen segment);
* ``gain-vs-N`` (the gain of non-harmonic strokes as N grows) lives in :mod:`optstroke.reproductions.gain_report`.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.app.frontier import frontier_csv, frontier_figure, frontier_problem
from optstroke.app.problems import co_design
from optstroke.app.solve import solve_problem
from optstroke.io.describe import model_text
from optstroke.io.output import markdown_table, staged_output_dir, write_summary, write_text_atomic
from optstroke.io.problem import load_problem
from optstroke.optimise.core import objectives
from optstroke.optimise.core.objectives import Shape
from optstroke.optimise.core.settings import AGREE_TOLERANCE
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.physics.hydro import rpy
from optstroke.physics.line.swimmer import Swimmer
from optstroke.reproductions.claims import fixed
from optstroke.reproductions.gain_report import GAIN_K, GAIN_N, gain_verdict, gain_vs_n_report
from optstroke.version import __version__

#: The finite-amplitude model of the co-design cases.
RPY = rpy.MODEL.name

#: The co-design cases run by ``reproduce co-design``: (N values, objective, K, model).
CO_DESIGN_CASES: tuple[tuple[tuple[int, ...], str, int, str], ...] = (
    ((3, 4, 5, 6, 7, 8), "velocity", 1, "leading"),
    ((3, 4, 5, 6, 7, 8), "efficiency", 1, "leading"),
    ((3, 4, 5, 6), "velocity", 5, "leading"),
    ((3, 4, 5, 6), "efficiency", 5, "leading"),
    ((3, 4, 5, 6), "velocity", 1, RPY),
    ((3, 4, 5, 6), "efficiency", 1, RPY),
)


def _mirror_gap(swimmer: Swimmer) -> float:
    """Largest difference between the geometry and its mirror image (0 for a mirror-symmetric swimmer)."""
    r, arms = swimmer.radius_array, swimmer.arm_array
    return float(max(np.max(np.abs(r - r[::-1])), np.max(np.abs(arms - arms[::-1]))))


def _geometry_notes(swimmer: Swimmer) -> dict[str, Any]:
    r, arms = swimmer.radius_array, swimmer.arm_array
    return {
        "mirror_symmetric": bool(_mirror_gap(swimmer) <= 1e-3),
        "mirror_gap": _mirror_gap(swimmer),
        "radii_at_lower_bound": [int(i) for i in np.flatnonzero(r <= 0.5 + 1e-6)],
        "radii_at_upper_bound": [int(i) for i in np.flatnonzero(r >= 2.0 - 1e-6)],
        "arms_at_lower_bound": [int(i) for i in np.flatnonzero(arms <= 0.5 + 1e-6)],
        "arms_at_upper_bound": [int(i) for i in np.flatnonzero(arms >= 1.5 - 1e-6)],
    }


def _fmt(values: list[float]) -> str:
    return ", ".join(f"{x:.3f}" for x in values)


def co_design_report(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Optimal geometry for velocity and efficiency against the homogeneous swimmer (subset of N, K, model)."""
    from optstroke.io.plots.figures import design_figure

    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    groups: dict[str, list[tuple[str, Swimmer]]] = {}
    for ns, objective, k, model in CO_DESIGN_CASES:
        for n in ns:
            problem = co_design(n, objective, k, model)
            data, _ = solve_problem(problem, cross_check=False)
            d = data["design"]
            scales = data["swimmer"]
            swimmer = Swimmer(tuple(d["radii"]), tuple(d["arms"]), scales.get("eps"), scales.get("delta"), "as_given")
            rows.append(
                {
                    "N": n,
                    "objective": objective,
                    "harmonics": k,
                    "model": model,
                    "value": data["value"],
                    "homogeneous_value": d["homogeneous"]["value"],
                    "gain": d["gain"],
                    "radii": d["radii"],
                    "arms": d["arms"],
                    "active_bounds": d["active_bounds"],
                    "status": data["status"],
                    "fixed_geometry_agrees": d["fixed_geometry_check"]["agrees"],
                    "fixed_geometry_relative_difference": d["fixed_geometry_check"]["relative_difference"],
                    "fixed_geometry_stroke_taken": d["fixed_geometry_check"]["stroke_replaced"],
                    # the two routes to the same optimum differ by this much: no digit finer is claimed
                    "relative_accuracy": max(
                        AGREE_TOLERANCE, abs(d["fixed_geometry_check"]["relative_difference"] or 0.0)
                    ),
                    "seconds": data["seconds_total"],
                    **_geometry_notes(swimmer),
                }
            )
            key = f"{objective}-K{k}-{model}"
            groups.setdefault(key, []).append((f"N = {n}: x{d['gain']:.2f}", swimmer))
    table = [
        [
            str(r["N"]),
            r["objective"],
            str(r["harmonics"]),
            r["model"],
            fixed(r["value"], r["relative_accuracy"] * r["value"]),
            fixed(r["homogeneous_value"], AGREE_TOLERANCE * r["homogeneous_value"]),
            "x" + fixed(r["gain"], (r["relative_accuracy"] + AGREE_TOLERANCE) * r["gain"], 3),
            _fmt(r["radii"]),
            _fmt(r["arms"]),
            "yes" if r["mirror_symmetric"] else f"no ({r['mirror_gap']:.2f})",
            r["status"],
        ]
        for r in rows
    ]
    statuses = {r["status"] for r in rows}
    seconds = time.perf_counter() - t0
    summary = {
        "version": __version__,
        "problem": "optstroke.app.problems.co_design(N, objective, K, model)",
        "status": "optimal" if statuses == {"optimal"} else "mixed: " + ", ".join(sorted(statuses)),
        "rows": rows,
        "cases": [list(c) for c in CO_DESIGN_CASES],
        "seconds_total": seconds,
    }
    md = [
        "# Geometry co-design: the best radii and arms, with the stroke",
        "",
        'Radii `R_i` in [0.5, 2] with mean 1 (`size = "mean_radius"`), arms `L_alpha` in [0.5, 1.5] with',
        'mean 1 (`total_length = "fixed"`), amplitude `|lt| <= 1` (and rate `4/pi` for the velocity at',
        "K > 1); `rpy` at eps = delta = 0.1. One IPOPT problem over stroke and geometry, 3 geometry starts",
        "(the homogeneous one tilted 1 %, and random ones), the standard solver re-run at the optimal",
        "geometry as a check. The gain is the value over that of the homogeneous swimmer (all `R = L = 1`)",
        "with the same limits and model. Values: `v` (velocity) or `e` (efficiency), and on `rpy` the",
        "model's `V/(eps^2 delta)` or `E/(eps^2 delta^2)`.",
        "",
        markdown_table(
            [
                "N",
                "objective",
                "K",
                "model",
                "value",
                "homogeneous",
                "gain",
                "radii",
                "arms",
                "mirror-symmetric",
                "status",
            ],
            table,
        ),
        "",
        "## Reading (computed from the rows above)",
        "",
    ]
    md += co_design_reading(rows)
    md += [
        "",
        "Subset: N = 3..8 at K = 1 on the leading order; K = 5 and the `rpy` model for N = 3..6 only. A",
        "leading-order N = 8, K = 5 co-design took about a minute on this shared 2-core machine (the",
        "joint NLP has a dense Hessian in stroke and geometry), so the full grid does not fit the",
        "reproduction budget. The geometry starts are few: the optima are local, the best of 3 starts.",
        "",
        f"Regenerated by `optimise-stroke reproduce co-design` (optstroke {__version__}); total {seconds:.1f} s.",
        "",
    ]
    md += [f"![{key}]({key}.png)" for key in groups]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        for key, swimmers in groups.items():
            objective, rung, model = key.split("-")
            scales = {"eps": swimmers[0][1].eps, "delta": swimmers[0][1].delta}
            design_figure(
                swimmers,
                stage / f"{key}.png",
                f"co-designed swimmers to scale: {objective}, {rung.replace('K', 'K = ')}, {model_text(model, scales)}"
                "\nlabel: gain over the homogeneous swimmer",
                "radii in [0.5, 2] with mean 1, arms in [0.5, 1.5] with mean 1, amplitude 1",
            )
    return summary


def co_design_reading(rows: list[dict[str, Any]]) -> list[str]:
    """Statements that hold for the rows, each checked against the data before it is written."""
    lines = []
    for objective in ("velocity", "efficiency"):
        sel = [r for r in rows if r["objective"] == objective]
        if not sel:
            continue
        gains = [r["gain"] for r in sel]
        lines.append(
            f"- **{objective}**: the co-designed swimmer gains x{min(gains):.2f} to x{max(gains):.2f} over the"
            " homogeneous one."
        )
        arm_low = sum(bool(r["arms_at_lower_bound"]) for r in sel)
        lines.append(
            f"  In {arm_low} of {len(sel)} cases some arm sits at its lower bound 0.5 (the triplet weights grow"
            " like 1/L^2); the total length being fixed, others lengthen, up to the upper bound 1.5 in"
            f" {sum(bool(r['arms_at_upper_bound']) for r in sel)} cases."
        )
        small = sum(bool(r["radii_at_lower_bound"]) for r in sel)
        large = sum(bool(r["radii_at_upper_bound"]) for r in sel)
        lines.append(
            f"  Some sphere shrinks to the lower bound 0.5 in {small} of {len(sel)} cases; some sphere reaches the"
            f" upper bound 2 in {large}."
        )
        sym = [r for r in sel if r["mirror_symmetric"]]
        lines.append(
            f"  {len(sym)} of {len(sel)} optima are mirror-symmetric (R_i = R_(N+1-i), L_a = L_(N-a)); the others"
            " are lopsided, and their mirror images (with the stroke reversed) are optima of the same value."
        )
        n3 = {r["harmonics"]: r["gain"] for r in sel if r["N"] == 3 and r["model"] == "leading"}
        if objectives.named(objective).shape is Shape.QUADRATIC and len(n3) > 1:  # v itself
            lines.append(
                "  For N = 3 the velocity is W_12(R, L) times a correlation of the stroke alone, so the"
                " geometry gain does not depend on K: "
                + ", ".join(f"x{g:.4f} at K = {k}" for k, g in sorted(n3.items()))
                + f"; closed form (1/0.5^2 + 1/1.5^2 - 1/4) / (7/4) = {(4 + 1 / 2.25 - 0.25) / 1.75:.4f}."
            )
        rpy = [r for r in sel if r["model"] == RPY]
        for r in rpy:
            lead = next(
                (x for x in sel if x["model"] == "leading" and x["N"] == r["N"] and x["harmonics"] == r["harmonics"]),
                None,
            )
            if lead is not None:
                lines.append(
                    f"  On RPY at eps = delta = 0.1, N = {r['N']}: gain x{r['gain']:.3f} against x{lead['gain']:.3f}"
                    " at leading order."
                )
    diffs = [r["fixed_geometry_relative_difference"] or 0.0 for r in rows]
    taken = sum(bool(r["fixed_geometry_stroke_taken"]) for r in rows)
    agree = sum(bool(r["fixed_geometry_agrees"]) for r in rows)
    lines.append(
        f"- The standard solver re-run at each optimal geometry differs from the joint optimum by"
        f" {min(diffs):+.1e} to {max(diffs):+.1e} (relative); it agrees with it (`fixed_geometry_check.agrees`)"
        f" in {agree} of {len(rows)} cases. In {taken} of {len(rows)} cases its stroke was better and is reported,"
        " the geometry staying the joint optimum's (at leading order the sequential LP holds the limits between"
        " collocation points by added rows, where the joint NLP scales its stroke down)."
    )
    worse = [r for r in rows if (r["fixed_geometry_relative_difference"] or 0.0) < -AGREE_TOLERANCE]
    if worse:
        lines.append(
            f"  In {len(worse)} of {len(rows)} cases the re-run is below the joint optimum by more than the solver's"
            f" agreement tolerance (by up to {-min(diffs):.1e}): the joint optimum's stroke is kept there."
        )
    lines.append(
        "- Accuracy: each value is printed to the digits that the larger of this difference and the solver's"
        " agreement tolerance supports (the gain with that of both values)."
    )
    return lines


def frontier_n4_report(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """The speed-power frontier of four equal spheres, K = 5, amplitude 1, rate 4/pi."""
    problem = load_problem(problems / "frontier-N4.toml")
    data, result = frontier_problem(problem, 21)
    f = data["frontier"]
    v, p, e = result.velocity, result.power, result.efficiency
    h = result.harmonic_power
    below = v <= result.limit_velocity
    eigen_gap = float(np.max(np.abs(p[below] - v[below] / result.velocity_per_power))) if below.any() else 0.0
    i_e = int(np.argmax(e))
    eig = velocity_per_power_bound(problem.swimmer).stroke
    amps = np.hypot(eig.cos[:, 0], eig.sin[:, 0])
    eigen_amplitudes = list(amps / amps.max())
    reach = np.isfinite(h) & (v > 0)
    saving = np.where(reach, 1 - p / np.where(reach, h, 1.0), np.nan)
    j = int(np.nanargmax(saving)) if np.any(reach) else 0
    table = [
        [f"{vi:.4f}", f"{pi:.5f}", f"{ei:.5f}", "" if np.isnan(hi) else f"{hi:.5f}", s]
        for vi, pi, ei, hi, s in zip(v, p, e, h, result.status, strict=True)
    ]
    summary = {
        **{k: data[k] for k in ("version", "problem", "status", "settings")},
        "frontier": f,
        "eigen_segment_largest_deviation": eigen_gap,
        "eigen_stroke_amplitude_ratios": eigen_amplitudes,
        "seconds_total": data["seconds_total"],
    }
    md = [
        "# Speed against power: the frontier of four equal spheres",
        "",
        "Least power coefficient `p` for each velocity coefficient `v` (leading order), K = 5, `|lt| <= 1`,",
        "`|d lt/d tau| <= 4/pi`; 21 points from 0 to the velocity optimum, each warm-started from its",
        "neighbour (`optimise-stroke frontier problems/frontier-N4.toml`). `e = rho v^2 / p`.",
        "",
        markdown_table(["v", "p (K = 5)", "e", "p, harmonic phases free", "status"], table),
        "",
        "## Reading",
        "",
        f"- Up to v = {result.limit_velocity:.4f} no limit is active and the curve is the exact line",
        f"  `p = v / lambda_max`, lambda_max = {result.velocity_per_power:.6f} (largest deviation of the",
        f"  solved points: {eigen_gap:.1e}). There the {result.limit_name} limit starts to bind and the cost of",
        "  speed rises faster than linearly.",
        f"- The fastest stroke reaches v = {result.max_velocity:.4f} (status {result.max_velocity_status}); harmonic",
        f"  strokes with the phases free reach only v = {result.harmonic_max_velocity:.4f}.",
        f"- The efficiency peaks at e = {e[i_e]:.4f} near v = {v[i_e]:.4f}, not at the top speed, where",
        f"  e = {e[-1]:.4f} (the top point is the velocity optimum's stroke: its power bounds the least",
        "  power from above, so its e is a lower bound).",
        f"- Against harmonic strokes the K = 5 strokes save up to {100 * saving[j]:.1f} % of the power"
        f" (at v = {v[j]:.4f}).",
        "  Below the kink the harmonic curve lies slightly above the exact line: the eigen stroke is",
        f"  harmonic but its arm amplitudes are in the ratios {_fmt(eigen_amplitudes)}, not equal.",
        "",
        f"Regenerated by `optimise-stroke reproduce frontier-N4` (optstroke {__version__});"
        f" {data['seconds_total']:.1f} s, status {data['status']}.",
        "",
        "![frontier](frontier.png)",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        write_text_atomic(stage / "frontier.csv", frontier_csv(result))
        frontier_figure(problem.swimmer, problem.require_optimise(), result, stage / "frontier.png")
    return summary


__all__ = [
    "CO_DESIGN_CASES",
    "GAIN_K",
    "GAIN_N",
    "co_design_reading",
    "co_design_report",
    "frontier_n4_report",
    "gain_verdict",
    "gain_vs_n_report",
]
