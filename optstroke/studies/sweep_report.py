"""Sweep reports: data (npz, CSV), figures (PNG), report.md and a self-contained report.html."""

from __future__ import annotations

import base64
import csv
import html
import io
import itertools
import time
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.io.figures import pyplot
from optstroke.io.output import markdown_table, staged_output_dir, to_json, write_text_atomic
from optstroke.io.problem import Problem
from optstroke.studies.paper import PRINTED_MAXIMA, explain_difference
from optstroke.studies.sweep import SweepResult, run_sweep
from optstroke.version import __version__

LABELS = {"velocity": "velocity coefficient v", "efficiency": "efficiency coefficient e"}


def paper_values(problem: Problem) -> dict[str, Any] | None:
    """The paper's printed maxima when the problem is one of its examples (equal, unit amplitudes)."""
    sw, settings = problem.swimmer, problem.require_sweep()
    n = sw.n_spheres
    equal = all(r == 1.0 for r in sw.radii) and all(a == 1.0 for a in sw.arms)
    if not equal or n not in (3, 4, 5) or settings.ratios is not None or any(a != 1.0 for a in settings.amplitudes):
        return None
    return {
        obj: {"value": PRINTED_MAXIMA[(n, obj)][0], "phase_differences": list(PRINTED_MAXIMA[(n, obj)][1])}
        for obj in ("velocity", "efficiency")
    }


def sweep_problem(
    problem: Problem,
    workers: int = 1,
    dask_address: str | None = None,
    show_progress: bool = False,
    checkpoint: Path | None = None,
) -> tuple[dict[str, Any], SweepResult]:
    """Run the sweep of a problem and build its JSON summary (resuming from ``checkpoint`` if it matches)."""
    settings = problem.require_sweep()
    bar = None
    progress = None
    if show_progress:
        from tqdm import tqdm

        total = int(np.prod(settings.resolution)) * (len(settings.ratios) if settings.ratios else 1)
        bar = tqdm(total=total, unit="stroke", unit_scale=True, desc="sweep", leave=False)
        progress = bar.update
    t0 = time.perf_counter()
    try:
        result = run_sweep(problem.swimmer, settings, workers, dask_address, progress, checkpoint)
    finally:
        if bar is not None:
            bar.close()
    data: dict[str, Any] = {
        "version": __version__,
        "problem": {"path": problem.source, "title": problem.title, "as_given": problem.raw},
        "status": "complete",
        "swimmer": problem.swimmer.to_dict(),
        **({"normalisation": problem.normalisation.to_dict()} if problem.normalisation is not None else {}),
        "sweep": settings.to_dict(),
        "axes": result.names + (["ratio"] if result.ratios is not None else []),
        "grid_points": int(result.velocity.size),
        "maxima": result.maxima,
        "seconds": result.seconds,
        "refine_seconds": result.refine_seconds,
        "seconds_total": time.perf_counter() - t0,
        "workers": workers,
        "workers_used": result.extra["workers"].processes if dask_address is None else None,
        "workers_note": result.extra["workers"].reason,
        "dask": dask_address,
        "resumed_chunks": result.extra.get("resumed_chunks", 0),
    }
    paper = paper_values(problem)
    if paper is not None:
        data["paper"] = paper
    return data, result


def _png(fig: Any, path: Path) -> None:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    pyplot().close(fig)


def _field(result: SweepResult, name: str, objective: str) -> np.ndarray:
    values = getattr(result, name)
    if result.ratios is not None:  # figures use the ratio of the maximum
        ridx = int(np.argmin(np.abs(result.ratios - result.maxima[objective]["ratio"])))
        values = values[..., ridx]
    return values


def figures(result: SweepResult, folder: Path) -> list[str]:
    """Write the figures for the sweep's dimension; returns the file names."""
    plt = pyplot()
    names = result.names
    dims = len(result.axes)
    written = []
    for objective in ("velocity", "efficiency"):
        values = _field(result, objective, objective)
        best = result.maxima[objective]
        if dims == 1:
            fig, ax = plt.subplots(figsize=(6, 4))
            ax.plot(result.axes[0], values)
            ax.plot(best["phase_differences"][0], best["value"], "r*", ms=12, label="refined maximum")
            ax.axhline(0, color="k", lw=0.5)
            ax.set_xlabel(names[0])
            ax.set_ylabel(LABELS[objective])
            ax.legend()
            ax.grid(alpha=0.3)
        elif dims == 2:
            fig, ax = plt.subplots(figsize=(6, 5))
            mesh = ax.pcolormesh(
                result.axes[0],
                result.axes[1],
                values.T,
                shading="auto",
                cmap="RdBu_r" if objective == "velocity" else "viridis",
            )
            fig.colorbar(mesh, ax=ax, label=LABELS[objective])
            ax.contour(
                result.axes[0], result.axes[1], _field(result, "velocity", objective).T, [0.0], colors="k", linewidths=1
            )
            ax.plot(*best["phase_differences"], "r*", ms=14, label="maximum")
            ax.set_xlabel(names[0])
            ax.set_ylabel(names[1])
            ax.set_title(f"{LABELS[objective]} (black: v = 0)")
            ax.legend(loc="upper right")
        else:
            pairs = list(itertools.combinations(range(dims), 2))
            fig, axs = plt.subplots(2, len(pairs), figsize=(4.2 * len(pairs), 7.5), squeeze=False)
            idx_best = [
                int(np.argmin(np.abs(ax - x))) for ax, x in zip(result.axes, best["phase_differences"], strict=True)
            ]
            for col, (i, j) in enumerate(pairs):
                sl = [idx_best[k] if k not in (i, j) else slice(None) for k in range(dims)]
                slab = values[tuple(sl)]
                if i > j:
                    slab = slab.T
                others = tuple(k for k in range(dims) if k not in (i, j))
                proj = values.max(axis=others)
                for row, (img, what) in enumerate(
                    ((slab, "slice through the maximum"), (proj, "maximum over the rest"))
                ):
                    ax = axs[row, col]
                    mesh = ax.pcolormesh(
                        result.axes[i],
                        result.axes[j],
                        img.T,
                        shading="auto",
                        cmap="RdBu_r" if objective == "velocity" else "viridis",
                    )
                    fig.colorbar(mesh, ax=ax)
                    ax.plot(best["phase_differences"][i], best["phase_differences"][j], "r*", ms=12)
                    ax.set_xlabel(names[i])
                    ax.set_ylabel(names[j])
                    ax.set_title(what, fontsize=9)
            fig.suptitle(LABELS[objective])
        name = f"{objective}.png"
        _png(fig, folder / name)
        written.append(name)
    return written


