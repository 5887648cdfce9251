"""Sweep figures: v and e against one phase difference, heat maps over two, slices and projections above."""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.app.sweep import SweepResult
from optstroke.io.describe import difference_label, difference_name, sweep_caption
from optstroke.io.plots.figures import Margins, caption_block, colours, pyplot
from optstroke.optimise.core import objectives

#: The two objectives a sweep maps, with their labels (from the objective registry).
LABELS = {o.name: f"{o.noun} {o.symbol}" for o in (objectives.VELOCITY, objectives.EFFICIENCY)}


def _field(result: SweepResult, name: str, objective: str) -> np.ndarray:
    values = getattr(result, name)
    if result.ratios is not None:  # figures use the ratio of the maximum
        ridx = int(np.argmin(np.abs(result.ratios - result.maxima[objective]["ratio"])))
        values = values[..., ridx]
    return values


def _image(ax: Any, x: np.ndarray, y: np.ndarray, values: np.ndarray, objective: str) -> Any:
    """A heat map of ``values[i, j]`` over the uniform axes ``x``, ``y``; velocity white at v = 0."""
    dx = (x[-1] - x[0]) / max(x.size - 1, 1)
    dy = (y[-1] - y[0]) / max(y.size - 1, 1)
    extent = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)
    if objectives.named(objective).signed:  # white at 0
        top = float(np.max(np.abs(values))) or 1.0
        style: dict[str, Any] = {"cmap": "RdBu_r", "vmin": -top, "vmax": top}
    else:
        style = {"cmap": "viridis", "vmin": 0.0}
    return ax.imshow(values.T, origin="lower", extent=extent, aspect="auto", interpolation="nearest", **style)


def figures(result: SweepResult, folder: Path, data: dict[str, Any]) -> list[str]:
    """Write the figures for the sweep's dimension; returns the file names.

    Each names the swimmer, the strokes and the maximum (:func:`optstroke.io.describe.sweep_caption`);
    the maximum is a red star, explained in the caption rather than in a legend over the data.
    """
    written = [objective_figure(result, folder, data, objective) for objective in LABELS]
    if result.ratios is not None:
        written.append(ratio_figure(result, folder, data))
    return written


def objective_figure(result: SweepResult, folder: Path, data: dict[str, Any], objective: str) -> str:
    """Write ``OBJECTIVE.png`` of :func:`figures` (one objective) into ``folder``; returns its name."""
    return draw_objective(objective_panels(result, data, objective), folder)


def objective_panels(result: SweepResult, data: dict[str, Any], objective: str) -> dict[str, Any]:
    """What ``OBJECTIVE.png`` shows, as numbers: its curves, heat map, or slices and projections (above 2-D).

    Above two phase differences these are a few 2-D panels, small beside the sweep itself, so that a child
    forked before the sweep (:class:`optstroke.app.parallel.forked.Prepared`) can draw them (:func:`draw_objective`).
    """
    dims = len(result.axes)
    values = _field(result, objective, objective)
    best = result.maxima[objective]
    panels: dict[str, Any] = {
        "objective": objective,
        "dims": dims,
        "axes": [np.asarray(a) for a in result.axes],
        "best": {"phase_differences": list(best["phase_differences"]), "value": best["value"]},
        "caption": sweep_caption(data, objective),
    }
    if dims == 1:
        if result.ratios is not None:  # every ratio's curve, the maximum's drawn thicker
            field = getattr(result, objective)
            panels["curves"] = [
                (field[:, k], colour, bool(np.isclose(ratio, best["ratio"])), f"ratio {ratio:g}")
                for k, (ratio, colour) in enumerate(zip(result.ratios, colours(len(result.ratios)), strict=True))
            ]
            panels["ratio_arm"] = data["sweep"]["ratio_arm"]
        else:
            panels["values"] = values
    elif dims == 2:
        panels["values"] = values
        panels["zero"] = _field(result, "velocity", objective)
    else:
        names = [difference_name(j) for j in range(dims)]
        idx_best = [
            int(np.argmin(np.abs(ax - x))) for ax, x in zip(result.axes, best["phase_differences"], strict=True)
        ]
        pairs = []
        for i, j in itertools.combinations(range(dims), 2):
            others = tuple(k for k in range(dims) if k not in (i, j))
            sl = [idx_best[k] if k not in (i, j) else slice(None) for k in range(dims)]
            slab = values[tuple(sl)]
            if i > j:
                slab = slab.T
            fixed = ", ".join(f"{names[k]} = {result.axes[k][idx_best[k]]:.2f}" for k in others)
            rest = ", ".join(names[k] for k in others)
            pairs.append((i, j, np.array(slab), values.max(axis=others), fixed, rest))
        panels["pairs"] = pairs
    return panels


