"""The certified upper bound (optstroke.optimise.certify.branch_and_bound) against closed forms and brute force.

Every check compares the certificate with a value found by a different method: the K = 1 closed
form, a fine grid over harmonic strokes, random search polished by Nelder-Mead, and a dense grid
for the dual-bound helpers. A deliberately too-tight relaxation (``shrink``) must fail them.
Lower bounds handed to ``certify`` are made deliberately weak where validity is tested, so that
the upper bound has to come from the relaxation and not from the incumbent.
"""

from __future__ import annotations

import json
import tomllib
from dataclasses import replace

import numpy as np
import pytest
import scipy.optimize
import scipy.sparse as sp
from clihelp import run_here

from optstroke.errors import ProblemError
from optstroke.io.problem import problem_from_dict
from optstroke.optimise.certify.branch_and_bound import certify, efficiency_from_lines, verified_max
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.physics.line.leading_order import power_coefficient_sampled, velocity_coefficient_triplet
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, sample_times

V_HARMONIC = 7.0 / 36.0  # three equal spheres, |lt| <= 1, K = 1: v = W_12 / 2 with W_12 = 7/18 (physics notes)


def settings(objective: str, k: int, amplitude, rate=None, **kw) -> OptimiseSettings:
    return OptimiseSettings(
        objective=objective,
        harmonics=k,
        amplitude=tuple(amplitude),
        rate=None if rate is None else tuple(rate),
        certify=True,
        **kw,
    )


def objective_values(swimmer: Swimmer, stroke: FourierStroke, objective: str) -> np.ndarray:
    """v by the triplet formula and p from sampled sphere velocities: code paths the certificate does not use."""
    v = velocity_coefficient_triplet(swimmer, stroke)
    if objective == "velocity":
        return v
    p = power_coefficient_sampled(swimmer, stroke, 2 * stroke.harmonics + 3)
    return swimmer.rho * v**2 / p


def harmonic(amps: np.ndarray, phi: np.ndarray) -> FourierStroke:
    """Strokes ``A_1 cos(tau + phi)``, ``A_2 cos(tau)``; amps (..., 2), phi (...)."""
    phases = np.stack([phi, np.zeros_like(phi)], axis=-1)[..., None]
    return FourierStroke(amps[..., None] * np.cos(phases), -amps[..., None] * np.sin(phases))


