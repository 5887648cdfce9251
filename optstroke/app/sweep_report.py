"""Sweep reports: data (npz, CSV), report.md and a self-contained report.html; figures in sweep_figures."""

from __future__ import annotations

import base64
import csv
import html
import io
import time
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from optstroke.app.paper_values import PRINTED_MAXIMA, explain_difference
from optstroke.app.parallel.forked import Forked, Prepared
from optstroke.app.sweep import SweepResult, run_sweep
from optstroke.app.sweep_figures import (
    LABELS,
    draw_objective,
    figures,
    objective_figure,
    objective_panels,
    ratio_caption,
    ratio_figure,
)
from optstroke.io.describe import (
    difference_name,
    inline_html,
    sweep_scales_text,
    swimmer_text,
)
from optstroke.io.output import markdown_table, staged_output_dir, to_json, write_text_atomic
from optstroke.io.plots.figures import pyplot
from optstroke.io.problem import Problem
from optstroke.optimise.core import objectives
from optstroke.version import __version__


def paper_values(problem: Problem) -> dict[str, Any] | None:
    """The paper's printed maxima when the problem is one of its examples (equal, unit amplitudes)."""
    sw, settings = problem.swimmer, problem.require_sweep()
    n = sw.n_spheres
    equal = all(r == 1.0 for r in sw.radii) and all(a == 1.0 for a in sw.arms)
    if not equal or n not in (3, 4, 5) or settings.ratios is not None or any(a != 1.0 for a in settings.amplitudes):
        return None
    return {
        obj: {"value": PRINTED_MAXIMA[(n, obj)][0], "phase_differences": list(PRINTED_MAXIMA[(n, obj)][1])}
        for obj in LABELS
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
    for objective in LABELS:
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
    for objective in LABELS:
        m, pv = data["maxima"][objective], data["paper"][objective]
        out[objective] = explain_difference(
            n, objective, m["value"], m["phase_differences"], pv["value"], tuple(pv["phase_differences"])
        )[1]
    return out


CSV_MAX_POINTS = 1_000_000
"""sweep.csv is written up to this many rows (grid points) unless asked for: above, it is slower to write
and read than sweep.npz, which holds every array (1.2 GB of text for a 4000 x 4000 sweep)."""

FLOAT32_ABOVE = 4_000_000
"""Arrays of more grid points are stored as float32 unless asked for float64: seven significant digits, more
than any figure or table shows (the maxima are refined and reported in float64 apart)."""


def output_plan(result: SweepResult, csv_file: bool | None = None, float64: bool | None = None) -> dict[str, Any]:
    """What the sweep writes at its size: ``csv`` (bool), ``dtype`` and the words that say why.

    ``csv_file``/``float64`` None: by size (:data:`CSV_MAX_POINTS`, :data:`FLOAT32_ABOVE`); True/False: as asked.
    """
    points = int(result.velocity.size)
    two_d = len(result.axes) <= 2
    write_csv = two_d and (points <= CSV_MAX_POINTS if csv_file is None else csv_file)
    double = points <= FLOAT32_ABOVE if float64 is None else float64
    plan: dict[str, Any] = {"csv": write_csv, "dtype": "float64" if double else "float32"}
    if not two_d:
        plan["csv_note"] = "sweep.csv is written for up to two axes; sweep.npz holds every array (numpy.load)"
    elif not write_csv:
        plan["csv_note"] = (
            f"sweep.csv not written: {points} rows (more than {CSV_MAX_POINTS}); sweep.npz holds every array"
            " (numpy.load), or re-run with --csv"
        )
    if not double:
        plan["dtype_note"] = (
            f"arrays stored as float32 ({points} points, more than {FLOAT32_ABOVE}): 7 significant digits, more"
            " than the figures and tables show; re-run with --float64 for double precision"
        )
    return plan


def write_sweep(
    problem: Problem,
    data: dict[str, Any],
    result: SweepResult,
    out: Path,
    force: bool,
    csv_file: bool | None = None,
    float64: bool | None = None,
    progress: TextIO | None = None,
    readme: str | None = None,
    artists: list[Prepared] | None = None,
) -> None:
    """Write sweep.npz, sweep.csv (up to 2-D and a size), figures, report.md, report.html and result.json.

    ``csv_file``, ``float64``: see :func:`output_plan` (recorded in ``data["output"]``); ``progress``: a stream
    that gets a line for each file written (a terminal); ``readme``: the command that regenerates the folder,
    with it README.md too (the report, and that line); ``artists``: two children forked before the sweep with
    matplotlib imported (:func:`optstroke.app.solve_output.prepare_figures`), which draw the velocity and
    efficiency figures of a sweep over three or more phase differences from their panels (small, unlike the
    sweep); this call stops them either way.
    """
    if "paper" in data:
        data["explanations"] = _explanations(problem, data)
    plan = output_plan(result, csv_file, float64)
    data["output"] = plan

    def say(text: str) -> None:
        if progress is not None:
            progress.write(f"\r\x1b[Kwriting {text}")
            progress.flush()

    with staged_output_dir(out, force) as stage:
        # the two figures are drawn in children while this process writes the arrays (in turn without a safe fork):
        # above two phase differences by the children prepared before the sweep, from the panels; else forked now
        drawing: list[Forked | Prepared]
        if artists is not None and len(artists) == len(LABELS) and len(result.axes) >= 3:
            drawing = [
                artist.submit(draw_objective, objective_panels(result, data, name), stage)
                for artist, name in zip(artists, LABELS, strict=True)
            ]
        else:
            for artist in artists or []:
                artist.cancel()
            pyplot()
            drawing = [Forked(objective_figure, result, stage, data, name) for name in LABELS]
        arrays: dict[str, Any] = {f"axis_{n}": a for n, a in zip(result.names, result.axes, strict=True)}
        if result.ratios is not None:
            arrays["axis_ratio"] = result.ratios
        dtype = np.dtype(plan["dtype"])
        fields = {name: getattr(result, name).astype(dtype, copy=False) for name in ("velocity", "power", "efficiency")}
        say(f"sweep.npz ({sum(f.nbytes for f in fields.values()) / 1e6:.0f} MB, uncompressed)")
        np.savez(stage / "sweep.npz", **fields, **arrays)  # uncompressed: zlib took 17 s for 382 MB
        if plan["csv"]:
            say(f"sweep.csv ({int(result.velocity.size)} rows)")
            write_text_atomic(stage / "sweep.csv", csv_text(result))
        say("figures")
        try:
            images = [child.result() for child in drawing]
        finally:
            for child in drawing:
                child.cancel()
        if result.ratios is not None:
            images.append(ratio_figure(result, stage, data))
        say("report")
        title = problem.title or "phase sweep"
        md, page = report_pages(title, data, images, {img: (stage / img).read_bytes() for img in images})
        write_text_atomic(stage / "report.md", md)
        if readme is not None:
            write_text_atomic(
                stage / "README.md",
                md.rstrip("\n") + f"\n\nRegenerated by `{readme}` (optstroke {data['version']}); the same page as"
                " report.md, and as report.html with the figures inline.\n",
            )
        write_text_atomic(stage / "report.html", page)
        write_text_atomic(stage / "result.json", to_json(data))
    if progress is not None:
        progress.write("\r\x1b[K")
        progress.flush()


REPORT_CSS = """
body { font-family: "DejaVu Sans", Helvetica, Arial, sans-serif; max-width: 62em; margin: 2em auto;
       padding: 0 1em; line-height: 1.5; color: #222; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
.math { font-family: "DejaVu Serif", "Times New Roman", serif; white-space: nowrap; }
table { border-collapse: collapse; margin: 1em 0; font-size: 0.95em; }
th, td { border: 1px solid #bbb; padding: 0.35em 0.7em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
figure { margin: 1.5em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; margin-top: 0.4em; }
.meta { font-size: 0.85em; color: #666; }
"""


def report_sections(data: dict[str, Any]) -> list[tuple[str, str]]:
    """``(heading, text)`` paragraphs of a sweep report; formulas between backticks."""
    sweep = data["sweep"]
    dims = len(data["maxima"]["velocity"]["phase_differences"])
    differences = ", ".join(f"`{difference_name(j)} = phi_{j + 1} - phi_{j + 2}`" for j in range(dims))
    resolution = " x ".join(str(n) for n in sweep["resolution"])
    strokes = (
        f"Harmonic strokes `lt_a = A_a cos(tau + phi_a)`, `tau = omega t`, with amplitudes"
        f" {', '.join(f'{a:g}' for a in sweep['amplitudes'])} (units of `eps L`), over the phase"
        f" differences {differences} (radians) on a {resolution} grid ({data['grid_points']} strokes)."
    )
    if sweep.get("ratios") is not None:
        strokes += (
            f" A further axis scales arm {sweep['ratio_arm']}'s amplitude by"
            f" {', '.join(f'{r:g}' for r in sweep['ratios'])}; the figures show the maximum's ratio."
        )
    strokes += (
        " The maxima found on the grid are refined by BFGS; the efficiency maximum is reported for its"
        " forward-swimming twin (`v > 0`)."
    )
    values = (
        "`v`: velocity coefficient, the leading-order velocity is `V0 = eps^2 delta v` (units of `omega L`)."
        " `e`: efficiency coefficient (Lighthill), `E = eps^2 delta^2 e`. " + sweep_scales_text(data["swimmer"])
    )
    return [("Swimmer", swimmer_text(data["swimmer"]) + "."), ("Strokes", strokes), ("Values", values)]


def report_table(data: dict[str, Any]) -> tuple[list[str], list[list[str]]]:
    """Header and rows of the maxima table, with physical values when eps and delta are given."""
    dims = len(data["maxima"]["velocity"]["phase_differences"])
    names = ", ".join(difference_name(j) for j in range(dims))
    header = ["objective", "refined maximum", f"at ({names})", "grid maximum"]
    rows = maxima_table(data)
    sw = data["swimmer"]
    if sw.get("eps") is not None and sw.get("delta") is not None:
        eps, delta = float(sw["eps"]), float(sw["delta"])
        header.insert(2, "physical value")
        for row, objective in zip(rows, LABELS, strict=True):
            swept = objectives.named(objective)
            physical = swept.physical_value(data["maxima"][objective]["value"], eps, delta)
            row.insert(2, f"`{swept.quantity} = {physical:.4g}{swept.unit}`")
    if "paper" in data:
        header += ["paper", "paper phases", "comparison"]
    return header, rows


def figure_caption(data: dict[str, Any], objective: str, number: int) -> str:
    """The caption of a sweep figure in a report (formulas between backticks)."""
    best = data["maxima"][objective]
    symbol = objectives.named(objective).symbol
    dims = len(best["phase_differences"])
    where = ", ".join(f"{difference_name(j)} = {x:.4f}" for j, x in enumerate(best["phase_differences"]))
    kind = {1: "against phi", 2: "over (phi, psi)"}.get(dims, "in slices and maximum-projections")
    text = (
        f"Figure {number}. {LABELS[objective].capitalize().replace(f' {symbol}', '')} `{symbol}` {kind};"
        f" red star: the refined maximum `{symbol} = {best['value']:.6g}` at `{where}`"
    )
    if dims == 2:
        text += "; black lines: `v = 0`"
    if data["sweep"].get("ratios") is not None and dims == 1:
        text += (
            f"; one curve for each amplitude ratio of arm {data['sweep']['ratio_arm']}, the maximum's"
            f" ({float(best['ratio']):g}) drawn thicker"
        )
    elif data["sweep"].get("ratios") is not None:
        text += f"; shown at the maximum's amplitude ratio {float(best['ratio']):g} of arm {data['sweep']['ratio_arm']}"
    return text + "."


def report_pages(title: str, data: dict[str, Any], images: list[str], pngs: dict[str, bytes]) -> tuple[str, str]:
    """report.md and a self-contained report.html (inline CSS, formulas, table, figures with captions)."""
    sections = report_sections(data)
    header, rows = report_table(data)
    workers = data.get("workers_note", "")
    timing = (
        f"Grid evaluation {data['seconds']:.3f} s ({workers}), refinement {data['refine_seconds']:.3f} s;"
        f" optstroke {data['version']}."
    )
    captions = {f"{objective}.png": figure_caption(data, objective, k + 1) for k, objective in enumerate(LABELS)}
    if data["sweep"].get("ratios") is not None:
        captions["ratios.png"] = f"Figure {len(LABELS) + 1}. {ratio_caption(data)}"
    md = [f"# {title}", ""]
    for heading, text in sections:
        md += [f"**{heading}.** {text}", ""]
    md += [markdown_table(header, rows), "", timing, ""]
    for img in images:
        md += [f"![{img}]({img})", "", f"*{captions.get(img, img)}*", ""]
    body = [f"<h1>{html.escape(title)}</h1>"]
    body += [f"<p><b>{html.escape(h)}.</b> {inline_html(t)}</p>" for h, t in sections]
    body.append("<h2>Maxima</h2>")
    body.append("<table>")
    body.append("<tr>" + "".join(f"<th>{inline_html(h)}</th>" for h in header) + "</tr>")
    for r in rows:
        cells = "".join(
            f"<td class='{'num' if c[:1].isdigit() or c[:1] == '-' else 'text'}'>{inline_html(c)}</td>" for c in r
        )
        body.append(f"<tr>{cells}</tr>")
    body.append("</table>")
    body.append(f"<p class='meta'>{inline_html(timing)}</p>")
    body.append("<h2>Figures</h2>")
    for img in images:
        b64 = base64.b64encode(pngs[img]).decode()
        body.append(
            f"<figure><img alt='{html.escape(img)}' src='data:image/png;base64,{b64}'>"
            f"<figcaption>{inline_html(captions.get(img, img))}</figcaption></figure>"
        )
    page = (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{REPORT_CSS}</style></head>\n<body>\n"
        + "\n".join(body)
        + "\n</body></html>\n"
    )
    return "\n".join(md) + "\n", page


__all__ = [
    "CSV_MAX_POINTS",
    "FLOAT32_ABOVE",
    "LABELS",
    "REPORT_CSS",
    "csv_text",
    "figure_caption",
    "figures",
    "maxima_table",
    "output_plan",
    "paper_values",
    "report_pages",
    "report_sections",
    "report_table",
    "sweep_problem",
    "write_sweep",
]
