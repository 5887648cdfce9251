"""How good is the leading order? Exact/asymptotic ratios on an (eps, delta) grid, observed orders,
and the finite-amplitude optimum against the leading-order stroke.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.io.describe import model_label
from optstroke.io.output import markdown_table, staged_output_dir, write_summary
from optstroke.io.plots.figures import caption_block, pyplot
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.dispatch import optimise
from optstroke.physics.hydro import registry
from optstroke.physics.hydro.friction import MODEL as FRICTION_MODEL
from optstroke.physics.line.exact import mean_velocity_and_power
from optstroke.physics.line.leading_order import leading_order
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke
from optstroke.reproductions.claims import method_text
from optstroke.version import __version__

#: The paper's friction form, whose range of validity the finite-amplitude study reports.
FRICTION = FRICTION_MODEL.name

GRID = np.geomspace(1e-3, 0.3, 9)


def reference_strokes() -> list[tuple[str, Swimmer, FourierStroke]]:
    """The paper's phase-only optima for N = 3, 4, 5 and the 2/pi stroke at K = 15, recomputed."""
    out = []
    for n in (3, 4, 5):
        sw = Swimmer.equal(n)
        for objective in ("velocity", "efficiency"):
            r = optimise(
                sw, OptimiseSettings(objective=objective, phase_only=True, amplitude=(1.0,) * (n - 1), starts=8)
            )
            out.append((f"N{n}-{objective}", sw, r.stroke))
    sw = Swimmer.equal(3)
    r = optimise(
        sw,
        OptimiseSettings(objective="velocity", harmonics=15, amplitude=(1.0, 1.0), rate=(4 / math.pi,) * 2, starts=1),
    )
    out.append(("two-over-pi-K15", sw, r.stroke))
    return out


def ratio_grid(swimmer: Swimmer, stroke: FourierStroke, model: str) -> dict[str, np.ndarray]:
    """``V/V0``, ``P/P0``, ``E/E0`` on ``GRID x GRID`` (eps along rows), vectorised over the grid."""
    eps, delta = np.meshgrid(GRID, GRID, indexing="ij")
    v, p = mean_velocity_and_power(swimmer, stroke, eps.ravel(), delta.ravel(), model)
    lo = leading_order(swimmer, stroke)
    v0 = eps.ravel() ** 2 * delta.ravel() * lo.velocity_coefficient
    p0 = eps.ravel() ** 2 * lo.power_coefficient
    e = swimmer.rho * v**2 / p
    e0 = eps.ravel() ** 2 * delta.ravel() ** 2 * lo.efficiency_coefficient
    shape = eps.shape
    return {
        "velocity": (v / v0).reshape(shape),
        "power": (p / p0).reshape(shape),
        "efficiency": (e / e0).reshape(shape),
    }


def observed_order(h: np.ndarray, ratio: np.ndarray, use: int = 4) -> float:
    """Slope of ``log |ratio - 1|`` against ``log h`` over the ``use`` smallest h (least squares)."""
    err = np.abs(ratio[:use] - 1.0)
    return float(np.polyfit(np.log(h[:use]), np.log(err), 1)[0])