def brute_k1(swimmer: Swimmer, objective: str, amplitude, rate) -> float:
    """Grid over every K = 1 stroke ``A_a cos(tau + phi_a)`` (the limits hold at all times iff A_a <= min(amp, rate)),
    then the best grid point polished by L-BFGS-B inside those bounds."""
    top = np.minimum(amplitude, rate if rate is not None else np.inf)
    a1, a2, phi = np.meshgrid(
        np.linspace(0, top[0], 41), np.linspace(0, top[1], 41), np.linspace(0, 2 * np.pi, 361), indexing="ij"
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        values = np.nan_to_num(objective_values(swimmer, harmonic(np.stack([a1, a2], -1), phi), objective))
    k = np.unravel_index(np.argmax(values), values.shape)

    def minus(y: np.ndarray) -> float:
        return -float(objective_values(swimmer, harmonic(y[:2], np.array(y[2])), objective))

    x0 = np.array([a1[k], a2[k], phi[k]])
    res = scipy.optimize.minimize(minus, x0, method="L-BFGS-B", bounds=[(1e-9, top[0]), (1e-9, top[1]), (None, None)])
    return float(max(values[k], -res.fun))


def brute_k2_velocity(swimmer: Swimmer, amplitude, rate, starts: int = 8) -> float:
    """Alternating exact LPs (scipy linprog) over one arm at a time on the 128 collocation times, many random starts.

    ``v = x_1^T C x_2`` is linear in each arm, so each step is exact; every point met meets the
    collocation limits, so its value can never exceed the certified bound.
    """
    k, m = 2, 128
    tau = sample_times(m)
    kk = np.arange(1, k + 1)
    e = np.hstack([np.cos(np.outer(tau, kk)), np.sin(np.outer(tau, kk))])
    d = np.hstack([-np.sin(np.outer(tau, kk)) * kk, np.cos(np.outer(tau, kk)) * kk])
    rows = np.vstack([e, -e, d, -d])

    def rhs(arm: int) -> np.ndarray:
        return np.concatenate([np.full(2 * m, amplitude[arm]), np.full(2 * m, rate[arm])])

    def v(x1: np.ndarray, x2: np.ndarray) -> float:
        return float(
            velocity_coefficient_triplet(swimmer, FourierStroke(np.stack([x1[:k], x2[:k]]), np.stack([x1[k:], x2[k:]])))
        )

    # v is bilinear: recover its matrix from the triplet formula on unit vectors
    c = np.array([[v(np.eye(2 * k)[i], np.eye(2 * k)[j]) for j in range(2 * k)] for i in range(2 * k)])
    rng = np.random.default_rng(7)
    best = 0.0
    for _ in range(starts):
        x1 = rng.normal(size=2 * k) * 0.1
        value = -np.inf
        for _ in range(30):
            x2 = scipy.optimize.linprog(-(c.T @ x1), A_ub=rows, b_ub=rhs(1), bounds=(None, None), method="highs").x
            x1 = scipy.optimize.linprog(-(c @ x2), A_ub=rows, b_ub=rhs(0), bounds=(None, None), method="highs").x
            new = float(x1 @ c @ x2)
            if new <= value * (1 + 1e-12):
                break
            value = new
        best = max(best, value)
    return best


RANDOM = [
    # (objective, K, seed)
    ("velocity", 1, 1),
    ("velocity", 2, 2),
    ("efficiency", 1, 3),
    ("efficiency", 1, 4),
]


def random_instance(objective: str, k: int, seed: int) -> tuple[Swimmer, OptimiseSettings, float]:
    rng = np.random.default_rng(100 + seed)
    swimmer = Swimmer(radii=tuple(rng.uniform(0.6, 1.4, 3)), arms=tuple(rng.uniform(0.7, 1.3, 2)))
    amplitude = rng.uniform(0.6, 1.4, 2)
    rate = amplitude * rng.uniform(1.1, 2.0, 2) if objective == "velocity" else None
    brute = brute_k1(swimmer, objective, amplitude, rate) if k == 1 else brute_k2_velocity(swimmer, amplitude, rate)
    return swimmer, settings(objective, k, amplitude, rate, certify_nodes=40, certify_seconds=20.0), brute


@pytest.fixture(scope="module")
def instances() -> list[tuple[Swimmer, OptimiseSettings, float]]:
    return [random_instance(*case) for case in RANDOM]


def test_k1_velocity_bound_encloses_the_closed_form_within_the_gap():
    swimmer = Swimmer.equal(3)
    s = settings("velocity", 1, (1.0, 1.0), (4 / np.pi,) * 2, certify_nodes=30)
    weak = certify(swimmer, s, 0.9 * V_HARMONIC)  # the bound must come from the relaxation
    assert V_HARMONIC <= weak.upper_bound <= 1.01 * V_HARMONIC
    tight = certify(swimmer, s, V_HARMONIC)
    assert tight.target_reached and tight.gap <= 0.01
    assert tight.upper_bound >= V_HARMONIC
    assert tight.gap == pytest.approx((tight.upper_bound - V_HARMONIC) / V_HARMONIC, rel=1e-12)


def test_random_instances_never_exceed_the_bound(instances):
    for swimmer, s, brute in instances:
        cert = certify(swimmer, s, 0.8 * brute)
        assert brute <= cert.upper_bound * (1 + 1e-9), (s.objective, s.harmonics, brute, cert.upper_bound)
        # the incumbent is the value of a point the LP found on the collocation polytope: a real stroke,
        # so it cannot beat the brute-force optimum by more than the collocation slack between points
        assert cert.incumbent <= brute * (1 + 2e-3)


def test_random_instances_gap_closes_around_the_brute_force_value(instances):
    for swimmer, s, brute in instances[1:3]:
        # node-limited, not time-limited: the same node count on a busy machine as on a quiet one
        cert = certify(swimmer, replace(s, certify_gap=0.02, certify_nodes=400, certify_seconds=600.0), brute)
        assert cert.target_reached, (s.objective, s.harmonics, cert.gap)
        assert cert.lower_bound <= brute <= cert.lower_bound * (1 + cert.gap) * (1 + 1e-9)


def test_weakened_relaxation_is_caught(instances):
    swimmer = Swimmer.equal(3)
    s = settings("velocity", 1, (1.0, 1.0), (4 / np.pi,) * 2, certify_nodes=15)
    assert certify(swimmer, s, 0.9 * V_HARMONIC, shrink=0.05).upper_bound < V_HARMONIC
    caught = [
        brute > certify(sw, replace(st, certify_nodes=15), 0.8 * brute, shrink=0.1).upper_bound
        for sw, st, brute in instances[:2]
    ]
    assert all(caught)


def test_verified_max_bounds_a_small_lp_for_any_multipliers():
    # max x + y s.t. x + 2y <= 4, 3x + y <= 6, 0 <= x, y <= 10; optimum 2.8 at (1.6, 1.2)
    cost = np.array([1.0, 1.0])
    a = sp.csr_matrix(-np.array([[1.0, 2.0], [3.0, 1.0]]))
    row_low = -np.array([4.0, 6.0])
    low, high = np.zeros(2), np.full(2, 10.0)
    exact_dual = -np.array([0.4, 0.2])
    assert verified_max(cost, a, row_low, low, high, exact_dual)[0] == pytest.approx(2.8, rel=1e-10)
    rng = np.random.default_rng(0)
    for y in rng.normal(size=(200, 2)):
        assert verified_max(cost, a, row_low, low, high, y)[0] >= 2.8 - 1e-12


def test_efficiency_from_lines_matches_a_dense_grid():
    rng = np.random.default_rng(1)
    for _ in range(20):
        lines = [(float(a), float(g)) for a, g in zip(rng.uniform(0, 1, 4), rng.uniform(0, 0.5, 4), strict=True)]
        ratio, t_max = 0.3, 10.0
        value, _ = efficiency_from_lines(lines, ratio, t_max)
        t = np.linspace(1e-6, t_max, 200_001)
        psi = np.minimum(ratio * t, np.min([a + g * t for a, g in lines], axis=0))
        grid = np.max(np.maximum(psi, 0) ** 2 / t)
        assert grid <= value * (1 + 1e-12)
        assert value == pytest.approx(grid, rel=1e-4)


def test_solve_certify_writes_the_certificate_block(tmp_path):
    problem = tmp_path / "p.toml"
    problem.write_text(
        "[swimmer]\nradii = [1.0, 1.0, 1.0]\narms = [1.0, 1.0]\n"
        '[optimise]\nobjective = "efficiency"\nharmonics = 1\namplitude = 1.0\nstarts = 1\n'
    )
    out = tmp_path / "out"
    run = run_here(
        "solve", str(problem), "--out", str(out), "--certify", "--json", "--no-cross-check", "--no-figures"
    )  # the certificate is what is tested
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    cert = data["certificate"]
    assert cert["lower_bound"] == data["value"]
    assert cert["upper_bound"] >= cert["lower_bound"]
    assert cert["gap"] == pytest.approx((cert["upper_bound"] - cert["lower_bound"]) / cert["lower_bound"])
    assert cert["target_reached"] and cert["gap"] <= 0.01
    # independent: the K = 1 efficiency optimum on a fine grid of harmonic strokes
    brute = brute_k1(Swimmer.equal(3), "efficiency", np.ones(2), None)
    assert cert["lower_bound"] * (1 - 1e-4) <= brute <= cert["upper_bound"]


@pytest.mark.parametrize(
    "extra, fragment",
    [
        ('model = "rpy"\ncertify = true\n', "optimise.certify"),
        ("certify = true\nphase_only = true\n", "optimise.certify"),
        ("certify = true\ncertify_gap = -1\n", "optimise.certify_gap"),
    ],
)
def test_uncertifiable_problems_are_refused(extra, fragment):
    text = (
        "[swimmer]\nradii = [1.0, 1.0, 1.0]\narms = [1.0, 1.0]\neps = 0.1\ndelta = 0.1\n"
        f'[optimise]\nobjective = "efficiency"\nharmonics = 1\namplitude = 1.0\n{extra}'
    )
    with pytest.raises(ProblemError) as info:
        problem_from_dict(tomllib.loads(text))
    assert info.value.key == fragment


def test_cli_certify_refuses_a_finite_amplitude_model(tmp_path):
    problem = tmp_path / "p.toml"
    problem.write_text(
        "[swimmer]\nradii = [1.0, 1.0, 1.0]\narms = [1.0, 1.0]\neps = 0.1\ndelta = 0.1\n"
        '[optimise]\nobjective = "efficiency"\nharmonics = 1\namplitude = 1.0\nmodel = "rpy"\n'
    )
    run = run_here("solve", str(problem), "--out", str(tmp_path / "o"), "--certify")
    assert run.returncode == 2
    # the flag was given on the command line, the model in the file: the line names each as the user wrote it
    assert "--certify" in run.stderr and "optimise.model" in run.stderr and "Traceback" not in run.stderr
    assert "optimise.certify" not in run.stderr
    assert not (tmp_path / "o").exists()


def test_cli_model_flag_with_certify_flag_names_both_flags(tmp_path):
    problem = tmp_path / "p.toml"
    problem.write_text(
        "[swimmer]\nradii = [1.0, 1.0, 1.0]\narms = [1.0, 1.0]\neps = 0.1\ndelta = 0.1\n"
        '[optimise]\nobjective = "efficiency"\nharmonics = 1\namplitude = 1.0\n'
    )
    run = run_here("solve", str(problem), "--out", str(tmp_path / "o"), "--model", "rpy", "--certify")
    assert run.returncode == 2 and len(run.stderr.strip().splitlines()) == 1
    assert "--certify" in run.stderr and "--model" in run.stderr
    assert "optimise.certify" not in run.stderr and "optimise.model" not in run.stderr
    assert not (tmp_path / "o").exists()


def test_history_is_thinned_keeping_first_and_last():
    from optstroke.optimise.certify.branch_and_bound import thinned

    history = [(i + 1, 1.0 / (i + 1), 0.01 * i) for i in range(5000)]
    short = thinned(history)
    assert len(short) <= 301
    assert short[0] == history[0] and short[-1] == history[-1]
    assert [h[0] for h in short] == sorted({h[0] for h in short})
