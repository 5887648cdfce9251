"""Figures of ``reproduce three-sphere-limits``: velocity against rate, efficiency against K, the gap against K."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from optstroke.io.plots.figures import caption_block, colours, pyplot
from optstroke.physics.stroke import sample_times

#: The line style of each objective in the ladder figure.
STYLES = {"velocity": "o-", "efficiency": "s--"}
MODEL = "leading-order model"


def _loop(stroke: Any, scale: np.ndarray) -> np.ndarray:
    lt, _ = stroke.evaluate(sample_times(600))
    lt = lt / scale[:, None]
    return np.hstack([lt, lt[:, :1]])


def _closed(curve: np.ndarray, scale: np.ndarray) -> np.ndarray:
    c = np.asarray(curve) / scale[:, None]
    return np.hstack([c, c[:, :1]])


def _q(fit: dict[str, Any]) -> str:
    return "" if fit["exponent"] is None else f" (q = {fit['exponent']:.2f})"


def _k_ticks(ax: Any, ks: list[int]) -> None:
    """Plain tick labels at the K of the ladder on a log axis."""
    from matplotlib.ticker import NullFormatter, NullLocator

    ax.xaxis.set_major_locator(NullLocator())
    ax.xaxis.set_minor_locator(NullLocator())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xticks(ks, [str(k) for k in ks])


def velocity_figure(path: Path, cases: list[dict[str, Any]], dense: np.ndarray, curve: list[float]) -> None:
    """Left: ``v`` against ``r / A`` (supremum and K-optima); right: the optimal loops in the shape plane."""
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12.5, 5.6), gridspec_kw={"width_ratios": [1.35, 1]})
    ax.plot(dense, curve, "k-", lw=1.6, label="supremum over every K")
    ks = sorted({o["harmonics"] for c in cases for o in c["optima"]})
    marks = "os^Dv<>p"
    for k, colour, mark in zip(ks, colours(len(ks)), marks, strict=False):
        xs = [c["problem"]["optimise"]["rate"][0] for c in cases for o in c["optima"] if o["harmonics"] == k]
        ys = [o["value"] for c in cases for o in c["optima"] if o["harmonics"] == k]
        ax.plot(xs, ys, mark, color=colour, ms=6, mfc="none", label=f"optimum, K = {k}")
    ax.axvline(4 / np.pi, color="gray", ls="--", lw=0.8)
    ax.text(4 / np.pi, ax.get_ylim()[1] * 0.02, " 4A/pi: square", fontsize=8, color="gray", rotation=90, va="bottom")
    ax.axvline(2 / np.pi, color="gray", ls=":", lw=0.8)
    ax.text(2 / np.pi, ax.get_ylim()[1] * 0.55, " 2A/pi: diamond fits", fontsize=8, color="gray", rotation=90)
    ax.set_xlabel("actuator rate limit r / A (both arms)")
    ax.set_ylabel("velocity coefficient v  (V0 = eps^2 delta v)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    ax.set_title("fastest stroke against the rate limit", fontsize=10)
    one = np.ones(2)
    for c, colour in zip(cases, colours(len(cases)), strict=True):
        r = c["problem"]["optimise"]["rate"][0]
        sup = _closed(c["curve"], one)
        bx.plot(
            sup[0], sup[1], "-", color=colour, lw=1.4, label=f"r = {r:.3g} A: supremum ({c['supremum']['summary']})"
        )
        top = max(c["strokes"])
        lp = _loop(c["strokes"][top], one)
        bx.plot(lp[0], lp[1], "--", color=colour, lw=0.9, label=f"r = {r:.3g} A: optimum K = {top}")
    bx.plot([-1, 1, 1, -1, -1], [-1, -1, 1, 1, -1], color="0.6", lw=0.6)
    bx.set_aspect("equal")
    bx.set_xlabel("lt_1 / A")
    bx.set_ylabel("lt_2 / A")
    bx.set_title("optimal loops (counter-clockwise)", fontsize=10)
    bx.grid(alpha=0.3)
    bx.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    caption_block(
        fig,
        [
            "Swimmer: N = 3 equal spheres, equal arms. Model: " + MODEL + ". Objective: velocity coefficient v.",
            "Limits: |lt_alpha| <= A = 1 and |d lt_alpha/d tau| <= r on both arms. K-optima: solve with default"
            " settings (continuation 1, 3, 7, 15, 31), each scaled to meet the limits at every time. Right: solid the"
            " supremum's loop, dashed the K = 31 optimum (at r = 2A the loop of r = A, run twice).",
        ],
    )
    fig.savefig(path, dpi=120)
    plt.close(fig)


def efficiency_figure(path: Path, cases: list[dict[str, Any]]) -> None:
    """Left: ``e / e_sup`` against K for each swimmer; right: the Cheeger loops and the top-K optima."""
    plt = pyplot()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12.5, 5.4), gridspec_kw={"width_ratios": [1.2, 1]})
    for c, colour in zip(cases, colours(len(cases)), strict=True):
        ks = [o["harmonics"] for o in c["optima"]]
        ax.plot(
            ks,
            [o["ratio"] for o in c["optima"]],
            "o-",
            color=colour,
            label=f"{c['label']}: e_sup = {c['supremum']['value']:.4f}",
        )
        amp = np.asarray(c["problem"]["optimise"]["amplitude"], float)
        sup = _closed(c["curve"], amp)
        bx.plot(sup[0], sup[1], "-", color=colour, lw=1.4, label=f"{c['label']}: supremum (Cheeger loop)")
        top = max(c["strokes"])
        lp = _loop(c["strokes"][top], amp)
        bx.plot(lp[0], lp[1], "--", color=colour, lw=0.9, label=f"{c['label']}: optimum K = {top}")
    ax.axhline(1.0, color="k", lw=1)
    ax.axhline(0.99, color="gray", ls=":", lw=0.8)
    ax.set_xscale("log")
    _k_ticks(ax, sorted({o["harmonics"] for c in cases for o in c["optima"]}))
    ax.set_xlabel("harmonics K")
    ax.set_ylabel("e(K-optimum) / e_sup")
    ax.set_title("most efficient stroke with K harmonics, against the supremum", fontsize=10)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8, loc="lower right")
    bx.plot([-1, 1, 1, -1, -1], [-1, -1, 1, 1, -1], color="0.6", lw=0.6)
    bx.set_aspect("equal")
    bx.set_xlabel("lt_1 / A_1")
    bx.set_ylabel("lt_2 / A_2")
    bx.set_title("optimal loops, scaled by the amplitudes", fontsize=10)
    bx.grid(alpha=0.3)
    bx.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    swimmers = "; ".join(
        f"{c['label']}: radii {c['problem']['swimmer']['radii']}, arms {c['problem']['swimmer']['arms']},"
        f" A = {c['problem']['optimise']['amplitude']}"
        for c in cases
    )
    caption_block(
        fig,
        [
            f"Swimmers: N = 3; {swimmers}. Model: {MODEL}. Objective: efficiency coefficient e = rho v^2 / p.",
            "Limits: |lt_alpha| <= A_alpha only. K-optima: solve with default settings (continuation 1, 3, 7, 15).",
        ],
    )
    fig.savefig(path, dpi=120)
    plt.close(fig)


def gap_figure(path: Path, velocity: list[dict[str, Any]], efficiency: list[dict[str, Any]]) -> None:
    """``1 - value / supremum`` against K on log axes, with the 1 % and 0.1 % lines."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(9.5, 5.6))
    cases = velocity + efficiency
    for c, colour in zip(cases, colours(len(cases)), strict=True):
        ks = [o["harmonics"] for o in c["optima"]]
        gaps = [max(1 - o["ratio"], 1e-7) for o in c["optima"]]
        style = STYLES[c["objective"]]
        ax.plot(ks, gaps, style, color=colour, label=f"{c['objective']}, {c['label']}" + _q(c["fit"]))
    for level, text in ((0.01, "1 %"), (0.001, "0.1 %")):
        ax.axhline(level, color="gray", ls=":", lw=0.9)
        ax.text(1.0, level * 1.08, text, fontsize=8, color="gray")
    ax.set_xscale("log")
    ax.set_yscale("log")
    _k_ticks(ax, sorted({o["harmonics"] for c in cases for o in c["optima"]}))
    ax.set_xlabel("harmonics K")
    ax.set_ylabel("gap 1 - value / supremum")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=7.5, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    caption_block(
        fig,
        [
            "Swimmers: N = 3 (velocity: equal spheres and arms, |lt| <= 1, |d lt/d tau| <= r; efficiency: the three"
            " swimmers of efficiency-vs-K.png, |lt_alpha| <= A_alpha). Model: " + MODEL + ".",
            "Gap of the K-optimum (solve, default settings) below the supremum over every K; q: slope of log gap"
            " against log K through the last three K.",
        ],
    )
    fig.savefig(path, dpi=120)
    plt.close(fig)
