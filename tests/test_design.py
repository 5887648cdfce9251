"""Geometry co-design ([design]): the joint NLP against closed forms and brute-force grids.

* N = 3, K = 1, amplitude bound: the velocity optimum is ``W_12 A^2 / 2``; its optimal
  geometry follows in closed form (AM-GM for the radii, convexity of ``1/L1^2 + 1/L2^2``
  for the arms) and is confirmed on a fine grid of (R1, R2, L1).
* N = 3, K = 1 efficiency: a grid over (R1, R2, L1) with the exact harmonic stroke optimum at
  every point (closed form in the phase, a scan of the amplitude ratio).
* The symbolic CasADi expressions of v, p and of the finite-amplitude models agree with the
  numpy production paths at unequal geometries.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from clihelp import assert_refused, run_cli

from optstroke.errors import IllPosedError, ProblemError
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.design.codesign import leading_order_symbolic, model_sample_function
from optstroke.optimise.design.settings import DesignSettings
from optstroke.optimise.dispatch import optimise_design
from optstroke.optimise.leading.eigen import velocity_per_power_bound
from optstroke.physics.line.exact import mean_velocity_and_power
from optstroke.physics.line.leading_order import power_coefficient, velocity_coefficient
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke

N3 = DesignSettings(radii=((0.5, 2.0),) * 3, arms=((0.5, 1.5),) * 2, starts=2)


def n3_weight(r1: np.ndarray, r2: np.ndarray, r3: np.ndarray, l1: np.ndarray, l2: np.ndarray) -> np.ndarray:
    """``W_12`` of three spheres (Golestanian's K without the dimensional factors)."""
    rho = r1 + r2 + r3
    return 2 * r1 * r2 * r3 * (1 / l1**2 + 1 / l2**2 - 1 / (l1 + l2) ** 2) / rho**2


def test_symbolic_leading_order_matches_numpy() -> None:
    import casadi as ca

    rng = np.random.default_rng(3)
    n, k = 5, 3
    r, arms = rng.uniform(0.5, 2.0, n), rng.uniform(0.5, 1.5, n - 1)
    stroke = FourierStroke(rng.normal(size=(n - 1, k)), rng.normal(size=(n - 1, k)))
    x, rs, ls = ca.SX.sym("x", 2 * (n - 1) * k), ca.SX.sym("r", n), ca.SX.sym("l", n - 1)
    v, p, _ = leading_order_symbolic(x, rs, ls, k)
    f = ca.Function("f", [x, rs, ls], [v, p])
    from optstroke.physics.line.leading_order import to_vector

    v_s, p_s = f(to_vector(stroke), r, arms)
    sw = Swimmer(tuple(r), tuple(arms), units="as_given")  # the symbolic form takes these numbers as they are
    assert float(v_s) == pytest.approx(float(velocity_coefficient(sw, stroke)), rel=1e-12)
    assert float(p_s) == pytest.approx(float(power_coefficient(sw, stroke)), rel=1e-12)


@pytest.mark.parametrize("model", ["rpy", "oseen", "friction"])
def test_symbolic_model_matches_numpy(model: str) -> None:
    rng = np.random.default_rng(4)
    n, eps, delta = 4, 0.2, 0.15
    r, arms = rng.uniform(0.6, 1.6, n), rng.uniform(0.8, 1.3, n - 1)
    sw = Swimmer(tuple(r), tuple(arms), eps, delta, "as_given")
    stroke = FourierStroke(0.4 * rng.normal(size=(n - 1, 2)), 0.4 * rng.normal(size=(n - 1, 2)))
    tau = np.linspace(0, 2 * np.pi, 16, endpoint=False)
    lt, dlt = stroke.evaluate(tau)
    f = model_sample_function(n, eps, delta, model).map(tau.size)
    x1t, power = f(lt, dlt, np.tile(r[:, None], tau.size), np.tile(arms[:, None], tau.size))
    v_np, p_np = mean_velocity_and_power(sw, stroke, eps, delta, model, samples=16)
    assert float(np.mean(np.array(x1t))) == pytest.approx(float(v_np[0]), rel=1e-10)
    assert float(np.mean(np.array(power))) == pytest.approx(float(p_np[0]), rel=1e-10)


def test_n3_velocity_closed_form_and_grid() -> None:
    settings = OptimiseSettings(objective="velocity", harmonics=1, amplitude=(1.0, 1.0), starts=2)
    result = optimise_design(Swimmer.equal(3), settings, N3)
    # closed form: R1 R2 R3 is largest at equal radii for sum R = 3 (AM-GM), and 1/L1^2 + 1/L2^2 with
    # L1 + L2 = 2 is convex, so one arm sits at its lower bound 0.5 (the other at 1.5)
    lo = 0.5
    best = n3_weight(1.0, 1.0, 1.0, lo, 2 - lo) / 2
    # the closed form against a fine grid of the geometry (R3 = 3 - R1 - R2, L2 = 2 - L1)
    g = np.linspace(0.5, 2.0, 151)
    r1, r2, l1 = np.meshgrid(g, g, np.linspace(0.5, 1.5, 51), indexing="ij")
    r3 = 3 - r1 - r2
    ok = (r3 >= 0.5) & (r3 <= 2.0)
    grid = np.where(ok, n3_weight(r1, r2, r3, l1, 2 - l1), 0.0) / 2
    assert grid.max() == pytest.approx(best, rel=1e-12)  # the grid contains the optimum
    assert result.result.value == pytest.approx(best, rel=1e-7)
    np.testing.assert_allclose(result.swimmer.radii, (1.0, 1.0, 1.0), atol=1e-6)
    assert sorted(result.swimmer.arms) == pytest.approx([0.5, 1.5], abs=1e-7)
    assert result.gain == pytest.approx(best / (7 / 36), rel=1e-6)  # homogeneous: v = 7/36
    assert any(b.startswith("arms[") and ">= 0.5" in b for b in result.active_bounds)
    assert result.fixed_geometry["agrees"]


def test_n3_velocity_active_radius_bound() -> None:
    # the middle sphere must be at least 1.2: then R1 = R3 = 0.9 maximise R1 R2 R3 at sum 3
    design = DesignSettings(radii=((0.5, 2.0), (1.2, 2.0), (0.5, 2.0)), arms=((0.6, 1.5),) * 2, starts=2)
    settings = OptimiseSettings(objective="velocity", harmonics=1, amplitude=(0.8, 0.8), starts=1)
    result = optimise_design(Swimmer.equal(3), settings, design)
    best = n3_weight(0.9, 1.2, 0.9, 0.6, 1.4) * 0.8**2 / 2
    assert result.result.value == pytest.approx(best, rel=1e-7)
    np.testing.assert_allclose(result.swimmer.radii, (0.9, 1.2, 0.9), atol=1e-6)
    assert "radii[1] >= 1.2" in result.active_bounds


def n3_efficiency(r1: np.ndarray, r2: np.ndarray, r3: np.ndarray, l1: np.ndarray, ratios: np.ndarray) -> np.ndarray:
    """Exact K = 1 efficiency optimum under ``|lt| <= 1`` at each geometry (arrays broadcast).

    Harmonic arms ``A_a cos(tau + phi_a)``: ``v = W A1 A2 sin(phi) / 2`` and ``p = (G11 A1^2 +
    G22 A2^2) / 2 + G12 A1 A2 cos(phi)``. The phase optimum of ``sin^2 / (a + b cos)`` gives
    ``e = rho W^2 A1^2 A2^2 / (a + sqrt(a^2 - b^2))`` with ``a = G11 A1^2 + G22 A2^2``,
    ``b = 2 G12 A1 A2``; one amplitude is 1, the other scans ``ratios``.
    """
    rho = r1 + r2 + r3
    w = n3_weight(r1, r2, r3, l1, 2 - l1)
    # G = B^T diag(R) B with B[i, a] = (P_a - rho [a >= i]) / rho
    p1, p2 = r1, r1 + r2
    b = [[(p1 - rho) / rho, (p2 - rho) / rho], [p1 / rho, (p2 - rho) / rho], [p1 / rho, p2 / rho]]
    radii = [r1, r2, r3]
    g11 = sum(radii[i] * b[i][0] ** 2 for i in range(3))
    g22 = sum(radii[i] * b[i][1] ** 2 for i in range(3))
    g12 = sum(radii[i] * b[i][0] * b[i][1] for i in range(3))
    best = np.zeros(np.broadcast(r1, l1).shape)
    for t in ratios:
        for a1, a2 in ((1.0, t), (t, 1.0)):
            a = g11 * a1**2 + g22 * a2**2
            bb = 2 * g12 * a1 * a2
            e = rho * w**2 * a1**2 * a2**2 / (a + np.sqrt(a**2 - bb**2))
            best = np.maximum(best, e)
    return best


def test_n3_efficiency_against_grid() -> None:
    # the closed form reproduces the paper's homogeneous maximum (7/12)^2 sin^2 / (2 + cos), at cos = sqrt3 - 2
    c = np.sqrt(3) - 2
    paper = (7 / 12) ** 2 * (1 - c**2) / (2 + c)
    assert float(n3_efficiency(1.0, 1.0, 1.0, 1.0, np.array([1.0]))) == pytest.approx(paper, rel=1e-12)
    # 1024 collocation points: the stroke scaled into |lt| <= 1 between them loses at most (pi/M)^2 ~ 1e-5
    settings = OptimiseSettings(objective="efficiency", harmonics=1, amplitude=(1.0, 1.0), starts=2, collocation=1024)
    result = optimise_design(Swimmer.equal(3), settings, N3)
    g = np.linspace(0.5, 2.0, 121)
    r1, r2, l1 = np.meshgrid(g, g, np.linspace(0.5, 1.5, 41), indexing="ij")
    r3 = 3 - r1 - r2
    ok = (r3 >= 0.5) & (r3 <= 2.0)
    e = np.where(ok, n3_efficiency(r1, r2, np.where(ok, r3, 1.0), l1, np.array([0.8, 0.9, 1.0])), 0.0)
    i = np.unravel_index(np.argmax(e), e.shape)
    # the NLP is at least as good as every grid point (up to the collocation loss) ...
    assert result.result.value >= e[i] * (1 - 2e-5)
    # ... and equals the exact stroke optimum at its own geometry
    r = result.swimmer.radii
    at_own = n3_efficiency(r[0], r[1], r[2], result.swimmer.arms[0], np.linspace(0.0, 1.0, 1001))
    assert result.result.value == pytest.approx(float(at_own), rel=2e-5)
    # a grid refinement of the best grid point by scipy reaches the same optimum
    from scipy.optimize import minimize

    def neg(z: np.ndarray) -> float:
        r3_ = 3 - z[0] - z[1]
        if not (0.5 <= r3_ <= 2.0):
            return 0.0
        return -float(n3_efficiency(z[0], z[1], r3_, z[2], np.array([1.0])))

    z0 = np.array([r1[i], r2[i], l1[i]])
    fine = minimize(neg, z0, method="L-BFGS-B", bounds=[(0.5, 2.0), (0.5, 2.0), (0.5, 1.5)])
    assert result.result.value == pytest.approx(-fine.fun, rel=2e-5)
    # strokes feasible on the check grid never beat the exact optimum by more than their overshoot between points
    assert result.result.value <= -fine.fun * (1 + 1e-6)
    assert sorted(result.swimmer.arms) == pytest.approx([0.5, 1.5], abs=1e-6)


def test_rpy_codesign_beats_homogeneous_and_keeps_spheres_apart() -> None:
    design = DesignSettings(radii=((0.5, 2.0),) * 3, arms=((0.5, 1.5),) * 2, starts=2)
    settings = OptimiseSettings(objective="velocity", harmonics=1, amplitude=(1.0, 1.0), starts=1, model="rpy")
    result = optimise_design(Swimmer.equal(3, 0.1, 0.1), settings, design)
    assert result.result.status.success
    # the standard finite-amplitude optimiser at the co-designed geometry finds no better stroke
    assert result.fixed_geometry["value"] <= result.result.value * (1 + 1e-6)
    assert result.gain > 2.0  # the leading order gives 2.397; RPY at eps = delta = 0.1 is close
    assert result.leading_order is not None
    assert result.result.value == pytest.approx(result.leading_order["value"], rel=0.25)
    assert result.result.check["contact_ok"]


def _problem(design: dict, swimmer: dict | None = None) -> dict:
    return {
        "swimmer": swimmer or {"radii": [1.0, 1.0, 1.0], "arms": [1.0, 1.0]},
        "optimise": {"objective": "velocity", "harmonics": 1},
        "design": design,
    }


def test_design_parsing_refusals() -> None:
    with pytest.raises(IllPosedError, match=r"design.arms\[0\].*no lower bound"):
        problem_from_dict(_problem({"arms": [[0.0, 1.5], [0.5, 1.5]]}))
    # the no-contact rule at given eps and delta bounds the gaps: accepted
    ok = problem_from_dict(
        _problem({"arms": [[0.0, 1.5], [0.5, 1.5]]}, {"radii": [1, 1, 1], "arms": [1, 1], "eps": 0.1, "delta": 0.1})
    )
    assert ok.design is not None and ok.design.free_arms.all()
    with pytest.raises(ProblemError, match=r"design\.radii"):
        problem_from_dict(_problem({"radii": [[0.5, 0.9], [0.5, 0.9], [0.5, 0.9]]}))  # sum R = 3 unreachable
    with pytest.raises(ProblemError, match=r"design\.size"):
        problem_from_dict(_problem({"radii": [[0.5, 2]] * 3, "size": "mass"}))
    with pytest.raises(ProblemError, match=r"design\.sizes"):
        problem_from_dict(_problem({"sizes": "volume"}))
    with pytest.raises(ProblemError, match="design"):
        problem_from_dict(_problem({"radii": [1.0, 1.0, 1.0]}))  # frees nothing
    bad = _problem({"radii": [[0.5, 2]] * 3})
    bad["optimise"]["objective"] = "power"
    bad["optimise"]["target_velocity"] = 0.1
    with pytest.raises(ProblemError, match=r"optimise\.objective"):
        problem_from_dict(bad)


def test_cli_refuses_codesign_without_arm_lower_bound(tmp_path: Path) -> None:
    path = tmp_path / "p.toml"
    path.write_text(
        "[swimmer]\nradii = [1, 1, 1]\narms = [1, 1]\n[optimise]\nobjective = 'velocity'\n"
        "[design]\narms = [[0, 1.5], [0.5, 1.5]]\n"
    )
    proc = run_cli("solve", str(path), "--out", str(tmp_path / "out"))
    assert_refused(proc, "design.arms[0]", "lower bound")
    assert not (tmp_path / "out").exists()


def test_cli_solve_writes_design_block(tmp_path: Path) -> None:
    path = tmp_path / "p.toml"
    path.write_text(
        "[swimmer]\nradii = [1, 1, 1]\narms = [1, 1]\n[optimise]\nobjective = 'velocity'\nstarts = 1\n"
        "[design]\nradii = [[0.5, 2], [0.5, 2], [0.5, 2]]\narms = [[0.5, 1.5], [0.5, 1.5]]\n"
        "size = 'volume'\nstarts = 2\n"
    )
    from optstroke.cli import main

    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--no-cross-check"]) == 0  # in process: fast
    data = json.loads((tmp_path / "out" / "result.json").read_text())
    d = data["design"]
    # sum R^3 = 3: R1 R2 R3 / rho^2 is largest at equal radii here too (checked on a grid in the notes)
    assert d["radii"] == pytest.approx([1.0, 1.0, 1.0], abs=1e-5)
    assert sorted(d["arms"]) == pytest.approx([0.5, 1.5], abs=1e-6)
    assert d["size"] == "volume" and "cube" in d["size_meaning"]
    assert d["gain"] == pytest.approx(n3_weight(1.0, 1.0, 1.0, 0.5, 1.5) / 2 / (7 / 36), rel=1e-6)
    assert data["swimmer"]["arms"] == d["arms"]
    assert (tmp_path / "out" / "design.png").stat().st_size > 0


def test_n3_velocity_under_a_power_budget() -> None:
    # with p <= P and no active amplitude bound, v = P lambda(R, L) with the exact K = 1 ratio
    # lambda = W_12 / (2 sqrt(det G)) (v = W/2 a^T J b, p = (a^T G a + b^T G b)/2, M J M^T = det(M) J)
    budget = 0.05
    settings = OptimiseSettings(objective="velocity", harmonics=1, amplitude=(1.0, 1.0), power=budget, starts=1)
    result = optimise_design(
        Swimmer.equal(3), settings, DesignSettings(radii=((0.5, 2.0),) * 3, arms=((0.5, 1.5),) * 2)
    )
    g = np.linspace(0.5, 2.0, 121)
    r1, r2, l1 = np.meshgrid(g, g, np.linspace(0.5, 1.5, 21), indexing="ij")
    r3 = 3 - r1 - r2
    ok = (r3 >= 0.5) & (r3 <= 2.0)
    r3 = np.where(ok, r3, 1.0)
    rho = r1 + r2 + r3
    b = [[(r1 - rho) / rho, (r1 + r2 - rho) / rho], [r1 / rho, (r1 + r2 - rho) / rho], [r1 / rho, (r1 + r2) / rho]]
    radii = [r1, r2, r3]
    g11, g22, g12 = (sum(radii[i] * b[i][p] * b[i][q] for i in range(3)) for p, q in ((0, 0), (1, 1), (0, 1)))
    lam = np.where(ok, n3_weight(r1, r2, r3, l1, 2 - l1) / (2 * np.sqrt(g11 * g22 - g12**2)), 0.0)
    assert lam[40, 40, 10] == pytest.approx(7 * np.sqrt(3) / 36, rel=1e-12)  # homogeneous: the paper's swimmer
    assert result.result.value >= budget * lam.max() * (1 - 1e-9)
    at_own = velocity_per_power_bound(result.swimmer).velocity_per_power
    assert result.result.value == pytest.approx(budget * at_own, rel=1e-7)
    assert "power" in result.active_bounds and not any(b.startswith("amplitude") for b in result.active_bounds)
