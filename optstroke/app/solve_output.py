"""What ``solve`` writes and prints: its figures (drawn in memory), the result folder and the summary."""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.app.parallel.forked import Forked
from optstroke.app.supremum import certificate_line, supremum_line
from optstroke.io.output import staged_output_dir, to_json, write_text_atomic
from optstroke.io.problem import Problem
from optstroke.io.stroke_table import stroke_csv
from optstroke.optimise.core import objectives
from optstroke.optimise.core.objectives import Shape
from optstroke.optimise.core.result import OptimisationResult
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import sample_times
from optstroke.physics.tree.geometry import TreeSwimmer


def contact_is_active(result: OptimisationResult, points: int = 2400) -> bool:
    """True when some arm comes within 1e-3 of its no-contact floor on ``points`` times."""
    lowest = result.limits.lowest
    if lowest is None:
        return False
    lt, _ = result.stroke.evaluate(sample_times(points))
    return bool(np.min(lt - np.asarray(lowest)[:, None]) <= 1e-3)


@dataclass
class DrawnFigures:
    """PNG files of a solve drawn in memory (name to bytes), the caption they carry and the positions' model."""

    caption: list[str]
    files: dict[str, bytes]
    positions_model: str = "leading"


def prepare_figures() -> None:
    """Import what the figures need (matplotlib on Agg), e.g. in a child forked before the solve."""
    from optstroke.io.plots.figures import pyplot

    pyplot()


def draw_figures(problem: Problem, data: dict[str, Any], result: OptimisationResult) -> DrawnFigures:
    """arms.png, loop.png, positions.png (and design.png for a co-design), drawn in memory.

    Sets ``data["positions_model"]``, the model the positions are drawn on.
    """
    from optstroke.io.describe import solve_caption
    from optstroke.io.plots.figures import arms_figure, design_figure, display_model

    swimmer = result.extra.get("design_swimmer", problem.swimmer)
    caption = solve_caption(data, contact_is_active(result))
    data["positions_model"] = display_model(data["model"], swimmer.has_scales)
    # the loop and the positions are drawn in forked children beside the arms (in turn without a safe fork)
    children = [
        Forked(loop_png, result.stroke, caption),
        Forked(positions_png, swimmer, result.stroke, data["model"], caption),
    ]
    try:
        files = {"arms.png": io.BytesIO()}
        arms_figure(result.stroke, files["arms.png"], caption, result.limits.amplitude, result.limits.rate)
        for name, child in zip(("loop.png", "positions.png"), children, strict=True):
            files[name] = io.BytesIO(child.result())
    finally:
        for child in children:
            child.cancel()
    if "design" in data:
        d = data["design"]
        homogeneous = Swimmer.equal(swimmer.n_spheres, swimmer.eps, swimmer.delta)
        files["design.png"] = io.BytesIO()
        design_figure(
            [
                (f"co-designed: {data['objective']} {d['value']:.4g}", swimmer),
                (f"homogeneous: {data['objective']} {d['homogeneous']['value']:.4g}", homogeneous),
            ],
            files["design.png"],
            design_title(data),
            "active: " + (", ".join(d["active_bounds"]) or "none"),
        )
    return DrawnFigures(caption, {name: buf.getvalue() for name, buf in files.items()}, data["positions_model"])


def loop_png(stroke: Any, caption: list[str]) -> bytes:
    """loop.png of :func:`draw_figures`, as PNG bytes."""
    from optstroke.io.plots.figures import loop_figure

    buf = io.BytesIO()
    loop_figure([("optimum", stroke)], buf, caption)
    return buf.getvalue()


def positions_png(swimmer: Swimmer, stroke: Any, model: str, caption: list[str]) -> bytes:
    """positions.png of :func:`draw_figures`, as PNG bytes."""
    from optstroke.io.plots.figures import positions_figure

    buf = io.BytesIO()
    positions_figure(swimmer, stroke, buf, model=model, caption=caption)
    return buf.getvalue()


def write_solution(
    problem: Problem,
    data: dict[str, Any],
    result: OptimisationResult,
    out: Path,
    force: bool,
    figures: bool = True,
    drawn: DrawnFigures | None = None,
) -> None:
    """Write result.json, stroke.csv and (unless ``figures`` is false) the figures into ``out``, atomically.

    ``drawn``: figures drawn already (:func:`draw_figures`, e.g. beside the cross-check); drawn again
    if their caption no longer matches ``data`` (a status changed since).
    """
    from optstroke.io.describe import solve_caption

    if problem.is_tree:
        from optstroke.app.tree_solve import write_tree_solution

        assert isinstance(problem.geometry, TreeSwimmer)
        return write_tree_solution(data, result, problem.geometry, out, force, figures)
    with staged_output_dir(out, force) as stage:
        if data["stroke"] is None:  # no feasible stroke: result.json alone says so
            write_text_atomic(stage / "result.json", to_json(data))
            return
        write_text_atomic(stage / "stroke.csv", stroke_csv(result.stroke))
        if figures:
            if drawn is None or drawn.caption != solve_caption(data, contact_is_active(result)):
                drawn = draw_figures(problem, data, result)
            data["positions_model"] = drawn.positions_model  # drawn perhaps in another process
            for name, png in drawn.files.items():
                (stage / name).write_bytes(png)
        write_text_atomic(stage / "result.json", to_json(data))