def asymptotics_validation(out: Path, force: bool) -> dict[str, Any]:
    """Write ``results/asymptotics-validation``: ratios, observed orders and figures."""
    t0 = time.perf_counter()
    strokes = reference_strokes()
    rows: list[dict[str, Any]] = []
    grids: dict[tuple[str, str], dict[str, np.ndarray]] = {}
    for name, sw, stroke in strokes:
        for model in registry.names():
            g = ratio_grid(sw, stroke, model)
            grids[(name, model)] = g
            diag = {q: np.diag(g[q]) for q in g}
            # eps alone (delta = 1e-3, the grid's smallest) and delta alone (eps = 1e-3)
            rows.append(
                {
                    "stroke": name,
                    "model": model,
                    "order_diagonal_velocity": observed_order(GRID, diag["velocity"]),
                    "order_diagonal_efficiency": observed_order(GRID, diag["efficiency"]),
                    "velocity_ratio_at_0.1": float(np.interp(0.1, GRID, diag["velocity"])),
                    "velocity_ratio_at_0.3": float(diag["velocity"][-1]),
                    "efficiency_ratio_at_0.3": float(diag["efficiency"][-1]),
                    "velocity_ratio_eps_0.3_delta_1e-3": float(g["velocity"][-1, 0]),
                    "velocity_ratio_eps_1e-3_delta_0.3": float(g["velocity"][0, -1]),
                }
            )
    summary = {
        "version": __version__,
        "grid": GRID.tolist(),
        "rows": rows,
        "seconds": time.perf_counter() - t0,
        "ratios": {f"{k[0]}/{k[1]}": {q: v.tolist() for q, v in g.items()} for k, g in grids.items()},
    }
    table: list[list[str]] = [
        [
            r["stroke"],
            r["model"],
            f"{r['order_diagonal_velocity']:.2f}",
            f"{r['order_diagonal_efficiency']:.2f}",
            f"{r['velocity_ratio_at_0.1']:.4f}",
            f"{r['velocity_ratio_at_0.3']:.4f}",
            f"{r['velocity_ratio_eps_0.3_delta_1e-3']:.4f}",
            f"{r['velocity_ratio_eps_1e-3_delta_0.3']:.4f}",
            f"{r['efficiency_ratio_at_0.3']:.4f}",
        ]
        for r in rows
    ]
    header = [
        "stroke",
        "model",
        "order (V, eps = delta)",
        "order (E, eps = delta)",
        "V/V0 at 0.1",
        "V/V0 at 0.3",
        "V/V0 eps 0.3, delta 1e-3",
        "V/V0 eps 1e-3, delta 0.3",
        "E/E0 at 0.3",
    ]
    md = [
        "# How good is the leading order?",
        "",
        "Exact mean velocity, power and efficiency of three finite-amplitude models against the leading",
        "order (`V0 = eps^2 delta v`, `P0 = eps^2 p`, `E0 = eps^2 delta^2 e`) for the paper's phase-only",
        "optima (N = 3, 4, 5) and the 2/pi stroke (K = 15), on a 9 x 9 grid of eps and delta from 1e-3",
        "to 0.3. The observed order is the least-squares slope of `log |ratio - 1|` against `log h` on",
        "`eps = delta = h` over the four smallest h: 1 means the relative error is O(eps) + O(delta).",
        "",
        markdown_table(header, table),
        "",
        "Reading: all three models agree with the leading order at first order. The friction form of the",
        "paper (eq. exact-1-dless) carries a large O(delta) correction, while the Oseen and RPY mobility forms",
        "stay much closer to the leading order; RPY differs from Oseen only at O(delta^2) (tests/test_exact.py).",
        "",
        f"Regenerated by `optimise-stroke reproduce asymptotics-validation` (optstroke {__version__}).",
        "",
        "![orders](orders.png)",
        "",
        "![ratio maps](ratio-maps.png)",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        plt = pyplot()
        fig, axs = plt.subplots(1, len(registry.names()), figsize=(14, 4.2), sharey=True)
        for ax, model in zip(axs, registry.names(), strict=True):
            for name, _, _ in strokes:
                ax.loglog(GRID, np.abs(np.diag(grids[(name, model)]["velocity"]) - 1), "o-", ms=3, label=name)
            ax.loglog(GRID, GRID, "k--", lw=0.8, label="slope 1")
            ax.set_title(f"{model_label(model)}: |V/V0 - 1| on eps = delta = h", fontsize=10)
            ax.set_xlabel("h = eps = delta")
            ax.grid(alpha=0.3, which="both")
        axs[0].set_ylabel("|V / V0 - 1| (relative error of the leading order)")
        axs[-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        caption_block(
            fig,
            [
                "Equal spheres and arms: the paper's phase-only optima (N = 3, 4, 5, velocity and efficiency,"
                " |lt| <= 1) and the 2/pi stroke (N = 3, K = 15, |lt| <= 1, |dlt/dtau| <= 4/pi), found at leading"
                " order and evaluated on each finite-amplitude model.",
                "Value: the mean velocity V of the model against the leading order V0 = eps^2 delta v; slope 1"
                " means an O(eps) + O(delta) error.",
            ],
        )
        fig.savefig(stage / "orders.png", dpi=110)
        plt.close(fig)
        fig, axs = plt.subplots(1, len(registry.names()), figsize=(14, 4.2))
        for ax, model in zip(axs, registry.names(), strict=True):
            vr = grids[("N4-velocity", model)]["velocity"]
            mesh = ax.pcolormesh(GRID, GRID, vr.T, shading="auto", cmap="coolwarm", vmin=0.5, vmax=1.5)
            cs = ax.contour(GRID, GRID, vr.T, [0.9, 0.95, 1.05, 1.1, 1.25], colors="k", linewidths=0.7)
            ax.clabel(cs, fontsize=7)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("eps")
            ax.set_ylabel("delta")
            ax.set_title(f"{model_label(model)}: V / V0", fontsize=10)
            fig.colorbar(mesh, ax=ax, label="V / V0")
        caption_block(
            fig,
            [
                "N = 4 equal spheres, equal arms; the leading-order velocity optimum over harmonic strokes of unit"
                " amplitude (phases free), evaluated on each finite-amplitude model at eps, delta in [1e-3, 0.3].",
                "Value: the model's mean velocity V over the leading order V0 = eps^2 delta v (1 = agreement);"
                " black lines: contours of V / V0.",
            ],
        )
        fig.savefig(stage / "ratio-maps.png", dpi=110)
        plt.close(fig)
    return summary


def finite_amplitude_comparison(out: Path, force: bool) -> dict[str, Any]:
    """Optimise on the models at eps = delta = 0.1, 0.2, 0.3 and compare with the leading-order stroke."""
    from optstroke.optimise.finite.line import optimise_exact

    t0 = time.perf_counter()
    rows = []
    base = {
        "velocity": OptimiseSettings(
            objective="velocity", harmonics=3, amplitude=(1.0,) * 3, rate=(4 / math.pi,) * 3, starts=2, samples=64
        ),
        "efficiency": OptimiseSettings(objective="efficiency", harmonics=3, amplitude=(1.0,) * 3, starts=2, samples=64),
    }
    from optstroke.errors import ProblemError
    from optstroke.physics.line.exact import smallest_eigenvalues

    VALIDITY_THRESHOLD = registry.validity_thresholds()

    for model in registry.names():
        for objective, settings in base.items():
            for h in (0.1, 0.2, 0.3):
                sw = Swimmer.equal(4, h, h)
                row: dict[str, Any] = {"model": model, "objective": objective, "eps_delta": h}
                try:
                    r = optimise_exact(sw, replace(settings, model=model))
                except ProblemError as exc:  # the model is outside its range of validity even at rest
                    rows.append({**row, "status": "refused", "reason": exc.message})
                    continue
                c = r.extra["leading_order"]
                rows.append(
                    {
                        **row,
                        "status": str(r.status),
                        "leading_order_coefficient": c["value"],
                        "leading_stroke_on_model": c["value_on_model"],
                        "leading_stroke_valid": c["valid_on_model"],
                        "leading_stroke_smallest_eigenvalue": c["smallest_eigenvalue_on_model"],
                        "model_optimum": r.value,
                        "optimum_smallest_eigenvalue": r.extra["model_validity"]["smallest_eigenvalue"],
                        "given_away": 1 - c["value_on_model"] / r.value,
                        "stroke_moved": c["stroke_distance"],
                        "solver_seconds": r.seconds,
                        "method": r.method,
                    }
                )
    summary = {
        "version": __version__,
        "swimmer": "4 equal spheres, K = 3",
        "eigenvalue_threshold": VALIDITY_THRESHOLD,
        "rows": rows,
        "seconds": time.perf_counter() - t0,
    }
    table = []
    for w in rows:
        head = [w["model"], w["objective"], f"{w['eps_delta']}"]
        if w["status"] == "refused":
            table.append([*head, "-", "-", "-", "-", "-", "-", "refused: not valid at rest"])
            continue
        lead = f"{w['leading_stroke_on_model']:.5f}" + ("" if w["leading_stroke_valid"] else " (invalid)")
        table.append(
            [
                *head,
                f"{w['leading_order_coefficient']:.5f}",
                lead,
                f"{w['model_optimum']:.5f}",
                f"{w['leading_stroke_smallest_eigenvalue']:.3f} / {w['optimum_smallest_eigenvalue']:.3f}",
                f"{100 * w['given_away']:.2f} %" if w["leading_stroke_valid"] else "-",
                f"{100 * w['stroke_moved']:.1f} %",
                w["status"],
            ]
        )
    header = [
        "model",
        "objective",
        "eps = delta",
        "leading-order optimum (v or e)",
        "leading stroke on model",
        "model optimum",
        "smallest eigenvalue (leading / optimum)",
        "given away by leading stroke",
        "stroke moved (RMS)",
        "status",
    ]
    thresholds = ", ".join(f"{m} {t:g}" for m, t in VALIDITY_THRESHOLD.items())
    rest = FourierStroke(np.zeros((3, 1)), np.zeros((3, 1)))
    at_rest = float(smallest_eigenvalues(Swimmer.equal(4, 0.3, 0.3), rest, FRICTION, np.zeros(1))[0])
    md = [
        "# Optimising beyond leading order",
        "",
        "Four equal spheres, K = 3, `|lt| <= 1` (and `|d lt/d tau| <= 4/pi` for the velocity). For each",
        "model and eps = delta, the optimum on the model (on the 64-point quadrature, started from the",
        "leading-order optimum; solver: " + method_text({w["method"] for w in rows if "method" in w}) + ")",
        "against the leading-order optimum evaluated on the same model. Values",
        "are the model's coefficients `V / (eps^2 delta)` and `E / (eps^2 delta^2)`. 'Stroke moved' is the",
        "RMS change of `lt(tau)` relative to the leading-order stroke, minimised over time shifts.",
        "",
        "Every optimum stays inside its model's range of validity: the smallest eigenvalue of the model's",
        "normalised matrix (resistance for friction, mobility for Oseen and RPY) over the period must stay",
        f"above {thresholds} (docs/models.md, 'Where a model is valid'). A leading-order stroke that leaves the region",
        "is marked (invalid); its value on the model means nothing, so nothing is 'given away' by it.",
        "",
        markdown_table(header, table),
        "",
        *_reading(rows),
        "",
        "What changed (optstroke 0.1.0 reported, without this check, an efficiency of 16.04 on the friction form",
        "at eps = delta = 0.3, 25 times the leading order, with the stroke moved by 21 %): that optimum sat where",
        "the friction form's resistance matrix is far from its free value (smallest eigenvalue 0.114 over the",
        "stroke's period, measured by re-running that version; it reaches 0.056 with all three arms at 0.7). For four",
        "spheres at delta = 0.3 the friction form is outside its range already at rest"
        f" ({at_rest:.3f} < {VALIDITY_THRESHOLD[FRICTION]:g}), so those",
        "rows are now refused; at 0.2 the leading-order strokes leave the region and the optimum is held on it.",
        "",
        f"Regenerated by `optimise-stroke reproduce finite-amplitude` (optstroke {__version__}),"
        f" {summary['seconds']:.0f} s.",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
    return summary


def _reading(rows: list[dict[str, Any]]) -> list[str]:
    """A short reading of the comparison table, with its numbers."""
    out = ["Reading:"]
    for model in sorted({r["model"] for r in rows}):
        sub = [r for r in rows if r["model"] == model and r["status"] != "refused"]
        refused = [r for r in rows if r["model"] == model and r["status"] == "refused"]
        valid = [r for r in sub if r["leading_stroke_valid"]]
        text = f"- {model}:"
        if valid:
            worst = max(valid, key=lambda r: r["given_away"])
            text += (
                f" where the leading-order stroke is valid, it gives away at most {100 * worst['given_away']:.2f} %"
                f" ({worst['objective']}, eps = delta = {worst['eps_delta']});"
            )
        held = [r for r in sub if not r["leading_stroke_valid"]]
        if held:
            text += f" the leading-order stroke leaves the valid region in {len(held)} case(s), held on it there;"
        if sub:
            text += f" the best stroke moves by at most {100 * max(r['stroke_moved'] for r in sub):.1f} %."
        if refused:
            levels = sorted({r["eps_delta"] for r in refused})
            text += f" Refused (not valid at rest): eps = delta = {', '.join(map(str, levels))}."
        out.append(text)
    return out
