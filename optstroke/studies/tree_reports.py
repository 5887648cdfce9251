"""Reproductions of issue 18's tree swimmers: the tetrahedral four-sphere swimmer, the V-shape, planar steering.

Every number is computed now by ``solve`` on the shipped problems (with the target, angle or objective varied as
each README says) and every optimum is checked by the finite-amplitude SE(3) integration at small eps.
"""

from __future__ import annotations

import copy
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.io.output import markdown_table, staged_output_dir, write_summary
from optstroke.io.problem import Problem, load_problem, problem_from_dict
from optstroke.optimise.tree_objectives import tree_stroke_forms
from optstroke.optimise.twist import TWIST_COMPONENTS, curvature_map, reachable_twists
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.exact import tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.studies.solve import solve_problem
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
#: The small eps of the finite-amplitude checks (the problem's eps, then a quarter of it).
CHECK_EPS_FACTORS = (1.0, 0.25)
#: Opening angles of the V-shape (degrees).
V_ANGLES = (60.0, 75.0, 90.0, 105.0, 120.0, 135.0, 150.0, 165.0, 180.0)
#: Circle radii of the planar steering reproduction (units of L; inf: straight).
CIRCLE_RADII = (0.5, 1.0, 2.0, 5.0, 10.0, float("inf"))


def _variant(problem: Problem, optimise: dict[str, Any], swimmer: dict[str, Any] | None = None) -> Problem:
    """The shipped problem with its [optimise] table (and optionally [swimmer] keys) replaced, validated again."""
    raw = copy.deepcopy(problem.raw)
    merged = {**raw.get("optimise", {}), **optimise}
    raw["optimise"] = {k: v for k, v in merged.items() if v is not None}  # None: drop the key
    if swimmer is not None:
        raw["swimmer"] = {**raw["swimmer"], **swimmer}
    raw.pop("stroke", None)
    return problem_from_dict(raw, problem.source)


def _tree(problem: Problem) -> TreeSwimmer:
    assert isinstance(problem.geometry, TreeSwimmer)
    return problem.geometry


def finite_amplitude_check(tree: TreeSwimmer, stroke: FourierStroke, model: str, target: np.ndarray) -> list[dict]:
    """Mean twist of the stroke by SE(3) integration at eps and eps/4 against ``eps^2 target`` (relative)."""
    rows = []
    for factor in CHECK_EPS_FACTORS:
        assert tree.eps is not None
        eps = tree.eps * factor
        r = tree_exact(replace(tree, eps=eps), stroke, model)
        rel = float(np.linalg.norm(r.mean_twist / eps**2 - target) / np.linalg.norm(target))
        rows.append(
            {
                "eps": eps,
                "mean_twist": r.mean_twist.tolist(),
                "relative_difference": rel,
                "integration_error": r.integration_error,
            }
        )
    return rows


def _order(check: list[dict]) -> str:
    """`` (order 1.0)``: the observed order in eps of the finite-amplitude difference, from eps and eps/4."""
    if len(check) != 2 or min(c["relative_difference"] for c in check) <= 0:
        return ""
    ratio = check[0]["relative_difference"] / check[1]["relative_difference"]
    return f" (order {np.log(ratio) / np.log(check[0]['eps'] / check[1]['eps']):.2f})"


def _figures(stage: Path, data: dict[str, Any], tree: TreeSwimmer, stroke: FourierStroke, name: str) -> None:
    from optstroke.io.figures import arms_figure
    from optstroke.io.tree_figures import path_figure, tree_caption

    caption = tree_caption(data)
    path_figure(tree, stroke, data["forms_model"], stage / f"path-{name}.png", caption)
    limits = data["limits"]
    arms_figure(
        stroke,
        stage / f"arms-{name}.png",
        caption,
        np.asarray(limits["amplitude"]),
        None if limits["rate"] is None else np.asarray(limits["rate"]),
    )


