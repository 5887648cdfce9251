"""Figures of a solve stay inside their canvas: every text, legend and title inside, tick labels apart,
distinct line colours (issue 16, item 10). Each figure is inspected when it is saved.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.text import Text

from optstroke.app.solve import design_title
from optstroke.io.plots import figures
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke

CAPTION = [
    "N = 4 spheres, radii 1.2, 0.8, 0.8, 1.2, arms 1, 0.8, 1.2",
    "leading order: maximise velocity over strokes of K = 7 harmonics; limits |lt| <= 1 (active),"
    " |dlt/dtau| <= 1.273 (active)",
    "v = 0.2448406: velocity coefficient, V0 = eps^2 delta v (units of omega L); status optimal",
]
MARGIN = 2.0  # pixels between any text and the canvas edge


@pytest.fixture
def saved(monkeypatch):
    """Figures as they are saved, each checked at once (drawn at the dpi it is saved with)."""
    out: list[Figure] = []
    original = Figure.savefig

    def capture(self, path, *args, **kwargs):
        self.set_dpi(kwargs.get("dpi", self.dpi))  # saved at the dpi it has: the save's drawing is the one checked
        original(self, path, *args, **kwargs)
        renderer = self.canvas.get_renderer()
        check_inside(self, renderer)  # here: closing the figure later drops its canvas
        check_apart(self, renderer)
        out.append(self)

    monkeypatch.setattr(Figure, "savefig", capture)
    return out


def drawn_ticklabels(axis) -> list[Text]:
    """The tick labels drawn: those of ticks inside the view (matplotlib keeps a few outside)."""
    lo, hi = sorted(axis.get_view_interval())
    slack = 1e-9 * max(1.0, hi - lo)
    ticks = zip(axis.get_majorticklocs(), axis.get_major_ticks(), strict=False)
    return [t.label1 for loc, t in ticks if lo - slack <= loc <= hi + slack and t.label1.get_visible()]


def check_inside(fig: Figure, renderer: object) -> None:
    """Every axes with its ticks, labels, title and legend, and every figure text, inside the canvas."""
    width, height = fig.bbox.width, fig.bbox.height
    boxes = [(ax.get_title()[:40] or "axes", ax.get_tightbbox(renderer)) for ax in fig.axes]
    boxes += [(t.get_text()[:40], t.get_window_extent(renderer)) for t in fig.texts if t.get_text().strip()]
    for legend in fig.findobj(Legend):
        boxes.append(("legend", legend.get_window_extent(renderer)))
    for name, box in boxes:
        assert box.x0 >= MARGIN and box.x1 <= width - MARGIN, (name, box, width)
        assert box.y0 >= MARGIN and box.y1 <= height - MARGIN, (name, box, height)


def check_apart(fig: Figure, renderer: object) -> None:
    """Tick labels of one axis do not touch, nor does a caption touch an axes' title or labels."""
    for ax in fig.axes:
        for axis, along in ((ax.xaxis, 0), (ax.yaxis, 1)):
            boxes = sorted(
                (t.get_window_extent(renderer) for t in drawn_ticklabels(axis) if t.get_text()),
                key=lambda b: b.x0 if along == 0 else b.y0,
            )
            for a, b in itertools.pairwise(boxes):  # crowded: closer than half a label
                gap, size = (b.x0 - a.x1, min(a.width, b.width)) if along == 0 else (b.y0 - a.y1, a.height)
                assert gap >= max(MARGIN, 0.5 * size), f"tick labels {gap:.1f} px apart, {size:.1f} px long"
        for caption in fig.texts:
            cb = caption.get_window_extent(renderer)
            for t in (ax.title, ax.xaxis.label, ax.yaxis.label):
                if t.get_text():
                    assert not cb.overlaps(t.get_window_extent(renderer)), (caption.get_text()[:40], t.get_text())


def stroke(n_arms: int, k: int = 3, seed: int = 0, scale: float = 1.0) -> FourierStroke:
    rng = np.random.default_rng(seed)
    return FourierStroke(scale * rng.normal(size=(n_arms, k)) / 3, scale * rng.normal(size=(n_arms, k)) / 3)


def square_loop() -> FourierStroke:
    """The N = 3 loop run at uniform speed, K = 15: the loop that crowded the tick labels."""
    k = np.arange(1, 16)
    a = np.where(k % 2 == 1, 8 / (np.pi**2 * k**2), 0.0)
    return FourierStroke(np.array([a, 0 * a]), np.array([0 * a, a]))


