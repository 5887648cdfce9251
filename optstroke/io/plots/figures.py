"""Figures of a solve (PNG, matplotlib with the Agg backend, imported lazily).

Arm oscillations, the loop in shape space and the sphere positions; titles and captions come
from :mod:`optstroke.io.describe` (issue 10, item 4). Positions: physics notes, "Finite-amplitude model".
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from optstroke.io.describe import model_label
from optstroke.physics.hydro import registry
from optstroke.physics.line.leading_order import velocity_coefficient
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, sample_times


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


TAU_LABEL = r"$\tau = \omega t$ (rad; one period is $2\pi$)"


def wrap_lines(fig: Any, lines: list[str], fontsize: float = 8.5) -> list[str]:
    """Caption lines wrapped to the width of the figure (15 characters an inch at 8.5 pt)."""
    import textwrap

    width = max(40, int(fig.get_figwidth() * 15 * 8.5 / fontsize))
    return [w for line in lines for w in textwrap.wrap(line, width)]


@dataclass(frozen=True)
class Margins:
    """Room around the grid of axes, in inches, besides the caption: a fixed layout, without a layout pass.

    A layout engine (``tight_layout``) draws every text once more to measure it, which cost about half
    of each figure's time; the figures of a solve know their labels and fonts, so their margins are fixed.
    """

    left: float = 0.9
    right: float = 0.25
    above: float = 0.4
    below: float = 0.6


def legend_width(labels: list[str], fontsize: float) -> float:
    """Inches taken by a legend of ``labels`` beside the axes (handle, padding and the longest line)."""
    chars = max((len(line) for label in labels for line in label.split("\n")), default=0)
    return (0.62 * chars + 5.0) * fontsize / 72


def caption_block(
    fig: Any, lines: list[str], top: bool = True, fontsize: float = 8.5, margins: Margins | None = None
) -> None:
    """Write caption lines (wrapped) at the top or the bottom of a figure and make room for them.

    With ``margins`` the axes are placed at once (:class:`Margins`); otherwise ``tight_layout`` measures.
    """
    wrapped = wrap_lines(fig, lines, fontsize)
    height = (len(wrapped) * 1.35 * fontsize + 6) / (72 * fig.get_figheight())
    if top:
        fig.text(0.01, 0.995, "\n".join(wrapped), ha="left", va="top", fontsize=fontsize)
    else:
        fig.text(0.01, 0.005, "\n".join(wrapped), ha="left", va="bottom", fontsize=fontsize)
    if margins is None:
        fig.tight_layout(rect=(0, 0, 1, 1 - height) if top else (0, height, 1, 1))
        return
    w, h = fig.get_figwidth(), fig.get_figheight()
    fig.subplots_adjust(
        left=margins.left / w,
        right=1 - margins.right / w,
        top=1 - margins.above / h - (height if top else 0.0),
        bottom=margins.below / h + (0.0 if top else height),
    )


def colours(n: int) -> list[Any]:
    """``n`` distinct line colours in order: matplotlib's ten up to 10, else evenly spaced on ``turbo``.

    Cycling the ten default colours would give arm 1 and arm 11 the same blue.
    """
    if n <= 10:
        return [f"C{i}" for i in range(n)]
    from matplotlib import colormaps

    return [colormaps["turbo"](x) for x in np.linspace(0.05, 0.95, n)]


def arms_figure(
    stroke: FourierStroke,
    path: Path | BinaryIO,
    caption: list[str] | None = None,
    amplitude: np.ndarray | None = None,
    rate: np.ndarray | None = None,
) -> None:
    """Arm oscillations ``lt_alpha(tau)`` and their rates over one period, with the limits dashed.

    ``caption``: the lines of :func:`optstroke.io.describe.solve_caption` (swimmer, problem, value).
    """
    plt = pyplot()
    tau = sample_times(721)
    lt, dlt = stroke.evaluate(tau)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 6.2), sharex=True)
    for a, colour in enumerate(colours(stroke.n_arms)):
        ax1.plot(tau, lt[a], color=colour, label=f"arm {a + 1}")
        ax2.plot(tau, dlt[a], color=colour)
    for ax, bound, name in ((ax1, amplitude, "amplitude"), (ax2, rate, "rate")):
        if bound is not None and np.allclose(bound, bound[0]):
            ax.axhline(bound[0], color="k", ls="--", lw=0.7, label="limits" if name == "amplitude" else None)
            ax.axhline(-bound[0], color="k", ls="--", lw=0.7)
    ax1.set_ylabel(r"$\tilde l_\alpha$ (units of $\varepsilon L$)")
    ax2.set_ylabel(r"$d\tilde l_\alpha/d\tau$")
    ax2.set_xlabel(TAU_LABEL)
    ax2.set_xlim(0, 2 * np.pi)
    title = r"arm oscillations $l_\alpha = L_\alpha + \varepsilon\,\tilde l_\alpha(\tau)$"
    right = 0.25
    if stroke.n_arms <= 12:
        ax1.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
        right = legend_width([f"arm {stroke.n_arms}", "limits"], 8) + 0.15
    else:  # a legend of dozens of arms would not fit beside the plot
        title += f" ({stroke.n_arms} arms, colours in arm order; limits dashed)"
    ax1.set_title(title, fontsize=9)
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    caption_block(fig, caption or ["arm oscillations over one period"], margins=Margins(right=right, above=0.4))
    fig.savefig(path, dpi=120)
    plt.close(fig)


@dataclass(frozen=True)
class LoopAxes:
    """Coordinates of a loop in shape space and what they are.

    ``directions`` holds the unit vectors (rows) onto which the arm oscillations are projected;
    ``share`` the fraction of the oscillation's variance that the two directions carry.
    """

    x: np.ndarray
    y: np.ndarray
    xlabel: str
    ylabel: str
    directions: np.ndarray
    share: float


def loop_axes(stroke: FourierStroke) -> LoopAxes:
    """The loop in shape space: the two arms (N = 3) or the first two principal directions."""
    lt, _ = stroke.evaluate(sample_times(721))
    if stroke.n_arms == 2:
        return LoopAxes(lt[0], lt[1], r"$\tilde l_1$ (arm 1)", r"$\tilde l_2$ (arm 2)", np.eye(2), 1.0)
    centred = lt - lt.mean(axis=1, keepdims=True)
    u, sv, _ = np.linalg.svd(centred, full_matrices=False)
    u = u[:, :2] * np.sign(u[np.argmax(np.abs(u[:, :2]), axis=0), [0, 1]])  # largest entry positive
    proj = u.T @ centred
    share = float((sv[:2] ** 2).sum() / max((sv**2).sum(), 1e-300))
    return LoopAxes(proj[0], proj[1], r"$d_1 \cdot \tilde l$", r"$d_2 \cdot \tilde l$", u.T, share)


def loop_caption(stroke: FourierStroke) -> str:
    """What the loop's axes and arrow mean (the directions d1, d2 spelt out for N > 3)."""
    axes = loop_axes(stroke)
    arrow = "The arrow starts at tau = 0 and points the way the loop is run as tau grows."
    if stroke.n_arms == 2:
        return f"Axes: the oscillations lt_1, lt_2 of arms 1 and 2 (units of eps L). {arrow}"
    d1, d2 = (", ".join(f"{x:+.2f}" for x in d) for d in axes.directions)
    return (
        f"Axes: projections of lt = (lt_1, ..., lt_{stroke.n_arms}) onto its two principal directions"
        f" (largest variance over the period), d1 = ({d1}), d2 = ({d2}); they carry {100 * axes.share:.1f} %"
        f" of the variance. {arrow}"
    )


