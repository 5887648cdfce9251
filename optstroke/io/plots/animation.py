"""Animated GIF of a swimmer over a few periods: spheres to scale, arms, and the net displacement."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.errors import ProblemError
from optstroke.io.describe import solve_caption, swimmer_text
from optstroke.io.output import FILE_MODE, check_output_file, mark_gif, note_written
from optstroke.io.plots.figures import caption_block, display_model, trajectory
from optstroke.io.problem import problem_from_result
from optstroke.io.results import read_result
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke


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
    eps and delta is drawn on the RPY model (:func:`~optstroke.io.plots.figures.display_model`).
    """
    return trajectory(swimmer, stroke, display_model(model, swimmer.has_scales), periods, frames)


def animation_caption(data: dict[str, Any], note: str) -> list[str]:
    """Title lines of the animation: swimmer, problem and value (for a solve result), and the model drawn."""
    if {"settings", "limits", "objective", "value", "status"} <= data.keys():
        lines = solve_caption(data)
    else:
        lines = [swimmer_text(data["swimmer"])]
    return [*lines, f"drawn on the {note}; spheres to scale (radius a_i = 2 delta R_i / 3)"]


def drift_magnification(x: np.ndarray, weights: np.ndarray, length: float) -> tuple[float, float]:
    """The net drift of the drag-weighted centre over the run and the factor that shows it.

    The drift is of order ``eps^2 delta`` while the arms move by ``eps``: drawn to scale it is invisible.
    The factor (1, 2 or 5 times a power of ten, at least 1) makes the drawn drift about a third of the
    swimmer's length ``length``. Returns ``(drift, factor)``.
    """
    centre = weights @ x / weights.sum()
    drift = float(centre[-1] - centre[0])
    if abs(drift) < 1e-300:
        return drift, 1.0
    wanted = 0.35 * length / abs(drift)
    if wanted <= 1.0:
        return drift, 1.0
    exponent = np.floor(np.log10(wanted))
    mantissa = max(m for m in (1.0, 2.0, 5.0) if m * 10**exponent <= wanted)
    return drift, float(mantissa * 10**exponent)


def magnified(tau: np.ndarray, x: np.ndarray, drift: float, factor: float) -> np.ndarray:
    """Positions with the mean drift (linear in time over the run) stretched ``factor`` times."""
    span = tau[-1] - tau[0]
    trend = drift * (tau - tau[0]) / span if span > 0 else 0.0 * tau
    return x + (factor - 1.0) * trend[None, :]


def animate(result_path: Path, out: Path, periods: float = 3.0, fps: int = 20, force: bool = False) -> Path:
    """Write an animated GIF of the swimmer of ``result_path`` to ``out`` (atomically).

    The static parts (axes, caption, start line) are drawn once; each frame restores them and draws only
    the spheres, arms, centre marker and time (blitting on the Agg canvas). The mean drift of the swimmer
    is magnified (:func:`drift_magnification`) and the figure says by how much.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle
    from PIL import Image

    from optstroke.io.plots.figures import colours

    if out.suffix.lower() != ".gif":
        raise ProblemError("--out", f"{out}: the animation is written as GIF; give a file name ending in .gif")
    from optstroke.io.plots.tree_animation import animate_tree, is_tree_result

    if is_tree_result(result_path):  # a swimmer in 3D
        return animate_tree(result_path, out, periods, fps, force)
    swimmer, stroke, data = load_result(result_path)
    check_output_file(out, force, [(result_path, "the result file")])  # before any work
    frames = int(max(10, min(600, periods * 40)))
    tau, x_true, note = positions(swimmer, stroke, periods, frames, str(data.get("model", "leading")))
    drift, factor = drift_magnification(x_true, swimmer.radius_array, float(np.sum(swimmer.arm_array)))
    x = magnified(tau, x_true, drift, factor)
    delta = swimmer.delta if swimmer.delta is not None else 0.1
    radii = (2 * delta / 3) * swimmer.radius_array
    fig = Figure(figsize=(9, 3.6), dpi=100)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()  # an Axes (matplotlib 3.8's stubs type fig.subplots() as a union)
    span = float(x.max() - x.min())
    ax.set_xlim(x.min() - radii.max() - 0.1 * span, x.max() + radii.max() + 0.1 * span)
    ax.set_ylim(-0.3 * span - radii.max(), 0.25 * span + radii.max())
    ax.set_aspect("equal")
    ax.set_yticks([])
    ax.set_xlabel("x (units of the mean arm L)")
    (arms,) = ax.plot([], [], "k-", lw=2, zorder=1, animated=True)
    circles = [
        Circle((x[i, 0], 0.0), radii[i], fc=colour, ec="k", zorder=2, animated=True)
        for i, colour in enumerate(colours(swimmer.n_spheres))
    ]
    for c in circles:
        ax.add_patch(c)
    weights = swimmer.radius_array / swimmer.rho
    centre0 = float(weights @ x[:, 0])
    ax.axvline(centre0, color="gray", ls=":", lw=1)
    (marker,) = ax.plot([], [], "rv", ms=8, animated=True)
    how = (
        f"the mean drift is drawn {factor:g} times magnified (to scale it is {abs(drift):.3g} L over"
        f" {periods:g} periods); arm oscillations to scale"
        if factor > 1
        else f"drawn to scale: the drift is {abs(drift):.3g} L over {periods:g} periods"
    )
    caption_block(fig, [*animation_caption(data, note), how], fontsize=7.5)
    fig.subplots_adjust(bottom=0.22)
    fig.text(0.01, 0.05, "red marker: the drag-weighted centre; dotted line: where it started", va="bottom", fontsize=8)
    clock = fig.text(0.01, 0.01, "", va="bottom", fontsize=8, animated=True)
    canvas.draw()  # everything static, once
    background = canvas.copy_from_bbox(fig.bbox)
    images = []
    centres = weights @ x_true
    for frame in range(frames):
        canvas.restore_region(background)
        xs = x[:, frame]
        arms.set_data(xs, np.zeros_like(xs))
        for c, xi in zip(circles, xs, strict=True):
            c.center = (xi, 0.0)
        marker.set_data([float(weights @ xs)], [0.2 * span])
        clock.set_text(
            f"t = {tau[frame] / (2 * np.pi):.2f} periods; the centre has moved {centres[frame] - centres[0]:+.4f} L"
            + (f" (drawn x{factor:g})" if factor > 1 else "")
        )
        for artist in (arms, *circles, marker, clock):
            fig.draw_artist(artist)
        images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3].copy()))
    palette = images[0].quantize(colors=255, method=Image.Quantize.MEDIANCUT)  # one palette for every frame
    gif_frames = [palette] + [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in images[1:]]
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".gif", dir=out.parent)
    os.close(fd)
    try:
        gif_frames[0].save(
            tmp, format="GIF", save_all=True, append_images=gif_frames[1:], duration=round(1000 / fps), loop=0
        )
        mark_gif(Path(tmp))  # so that --force may replace it later
        check_output_file(out, force, [(result_path, "the result file")])  # nothing foreign arrived meanwhile
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, out)
        note_written(out)  # e.g. animation.gif inside the folder that solve wrote
    finally:
        Path(tmp).unlink(missing_ok=True)
    return out