@pytest.mark.parametrize("n", [3, 4, 6, 12, 16])
def test_solve_figures_stay_inside_with_ticks_apart(saved, tmp_path, n):
    st = square_loop() if n == 3 else stroke(n - 1, seed=n)
    figures.arms_figure(st, tmp_path / "arms.png", CAPTION, np.ones(n - 1), np.full(n - 1, 4 / np.pi))
    figures.loop_figure([("optimum", st)], tmp_path / "loop.png", CAPTION)
    figures.positions_figure(Swimmer.equal(n), st, tmp_path / "positions.png", caption=CAPTION)
    assert len(saved) == 3
    # each figure was checked when saved (the fixture)


@pytest.mark.parametrize("n", [11, 12, 16])
def test_line_colours_are_distinct(saved, tmp_path, n):
    st = stroke(n - 1, seed=n)
    figures.arms_figure(st, tmp_path / "arms.png", CAPTION, np.ones(n - 1), None)
    figures.positions_figure(Swimmer.equal(n), st, tmp_path / "positions.png", caption=CAPTION)
    arms, positions = saved
    for fig, count in ((arms, n - 1), (positions, n)):
        lines = [line for line in fig.axes[0].get_lines() if line.get_linestyle() == "-"][:count]
        rgb = {tuple(np.round(to_rgb(line.get_color()), 3)) for line in lines}
        assert len(rgb) == count


def test_design_figure_is_inside_and_says_model_k_and_limits(saved, tmp_path):
    data = {
        "model": "leading",
        "objective": "velocity",
        "swimmer": {"radii": [1.0] * 4, "arms": [1.0] * 3},
        "settings": {"harmonics": 3},
        "limits": {"amplitude": [1.0] * 3, "rate": [1.2] * 3},
        "constraint_check": {"amplitude_ratio": 1.0, "rate_ratio": 0.5},
        "design": {"radii": [1.0] * 4, "gain": 2.4, "size": "mean_radius"},
    }
    title = design_title(data)
    note = "active: " + ", ".join(f"radii[{i}] >= 0.5, arms[{i}] <= 1.5, amplitude arm {i}" for i in range(3))
    designed = Swimmer((1.04, 0.5, 1.2, 1.26), (1.0, 1.5, 0.5))
    rows = [("co-designed", designed), ("homogeneous", Swimmer.equal(4))]
    figures.design_figure(rows, tmp_path / "d.png", title, note)
    assert len(saved) == 1  # checked when saved (the fixture): the long note used to run off the right edge
    assert "leading order" in title and "leading model" not in title
    assert "K = 3" in title and "|lt| <= 1 (active)" in title and "|dlt/dtau| <= 1.2" in title


def test_frontier_marks_the_velocity_optimum_alike_in_both_panels(saved, tmp_path):
    """The top point (the velocity optimum) is an open square in the power and the efficiency panel alike."""
    from optstroke.app.frontier import frontier_figure, power_frontier
    from optstroke.optimise.core.settings import OptimiseSettings

    settings = OptimiseSettings(objective="velocity", harmonics=1, amplitude=(1.0, 1.0), starts=1)
    swimmer = Swimmer.equal(3)
    result = power_frontier(swimmer, settings, 4)
    frontier_figure(swimmer, settings, result, tmp_path / "frontier.png")
    (fig,) = saved
    power, efficiency = fig.axes
    for ax, values in ((power, result.power), (efficiency, result.efficiency)):
        squares = [line for line in ax.get_lines() if line.get_marker() == "s"]
        assert len(squares) == 1 and squares[0].get_markerfacecolor() == "white"
        assert squares[0].get_xdata()[0] == result.velocity[-1] and squares[0].get_ydata()[0] == values[-1]
        assert "velocity optimum" in squares[0].get_label()
        for line in ax.get_lines():  # the top point is not also drawn as an ordinary point
            if line.get_marker() == "o":
                assert result.velocity[-1] not in list(line.get_xdata())


@pytest.mark.parametrize("n", [6])  # the widest of the shipped cases: six columns of panels and colour bars
def test_sweep_panels_stay_inside(saved, tmp_path, n):
    """The slices and projections of a sweep over three or more phase differences (placed without a layout pass)."""
    from optstroke.app.sweep_report import figures as sweep_figures
    from optstroke.app.sweep_report import sweep_problem
    from optstroke.io.problem import problem_from_dict

    problem = problem_from_dict({"swimmer": {"radii": [1.0] * n, "arms": [1.0] * (n - 1)}, "sweep": {"resolution": 6}})
    data, result = sweep_problem(problem)
    assert sweep_figures(result, tmp_path, data) == ["velocity.png", "efficiency.png"]
    assert len(saved) == 2  # each checked when saved (the fixture)