def loop_figure(
    strokes: list[tuple[str, FourierStroke]],
    path: Path | BinaryIO,
    caption: list[str] | None = None,
    square: bool = False,
) -> None:
    """Loops of one or several strokes in shape space; the caption defines the axes and the arrow."""
    plt = pyplot()
    from matplotlib.ticker import MaxNLocator

    fig, ax = plt.subplots(figsize=(6.4, 6.4))
    labels = [label for label, _ in strokes]
    for (label, stroke), colour in zip(strokes, colours(len(strokes)), strict=True):
        loop = loop_axes(stroke)
        ax.plot(loop.x, loop.y, color=colour, label=label)
        ax.annotate("", xy=(loop.x[12], loop.y[12]), xytext=(loop.x[0], loop.y[0]), arrowprops={"arrowstyle": "->"})
    if square:
        ax.plot([-1, 1, 1, -1, -1], [-1, -1, 1, 1, -1], "k--", lw=0.8, label="square (2/pi)")
        labels.append("square (2/pi)")
    ax.set_xlabel(loop.xlabel)
    ax.set_ylabel(loop.ylabel)
    ax.set_aspect("equal")
    for axis in (ax.xaxis, ax.yaxis):  # not nine labels like -0.75 touching each other
        axis.set_major_locator(MaxNLocator(nbins=6, steps=[1, 2, 5, 10]))
    ax.grid(alpha=0.3)
    right = 0.3
    if len(strokes) > 1 or square:
        ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
        right = legend_width(labels, 8) + 0.2
    ax.set_title("loop in shape space", fontsize=9)
    lines = list(caption or [])
    caption_block(fig, [*lines, loop_caption(strokes[-1][1])], top=False, margins=Margins(right=right, above=0.4))
    fig.savefig(path, dpi=120)
    plt.close(fig)