def draw_objective(panels: dict[str, Any], folder: Path) -> str:
    """Draw :func:`objective_panels` as ``OBJECTIVE.png`` in ``folder``; returns its name."""
    plt = pyplot()
    objective, dims, axes, best = panels["objective"], panels["dims"], panels["axes"], panels["best"]
    labels = [difference_label(j) for j in range(dims)]
    caption = panels["caption"]
    if dims == 1:
        fig, ax = plt.subplots(figsize=(7, 4.6))
        if "curves" in panels:
            for y, colour, thick, label in panels["curves"]:
                ax.plot(axes[0], y, color=colour, lw=2.2 if thick else 1.0, label=label)
            ax.legend(fontsize=7, title=f"arm {panels['ratio_arm']} amplitude", title_fontsize=7)
        else:
            ax.plot(axes[0], panels["values"])
        ax.plot(best["phase_differences"][0], best["value"], "r*", ms=12)
        ax.axhline(0, color="k", lw=0.5)
        ax.set_xlabel(labels[0])
        ax.set_ylabel(LABELS[objective])
        ax.grid(alpha=0.3)
    elif dims == 2:
        fig, ax = plt.subplots(figsize=(7, 6.2))
        mesh = _image(ax, axes[0], axes[1], panels["values"], objective)
        fig.colorbar(mesh, ax=ax, label=LABELS[objective])
        ax.contour(axes[0], axes[1], panels["zero"].T, [0.0], colors="k", linewidths=1)
        ax.plot(*best["phase_differences"], "r*", ms=14)
        ax.set_xlabel(labels[0])
        ax.set_ylabel(labels[1])
        ax.set_title(f"{LABELS[objective]}; black lines: v = 0", fontsize=9)
    else:
        pairs = panels["pairs"]
        fig, axs = plt.subplots(2, len(pairs), figsize=(4.4 * len(pairs), 8.6), squeeze=False)
        for col, (i, j, slab, proj, fixed, rest) in enumerate(pairs):
            for row, (img, what) in enumerate(((slab, f"slice at {fixed}"), (proj, f"maximum over {rest}"))):
                ax = axs[row, col]
                mesh = _image(ax, axes[i], axes[j], img, objective)
                fig.colorbar(mesh, ax=ax)
                ax.plot(best["phase_differences"][i], best["phase_differences"][j], "r*", ms=12)
                ax.set_xlabel(labels[i], fontsize=8)
                ax.set_ylabel(labels[j], fontsize=8)
                ax.set_title(what, fontsize=9)
        caption = [
            *caption,
            f"Colour: {LABELS[objective]}; top row: slices through the maximum's grid point,"
            " bottom row: the largest value over the other phase differences.",
        ]
        # fixed margins: a layout pass over a dozen panels and colour bars took half of the sweep's writing
        caption_block(fig, caption, margins=Margins(left=0.55, right=0.6, above=0.35, below=0.5))
        fig.subplots_adjust(wspace=0.5, hspace=0.35)
    if dims <= 2:
        caption_block(fig, caption)
    name = f"{objective}.png"
    fig.savefig(folder / name, dpi=110)
    plt.close(fig)
    return name


def ratio_figure(result: SweepResult, folder: Path, data: dict[str, Any]) -> str:
    """ratios.png: the largest v and e over the phase differences at each amplitude ratio, the maximum starred."""
    assert result.ratios is not None
    plt = pyplot()
    fig, axs = plt.subplots(1, 2, figsize=(9, 4.2))
    phases = tuple(range(len(result.axes)))
    for ax, objective in zip(axs, LABELS, strict=True):
        best = result.maxima[objective]
        ax.plot(result.ratios, getattr(result, objective).max(axis=phases), "o-", ms=4)
        ax.plot(best["ratio"], best["grid_value"], "r*", ms=12)
        ax.set_xlabel(f"amplitude ratio of arm {data['sweep']['ratio_arm']}")
        ax.set_ylabel(f"largest {LABELS[objective]} on the grid")
        ax.grid(alpha=0.3)
    caption_block(fig, [*sweep_caption(data, "velocity")[:2], ratio_caption(data).replace("`", "")])
    fig.savefig(folder / "ratios.png", dpi=110)
    plt.close(fig)
    return "ratios.png"


def ratio_caption(data: dict[str, Any]) -> str:
    """What ratios.png shows (one line, formulas between backticks)."""
    arm = data["sweep"]["ratio_arm"]
    v, e = (data["maxima"][o] for o in ("velocity", "efficiency"))
    return (
        f"The largest `v` and `e` over the phase differences at each amplitude ratio of arm {arm} (the grid's"
        f" values); red stars: the maxima, `v` at ratio {float(v['ratio']):g}, `e` at ratio {float(e['ratio']):g}."
    )


__all__ = ["LABELS", "figures", "ratio_caption", "ratio_figure"]