def tetrahedral_report(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Curvature, reach and least power for four target twists of the tetrahedral swimmer, checked at small eps."""
    from optstroke.io.tree_figures import swimmer_figure, tree_caption

    t0 = time.perf_counter()
    base = load_problem(problems / "tetrahedral-four-sphere.toml")
    tree = _tree(base)
    forms = tree_stroke_forms(tree)
    reach = reachable_twists(forms)
    cmap = curvature_map(forms)
    pairs = [f"({a + 1},{b + 1})" for a, b in zip(*np.triu_indices(tree.n_arms, 1), strict=True)]
    runs, rows, solved = [], [], []
    for name, text, target in TETRAHEDRAL_TARGETS:
        problem = _variant(base, {"target_twist": list(target)})
        data, result = solve_problem(problem, workers=1)
        try:
            one = solve_problem(
                _variant(base, {"target_twist": list(target), "harmonics": 1}), cross_check=False, workers=1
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
        rel = " / ".join(f"{c['relative_difference']:.2e}" for c in check) + _order(check)
        rows.append(
            [
                text,
                "[" + ", ".join(f"{x:g}" for x in target) + "]",
                data["status"],
                f"{data['value']:.6g}" if data["value"] is not None else "-",
                f"{data.get('eigen_power_bound', float('nan')):.6g}",
                f"{data.get('power_over_bound') or float('nan'):.4f}",
                k1,
                rel,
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
        lead, _ = solve_problem(_variant(base, settings, swim), workers=1)
        rpy, _ = solve_problem(_variant(base, {**settings, "model": "rpy"}, swim), workers=1)
        lo = rpy.get("leading_order", {})
        fastest.append(
            {
                "eps": tree.eps * factor,
                "leading": lead["value"],
                "rpy": rpy["value"],
                "rpy_over_leading": rpy["value"] / lead["value"],
                "leading_optimum_on_rpy": lo.get("value_on_model"),
                "status": [lead["status"], rpy["status"]],
                "first_order_gap": rpy.get("first_order_gap"),
                "solver_seconds": rpy["solver"]["seconds"],
                "solvers": [
                    {"model": "leading", "method": lead["solver"]["method"], "seconds": lead["solver"]["seconds"]},
                    {"model": "rpy", "method": rpy["solver"]["method"], "seconds": rpy["solver"]["seconds"]},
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
                "/".join(dict.fromkeys([lead["status"], rpy["status"]])),
            ]
        )
    summary = {
        "version": __version__,
        "problem": "problems/tetrahedral-four-sphere.toml",
        "fastest_translation_x": fastest,
        "status": "optimal" if all(r["status"] == "optimal" for r in runs) else "see runs",
        "forms_model": "rpy",
        "delta": tree.delta,
        "curvature_map": cmap.tolist(),
        "pairs": pairs,
        "reach": reach.to_dict(),
        "runs": runs,
        "seconds_total": time.perf_counter() - t0,
    }
    eps = tree.eps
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
                "finite amplitude: rel. difference at eps / eps/4 (order)",
            ],
            rows,
        ),
        "",
        "`eigen bound`: max over u of (u . t) / lambda_max(Q_u, Q_p), a lower bound on the power of every stroke with"
        " this twist (any K). `K = 1`: the same problem with one harmonic (four arms: the correlation reaching a"
        " target is unique; a one-harmonic stroke has a rank-2 correlation, so targets whose correlation has rank 4"
        " are refused; otherwise the least power is in closed form). The last column integrates the motion of the"
        " optimal stroke on SE(3) (RPY) at eps and eps/4 and compares the mean twist / eps^2 with the target: the"
        " difference falls like a power of eps (its observed order in brackets: 1, or 2 where symmetry removes the"
        " first-order correction).",
        "",
        "## Fastest translation along x: leading order and the RPY model (K = 2, |lt| <= 1, |dlt/dtau| <= 4/pi)",
        "",
        markdown_table(
            ["eps", "leading order Ux/eps^2", "its stroke on RPY", "RPY optimum (SE(3))", "RPY / leading", "status"],
            fast_rows,
        ),
        "",
        "The RPY optimum is found by the sequential LP on the SE(3)-integrated mean twist with central-difference"
        " gradients, from the leading-order optimum. The leading-order translation of this hub swimmer is O(delta)"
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
                _figures(stage, data, tree, result.stroke, name)
    return summary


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

    from optstroke.io.figures import caption_block, pyplot
    from optstroke.io.tree_figures import swimmer_figure, tree_caption, tree_swimmer_text

    matplotlib.use("Agg")
    t0 = time.perf_counter()
    base = load_problem(problems / "v-shape.toml")
    rows, table = [], []
    for angle in V_ANGLES:
        swim = _v_swimmer(angle)
        vel, vres = solve_problem(_variant(base, {}, swim), workers=1)
        eff, eres = solve_problem(_variant(base, {"objective": "efficiency"}, swim), workers=1)  # direction kept
        rpy, _ = solve_problem(_variant(base, {"model": "rpy"}, swim), workers=1)
        t = np.asarray(vel["asymptotic"]["twist_coefficient"])
        tree = _tree(_variant(base, {}, swim))
        assert tree.eps is not None
        on_rpy = tree_exact(tree, eres.stroke, "rpy")
        e_rpy = tree.rho * (on_rpy.mean_twist[1]) ** 2 / on_rpy.power / tree.eps**2
        radius = abs(t[1] / t[5]) if abs(t[5]) > 1e-12 * abs(t[1]) else float("inf")
        rows.append(
            {
                "angle": angle,
                "velocity": vel["value"],
                "velocity_rpy": rpy["value"],
                "efficiency": eff["value"],
                "efficiency_rpy_of_leading_optimum": float(e_rpy),
                "rotation": float(t[5]),
                "circle_radius": radius,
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
                "straight" if radius == float("inf") else f"{radius:.3g}",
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
    verdict = (
        f"The fastest V (leading order) opens at {best_v['angle']:g} degrees,"
        f" {best_v['velocity'] / line['velocity']:.4f} x the line's speed; a V is faster than the line at"
        f" {faster_text} and more efficient at {better_text} (best"
        f" {best_e['angle']:g} degrees, {best_e['efficiency'] / line['efficiency']:.4f} x). But every V below 180"
        " degrees (but 60, the equilateral triangle) also rotates about z, so it swims on a circle (radius in the"
        " table). This holds for arms of fixed length 1 and |lt| <= 1 at the same eps and delta."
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
                "circle radius (L)",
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
                "values: the optimum at each angle (twist-coefficient units; 180 degrees is the line)",
            ],
        )
        fig.savefig(stage / "v-shape.png", dpi=110)
        plt.close(fig)
        vel, vres, tree = example
        swimmer_figure(tree, stage / "swimmer.png", tree_caption(vel))
        from optstroke.io.tree_figures import path_figure

        path_figure(tree, vres.stroke, "rpy", stage / "path-120.png", tree_caption(vel))
    return summary


def planar_steering_report(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Fastest rotation of a planar star, and least power for circles of given radius (rotation/translation)."""
    from optstroke.io.tree_figures import swimmer_figure, tree_caption

    t0 = time.perf_counter()
    base = load_problem(problems / "planar-steering.toml")
    tree = _tree(base)
    rot, rres = solve_problem(base, workers=1)
    reach = reachable_twists(tree_stroke_forms(tree))
    speed = 1e-3  # prescribed translation speed along x (twist-coefficient units); the rotation rate is speed / R
    rows, table, solved = [], [], []
    for radius in CIRCLE_RADII:
        w = 0.0 if radius == float("inf") else speed / radius
        target = [speed, 0.0, 0.0, 0.0, 0.0, w]
        data, result = solve_problem(
            _variant(base, {"objective": "power", "target_twist": target, "rate": None, "axis": None}), workers=1
        )
        check = finite_amplitude_check(tree, result.stroke, "rpy", np.asarray(target)) if data["stroke"] else []
        reached = np.asarray(data["asymptotic"]["twist_coefficient"]) if data["stroke"] else np.zeros(6)
        circle = abs(reached[0] / reached[5]) if abs(reached[5]) > 1e-9 * abs(reached[0]) else float("inf")
        rows.append(
            {
                "radius": radius,
                "target_twist": target,
                "status": data["status"],
                "power": data["value"],
                "eigen_power_bound": data.get("eigen_power_bound"),
                "circle_radius_reached": circle,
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
                "straight" if circle == float("inf") else f"{circle:.6g}",
                " / ".join(f"{c['relative_difference']:.2e}" for c in check) + _order(check),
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
                "circle radius reached",
                "finite amplitude: rel. difference at eps / eps/4 (order)",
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
        _figures(stage, rot, tree, rres.stroke, "rotation")
        from optstroke.io.tree_figures import path_figure

        for radius, data, result in solved:
            if data["stroke"] is not None:
                tag = "straight" if radius == float("inf") else f"R{radius:g}"
                path_figure(tree, result.stroke, "rpy", stage / f"path-{tag}.png", tree_caption(data))
    return summary
