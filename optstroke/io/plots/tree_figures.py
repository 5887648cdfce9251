"""Figures of a tree swimmer (PNG): the swimmer at rest in 3D to scale, the path and orientation, the arm strokes.

Every figure names the swimmer, model, objective, limits and value (:func:`tree_caption`).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.io.describe import limits_text, model_label
from optstroke.io.plots.figures import arms_figure, caption_block, pyplot
from optstroke.optimise.core.limits import Limits
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.tree.geometry import TreeSwimmer
from optstroke.physics.tree.screw import HELIX, STRAIGHT, Screw, screw_of


def tree_swimmer_text(swimmer: Mapping[str, Any]) -> str:
    """``tree of 4 spheres and 1 hub on 4 arms, eps = 0.05, delta = 0.05``."""
    radii = swimmer["radii"]
    hubs = sum(1 for r in radii if r == 0)
    text = (
        f"tree of {len(radii) - hubs} spheres and {hubs} hub{'s' if hubs != 1 else ''} on {len(swimmer['arms'])} arms"
    )
    if swimmer.get("eps") is not None:
        text += f", eps = {float(swimmer['eps']):g}"
    if swimmer.get("delta") is not None:
        text += f", delta = {float(swimmer['delta']):g}"
    return text


def tree_caption(data: Mapping[str, Any]) -> list[str]:
    """Swimmer; model, objective, K and limits; value and status (a result.json of a tree solve)."""
    settings = data["settings"]
    model = model_label(data["model"])
    forms = f" (forms: {data['forms_model']} at the swimmer's delta)" if data["model"] == "leading" else ""
    task = f"{data['objective_label']}, K = {settings['harmonics']}"
    limits = "limits " + limits_text(data["limits"], data.get("constraint_check"))
    value = f"value {float(data['value']):.6g}: {data['value_meaning']}"
    return [
        tree_swimmer_text(data["swimmer"]),
        f"{model}{forms}: {task}; {limits}",
        f"{value}; status {data['status']}",
    ]


def _sphere(ax: Any, centre: np.ndarray, radius: float, colour: str) -> None:
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, 24), np.linspace(0, np.pi, 12))
    x = centre[0] + radius * np.cos(u) * np.sin(v)
    y = centre[1] + radius * np.sin(u) * np.sin(v)
    z = centre[2] + radius * np.cos(v)
    ax.plot_surface(x, y, z, color=colour, alpha=0.85, linewidth=0, shade=True)


def _equal_box(ax: Any, points: np.ndarray, pad: float = 0.0) -> None:
    low, high = points.min(axis=0) - pad, points.max(axis=0) + pad
    centre, half = (low + high) / 2, max(float(np.max(high - low)) / 2, 1e-12)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def swimmer_figure(tree: TreeSwimmer, path: Path, caption: list[str]) -> None:
    """The swimmer at rest in 3D, to scale: spheres of radius ``2 delta R / 3``, arms with directions, hubs, ``o``."""
    plt = pyplot()
    fig = plt.figure(figsize=(7.0, 6.6))
    ax = fig.add_subplot(projection="3d")
    ax.view_init(elev=22, azim=-40)
    x = tree.rest_positions
    a = (2.0 * tree.delta / 3.0) * np.asarray(tree.radii) if tree.delta is not None else 0.06 * np.asarray(tree.radii)
    for k, parent in enumerate(tree.parents or ()):
        p, c = x[parent], x[k + 1]
        ax.plot(*np.column_stack([p, c]), color="0.35", linewidth=2.0)
        mid = p + 0.55 * (c - p)
        d = tree.direction_array[k] * 0.18
        ax.quiver(*mid, *d, color="tab:red", arrow_length_ratio=0.4, linewidth=1.2)
        ax.text(*(p + 0.5 * (c - p)), f" {k + 1}", fontsize=8, color="tab:red")
    colours = plt.get_cmap("tab10")
    for i, r in enumerate(tree.radii):
        if r > 0:
            _sphere(ax, x[i], float(a[i]), colours(i % 10))
        else:
            ax.scatter(*x[i], color="black", s=18, marker="s")
            ax.text(*x[i], "  hub", fontsize=8)
    o = tree.reference_point
    ax.scatter(*o, color="black", marker="x", s=40)
    ax.text(*o, "  o", fontsize=9)
    _equal_box(ax, x, pad=float(np.max(a)) + 0.05)
    ax.set_xlabel("x (units of L)")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.set_title("swimmer at rest, to scale (red: arm directions; x: reference point o)", fontsize=9)
    caption_block(fig, caption)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def motion_periods(g_one: np.ndarray, screw: Screw, most: int = 1_000_000) -> int:
    """Periods that show the net motion: one full turn when the body rotates (the screw's rule for a rotation),
    else a drift 5x the wiggle."""
    c = g_one[:, :3, 3]
    span = float(np.max(np.ptp(c, axis=0)))
    drift = float(np.linalg.norm(c[-1] - c[0]))
    if screw.angle > 0:
        return int(min(most, max(4, np.ceil(2 * np.pi / screw.angle))))
    if drift > 0:
        return int(min(most, max(4, np.ceil(5.0 * span / drift))))
    return 4


def screw_text(screw: Screw) -> str:
    """The motion over many periods in two lines of words, e.g. ``o goes on a helix of radius 0.0245 L and pitch
    6.2e-06 L about (0.02, -0.59, -0.81);`` and ``per period the body turns 0.2 deg and o drifts 3.5e-09 L``."""
    turn = f"the body turns {np.degrees(screw.angle):.3g} deg"
    if screw.kind == STRAIGHT:
        return f"over many periods o goes on a straight line;\nper period o drifts {screw.along_axis:.3g} L" + (
            f" and {turn} about it" if screw.angle > 0 else " and the body does not turn"
        )
    assert screw.axis is not None
    axis = "(" + ", ".join(f"{x:.2g}" for x in screw.axis) + ")"
    shape = f"over many periods o goes on a {screw.kind} of radius {screw.radius:.3g} L"
    if screw.kind == HELIX:
        drift = f"o drifts {screw.along_axis:.3g} L along it"
        return f"{shape} and pitch {screw.pitch:.3g} L about {axis};\nper period {turn} and {drift}"
    return f"{shape} about {axis};\nper period {turn}, with no drift along the axis"


def stroboscopic(g_period: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """``g(2 pi)^k`` (len(periods), 4, 4) for real ``k``: ``expm(k logm(g(2 pi)))``."""
    import scipy.linalg

    log = np.real(scipy.linalg.logm(g_period))
    return np.stack([scipy.linalg.expm(k * log) for k in periods])


def path_figure(tree: TreeSwimmer, stroke: FourierStroke, model: str, path: Path, caption: list[str]) -> None:
    """The reference point's path: during a few periods, and at period ends until the net motion shows (SE(3))."""
    from optstroke.physics.tree.exact import tree_motion

    plt = pyplot()
    _, one = tree_motion(tree, stroke, model, periods=1, steps_per_period=128)
    screw = screw_of(one[-1])
    periods = motion_periods(one, screw)
    strobe = stroboscopic(one[-1], np.linspace(0.0, periods, 241))
    _, g = tree_motion(tree, stroke, model, periods=min(periods, 3), steps_per_period=128)
    c, s_c = g[:, :3, 3], strobe[:, :3, 3]
    fig = plt.figure(figsize=(7.0, 6.8))
    ax = fig.add_subplot(projection="3d")
    ax.plot(*c.T, color="tab:blue", linewidth=0.7, alpha=0.6, label=f"o during the first {min(periods, 3)} periods")
    ax.plot(*s_c.T, color="navy", linewidth=1.4, label=f"o at period ends, {periods} periods")
    ax.legend(loc="upper left", fontsize=8)
    pts = np.concatenate([c, s_c])
    span = max(float(np.max(np.ptp(pts, axis=0))), 1e-12)
    for n in np.linspace(0, strobe.shape[0] - 1, 9).round().astype(int):
        for j, colour in enumerate(("tab:red", "tab:green", "tab:purple")):
            axis = strobe[n, :3, j] * 0.12 * span
            ax.quiver(*s_c[n], *axis, color=colour, arrow_length_ratio=0.2, linewidth=1.0)
    ax.scatter(*c[0], color="black", s=15)
    _equal_box(ax, pts, pad=0.15 * span)
    ax.set_xlabel("x (units of L)")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    ax.set_title(
        f"{model_label(model)}: path of the reference point o (start: black dot); body axes x, y, z (red,"
        f" green, purple) at 9 period ends;\n{screw_text(screw)}",
        fontsize=8.5,
    )
    caption_block(fig, caption)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def tree_solution_figures(
    data: Mapping[str, Any],
    tree: TreeSwimmer,
    stroke: FourierStroke,
    limits: Limits,
    folder: Path,
    parts: tuple[str, ...] = ("swimmer", "arms", "path"),
) -> None:
    """``swimmer.png``, ``arms.png`` and (with eps and delta) ``path.png`` of a tree solve into ``folder``.

    ``parts`` names the figures to draw (the solve draws ``path`` in a child beside the others).
    """
    caption = tree_caption(data)
    if "swimmer" in parts:
        swimmer_figure(tree, folder / "swimmer.png", caption)
    if "arms" in parts:
        arms_figure(stroke, folder / "arms.png", caption, limits.amplitude, limits.rate)
    if "path" in parts and tree.has_scales:
        model = data["model"] if data["model"] != "leading" else data["forms_model"]
        path_figure(tree, stroke, model, folder / "path.png", caption)