def design_title(data: dict[str, Any]) -> str:
    """Figure title of a co-design result: N, model, objective, K, the gain and its meaning; the limits below."""
    from optstroke.io.describe import limits_text, model_text

    d = data["design"]
    n = len(d["radii"])
    settings = data["settings"]
    return (
        f"N = {n}, {model_text(data['model'], data.get('swimmer'))}, {data['objective']},"
        f" K = {settings['harmonics']}: gain x{d['gain']:.3f} over the homogeneous swimmer (size: {d['size']})\n"
        f"limits {limits_text(data['limits'], data.get('constraint_check'))}"
    )


def collocation_lines(data: dict[str, Any]) -> list[str]:
    """Words for the collocation value beside the reported (fine-grid) value."""
    if "collocation_value" not in data:
        return []
    check = data["constraint_check"]
    cv, value = float(data["collocation_value"]), float(data["value"])
    k = data["settings"]["harmonics"]
    slp = str(data.get("solver", {}).get("method", "")).startswith("slp")
    semi_infinite = slp and objectives.named(data["settings"]["objective"]).shape is Shape.QUADRATIC  # peak rows
    where = f"at {check['collocation_points']} points only" if check.get("collocation_points") else "at its points only"
    if semi_infinite:
        where = "on the step LP's grid and at the peaks it found (to 1e-6)"
    first = (
        f"  collocation optimum {cv:.10g}: the optimum with the limits imposed {where}, an upper bound"
        f" for K = {k} (if the solver found the global optimum)"
    )
    if abs(cv - value) <= 1e-12 * max(abs(cv), 1e-300):
        return [first + f"; its stroke already holds every limit on the {check['points']}-point fine grid"]
    change = 100 * (cv - value) / max(abs(cv), 1e-300)
    how = "refined (fine-grid rows added to the LP) and scaled" if slp else "scaled down"
    if semi_infinite:
        how = "refined (a row at the peak of every lobe that breaks a limit) and scaled"
    return [
        first + ";",
        f"    between those points its stroke overshoots the limits, so the stroke reported is {how} until they"
        f" hold on the {check['points']}-point fine grid: {value:.10g} ({abs(change):.3g} % "
        + ("less)" if change > 0 else "more)"),
    ]


