"""Figures (PNG, matplotlib with the Agg backend, imported lazily)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from optstroke.physics.leading_order import velocity_coefficient
from optstroke.physics.stroke import FourierStroke, sample_times
from optstroke.physics.swimmer import Swimmer


def pyplot() -> Any:
    """``matplotlib.pyplot`` on the non-interactive Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def arms_figure(stroke: FourierStroke, path: Path, title: str = "") -> None:
    """Arm oscillations ``lt_alpha(tau)`` and their rates over one period."""
    plt = pyplot()
    tau = sample_times(721)
    lt, dlt = stroke.evaluate(tau)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for a in range(stroke.n_arms):
        ax1.plot(tau, lt[a], label=f"arm {a + 1}")
        ax2.plot(tau, dlt[a])
    ax1.set_ylabel(r"$\tilde l_\alpha$")
    ax2.set_ylabel(r"$d\tilde l_\alpha/d\tau$")
    ax2.set_xlabel(r"$\tau$")
    ax1.legend(ncol=min(stroke.n_arms, 5), fontsize=8)
    ax1.set_title(title or "arm oscillations over one period")
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def loop_axes(stroke: FourierStroke) -> tuple[np.ndarray, np.ndarray, str, str]:
    """The loop in shape space: the two arms (N = 3) or the first two principal directions."""
    lt, _ = stroke.evaluate(sample_times(721))
    if stroke.n_arms == 2:
        return lt[0], lt[1], r"$\tilde l_1$", r"$\tilde l_2$"
    centred = lt - lt.mean(axis=1, keepdims=True)
    u, _, _ = np.linalg.svd(centred, full_matrices=False)
    proj = u[:, :2].T @ centred
    return proj[0], proj[1], "principal direction 1", "principal direction 2"


def loop_figure(strokes: list[tuple[str, FourierStroke]], path: Path, title: str = "", square: bool = False) -> None:
    """Loops of one or several strokes in shape space."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 5.5))
    for label, stroke in strokes:
        x, y, xl, yl = loop_axes(stroke)
        ax.plot(x, y, label=label)
        ax.annotate("", xy=(x[10], y[10]), xytext=(x[0], y[0]), arrowprops={"arrowstyle": "->"})
    if square:
        ax.plot([-1, 1, 1, -1, -1], [-1, -1, 1, 1, -1], "k--", lw=0.8, label="square (2/pi)")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    ax.set_aspect("equal")
    ax.grid(alpha=0.3)
    if len(strokes) > 1 or square:
        ax.legend(fontsize=8)
    ax.set_title(title or "loop in shape space")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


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


def positions_figure(swimmer: Swimmer, stroke: FourierStroke, path: Path, periods: float = 3.0) -> None:
    """Sphere positions over a few periods (exact friction model when eps and delta are given)."""
    plt = pyplot()
    if swimmer.has_scales:
        from optstroke.physics.finite_amplitude import trajectories

        tau, x = trajectories(swimmer, stroke, periods, "friction", 400)
        note = f"friction model, eps = {swimmer.eps:g}, delta = {swimmer.delta:g}"
    else:
        tau, x, eps, delta = leading_order_positions(swimmer, stroke, periods)
        note = f"leading order, shown at eps = {eps:g}, delta = {delta:g}"
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for i in range(swimmer.n_spheres):
        ax.plot(tau / (2 * np.pi), x[i] - x[i, 0], label=f"sphere {i + 1}")
    centroid = (swimmer.radius_array @ x) / swimmer.rho
    ax.plot(tau / (2 * np.pi), centroid - centroid[0], "k", lw=2, label="drag-weighted centre")
    ax.set_xlabel("time (periods)")
    ax.set_ylabel("displacement from start (units of L)")
    ax.set_title(f"sphere positions ({note})", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def design_figure(swimmers: list[tuple[str, Swimmer]], path: Path, title: str, note: str = "") -> None:
    """Swimmers drawn to scale at rest, one row each: spheres of radius ``(2 delta / 3) R_i`` at the mean positions.

    Lengths are in units of the mean arm L. Without ``delta`` the spheres are drawn at
    ``delta = 0.3``, or smaller so that neighbours do not overlap (the leading order holds for any
    small delta; the figure says which).
    """
    plt = pyplot()
    from matplotlib.patches import Circle

    fig, ax = plt.subplots(figsize=(8, 1.2 + 1.2 * len(swimmers)))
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
    fig.text(0.01, 0.01, f"{scale}. {note}", fontsize=7, ha="left", va="bottom")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(path, dpi=120)
    plt.close(fig)
