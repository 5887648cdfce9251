"""Reproductions of issue 18's tree swimmers: the tetrahedral four-sphere swimmer, the V-shape, planar steering.

Every number is computed now by ``solve`` on the shipped problems (with the target, angle or objective varied as
each README says) and every optimum is checked by the finite-amplitude SE(3) integration at small eps.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.app.solve import solve_problem
from optstroke.errors import ProblemError
from optstroke.io.output import markdown_table, staged_output_dir, write_summary
from optstroke.io.problem import load_problem
from optstroke.optimise.twist.objectives import tree_stroke_forms
from optstroke.optimise.twist.reach import TWIST_COMPONENTS, curvature_map, reachable_twists
from optstroke.reproductions.steering_reports import CIRCLE_RADII, RPY, V_ANGLES, planar_steering_report, v_shape_report
from optstroke.reproductions.tree_checks import (
    CHECK_EPS_FACTORS,
    difference_cell,
    finite_amplitude_check,
    motion_cell,
    path_and_arms_figures,
    problem_variant,
    tree_of,
)
from optstroke.version import __version__

#: Targets of the tetrahedral reproduction (twist-coefficient units): name, description, target.
TETRAHEDRAL_TARGETS: tuple[tuple[str, str, tuple[float, ...]], ...] = (
    ("translation-x", "translation along x", (1e-3, 0.0, 0.0, 0.0, 0.0, 0.0)),
    ("rotation-z", "rotation about z", (0.0, 0.0, 0.0, 0.0, 0.0, 0.05)),
    ("screw-z", "screw along z (translation along and rotation about z)", (0.0, 0.0, 1e-3, 0.0, 0.0, 0.05)),
    (
        "translation-x-rotation-z",
        "translation along x, perpendicular to the rotation axis z",
        (1e-3, 0.0, 0.0, 0.0, 0.0, 0.05),
    ),
)


def tetrahedral_report(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Curvature, reach and least power for four target twists of the tetrahedral swimmer, checked at small eps."""
    from optstroke.io.plots.tree_figures import swimmer_figure, tree_caption

    t0 = time.perf_counter()
    base = load_problem(problems / "tetrahedral-four-sphere.toml")
    tree = tree_of(base)
    forms = tree_stroke_forms(tree)
    reach = reachable_twists(forms)
    cmap = curvature_map(forms)
    pairs = [f"({a + 1},{b + 1})" for a, b in zip(*np.triu_indices(tree.n_arms, 1), strict=True)]
    runs, rows, solved = [], [], []
    for name, text, target in TETRAHEDRAL_TARGETS:
        problem = problem_variant(base, {"target_twist": list(target)})
        data, result = solve_problem(problem, workers=1)
        try:
            one = solve_problem(
                problem_variant(base, {"target_twist": list(target), "harmonics": 1}), cross_check=False, workers=1
            )[0]
            k1 = f"{one['value']:.6g} ({one.get('method', '')[:11]})" if one["stroke"] is not None else one["status"]
        except ProblemError as exc:
            k1 = "refused: " + str(exc).split(":", 2)[-1].split(";")[0].strip()
        check = (
            finite_amplitude_check(tree, result.stroke, data["forms_model"], np.asarray(target))
            if data["stroke"] is not None
            else []
        )
        runs.append(
            {
                "name": name,
                "description": text,
                "target_twist": list(target),
                "status": data["status"],
                "power": data["value"],
                "eigen_power_bound": data.get("eigen_power_bound"),
                "power_over_bound": data.get("power_over_bound"),
                "k1": k1,
                "finite_amplitude": check,
                "twist_reached": data.get("twist_reached"),
                "solver_seconds": data["solver"]["seconds"],
                "run": data,
            }
        )
        solved.append((name, data, result))
        rows.append(
            [
                text,
                "[" + ", ".join(f"{x:g}" for x in target) + "]",
                data["status"],
                f"{data['value']:.6g}" if data["value"] is not None else "-",
                f"{data.get('eigen_power_bound', float('nan')):.6g}",
                f"{data.get('power_over_bound') or float('nan'):.4f}",
                k1,
                motion_cell(data["asymptotic"]["motion"]) if data["stroke"] is not None else "-",
                difference_cell(check, "translation"),
                difference_cell(check, "rotation"),
            ]
        )
    fastest, fast_rows = [], []
    for factor in CHECK_EPS_FACTORS:  # the fastest translation along x, at leading order and on RPY
        assert tree.eps is not None
        settings = {
            "objective": "translation",
            "direction": [1.0, 0.0, 0.0],
            "target_twist": None,
            "harmonics": 2,
            "rate": 4 / np.pi,
            "starts": 2,
        }
        swim = {"eps": tree.eps * factor}
        lead, _ = solve_problem(problem_variant(base, settings, swim), workers=1)
        rpy, _ = solve_problem(problem_variant(base, {**settings, "model": RPY}, swim), workers=1)
        lo = rpy.get("leading_order", {})
        motions = {"leading": lead["asymptotic"]["motion"], RPY: rpy["exact"][RPY]["motion"]}
        fastest.append(
            {
                "eps": tree.eps * factor,
                "leading": lead["value"],
                RPY: rpy["value"],
                "rpy_over_leading": rpy["value"] / lead["value"],
                "leading_optimum_on_rpy": lo.get("value_on_model"),
                "status": [lead["status"], rpy["status"]],
                "first_order_gap": rpy.get("first_order_gap"),
                "motion": motions,
                "motion_note": rpy.get("motion_note"),
                "solver_seconds": rpy["solver"]["seconds"],
                "solvers": [
                    {"model": "leading", "method": lead["solver"]["method"], "seconds": lead["solver"]["seconds"]},
                    {"model": RPY, "method": rpy["solver"]["method"], "seconds": rpy["solver"]["seconds"]},
                ],
            }
        )
        fast_rows.append(
            [
                f"{tree.eps * factor:g}",
                f"{lead['value']:.6g}",
                f"{lo.get('value_on_model', 0):.6g}",
                f"{rpy['value']:.6g}",
                f"{rpy['value'] / lead['value']:.4f}",
                *(motion_cell(m, tree.eps * factor) for m in motions.values()),
                "/".join(dict.fromkeys([lead["status"], rpy["status"]])),
            ]
        )
    summary = {
        "version": __version__,
        "problem": "problems/tetrahedral-four-sphere.toml",
        "fastest_translation_x": fastest,
        "status": "optimal" if all(r["status"] == "optimal" for r in runs) else "see runs",
        "forms_model": RPY,
        "delta": tree.delta,
        "curvature_map": cmap.tolist(),
        "pairs": pairs,
        "reach": reach.to_dict(),
        "runs": runs,
        "seconds_total": time.perf_counter() - t0,
    }
    eps = tree.eps
    note = fastest[0]["motion_note"]
    motion_paragraph = [f"**Motion of the RPY optimum at eps = {eps:g}.** {note}", ""] if note else []
    md = [
        "# Tetrahedral four-sphere swimmer: curvature, reach and least power for a twist",
        "",
        f"Four equal spheres on arms of length 1 from a massless hub, in the exact tetrahedral directions; delta ="
        f" {tree.delta:g}, eps = {eps:g} (`problems/tetrahedral-four-sphere.toml`). Leading order in eps with the RPY"
        " mobility at this delta; twists `[Ux, Uy, Uz, Wx, Wy, Wz]` in twist-coefficient units (mean twist / eps^2).",
        "",
        "## Curvature map (arm pair -> twist coefficient per unit correlation <lt_a dlt_b/dtau>)",
        "",
        markdown_table(
            ["pair", *TWIST_COMPONENTS], [[p, *[f"{v:.4e}" for v in cmap[:, j]]] for j, p in enumerate(pairs)]
        ),
        "",
        f"Singular values: {', '.join(f'{s:.4g}' for s in reach.singular_values)}; **rank {reach.rank}**: "
        + (
            "all six twist components are reachable at leading order."
            if reach.rank == 6
            else f"only {reach.rank} of the six twist components are reachable."
        ),
        " Rotation is cheaper than translation by the ratio of the singular values: translation of a hub swimmer"
        " arises only through the hydrodynamic interactions (O(delta)), rotation through the geometry alone.",
        "",
        f"## Least power for a prescribed twist (K = {base.require_optimise().harmonics}, |lt| <= 1)",
        "",
        markdown_table(
            [
                "target",
                "twist coefficient",
                "status",
                "least p",
                "eigen bound",
                "p / bound",
                "K = 1",
                "motion at eps (leading order)",
                "finite amplitude: translation difference at eps / eps/4 (order)",
                "rotation difference",
            ],
            rows,
        ),
        "",
        "`eigen bound`: max over u of (u . t) / lambda_max(Q_u, Q_p), a lower bound on the power of every stroke with"
        " this twist (any K). `K = 1`: the same problem with one harmonic (four arms: the correlation reaching a"
        " target is unique; a one-harmonic stroke has a rank-2 correlation, so targets whose correlation has rank 4"
        " are refused; otherwise the least power is in closed form). The last column integrates the motion of the"
        " optimal stroke on SE(3) (RPY) at eps and eps/4 and compares the mean twist / eps^2 with the target, the"
        " translation and the rotation apart (each relative to its own part of the target; `|.|`: the absolute"
        " difference, in twist-coefficient units, of a part the target does not have): each difference falls like a"
        " power of eps (its observed order in brackets: 1, or 2 where symmetry removes the first-order correction)."
        " `motion`: the motion over many periods at eps, a screw (straight line, circle of radius R, or helix of"
        " pitch P; docs/tree-swimmers.md).",
        "",
        "## Fastest translation along x: leading order and the RPY model (K = 2, |lt| <= 1, |dlt/dtau| <= 4/pi)",
        "",
        markdown_table(
            [
                "eps",
                "leading order Ux/eps^2",
                "its stroke on RPY",
                "RPY optimum (SE(3))",
                "RPY / leading",
                "motion of the leading-order optimum (long-time Ux/eps^2)",
                "motion of the RPY optimum (long-time Ux/eps^2)",
                "status",
            ],
            fast_rows,
        ),
        "",
        *motion_paragraph,
        "The RPY optimum is found by the sequential LP on the SE(3)-integrated mean twist with its exact gradient"
        " (reverse mode), from the leading-order optimum. The leading-order translation of this hub swimmer is O(delta)"
        " small while its rotation is O(1), so finite-amplitude corrections (relative O(eps) of the large rotational"
        " terms) are comparable to it at eps = delta; the ratio tends to 1 as eps falls.",
        "",
        "Solver methods (result.json `solver.method`): "
        + ", ".join(
            f"`{m}`"
            for m in sorted(
                {r["run"]["solver"]["method"] for r in runs} | {x["method"] for f in fastest for x in f["solvers"]}
            )
        )
        + " (`ipopt`: IPOPT, `slp`: the sequential LP, `slp+ipopt`: the sequential LP polished by IPOPT).",
        "",
        f"Regenerated by `optimise-stroke reproduce tetrahedral-four-sphere` (optstroke {__version__}) in"
        f" {summary['seconds_total']:.1f} s.",
        "",
        "![swimmer](swimmer.png)",
        "",
    ]
    for name, text, _ in TETRAHEDRAL_TARGETS:
        md += [f"### {text}", "", f"![path](path-{name}.png)", "", f"![arms](arms-{name}.png)", ""]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        swimmer_figure(
            tree,
            stage / "swimmer.png",
            tree_caption(solved[0][1])[:1] + ["curvature at rest (RPY): rank " + str(reach.rank) + " of 6"],
        )
        for name, data, result in solved:
            if data["stroke"] is not None:
                path_and_arms_figures(stage, data, tree, result.stroke, name)
    return summary


__all__ = [
    "CHECK_EPS_FACTORS",
    "CIRCLE_RADII",
    "TETRAHEDRAL_TARGETS",
    "V_ANGLES",
    "finite_amplitude_check",
    "planar_steering_report",
    "tetrahedral_report",
    "v_shape_report",
]