def format_solution(data: dict[str, Any], out: Path) -> str:
    """Human-readable summary of a solve."""
    if "twist_coefficient" in data.get("asymptotic", {}) or "objective_label" in data:
        from optstroke.app.tree_solve import format_tree_solution

        return format_tree_solution(data, out)
    if data["stroke"] is None:
        return "\n".join(
            [
                f"{data['objective']}: no stroke satisfies every limit; status {data['status']}",
                *([f"  {data['hint']}"] if "hint" in data else []),
                f"  written to {out} (result.json only, with stroke = null)",
            ]
        )
    a = data["asymptotic"]
    lines = [
        f"{data['objective']} optimum  {data['value']:.10g}   status {data['status']}",
        f"  v = {a['velocity_coefficient']:.8g}   p = {a['power_coefficient']:.8g}"
        f"   e = {a['efficiency_coefficient']:.8g}",
    ]
    if "phase_differences" in data:
        lines.append("  phase differences " + ", ".join(f"{x:.6f}" for x in data["phase_differences"]))
    if data.get("model", "leading") != "leading":
        c = data["leading_order_comparison"]
        lines.append(
            f"  on the {data['model']} model ({data['value_meaning']}): the leading-order optimum gives"
            f" {c['value_on_model']:.8g}; this stroke gains {100 * c['gain_on_model']:.3f} % and differs from it by"
            f" {100 * c['stroke_distance']:.2f} % (RMS, modulo time shift)"
        )
    if "model_validity" in data:
        c = data.get("leading_order_comparison", {})
        mv = data["model_validity"]
        lines.append(
            f"  model validity: smallest eigenvalue {mv['smallest_eigenvalue']:.4f} (threshold"
            f" {mv['eigenvalue_threshold']:g}) on {mv['samples']} samples"
            + ("" if c.get("valid_on_model", True) else "; the leading-order optimum leaves the valid region")
        )
    if "design" in data:
        d = data["design"]
        lines.append("  radii " + ", ".join(f"{x:.5f}" for x in d["radii"]) + f"  (size {d['size']})")
        lines.append("  arms  " + ", ".join(f"{x:.5f}" for x in d["arms"]) + f"  (total length {d['total_length']})")
        lines.append(
            f"  gain x{d['gain']:.5f} over the homogeneous swimmer ({d['homogeneous']['value']:.8g});"
            f" active: {', '.join(d['active_bounds']) or 'none'}"
        )
    check = data["constraint_check"]
    lines.append(f"  fine-grid check on {check['points']} points: largest violation {check['largest_violation']:.3g}")
    lines += collocation_lines(data)
    if "square_loop" in data:
        sq = data["square_loop"]
        lines.append(
            f"  correlation <lt_1 dlt_2/dtau> = {sq['correlation']:.6f} = {sq['ratio']:.4f} x 2 A^2/pi, the value"
            " of the square loop run once at uniform speed (the 2/pi optimum, approached as K grows)"
        )
    if "supremum" in data:
        lines.append(supremum_line(data["supremum"]))
    solver = data["solver"]
    if solver.get("method") == "eigen":
        lines.append(f"  solver: {solver['name']}, {solver['seconds']:.3g} s")
    else:
        lines.append(
            f"  solver {solver['method']}, {solver['seconds']:.3f} s, {solver['iterations']} iterations,"
            f" {len(solver['starts'])} starts"
        )
    check_method = solver.get("method_check")
    if check_method and check_method.get("skipped"):
        lines.append(
            f"  method {solver['method']}; ipopt cross-check skipped ({check_method['skipped']}); KKT residual of"
            f" the LP's duals {check_method['kkt_residual']:.2g}: a KKT point = {check_method['kkt_point']}"
        )
    elif check_method and "interior_point_value" in check_method:
        lines.append(
            f"  method {solver['method']}; ipopt cross-check (the collocation grid, then scaled into the limits)"
            f" {check_method['value']:.10g} against {check_method['interior_point_value']:.10g}:"
            f" finds nothing better = {check_method['agrees']}"
        )
    elif check_method:
        lines.append(
            f"  method {solver['method']}; ipopt cross-check (the LP's rows, then scaled into the limits)"
            f" {check_method['value']:.10g} against {check_method['sequential_lp_value']:.10g}:"
            f" finds nothing better = {check_method['agrees']}"
        )
    cc = data.get("cross_checks", {})
    if "block_ascent" in cc:
        b = cc["block_ascent"]
        verdict = "finds no better stroke" if b["agrees"] else "finds a better stroke: the solver stopped short"
        lines.append(
            f"  block ascent (cvxpy) on the collocation grid from {b['start_value']:.10g} reaches {b['value']:.10g};"
            f" scaled into the limits at every time {b['value_within_limits']:.10g} against the reported value"
            f" (gain {b['gain_over_reported']:.1e}, at most 1e-6 allowed): it {verdict}"
        )
    if "block_efficiency_ascent" in cc:
        b = cc["block_efficiency_ascent"]
        lines.append(
            f"  block efficiency ascent (cvxpy) {b['value']:.10g} from {b['start_value']:.10g}: agrees = {b['agrees']}"
        )
    if "block_descent" in cc:
        b = cc["block_descent"]
        lines.append(f"  block descent (cvxpy) {b['value']:.10g} from {b['start_value']:.10g}: agrees = {b['agrees']}")
    if cc:
        lines.append(f"  v/p = {cc['velocity_per_power']:.6g} <= bound {cc['velocity_per_power_bound']:.6g}")
    for verdict in data.get("cross_check_disagreements", []):
        lines.append(f"  cross-check disagrees (status {data['status']}): {verdict}")
    cert = data.get("certificate")
    if cert is not None and cert.get("attempted"):
        reached = "reached" if cert["target_reached"] else f"NOT reached (stopped by {cert['stopped_by']})"
        closed = {"supremum": "the all-K supremum", "eigen": "the eigen bound of the power budget"}
        by = closed.get(cert.get("closed_by", ""), "the branch-and-bound")
        lines.append(
            f"  certified upper bound {cert['upper_bound']:.10g} (from {by}): gap {100 * cert['gap']:.3g} % (target"
            f" {100 * cert['target_gap']:.3g} % {reached}), {cert['nodes']} node LPs, {cert['seconds']:.1f} s of"
            f" {cert.get('budget_seconds', 0):g} s"
        )
        compared = certificate_line(cert)
        if compared:
            lines.append(compared)
    elif cert is not None:
        lines.append(f"  certificate not attempted: {cert['reason']}")
    lines.append(f"  written to {out}")
    return "\n".join(lines)


__all__ = [
    "DrawnFigures",
    "collocation_lines",
    "contact_is_active",
    "design_title",
    "draw_figures",
    "format_solution",
    "prepare_figures",
    "write_solution",
]