def csv_text(result: SweepResult) -> str:
    """Long-format CSV (one row per grid point) for sweeps of up to two phase axes."""
    grids = np.meshgrid(*result.axes, indexing="ij")
    cols = [g.ravel() for g in grids]
    header = list(result.names)
    v, p, e = result.velocity, result.power, result.efficiency
    if result.ratios is not None:
        grids = np.meshgrid(*result.axes, result.ratios, indexing="ij")
        cols = [g.ravel() for g in grids]
        header.append("ratio")
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow([*header, "v", "p", "e"])
    for row in np.column_stack([*cols, v.ravel(), p.ravel(), e.ravel()]):
        w.writerow([f"{x:.12g}" for x in row])
    return buf.getvalue()


def maxima_table(data: dict[str, Any]) -> list[list[str]]:
    """Rows: objective, value, phase differences, grid value, paper value, paper phases, comparison."""
    rows = []
    paper = data.get("paper")
    for objective in ("velocity", "efficiency"):
        m = data["maxima"][objective]
        row = [
            objective,
            f"{m['value']:.6f}",
            ", ".join(f"{x:.4f}" for x in m["phase_differences"]),
            f"{m['grid_value']:.6f}",
        ]
        if paper is not None:
            pv = paper[objective]
            row += [
                f"{pv['value']}",
                ", ".join(f"{x:.2f}" for x in pv["phase_differences"]),
                data.get("explanations", {}).get(objective, ""),
            ]
        rows.append(row)
    return rows


def _explanations(problem: Problem, data: dict[str, Any]) -> dict[str, str]:

    out = {}
    n = problem.swimmer.n_spheres
    for objective in ("velocity", "efficiency"):
        m, pv = data["maxima"][objective], data["paper"][objective]
        out[objective] = explain_difference(
            n, objective, m["value"], m["phase_differences"], pv["value"], tuple(pv["phase_differences"])
        )[1]
    return out


def write_sweep(problem: Problem, data: dict[str, Any], result: SweepResult, out: Path, force: bool) -> None:
    """Write sweep.npz, sweep.csv (up to 2-D), figures, report.md, report.html and result.json."""
    if "paper" in data:
        data["explanations"] = _explanations(problem, data)
    with staged_output_dir(out, force) as stage:
        arrays: dict[str, Any] = {f"axis_{n}": a for n, a in zip(result.names, result.axes, strict=True)}
        if result.ratios is not None:
            arrays["axis_ratio"] = result.ratios
        np.savez_compressed(
            stage / "sweep.npz", velocity=result.velocity, power=result.power, efficiency=result.efficiency, **arrays
        )
        if len(result.axes) <= 2:
            write_text_atomic(stage / "sweep.csv", csv_text(result))
        images = figures(result, stage)
        header = ["objective", "refined maximum", "phase differences", "grid maximum"]
        if "paper" in data:
            header += ["paper", "paper phases", "comparison"]
        rows = maxima_table(data)
        title = problem.title or "phase sweep"
        intro = (
            f"Harmonic strokes, amplitudes {list(problem.require_sweep().amplitudes)}, over "
            f"{data['grid_points']} grid points of ({', '.join(data['axes'])}); maxima refined by BFGS from the best"
            " grid point. `v`: velocity coefficient (`V0 = eps^2 delta v`), `e`: efficiency coefficient"
            " (`E = eps^2 delta^2 e`)."
        )
        timing = (
            f"Grid evaluation {data['seconds']:.3f} s, refinement {data['refine_seconds']:.3f} s"
            f" (optstroke {data['version']})."
        )
        md = [f"# {title}", "", intro, "", markdown_table(header, rows), "", timing, ""]
        md += [f"![{img}]({img})\n" for img in images]
        write_text_atomic(stage / "report.md", "\n".join(md) + "\n")
        body = [
            f"<h1>{html.escape(title)}</h1>",
            f"<p>{html.escape(intro)}</p>",
            "<table border='1' cellpadding='4'>",
            "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>",
        ]
        body += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows]
        body.append("</table>")
        body.append(f"<p>{html.escape(timing)}</p>")
        for img in images:
            b64 = base64.b64encode((stage / img).read_bytes()).decode()
            body.append(f"<h2>{html.escape(img[:-4])}</h2><img alt='{img}' src='data:image/png;base64,{b64}'>")
        page = (
            "<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
            + html.escape(title)
            + "</title></head><body>"
            + "\n".join(body)
            + "</body></html>\n"
        )
        write_text_atomic(stage / "report.html", page)
        write_text_atomic(stage / "result.json", to_json(data))
