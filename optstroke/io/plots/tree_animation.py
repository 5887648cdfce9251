"""``animate`` for a tree swimmer: the swimmer in 3D over a few periods, moving as the SE(3) integration says."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from optstroke.io.output import FILE_MODE, check_output_file, mark_gif, note_written
from optstroke.io.plots.figures import caption_block, pyplot
from optstroke.io.plots.tree_figures import tree_caption, tree_swimmer_text
from optstroke.io.problem import parse_swimmer, stored_stroke
from optstroke.physics.hydro import registry
from optstroke.physics.tree.exact import tree_motion
from optstroke.physics.tree.geometry import TreeSwimmer


def is_tree_result(path: Path) -> bool:
    """True when the result.json describes a tree swimmer (its swimmer has ``parents``)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and isinstance(data.get("swimmer"), dict) and "parents" in data["swimmer"]


def world_positions(tree: TreeSwimmer, stroke: Any, model: str, periods: int, frames_per_period: int) -> tuple:
    """Times (F,), node positions (F, n, 3) in the world frame (= initial body frame) and the model drawn."""
    if tree.has_scales:
        tau, g = tree_motion(tree, stroke, model, periods=periods, steps_per_period=frames_per_period)
        note = f"{model.upper()} model (SE(3) motion)"
    else:
        tau = np.linspace(0.0, 2 * np.pi * periods, periods * frames_per_period + 1)
        g = np.broadcast_to(np.eye(4), (tau.size, 4, 4))
        note = "shape only (no eps, delta: no motion)"
    eps = tree.eps if tree.eps is not None else 0.1
    lt, _ = stroke.evaluate(np.mod(tau, 2 * np.pi))
    lengths = (tree.arm_array[:, None] + eps * lt).T  # (F, m)
    body = tree.node_positions(lengths) - tree.reference_point  # (F, n, 3)
    world = np.einsum("fij,fnj->fni", g[:, :3, :3], body) + g[:, None, :3, 3]
    return tau, world, note


def animate_tree(result_path: Path, out: Path, periods: float = 3.0, fps: int = 20, force: bool = False) -> Path:
    """Write an animated GIF of the tree swimmer of a result.json (solve or evaluate) to ``out``, atomically."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    data = json.loads(result_path.read_text())
    tree = parse_swimmer({k: v for k, v in data["swimmer"].items()})
    assert isinstance(tree, TreeSwimmer)
    stroke = stored_stroke(result_path, tree.n_arms, "")
    check_output_file(out, force, [(result_path, "the result file")])
    n_periods = max(1, int(np.ceil(periods)))
    model = data.get("model", "leading")
    model = data.get("forms_model", registry.DEFAULT_MODEL) if model == registry.LEADING else model
    tau, x, note = world_positions(tree, stroke, model, n_periods, 24)
    keep = max(6, round(periods * 24)) + 1  # frames of the periods asked for
    tau, x = tau[:keep], x[:keep]
    plt = pyplot()
    fig = plt.figure(figsize=(6.8, 6.4))
    ax = fig.add_subplot(projection="3d")
    low, high = x.reshape(-1, 3).min(axis=0), x.reshape(-1, 3).max(axis=0)
    centre, half = (low + high) / 2, float(np.max(high - low)) / 2 + 0.1
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (units of L)")
    ax.set_ylabel("y")
    ax.set_zlabel("z")
    spheres = np.flatnonzero(np.asarray(tree.radii) > 0)
    hubs = np.flatnonzero(np.asarray(tree.radii) == 0)
    lines = [ax.plot([], [], [], color="0.35", lw=2)[0] for _ in range(tree.n_arms)]
    dots = ax.scatter(*x[0, spheres].T, s=120, c=[f"C{i % 10}" for i in spheres], depthshade=False)
    hub_dots = ax.scatter(*x[0, hubs].T, s=20, c="k", marker="s") if hubs.size else None
    (trace,) = ax.plot([], [], [], color="tab:blue", lw=0.8)
    caption = tree_caption(data) if "objective_label" in data else [tree_swimmer_text(data["swimmer"])]
    caption_block(fig, [*caption, f"drawn on the {note}; blue: path of the reference point"], fontsize=7.5)
    text = fig.text(0.01, 0.01, "", fontsize=8)
    o = np.asarray([np.asarray(tree.radii)[spheres] @ x[f, spheres] / tree.rho for f in range(x.shape[0])])

    def draw(frame: int) -> list[Any]:
        xs = x[frame]
        for k, line in enumerate(lines):
            p, c = xs[tree.parents[k]], xs[k + 1]  # type: ignore[index]
            line.set_data_3d([p[0], c[0]], [p[1], c[1]], [p[2], c[2]])
        dots._offsets3d = tuple(xs[spheres].T)
        if hub_dots is not None:
            hub_dots._offsets3d = tuple(xs[hubs].T)
        trace.set_data_3d(*o[: frame + 1].T)
        text.set_text(f"t = {tau[frame] / (2 * np.pi):.2f} periods")
        return [*lines, dots, trace, text]

    anim = FuncAnimation(fig, draw, frames=x.shape[0], blit=False)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".gif", dir=out.parent)
    os.close(fd)
    try:
        anim.save(tmp, writer=PillowWriter(fps=fps))
        mark_gif(Path(tmp))
        check_output_file(out, force, [(result_path, "the result file")])
        os.chmod(tmp, FILE_MODE)
        os.replace(tmp, out)
        note_written(out)
    finally:
        Path(tmp).unlink(missing_ok=True)
        plt.close(fig)
    return out
