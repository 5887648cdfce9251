"""Reproductions regenerated into ``results/``: the 2/pi optimum, the paper's examples, and
the gain of non-harmonic strokes in efficiency; plus notes on where the paper differs.

Every number is recomputed by the engine from the shipped problems; the paper's printed
values (:mod:`optstroke.studies.paper`) appear only beside them.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.io.output import markdown_table, staged_output_dir, write_summary
from optstroke.io.problem import load_problem
from optstroke.optimise.settings import AGREE_TOLERANCE
from optstroke.physics.leading_order import correlation_matrix, velocity_coefficient
from optstroke.physics.stroke import FourierStroke, harmonic_stroke, phases_from_differences
from optstroke.physics.swimmer import Swimmer
from optstroke.studies.certificates import certificates
from optstroke.studies.claims import method_text, rung_rows
from optstroke.studies.design_reports import co_design_report, frontier_n4_report, gain_vs_n_report
from optstroke.studies.paper import PRINTED_MAXIMA, explain_difference
from optstroke.studies.solve import solve_problem
from optstroke.studies.three_sphere_study import three_sphere_limits
from optstroke.studies.tree_reports import planar_steering_report, tetrahedral_report, v_shape_report
from optstroke.version import __version__

TWO_OVER_PI = 2 / math.pi


def _run(problems: Path, name: str, cross_check: bool = True) -> tuple[dict[str, Any], Any]:
    problem = load_problem(problems / name)
    data, result = solve_problem(problem, cross_check=cross_check)
    return data, result


def _run_record(name: str, data: dict[str, Any]) -> dict[str, Any]:
    return {
        "problem": name,
        "status": data["status"],
        "value": data["value"],
        "solver_seconds": data["solver"]["seconds"],
        "seconds_total": data["seconds_total"],
        "method": data["solver"]["method"],
    }


def two_over_pi(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """K against the correlation ``<lt_1 d lt_2/d tau> = 18 v / 7`` and its ratio to 2/pi."""
    from optstroke.io.describe import limits_text, model_text, swimmer_text
    from optstroke.io.figures import caption_block, loop_figure, pyplot

    problem = load_problem(problems / "two-over-pi.toml")
    data, result = solve_problem(problem)
    settings = problem.require_optimise()
    amplitude = float(settings.amplitude[0])
    square = TWO_OVER_PI * amplitude**2
    rows, table, strokes = [], [], {}
    for rung in rung_rows(problem.swimmer, settings, result):
        k = rung["harmonics"]
        stroke = FourierStroke(np.asarray(rung["stroke"]["cos"]), np.asarray(rung["stroke"]["sin"]))
        strokes[k] = stroke
        corr = float(correlation_matrix(stroke)[0, 1])  # of the same stroke as the value
        acc = rung["relative_accuracy"]
        rows.append(
            {**rung, "correlation": corr, "ratio_to_two_over_pi": corr / square, "velocity_coefficient": rung["value"]}
        )
        bound = rung["collocation_value"]
        table.append(
            [
                str(k),
                f"{corr:.6f}",
                f"{corr / square:.5f}",
                f"{rung['value']:.6f}",
                "-" if bound is None else f"{bound:.6f}",
                f"{acc:.1e}",
                rung["status"],
            ]
        )
    method = data["solver"]["method"]
    summary = {
        "version": __version__,
        "problem": "problems/two-over-pi.toml",
        "status": data["status"],
        "harmonic_correlation": 0.5 * amplitude**2,
        "two_over_pi": TWO_OVER_PI,
        "rows": rows,
        "solver_seconds": data["solver"]["seconds"],
        "seconds_total": data["seconds_total"],
        "run": data,
    }
    md = [
        "# The 2/pi non-harmonic optimum (paper, Discussion item 4)",
        "",
        "Three equal spheres, `|lt| <= 1`, actuator rate `|d lt/d tau| <= 4/pi`; the fastest stroke",
        f"with K harmonics, continuation in K; solver: {method_text([method])}. Correlation",
        "`<lt_1 d lt_2/d tau> = 18 v / 7`. The best harmonic stroke gives 1/2; the square loop run once at",
        f"uniform speed gives 2/pi = {TWO_OVER_PI:.6f}. Each row is one stroke, scaled to hold the limits at every",
        "time (exact peaks), and every number of the row is that stroke's, exact to rounding. Whether it is",
        "the optimum at K: the collocation bound is the optimum of the collocation problem, which relaxes the",
        "limits between its points, so if the solver found it the K-harmonic optimum lies between v and the",
        "bound; 'bracket' is their relative distance (at least the solver's agreement tolerance).",
        "",
        markdown_table(["K", "correlation", "ratio to 2/pi", "v", "collocation bound", "bracket", "status"], table),
        "",
        f"Harmonic stroke: correlation 0.5, ratio {0.5 / TWO_OVER_PI:.5f}.",
        "",
        f"Regenerated by `optimise-stroke reproduce two-over-pi` (optstroke {__version__}); "
        f"solver time {data['solver']['seconds']:.2f} s, total {data['seconds_total']:.2f} s, status {data['status']}.",
        "",
        "![loops](loops.png)",
        "",
        "![convergence](convergence.png)",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        picks = [k for k in sorted(strokes) if k in (1, 3, 9, 25)] or sorted(strokes)
        task = (
            f"{model_text(data['model'])}: maximise velocity over strokes of K harmonics;"
            f" limits {limits_text(data['limits'], data['constraint_check'])}"
        )
        top = rows[-1]
        loop_figure(
            [(f"K = {k}", strokes[k]) for k in picks],
            stage / "loops.png",
            [
                swimmer_text(data["swimmer"]),
                task,
                f"Optimal loops for K = {', '.join(map(str, picks))} approach the square (dashed), whose correlation"
                f" <lt_1 dlt_2/dtau> is 2/pi; at K = {top['harmonics']} the correlation is"
                f" {top['ratio_to_two_over_pi']:.4f} x 2/pi.",
            ],
            square=True,
        )
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7.5, 4.8))
        ks = [r["harmonics"] for r in rows]
        ax.plot(ks, [r["correlation"] for r in rows], "o-", label="optimum at K")
        ax.axhline(TWO_OVER_PI, color="k", ls="--", label="square loop, 2/pi")
        ax.axhline(0.5, color="gray", ls=":", label="best harmonic, 1/2")
        ax.set_xlabel("harmonics K")
        ax.set_ylabel(r"correlation $\langle \tilde l_1\, d\tilde l_2/d\tau\rangle = 18 v/7$")
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        ax.grid(alpha=0.3)
        caption_block(
            fig,
            [
                swimmer_text(data["swimmer"]),
                task,
                "Value: the correlation of the optimum at each K (leading order, V0 = eps^2 delta v, v = 7/18 x"
                " correlation).",
            ],
        )
        fig.savefig(stage / "convergence.png", dpi=120)
        plt.close(fig)
    return summary


def paper_examples(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Maximum v and e of harmonic strokes with free phases, N = 3, 4, 5, beside the paper's values."""
    rows, runs, table = [], [], []
    for n in (3, 4, 5):
        for objective in ("velocity", "efficiency"):
            name = f"paper-N{n}-{objective}.toml"
            data, _ = _run(problems, name)
            printed, printed_phases = PRINTED_MAXIMA[(n, objective)]
            ours = data["value"]
            phases = data["phase_differences"]
            agrees, note = explain_difference(n, objective, ours, phases, printed, printed_phases)
            rows.append(
                {
                    "N": n,
                    "objective": objective,
                    "value": ours,
                    "phase_differences": phases,
                    "paper_value": printed,
                    "paper_phase_differences": list(printed_phases),
                    "agrees": agrees,
                    "explanation": note,
                    "status": data["status"],
                }
            )
            runs.append(_run_record(f"problems/{name}", data))
            table.append(
                [
                    str(n),
                    objective,
                    f"{ours:.5f}",
                    ", ".join(f"{p:.4f}" for p in phases),
                    f"{printed}",
                    ", ".join(f"{p:.2f}" for p in printed_phases),
                    note,
                ]
            )
    summary = {
        "version": __version__,
        "rows": rows,
        "runs": runs,
        "status": "optimal" if all(r["status"] == "optimal" for r in runs) else "mixed",
    }
    md = [
        "# The paper's examples: harmonic strokes of unit amplitude, phases free",
        "",
        "Equal spheres and arms. Maximum velocity coefficient `v` (`V0 = eps^2 delta v`) and efficiency",
        "coefficient `e` (`E = eps^2 delta^2 e`) over the phase differences `(phi, psi, chi)`; multistart over",
        "the phases (solver: " + method_text({r["method"] for r in runs}) + "), recomputed here, beside the",
        "values printed in the paper (eqs. 3-maxima, 4-maxima, 5-maxima).",
        "",
        markdown_table(
            ["N", "objective", "optstroke", "phase differences", "paper", "paper phases", "comparison"], table
        ),
        "",
        "The closed forms themselves (eqs. 3-vel-phase, V04, 4-eff, V05, 5-eff) agree with the engine to",
        "rounding at every phase (tests/test_theory.py); the differences above are in the paper's printed",
        "maxima only.",
        "",
        f"Regenerated by `optimise-stroke reproduce paper-examples` (optstroke {__version__}).",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
    return summary


def nonharmonic_efficiency(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Efficiency of the best K-harmonic stroke under ``|lt| <= 1`` against the best harmonic stroke."""
    from optstroke.io.figures import caption_block, pyplot

    rows, runs, curves, phase_only = [], [], {}, {}
    for n in (3, 4, 5):
        phase_data, _ = _run(problems, f"paper-N{n}-efficiency.toml")
        problem = load_problem(problems / f"nonharmonic-efficiency-N{n}.toml")
        data, result = solve_problem(problem)
        runs += [
            _run_record(f"problems/paper-N{n}-efficiency.toml", phase_data),
            _run_record(f"problems/nonharmonic-efficiency-N{n}.toml", data),
        ]
        rungs = rung_rows(problem.swimmer, problem.require_optimise(), result)
        k1 = next(r for r in rungs if r["harmonics"] == 1)
        phase_only[n] = {"value": phase_data["value"], "method": phase_data["solver"]["method"]}
        harmonic = max(phase_data["value"], k1["value"])
        # the phase-only stroke holds its unit amplitudes exactly: its accuracy is the solver's agreement
        harmonic_accuracy = k1["relative_accuracy"] if k1["value"] > phase_data["value"] else AGREE_TOLERANCE
        curves[n] = [(r["harmonics"], r["value"] / harmonic) for r in rungs]
        for r in rungs:
            rows.append(
                {
                    "N": n,
                    **r,
                    "efficiency": r["value"],
                    "best_harmonic": harmonic,
                    "gain": r["value"] / harmonic - 1,
                    "best_harmonic_accuracy": harmonic_accuracy,
                    "gain_accuracy": r["value"] / harmonic * (r["relative_accuracy"] + harmonic_accuracy),
                    "method": data["solver"]["method"],
                }
            )
    table = []
    for r in rows:
        acc = r["relative_accuracy"]
        table.append(
            [
                str(r["N"]),
                str(r["harmonics"]),
                f"{r['efficiency']:.6f}",
                f"{r['best_harmonic']:.6f}",
                f"{100 * r['gain']:+.2f} %",
                f"{acc:.1e}",
                r["status"],
            ]
        )
    reading = nonharmonic_reading(rows, phase_only)
    summary = {"version": __version__, "rows": rows, "runs": runs, "phase_only": phase_only, "reading": reading}
    md = [
        "# How much do non-harmonic strokes gain in efficiency?",
        "",
        "Equal spheres and arms, `|lt_alpha| <= 1` only (efficiency is well posed under amplitude bounds:",
        "running a loop k times leaves `e` unchanged). The best harmonic stroke is the better of the",
        "phase-only optimum with unit amplitudes and the general K = 1 optimum. Each K is warm-started from",
        "the lower K; solver: " + method_text({r["method"] for r in runs}) + ". Each row is one stroke, scaled to hold",
        "`|lt| <= 1` at every time (exact peaks); its numbers are exact to rounding. 'Bracket': the relative",
        "distance to the collocation optimum at that K, which bounds the K-harmonic optimum from above if the",
        "solver found it (at least the solver's agreement tolerance); the reading below uses it as its tolerance.",
        "",
        markdown_table(["N", "K", "efficiency e", "best harmonic e", "gain", "bracket", "status"], table),
        "",
        "## Reading (computed from the rows above)",
        "",
        *reading["lines"],
        "",
        f"Regenerated by `optimise-stroke reproduce nonharmonic-efficiency` (optstroke {__version__}).",
        "",
        "![gain](gain.png)",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, summary, md)
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(7.5, 5))
        for n, pts in curves.items():
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", label=f"N = {n}")
        ax.set_xlabel("harmonics K")
        ax.set_ylabel("e at K / e of the best harmonic stroke")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        best = {n: pts[-1][1] for n, pts in curves.items()}
        caption_block(
            fig,
            [
                "N = 3, 4, 5 equal spheres, equal arms",
                "leading order: maximise efficiency over strokes of K harmonics (continuation K = 1, 2, ...);"
                " limits |lt| <= 1 (active)",
                "Value: the efficiency coefficient e (E = eps^2 delta^2 e) of the optimum at K over that of the"
                " best harmonic stroke; at the largest K: " + ", ".join(f"N = {n}: {g:.3f}" for n, g in best.items()),
            ],
        )
        fig.savefig(stage / "gain.png", dpi=120)
        plt.close(fig)
    return summary


def nonharmonic_reading(rows: list[dict[str, Any]], phase_only: dict[int, dict[str, Any]]) -> dict[str, Any]:
    """Statements about the efficiency ladder, each computed from the rows with their accuracies.

    Two values count as equal when they differ by less than the sum of their relative accuracies
    (:func:`optstroke.studies.claims.relative_accuracy`), which is derived from the data, not chosen.
    """
    lines: list[str] = []
    flags: dict[str, Any] = {}
    by_n: dict[int, dict[int, dict[str, Any]]] = {}
    for r in rows:
        by_n.setdefault(r["N"], {})[r["harmonics"]] = r

    def same(a: dict[str, Any], b: dict[str, Any]) -> bool:
        tol = (a["relative_accuracy"] + b["relative_accuracy"]) * max(abs(a["value"]), abs(b["value"]))
        return abs(a["value"] - b["value"]) <= tol

    pairs = [(n, k) for n, ks in by_n.items() for k in ks if k % 2 == 0 and k - 1 in ks]
    even_adds_nothing = all(same(by_n[n][k], by_n[n][k - 1]) for n, k in pairs)
    flags["even_harmonics_add_nothing"] = even_adds_nothing
    if pairs:
        worst = max(abs(by_n[n][k]["value"] / by_n[n][k - 1]["value"] - 1) for n, k in pairs)
        if even_adds_nothing:
            lines.append(
                "- Even harmonics add nothing: the optimum at each even K equals that at K - 1 within their accuracy"
                f" (largest relative difference {worst:.1e}), as for loops with the half-period symmetry"
                " `lt(tau + pi) = -lt(tau)`; the gain comes from odd harmonics that square the loop."
            )
        else:
            lines.append(
                f"- Even harmonics do add something: the optimum at an even K differs from that at K - 1 by up to"
                f" {worst:.1e} (relative), beyond their accuracy."
            )
    ks = sorted(set.intersection(*(set(v) for v in by_n.values()))) if by_n else []
    ns = sorted(by_n)
    grows = {
        k: all(
            by_n[b][k]["gain"] - by_n[a][k]["gain"] > by_n[b][k]["gain_accuracy"] + by_n[a][k]["gain_accuracy"]
            for a, b in itertools.pairwise(ns)
        )
        for k in ks
        if k > 2
    }
    flags["gain_grows_with_N"] = grows
    if grows:
        yes = [k for k, g in grows.items() if g]
        no = [k for k, g in grows.items() if not g]
        text = f"- The gain grows with N (beyond the accuracy of both gains) at K = {', '.join(map(str, yes))}"
        text = text if yes else ""
        if no:
            text += ("; " if text else "- ") + f"it does not at K = {', '.join(map(str, no))}"
        lines.append(text + ".")
    for n, ladder in sorted(by_n.items()):
        if 1 not in ladder:
            continue
        k1, po = ladder[1], phase_only[n]["value"]
        diff = k1["value"] / po - 1
        tol = k1["relative_accuracy"] + AGREE_TOLERANCE
        if abs(diff) <= tol:
            verdict = "the same optimum within their accuracy"
        elif diff < 0:
            verdict = "below it, beyond their accuracy: the general K = 1 solve stopped short"
        else:
            verdict = "above it, beyond their accuracy: unequal amplitudes beat the phase-only stroke"
        flags[f"N{n}_k1_vs_phase_only"] = {"relative_difference": diff, "tolerance": tol, "verdict": verdict}
        lines.append(
            f"- N = {n}: the general K = 1 stroke has e = {k1['value']:.8f}, the phase-only optimum with unit"
            f" amplitudes ({phase_only[n]['method']}) e = {po:.8f} (each exact for its stroke): relative difference"
            f" {diff:+.1e}, {verdict}."
        )
    return {"lines": lines, "flags": flags}


def paper_notes(problems: Path, out: Path, force: bool) -> dict[str, Any]:
    """Where the engine and the paper differ, each shown by a computation made now."""
    from optstroke.physics.finite_amplitude import exact
    from optstroke.physics.leading_order import leading_order
    from optstroke.physics.stroke import FourierStroke, sample_times

    notes: dict[str, Any] = {"version": __version__}
    # 1. sign factor of eq. (M-1)
    errs = {}
    for n in (3, 4, 5, 6):
        sw = Swimmer(tuple(np.linspace(0.6, 1.4, n)), (1.0,) * (n - 1))
        r = sw.radius_array
        rho_k = np.cumsum(r)
        i = np.arange(n)[:, None]
        a = np.arange(n - 1)[None, :]
        matrix = np.hstack([np.where(a >= i, rho_k[:-1] - rho_k[-1], rho_k[:-1]), np.ones((n, 1))])
        inv = np.linalg.inv(sw.constraint_matrix)
        errs[n] = {
            "without_sign_factor": float(np.abs(matrix / rho_k[-1] - inv).max()),
            "with_sign_factor": float(np.abs((-1) ** (n + 1) * matrix / rho_k[-1] - inv).max()),
        }
    notes["inverse_sign_factor"] = errs
    # 2. N = 3 efficiency maximiser
    phi_star = math.acos(math.sqrt(3) - 2)
    e_star = (7 / 12) ** 2 * math.sin(phi_star) ** 2 / (2 + math.cos(phi_star))
    e_180 = (7 / 12) ** 2 * math.sin(1.80) ** 2 / (2 + math.cos(1.80))
    notes["n3_efficiency_maximiser"] = {"phi_star": phi_star, "e_star": e_star, "e_at_1.80": e_180}
    # 3. N = 5 velocity maximum
    sw5 = Swimmer.equal(5)
    v_printed_phases = float(velocity_coefficient(sw5, harmonic_stroke(phases_from_differences([0.86, 0.83, 0.86]))))
    grid = np.stack(np.meshgrid(*[np.linspace(0, 2 * np.pi, 97)] * 3, indexing="ij"), -1).reshape(-1, 3)
    v_grid = float(np.max(velocity_coefficient(sw5, harmonic_stroke(phases_from_differences(grid)))))
    notes["n5_velocity_maximum"] = {"v_at_printed_phases": v_printed_phases, "grid_maximum_97_cubed": v_grid}
    # 4. power weighting with unequal radii
    rng = np.random.default_rng(0)
    stroke = FourierStroke(rng.normal(size=(3, 2)), rng.normal(size=(3, 2)))
    sw = Swimmer((1.0, 2.0, 0.7, 1.3), (1.0, 1.4, 0.8), 1e-4, 1e-4, "as_given")
    lo = leading_order(sw, stroke)
    ex = exact(sw, stroke, "friction")
    _, dlt = stroke.evaluate(sample_times(64))
    unweighted = float(np.mean(np.sum((sw.oscillation_map @ dlt) ** 2, axis=0)))
    notes["power_weighting"] = {
        "exact_power_over_eps2": ex.power / 1e-8,
        "weighted_p": lo.power_coefficient,
        "unweighted_p": unweighted,
    }
    md = [
        "# Notes on the paper, each shown by a computation",
        "",
        f"Regenerated by `optimise-stroke reproduce paper-notes` (optstroke {__version__}).",
        "",
        "## 1. The prefactor of the inverse constraint matrix, eq. (M-1)",
        "",
        "The paper writes `(-1)^(N+1) rho C^-1 = [matrix]`. Solving `C g = (dlt/dtau, 0)` directly gives",
        "`g_i = (1/rho) sum_alpha (rho_alpha - rho [alpha >= i]) dlt_alpha/dtau`, i.e. `rho C^-1 = [matrix]` with",
        "no sign factor. Largest difference from `numpy.linalg.inv(C)`:",
        "",
        markdown_table(
            ["N", "without (-1)^(N+1)", "with (-1)^(N+1)"],
            [[str(n), f"{e['without_sign_factor']:.1e}", f"{e['with_sign_factor']:.2f}"] for n, e in errs.items()],
        ),
        "",
        "The factor is wrong for even N. It does not propagate: the paper's velocity formulae",
        "(vel-self-prop-final+, G) and all closed forms agree with the engine (tests/test_theory.py).",
        "",
        "## 2. The N = 3 efficiency maximum is at phi = 1.842, not 1.80",
        "",
        "`d/dphi [sin^2 phi / (2 + cos phi)] = sin phi (cos^2 phi + 4 cos phi + 1) / (2 + cos phi)^2`, so the",
        f"maximiser is `cos phi = sqrt(3) - 2`, `phi* = {phi_star:.5f}`, with `e* = {e_star:.5f}`. At the printed",
        f"`phi = 1.80` the value is {e_180:.5f}: the printed value 0.182 is right, its location is not.",
        "",
        "## 3. The N = 5 velocity maximum is 0.726, not 0.77",
        "",
        "The paper's own closed form `S5 / 50` (eq. V05) at its printed phases (0.86, 0.83, 0.86) gives",
        f"`v = {v_printed_phases:.4f}`; the maximum over a 97^3 grid of phase differences is {v_grid:.4f},",
        "and IPOPT's maximum (results/paper-examples) agrees. The printed location is right; the printed",
        "value is about 6 % too high.",
        "",
        "## 4. The power of unequal spheres is weighted by their radii",
        "",
        "The paper (and the project notes) write the mean power as `eps^2 <|x1_tau|^2>`, derived for equal",
        "spheres. The dissipation `<f . x_t>` of eq. (exact-1-dless) is `sum_i R_i x_it^2` at leading order,",
        "so optstroke uses `p = <x1_tau^T diag(R) x1_tau>`. For radii (1, 2, 0.7, 1.3) at eps = delta = 1e-4:",
        "",
        markdown_table(
            ["exact <f . x_t> / eps^2", "p (weighted, optstroke)", "<\\|x1_tau\\|^2> (unweighted)"],
            [[f"{ex.power / 1e-8:.6f}", f"{lo.power_coefficient:.6f}", f"{unweighted:.6f}"]],
        ),
        "",
        "For equal spheres the two coincide, so the paper's examples are unaffected.",
        "",
        "## 5. A typo",
        "",
        "Eq. (3-vel-phase) defines `phi = phi_1 - phi_1`; it means `phi_1 - phi_2` (eq. 3-harm).",
    ]
    with staged_output_dir(out, force) as stage:
        write_summary(stage, notes, md)
    return notes


def paper_sweep(n: int) -> Callable[[Path, Path, bool], dict[str, Any]]:
    """The paper's phase sweep for N spheres (problems/paper-sweep-N{n}.toml)."""

    def run(problems: Path, out: Path, force: bool) -> dict[str, Any]:
        from optstroke.studies.sweep_report import sweep_problem, write_sweep

        problem = load_problem(problems / f"paper-sweep-N{n}.toml")
        data, result = sweep_problem(problem)
        write_sweep(problem, data, result, out, force, readme=f"optimise-stroke reproduce paper-sweep-N{n}")
        return data

    return run


REPRODUCTIONS: dict[str, Callable[[Path, Path, bool], dict[str, Any]]] = {
    "paper-notes": paper_notes,
    "paper-examples": paper_examples,
    "paper-sweep-N3": paper_sweep(3),
    "paper-sweep-N4": paper_sweep(4),
    "paper-sweep-N5": paper_sweep(5),
    "two-over-pi": two_over_pi,
    "nonharmonic-efficiency": nonharmonic_efficiency,
    "certificates": certificates,
    "three-sphere-limits": three_sphere_limits,
    "asymptotics-validation": lambda problems, out, force: _validation("asymptotics_validation", out, force),
    "finite-amplitude": lambda problems, out, force: _validation("finite_amplitude_comparison", out, force),
    "co-design": co_design_report,
    "frontier-N4": frontier_n4_report,
    "gain-vs-N": gain_vs_n_report,
    "tetrahedral-four-sphere": tetrahedral_report,
    "v-shape": v_shape_report,
    "planar-steering": planar_steering_report,
}


def _validation(name: str, out: Path, force: bool) -> dict[str, Any]:
    from optstroke.studies import validation

    return getattr(validation, name)(out, force)


def reproduce(names: list[str], problems: Path, results: Path, force: bool) -> dict[str, float]:
    """Run the named reproductions (all when empty) into ``results/NAME``; returns seconds per name."""
    from optstroke.errors import ProblemError

    unknown = [n for n in names if n not in REPRODUCTIONS]
    if unknown:
        raise ProblemError("reproduce", f"unknown reproduction {unknown[0]!r}; choose from {', '.join(REPRODUCTIONS)}")
    chosen = names or list(REPRODUCTIONS)
    from optstroke.io.output import check_output_dir

    for name in chosen:  # every target is checked (and probed for writing) before any work
        check_output_dir(results / name, force, [(problems, "the problems folder")], label="--results")
    seconds = {}
    for name in chosen:
        t0 = time.perf_counter()
        REPRODUCTIONS[name](problems, results / name, force)
        seconds[name] = time.perf_counter() - t0
    return seconds
