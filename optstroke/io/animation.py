"""Animated GIF of a swimmer over a few periods: spheres to scale, arms, and the net displacement."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.io.describe import solve_caption, swimmer_text
from optstroke.io.figures import caption_block, display_model, pyplot, trajectory
from optstroke.io.output import FILE_MODE, check_output_file, mark_gif, note_written
from optstroke.io.problem import problem_from_result
from optstroke.io.results import read_result
from optstroke.physics.stroke import FourierStroke
from optstroke.physics.swimmer import Swimmer


def load_result(path: Path) -> tuple[Swimmer, FourierStroke, dict[str, Any]]:
    """Swimmer, stroke and dictionary of a result.json written by ``solve``."""
    problem = problem_from_result(path)
    assert problem.stroke is not None
    return problem.swimmer, problem.stroke, read_result(path)


def positions(
    swimmer: Swimmer, stroke: FourierStroke, periods: float, frames: int, model: str = "leading"
) -> tuple[np.ndarray, np.ndarray, str]:
    """Times, sphere positions (N, frames) and a note on the model used.

    ``model`` is the model the stroke was solved on; a leading-order stroke of a swimmer with
    eps and delta is drawn on the RPY model (:func:`~optstroke.io.figures.display_model`).
    """
    return trajectory(swimmer, stroke, display_model(model, swimmer.has_scales), periods, frames)


def animation_caption(data: dict[str, Any], note: str) -> list[str]:
    """Title lines of the animation: swimmer, problem and value (for a solve result), and the model drawn."""
    if {"settings", "limits", "objective", "value", "status"} <= data.keys():
        lines = solve_caption(data)
    else:
        lines = [swimmer_text(data["swimmer"])]
    return [*lines, f"drawn on the {note}; spheres to scale (radius a_i = 2 delta R_i / 3)"]


def animate(result_path: Path, out: Path, periods: float = 3.0, fps: int = 20, force: bool = False) -> Path:
    """Write an animated GIF of the swimmer of ``result_path`` to ``out`` (atomically)."""
    from matplotlib.animation import FuncAnimation, PillowWriter
    from matplotlib.patches import Circle

    if out.suffix.lower() != ".gif":
        raise ProblemError("--out", f"{out}: the animation is written as GIF; give a file name ending in .gif")
    from optstroke.io.tree_animation import animate_tree, is_tree_result

    if is_tree_result(result_path):  # a swimmer in 3D
        return animate_tree(result_path, out, periods, fps, force)
    swimmer, stroke, data = load_result(result_path)
    check_output_file(out, force, [(result_path, "the result file")])  # before any work
    frames = int(max(10, min(600, periods * 40)))
    tau, x, note = positions(swimmer, stroke, periods, frames, str(data.get("model", "leading")))
    delta = swimmer.delta if swimmer.delta is not None else 0.1
    radii = (2 * delta / 3) * swimmer.radius_array
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9, 3.6))
    span = float(x.max() - x.min())
    ax.set_xlim(x.min() - radii.max() - 0.1 * span, x.max() + radii.max() + 0.1 * span)
    ax.set_ylim(-0.3 * span - radii.max(), 0.25 * span + radii.max())
    ax.set_aspect("equal")
    ax.set_yticks([])
    ax.set_xlabel("x (units of the mean arm L)")
    (arms,) = ax.plot([], [], "k-", lw=2, zorder=1)
    circles = [Circle((x[i, 0], 0.0), radii[i], fc=f"C{i % 10}", ec="k", zorder=2) for i in range(swimmer.n_spheres)]
    for c in circles:
        ax.add_patch(c)
    centre0 = float(swimmer.radius_array @ x[:, 0] / swimmer.rho)
    ax.axvline(centre0, color="gray", ls=":", lw=1)
    (marker,) = ax.plot([], [], "rv", ms=8)
    caption_block(fig, animation_caption(data, note), fontsize=7.5)
    fig.subplots_adjust(bottom=0.22)
    text = fig.text(0.01, 0.01, "", va="bottom", fontsize=8)

    def draw(frame: int) -> list[Any]:
        xs = x[:, frame]
        arms.set_data(xs, np.zeros_like(xs))
        for c, xi in zip(circles, xs, strict=True):
            c.center = (xi, 0.0)
        centre = float(swimmer.radius_array @ xs / swimmer.rho)
        marker.set_data([centre], [0.2 * span])
        text.set_text(
            f"t = {tau[frame] / (2 * np.pi):.2f} periods; red marker: the drag-weighted centre, moved"
            f" {centre - centre0:+.4f} L from its start (dotted line)"
        )
        return [arms, marker, text, *circles]

    anim = FuncAnimation(fig, draw, frames=frames, blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".gif", dir=out.parent)
    os.close(fd)
    try:
        anim.save(tmp, writer=PillowWriter(fps=fps))
        mark_gif(Path(tmp))  # so that --force may replace it later
        check_output_file(out, force, [(result_path, "the result file")])  # nothing foreign arrived meanwhile
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, out)
        note_written(out)  # e.g. animation.gif inside the folder that solve wrote
    finally:
        Path(tmp).unlink(missing_ok=True)
        plt.close(fig)
    return out
