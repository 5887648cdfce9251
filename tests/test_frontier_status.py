"""An interrupted frontier says so (issue 16.3): exit 130, ``OUT.partial``, and no stopped row drawn as a point.

Also: ``frontier`` takes ``objective = "power"`` without ``target_velocity``, since it sweeps the target (16.8).
"""

from __future__ import annotations

import csv
import json
import signal

import numpy as np
from clihelp import signal_when_ready

from optstroke.app import frontier as fr
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.physics.line.swimmer import Swimmer

LONG = """
[swimmer]
radii = [1.0, 1.4, 0.8]
arms = [1.0, 1.2]
[optimise]
objective = "power"
harmonics = 2
amplitude = 0.9
rate = 1.0
starts = 2
"""


def test_interrupted_frontier_exits_130_and_writes_only_the_partial_folder(tmp_path):
    path = tmp_path / "long.toml"
    path.write_text(LONG)  # objective "power" without target_velocity: the frontier sweeps it
    out = tmp_path / "out"
    code, err, _ = signal_when_ready(
        ["frontier", str(path), "--out", str(out), "--points", "1000"], "row", signal.SIGINT, tmp_path
    )
    partial = tmp_path / "out.partial"
    assert code == 130, err
    assert "Traceback" not in err and "interrupted" in err
    assert not out.exists()
    data = json.loads((partial / "result.json").read_text())
    assert data["status"] == "interrupted" and data["partial"] is True and data["frontier"]["interrupted"] is True
    rows = list(csv.DictReader((partial / "frontier.csv").open()))
    assert len(rows) < 1000  # stopped, not finished
    assert not (partial / "frontier.png").exists()


def _result(status: list[str]) -> fr.FrontierResult:
    v = np.linspace(0, 0.3, len(status))
    p = 2 * v
    p[2] = 50.0  # a stopped row, far above the true frontier
    nan = np.full(len(status), np.nan)
    return fr.FrontierResult(v, p, v**2 / np.maximum(p, 1e-9), status, 0.5, 0.1, "amplitude", nan, 0.3, 0.3, status[-1])


def test_stopped_rows_are_not_drawn_as_frontier_points(tmp_path, monkeypatch):
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure

    figures = []  # the figures closed (matplotlib 3.8 also calls close("all") on its own)
    monkeypatch.setattr(plt, "close", lambda fig=None: figures.append(fig) if isinstance(fig, Figure) else None)
    status = ["optimal", "optimal", "interrupted", "optimal", "optimal"]
    fr.frontier_figure(Swimmer.equal(3), OptimiseSettings(amplitude=(1.0, 1.0)), _result(status), tmp_path / "f.png")
    lines = [line for ax in figures[0].axes for line in ax.get_lines()]
    stopped = [line for line in lines if 50.0 in line.get_ydata()]
    assert len(stopped) == 1 and "interrupted" in stopped[0].get_label()
    assert stopped[0].get_linestyle() == "None"
    assert fr.FrontierResult.overall_status.fget(_result(status)) == "interrupted"


def test_frontier_takes_objective_power_without_target():
    problem = problem_from_dict(
        {"swimmer": {"radii": [1, 1, 1], "arms": [1, 1]}, "optimise": {"objective": "power", "harmonics": 1}},
        sweeps_target=True,
    )
    assert fr.check_frontier(problem).target_velocity is None
