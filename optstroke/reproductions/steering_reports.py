"""Reproductions ``v-shape`` and ``planar-steering`` of issue 18: the V-shape's opening angle, and
circles of given radius swum by a planar tree swimmer; each optimum checked at finite amplitude.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.app.solve import solve_problem
from optstroke.io.output import markdown_table, staged_output_dir, write_summary
from optstroke.io.problem import load_problem
from optstroke.optimise.twist.objectives import tree_stroke_forms
from optstroke.optimise.twist.reach import reachable_twists
from optstroke.physics.hydro.rpy import MODEL as RPY_MODEL
from optstroke.physics.tree.exact import tree_exact
from optstroke.reproductions.tree_checks import (
    difference_cell,
    finite_amplitude_check,
    motion_cell,
    path_and_arms_figures,
    problem_variant,
    tree_of,
)
from optstroke.version import __version__

#: The model of the finite-amplitude runs and the figures drawn on one.
RPY = RPY_MODEL.name

#: Opening angles of the V-shape (degrees).
V_ANGLES = (60.0, 75.0, 90.0, 105.0, 120.0, 135.0, 150.0, 165.0, 180.0)
#: Circle radii of the planar steering reproduction (units of L; inf: straight).
CIRCLE_RADII = (0.5, 1.0, 2.0, 5.0, 10.0, float("inf"))


def _v_swimmer(angle: float) -> dict[str, Any]:
    half = np.radians(angle) / 2
    return {
        "directions": [
            [float(np.cos(half)), float(np.sin(half)), 0.0],
            [float(np.cos(half)), float(-np.sin(half)), 0.0],
        ]
    }


def v_shape_report(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Best velocity and efficiency of the V against its opening angle, at leading order and on RPY."""
    import matplotlib

    from optstroke.io.plots.figures import caption_block, pyplot
    from optstroke.io.plots.tree_figures import swimmer_figure, tree_caption, tree_swimmer_text

    matplotlib.use("Agg")
    t0 = time.perf_counter()
    base = load_problem(problems / "v-shape.toml")
    rows, table = [], []
    for angle in V_ANGLES:
        swim = _v_swimmer(angle)
        vel, vres = solve_problem(problem_variant(base, {}, swim), workers=1)
        eff, eres = solve_problem(problem_variant(base, {"objective": "efficiency"}, swim), workers=1)  # direction kept
        rpy, _ = solve_problem(problem_variant(base, {"model": RPY}, swim), workers=1)
        t = np.asarray(vel["asymptotic"]["twist_coefficient"])
        tree = tree_of(problem_variant(base, {}, swim))
        assert tree.eps is not None
        on_rpy = tree_exact(tree, eres.stroke, RPY)
        e_rpy = tree.rho * (on_rpy.mean_twist[1]) ** 2 / on_rpy.power / tree.eps**2
        motion = vel["asymptotic"]["motion"]  # the screw per period at eps (leading order)
        radius = float("inf") if motion["kind"] == "straight line" else motion["circle_radius"]
        rows.append(
            {
                "angle": angle,
                "velocity": vel["value"],
                "velocity_rpy": rpy["value"],
                "efficiency": eff["value"],
                "efficiency_rpy_of_leading_optimum": float(e_rpy),
                "rotation": float(t[5]),
                "circle_radius": radius,
                "motion": motion,
                "motion_rpy": rpy["exact"][RPY]["motion"],
                "status": [vel["status"], eff["status"], rpy["status"]],
            }
        )
        table.append(
            [
                f"{angle:g}",
                f"{vel['value']:.6g}",
                f"{rpy['value']:.6g}",
                f"{eff['value']:.6g}",
                f"{e_rpy:.6g}",
                f"{t[5]:.4g}",
                motion_cell(motion, tree.eps),
                motion_cell(rpy["exact"][RPY]["motion"], tree.eps),
                "/".join({vel["status"], eff["status"], rpy["status"]}),
            ]
        )
        if angle == 120.0:
            example = (vel, vres, tree)
    line = rows[-1]
    faster = [r["angle"] for r in rows if r["velocity"] > line["velocity"] * (1 + 1e-9)]
    better = [r["angle"] for r in rows if r["efficiency"] > line["efficiency"] * (1 + 1e-9)]
    best_v = max(rows, key=lambda r: r["velocity"])
    best_e = max(rows, key=lambda r: r["efficiency"])
    faster_text = (", ".join(f"{a:g}" for a in faster) + " degrees") if faster else "no angle"
    better_text = (", ".join(f"{a:g}" for a in better) + " degrees") if better else "no angle"
    straight = [r["angle"] for r in rows if r["motion"]["kind"] == "straight line"]
    angles = " and ".join(", ".join(f"{a:g}" for a in straight).rsplit(", ", 1))
    round_text = (
        "every V swims on a circle"
        if not straight
        else f"every V but the one{'s' if len(straight) > 1 else ''} at {angles} degrees (straight lines) swims on a"
        " circle"
    )
    verdict = (
        f"The fastest V (leading order) opens at {best_v['angle']:g} degrees,"
        f" {best_v['velocity'] / line['velocity']:.4f} x the line's speed; a V is faster than the line at"
        f" {faster_text} and more efficient at {better_text} (best"
        f" {best_e['angle']:g} degrees, {best_e['efficiency'] / line['efficiency']:.4f} x). But over many periods"
        f" {round_text} about z at leading order (the motion in the table), so its long-time progress along y is"
        " zero: the velocity is that of one period. This holds for arms of fixed length 1 and |lt| <= 1 at the same"
        " eps and delta."
    )
    summary = {
        "version": __version__,
        "problem": "problems/v-shape.toml",
        "status": "optimal" if all(s == "optimal" for r in rows for s in r["status"]) else "see rows",
        "rows": rows,
        "verdict": verdict,
        "seconds_total": time.perf_counter() - t0,
    }
    md = [
        "# V-shaped three-sphere swimmer: speed and efficiency against the opening angle",
        "",
        f"Three equal spheres, two arms of length 1 from the vertex sphere at +-angle/2 from x; delta ="
        f" {base.geometry.delta:g}, eps = {base.geometry.eps:g}, |lt| <= 1, K = 1 (`problems/v-shape.toml`)."
        " 180 degrees is the line swimmer (along y). By the mirror symmetry y -> -y the V translates along y (across"
        " its bisector) and rotates about z; with two arms every stroke gives the same twist direction, times"
        " <lt_1 dlt_2/dtau>.",
        "",
        markdown_table(
            [
                "angle (deg)",
                "velocity Uy/eps^2 (leading, RPY forms)",
                "velocity on RPY model",
                "efficiency (leading)",
                "efficiency on RPY (leading optimum)",
                "Wz/eps^2",
                "motion at eps (leading; long-time Uy/eps^2)",
                "motion on RPY",
                "status",
            ],
            table,
        ),
        "",
        "Velocity: the fastest translation along y (twist-coefficient units, omega L / eps^2); on RPY: optimised on"
        " the finite-amplitude model (SE(3) integration). Efficiency: rho (d . t)^2 / p, the Lighthill efficiency over"
        " eps^2; on RPY the leading-order optimum is evaluated (the finite-amplitude optimiser covers translation and"
        " rotation).",
        "",
        f"**Verdict.** {verdict}",
        "",
        f"Regenerated by `optimise-stroke reproduce v-shape` (optstroke {__version__}) in"
        f" {summary['seconds_total']:.1f} s.",
        "",
        "![speed and efficiency](v-shape.png)",
        "",
        "![swimmer at 120 degrees](swimmer.png)",
        "",
        "![path at 120 degrees](path-120.png)",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        plt = pyplot()
        fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
        a = [r["angle"] for r in rows]
        axes[0].plot(a, [r["velocity"] for r in rows], "o-", label="leading order")
        axes[0].plot(a, [r["velocity_rpy"] for r in rows], "s--", label=f"RPY, eps = {base.geometry.eps:g}")
        axes[0].set_ylabel("best velocity Uy / eps^2 (omega L)")
        axes[1].plot(a, [r["efficiency"] for r in rows], "o-", label="leading order")
        axes[1].plot(a, [r["efficiency_rpy_of_leading_optimum"] for r in rows], "s--", label="RPY (leading optimum)")
        axes[1].set_ylabel("best efficiency E / eps^2")
        for ax in axes:
            ax.set_xlabel("opening angle (degrees); 180: the line")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        caption_block(
            fig,
            [
                tree_swimmer_text(base.geometry.to_dict()) + ", opening angle varied",
                "leading order (RPY forms at delta) and RPY model: fastest translation along y, best"
                " efficiency; K = 1, |lt| <= 1",
                "values: the optimum at each angle (twist-coefficient units; 180 degrees is the line); velocity: the"
                " mean over a period",
                f"over many periods {round_text} (leading order): no long-time progress along y",
            ],
        )
        fig.savefig(stage / "v-shape.png", dpi=110)
        plt.close(fig)
        vel, vres, tree = example
        swimmer_figure(tree, stage / "swimmer.png", tree_caption(vel))
        from optstroke.io.plots.tree_figures import path_figure

        path_figure(tree, vres.stroke, RPY, stage / "path-120.png", tree_caption(vel))
    return summary


def planar_steering_report(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Fastest rotation of a planar star, and least power for circles of given radius (rotation/translation)."""
    from optstroke.io.plots.tree_figures import swimmer_figure, tree_caption

    t0 = time.perf_counter()
    base = load_problem(problems / "planar-steering.toml")
    tree = tree_of(base)
    rot, rres = solve_problem(base, workers=1)
    reach = reachable_twists(tree_stroke_forms(tree))
    speed = 1e-3  # prescribed translation speed along x (twist-coefficient units); the rotation rate is speed / R
    rows, table, solved = [], [], []
    for radius in CIRCLE_RADII:
        w = 0.0 if radius == float("inf") else speed / radius
        target = [speed, 0.0, 0.0, 0.0, 0.0, w]
        data, result = solve_problem(
            problem_variant(base, {"objective": "power", "target_twist": target, "rate": None, "axis": None}), workers=1
        )
        check = finite_amplitude_check(tree, result.stroke, RPY, np.asarray(target)) if data["stroke"] else []
        motion = data["asymptotic"]["motion"] if data["stroke"] else None  # the screw per period at eps
        circle = float("inf") if motion is None or motion["kind"] == "straight line" else motion["circle_radius"]
        rows.append(
            {
                "radius": radius,
                "target_twist": target,
                "status": data["status"],
                "power": data["value"],
                "eigen_power_bound": data.get("eigen_power_bound"),
                "circle_radius_reached": circle,
                "motion": motion,
                "finite_amplitude": check,
            }
        )
        table.append(
            [
                "straight" if radius == float("inf") else f"{radius:g}",
                f"{speed:g}",
                f"{w:g}",
                data["status"],
                f"{data['value']:.6g}" if data["value"] is not None else "-",
                f"{data.get('eigen_power_bound', float('nan')):.6g}",
                "-" if motion is None else motion_cell(motion),
                difference_cell(check, "translation"),
                difference_cell(check, "rotation"),
            ]
        )
        solved.append((radius, data, result))
    summary = {
        "version": __version__,
        "problem": "problems/planar-steering.toml",
        "status": rot["status"],
        "fastest_rotation": {
            "value": rot["value"],
            "status": rot["status"],
            "twist_coefficient": rot["asymptotic"]["twist_coefficient"],
            "solver_seconds": rot["solver"]["seconds"],
        },
        "reach": reach.to_dict(),
        "circles": rows,
        "seconds_total": time.perf_counter() - t0,
    }
    md = [
        "# Planar steering: a three-arm star in the xy-plane",
        "",
        f"Three equal spheres on arms of length 1 from a massless hub at 0, 120 and 240 degrees; delta ="
        f" {tree.delta:g}, eps = {tree.eps:g} (`problems/planar-steering.toml`); leading order with the RPY forms.",
        f" The curvature of a planar swimmer reaches rank {reach.rank}: Ux, Uy and Wz (in-plane translation, rotation"
        " about the normal); out-of-plane twists are refused.",
        "",
        "## Fastest rotation about z",
        "",
        f"K = {base.require_optimise().harmonics}, |lt| <= 1, |dlt/dtau| <= 4/pi: Wz / eps^2 = {rot['value']:.8g}"
        f" (status {rot['status']}), while the translation stays"
        f" {np.linalg.norm(rot['asymptotic']['twist_coefficient'][:3]):.2e}.",
        "",
        f"## Least power for a circle of radius R (Ux = {speed:g}, Wz = Ux / R; K = 3, |lt| <= 1)",
        "",
        markdown_table(
            [
                "R (L)",
                "Ux/eps^2",
                "Wz/eps^2",
                "status",
                "least p",
                "eigen bound",
                "motion reached at eps (leading order)",
                "finite amplitude: translation difference at eps / eps/4 (order)",
                "rotation difference",
            ],
            table,
        ),
        "",
        "The path of the reference point at eps (figures below) is a circle of the prescribed radius, traced at the"
        " prescribed rate, up to O(eps).",
        "",
        f"Regenerated by `optimise-stroke reproduce planar-steering` (optstroke {__version__}) in"
        f" {summary['seconds_total']:.1f} s.",
        "",
        "![swimmer](swimmer.png)",
        "",
        "![fastest rotation](path-rotation.png)",
        "",
    ]
    for radius, _, _ in solved:
        tag = "straight" if radius == float("inf") else f"R{radius:g}"
        md += [f"![circle {tag}](path-{tag}.png)", ""]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        swimmer_figure(tree, stage / "swimmer.png", tree_caption(rot))
        path_and_arms_figures(stage, rot, tree, rres.stroke, "rotation")
        from optstroke.io.plots.tree_figures import path_figure

        for radius, data, result in solved:
            if data["stroke"] is not None:
                tag = "straight" if radius == float("inf") else f"R{radius:g}"
                path_figure(tree, result.stroke, RPY, stage / f"path-{tag}.png", tree_caption(data))
    return summary


__all__ = [
    "CIRCLE_RADII",
    "V_ANGLES",
    "planar_steering_report",
    "v_shape_report",
]