def display_model(model: str, has_scales: bool) -> str:
    """The model a trajectory is drawn on: the solved one; the default model for a leading-order solve with eps
    and delta (:func:`~optstroke.physics.hydro.registry.hydro_model_of`).

    Without eps and delta only the leading-order kinematics can be drawn (``leading``).
    """
    if model == registry.LEADING and not has_scales:
        return model
    return registry.hydro_model_of(model)


def leading_order_positions(
    swimmer: Swimmer, stroke: FourierStroke, periods: float = 3.0, points: int = 600
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Sphere positions ``X_i + eps (B lt)_i + eps^2 delta v tau`` at leading order.

    Uses the swimmer's eps and delta, or 0.1 each for display when they are not given.
    """
    eps = swimmer.eps or 0.1
    delta = swimmer.delta or 0.1
    tau = np.linspace(0, 2 * np.pi * periods, points)
    lt, _ = stroke.evaluate(tau)
    v = float(velocity_coefficient(swimmer, stroke))
    mean = np.concatenate([[0.0], np.cumsum(swimmer.arm_array)])
    x = mean[:, None] + eps * (swimmer.oscillation_map @ lt) + eps**2 * delta * v * tau[None, :]
    return tau, x, eps, delta


def trajectory(
    swimmer: Swimmer, stroke: FourierStroke, model: str, periods: float, points: int
) -> tuple[np.ndarray, np.ndarray, str]:
    """Times, sphere positions (N, points) and a note naming the model they were computed on.

    ``model`` comes from :func:`display_model`.
    """
    if model != "leading":
        from optstroke.physics.line.exact import trajectories

        tau, x = trajectories(swimmer, stroke, periods, model, points)
        return tau, x, f"{model_label(model)}, eps = {swimmer.eps:g}, delta = {swimmer.delta:g}"
    tau, x, eps, delta = leading_order_positions(swimmer, stroke, periods, points)
    return tau, x, f"leading-order kinematics, drawn at eps = {eps:g}, delta = {delta:g} (not given)"


def positions_figure(
    swimmer: Swimmer,
    stroke: FourierStroke,
    path: Path | BinaryIO,
    periods: float = 3.0,
    model: str = "leading",
    caption: list[str] | None = None,
) -> str:
    """Sphere positions over a few periods on ``display_model(model, ...)``; returns the model used."""
    plt = pyplot()
    shown = display_model(model, swimmer.has_scales)
    tau, x, note = trajectory(swimmer, stroke, shown, periods, 400)
    fig, ax = plt.subplots(figsize=(8.4, 5.2))
    many = swimmer.n_spheres > 12  # a legend of dozens of spheres would not fit beside the plot
    for i, colour in enumerate(colours(swimmer.n_spheres)):
        ax.plot(tau / (2 * np.pi), x[i] - x[i, 0], color=colour, label=None if many else f"sphere {i + 1}")
    centroid = (swimmer.radius_array @ x) / swimmer.rho
    ax.plot(tau / (2 * np.pi), centroid - centroid[0], "k", lw=2, label="drag-weighted\ncentre")
    ax.set_xlabel(r"$t/T = \tau / 2\pi$ (periods)")
    ax.set_ylabel(r"$x_i(t) - x_i(0)$ (units of the mean arm $L$)")
    ax.set_title(f"sphere positions on the {note}" + (", colours in sphere order" if many else ""), fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    names = ["drag-weighted\ncentre"] + ([] if many else [f"sphere {swimmer.n_spheres}"])
    caption_block(fig, list(caption or []), margins=Margins(right=legend_width(names, 7) + 0.15))
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return shown


def design_figure(swimmers: list[tuple[str, Swimmer]], path: Path | BinaryIO, title: str, note: str = "") -> None:
    """Swimmers drawn to scale at rest, one row each: spheres of radius ``(2 delta / 3) R_i`` at the mean positions.

    Lengths are in units of the mean arm L. Without ``delta`` the spheres are drawn at
    ``delta = 0.3``, or smaller so that neighbours do not overlap (the leading order holds for any
    small delta; the figure says which).
    """
    plt = pyplot()
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=(8, 1.6 + 1.2 * len(swimmers)))
    given = all(sw.delta is not None for _, sw in swimmers)
    # without delta: 0.3, or less so that no two neighbours overlap in the drawing
    shown = min(
        [0.3]
        + [0.9 * 1.5 * float(np.min(sw.arm_array / (sw.radius_array[:-1] + sw.radius_array[1:]))) for _, sw in swimmers]
    )
    ys, labels, width = [], [], 0.0
    for row, (label, swimmer) in enumerate(swimmers):
        delta = swimmer.delta if swimmer.delta is not None else shown
        y = -1.3 * row
        x = np.concatenate([[0.0], np.cumsum(swimmer.arm_array)])
        width = max(width, float(x[-1]))
        a = (2.0 * delta / 3.0) * swimmer.radius_array
        ax.plot([x[0], x[-1]], [y, y], color="0.4", lw=1.5, zorder=1)
        for i, (xi, ai) in enumerate(zip(x, a, strict=True)):
            ax.add_patch(Circle((xi, y), ai, color=f"C{row}", alpha=0.8, zorder=2))
            ax.text(xi, y - max(a) - 0.08, f"{swimmer.radii[i]:.3g}", ha="center", va="top", fontsize=7)
        for alpha in range(swimmer.n_arms):
            ax.text(
                (x[alpha] + x[alpha + 1]) / 2,
                y + max(a) + 0.06,
                f"{swimmer.arms[alpha]:.3g}",
                ha="center",
                va="bottom",
                fontsize=7,
                color="0.3",
            )
        ys.append(y)
        labels.append(label)
    ax.set_aspect("equal")
    ax.set_xlim(-0.6, width + 0.6)
    ax.set_ylim(-1.3 * (len(swimmers) - 1) - 0.75, 0.75)
    ax.set_yticks(ys, labels, fontsize=8)
    ax.set_xlabel("position at rest (units of the mean arm L); numbers: R_i below, L_alpha above", fontsize=8)
    ax.set_title(title, fontsize=9)
    scale = "sphere radii (2 delta/3) R_i" + ("" if given else f" drawn at delta = {shown:.3g} (delta not given)")
    caption_block(fig, [f"{scale}. {note}"], top=False, fontsize=7)  # wrapped: a long list of active bounds
    fig.savefig(path, dpi=120)
    plt.close(fig)
