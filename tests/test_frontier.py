"""The speed-power frontier against closed forms for three equal spheres at K = 1.

Below the velocity where the eigen stroke meets the amplitude bound, ``p = v / lambda_max``
with ``lambda_max = 7 sqrt(3) / 36`` (equal amplitudes at phase difference 2 pi / 3, where
``(7/12) sin(phi) / (2 + cos phi)`` is largest), and that velocity is ``7 sqrt(3) / 72``. Above
it both arms stay at amplitude 1 and ``p = (2 + cos phi) / 3`` with ``(7/36) sin(phi) = v``, up
to ``v = 7/36`` at ``phi = pi/2``.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
from clihelp import run_cli

from optstroke.app.frontier import check_frontier, power_frontier
from optstroke.errors import IllPosedError
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.physics.line.swimmer import Swimmer

LAMBDA = 7 * np.sqrt(3) / 36
V_LIMIT = 7 * np.sqrt(3) / 72


def exact_power(v: np.ndarray) -> np.ndarray:
    above = (2 - np.sqrt(np.clip(1 - (36 * v / 7) ** 2, 0, None))) / 3
    return np.where(v <= V_LIMIT, v / LAMBDA, above)


def test_frontier_n3_closed_forms() -> None:
    settings = OptimiseSettings(objective="velocity", harmonics=1, amplitude=(1.0, 1.0), starts=2)
    result = power_frontier(Swimmer.equal(3), settings, 9)
    assert result.velocity_per_power == pytest.approx(LAMBDA, rel=1e-12)
    assert result.limit_velocity == pytest.approx(V_LIMIT, rel=1e-9)
    assert result.limit_name == "amplitude"
    assert result.max_velocity == pytest.approx(7 / 36, rel=1e-7)
    v, p = result.velocity, result.power
    below = v <= V_LIMIT
    assert below.sum() >= 6
    np.testing.assert_allclose(p[below], v[below] / LAMBDA, rtol=1e-12)  # exact below the kink
    # above it the least-power solver (limits tightened until they hold between collocation points)
    np.testing.assert_allclose(p[~below], exact_power(v[~below]), rtol=5e-5)
    assert np.all(p[~below] >= exact_power(v[~below]) * (1 - 1e-9))  # feasible strokes never beat the optimum
    # for N = 3 equal spheres the best harmonic stroke of each v is the K = 1 optimum itself
    np.testing.assert_allclose(result.harmonic_power, exact_power(v), rtol=1e-4, atol=1e-12)  # a 65536-point phase grid
    np.testing.assert_allclose(result.efficiency[1:], 3 * v[1:] ** 2 / p[1:], rtol=1e-12)


def test_cli_frontier_writes_csv_and_figure(tmp_path: Path) -> None:
    path = tmp_path / "p.toml"
    path.write_text("[swimmer]\nradii = [1, 1, 1]\narms = [1, 1]\n[optimise]\nharmonics = 1\nstarts = 1\n")
    proc = run_cli("frontier", str(path), "--out", str(tmp_path / "f"), "--points", "4")
    assert proc.returncode == 0, proc.stderr
    rows = list(csv.DictReader((tmp_path / "f" / "frontier.csv").open()))
    assert [r["status"] for r in rows] == ["optimal"] * 4
    v = np.array([float(r["v"]) for r in rows])
    p = np.array([float(r["p"]) for r in rows])
    np.testing.assert_allclose(p, exact_power(v), rtol=5e-5)
    assert (tmp_path / "f" / "frontier.png").stat().st_size > 0


def test_frontier_refuses_an_unbounded_top() -> None:
    # the velocity at the top of the curve needs a speed limit once K > 1
    problem = problem_from_dict({"swimmer": {"radii": [1, 1, 1], "arms": [1, 1]}, "optimise": {"harmonics": 3}})
    with pytest.raises(IllPosedError, match=r"optimise\.rate"):
        check_frontier(problem)
