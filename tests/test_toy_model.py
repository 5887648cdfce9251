"""The change-ease target for models: a toy model in a new module (tests/toy_model.py), registered by one call
here with no edit to the package, passes the conformance check and runs through ``evaluate`` and a
finite-amplitude ``solve --model toy``, with values checked against a hand formula (docs/contributing.md,
"Add a hydrodynamic model").

The hand formula: the toy's mobility on a line is ``M_ii = 1 / R_i``, ``M_ij = SCALE delta / |x_i - x_j|``;
force balance ``sum f_i = 0`` with ``f = M^-1 u`` and ``u = U + (S l_t)`` gives the rigid velocity U at each
time, and the mean velocity and power are averages over a period. It is written out below without the
package's matrices; and the toy at delta is Oseen at SCALE delta, a second check through another model.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import toy_model
from test_fuzz import run_main
from test_model_conformance import check_round_trip, round_trip

from optstroke.physics.hydro import registry
from optstroke.physics.hydro.conformance import check_model
from optstroke.physics.line.exact import exact
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke, sample_times
from optstroke.physics.tree.exact import tree_exact
from optstroke.physics.tree.geometry import TreeSwimmer

RADII, ARMS, EPS, DELTA = (1.2, 0.8, 1.0), (1.1, 0.9), 0.2, 0.2
STROKE = FourierStroke(np.array([[0.8], [0.1]]), np.array([[0.0], [-0.7]]))


@pytest.fixture
def toy():
    """The toy model, registered for one test (the one registration line a contributor adds)."""
    registry.register(toy_model.MODEL)
    yield toy_model.MODEL
    registry.unregister(toy_model.MODEL.name)


def by_hand(radii, arms, eps, delta, stroke, samples=1024):
    """Mean velocity and power of the toy on a line, from its mobility written out."""
    r, l0 = np.asarray(radii), np.asarray(arms)
    n = r.size
    lt, dlt = stroke.evaluate(sample_times(samples))
    velocity, power = [], []
    for m in range(samples):
        x = np.concatenate([[0.0], np.cumsum(l0 + eps * lt[:, m])])
        shape = np.concatenate([[0.0], np.cumsum(eps * dlt[:, m])])
        mob = np.diag(1.0 / r)
        for i in range(n):
            for j in range(n):
                if i != j:
                    mob[i, j] = toy_model.SCALE * delta / abs(x[i] - x[j])
        res = np.linalg.inv(mob)
        u_rigid = -(res.sum(axis=0) @ shape) / res.sum()
        u = u_rigid + shape
        velocity.append(u_rigid)
        power.append(u @ res @ u)
    return float(np.mean(velocity)), float(np.mean(power))


def test_the_toy_conforms(toy):
    check_model(toy)
    assert registry.names()[-1] == "toy"


def test_evaluate_reports_the_toy_with_its_hand_formula(toy, tmp_path):
    path = tmp_path / "toy.toml"
    path.write_text(
        f"[swimmer]\nradii = {list(RADII)}\narms = {list(ARMS)}\neps = {EPS}\ndelta = {DELTA}\n"
        f"[stroke]\ncos = {STROKE.cos.tolist()}\nsin = {STROKE.sin.tolist()}\n"
    )
    code, stdout, stderr = run_main(["evaluate", str(path), "--json"])
    assert code == 0, stderr
    block = json.loads(stdout)["exact"]["toy"]
    velocity, power = by_hand(RADII, ARMS, EPS, DELTA, STROKE)
    assert abs(velocity) > 1e-4  # a real motion, not two near-zeros
    assert block["velocity"] == pytest.approx(velocity, rel=1e-12)
    assert block["power"] == pytest.approx(power, rel=1e-12)
    assert block["eigenvalue_threshold"] == 0.1 and block["model_valid"] is True
    code, text, _ = run_main(["evaluate", str(path)])
    assert code == 0 and "  toy " in text
    # the toy at delta is Oseen at SCALE delta (code units: only the pair term carries delta)
    oseen = exact(Swimmer(RADII, ARMS, EPS, toy_model.SCALE * DELTA), STROKE, "oseen")
    assert block["velocity"] == pytest.approx(oseen.velocity, rel=1e-12)


def test_a_tree_evaluates_on_the_toy_too(toy):
    # the 3D path: a bent three-sphere swimmer, the toy at delta against Oseen at SCALE delta
    def bent(delta):
        return TreeSwimmer(
            radii=(1.0, 1.0, 1.0),
            arms=(1.0, 1.0),
            parents=(0, 1),
            directions=((1.0, 0.0, 0.0), (0.6, 0.8, 0.0)),
            eps=0.1,
            delta=delta,
        )

    stroke = STROKE
    on_toy = tree_exact(bent(DELTA), stroke, "toy", samples=256)
    on_oseen = tree_exact(bent(toy_model.SCALE * DELTA), stroke, "oseen", samples=256)
    assert np.linalg.norm(on_toy.mean_twist) > 1e-5
    assert np.allclose(
        on_toy.mean_twist, on_oseen.mean_twist, rtol=1e-10, atol=1e-14 * np.abs(on_oseen.mean_twist).max()
    )
    assert on_toy.power == pytest.approx(on_oseen.power, rel=1e-10)


def test_a_finite_amplitude_solve_runs_on_the_toy(toy, tmp_path):
    solved, evaluated = round_trip(tmp_path, "toy")
    check_round_trip(solved, evaluated, "toy")
    assert solved["status"] == "optimal"
    stroke = FourierStroke(np.array(solved["stroke"]["cos"]), np.array(solved["stroke"]["sin"]))
    velocity, _ = by_hand(RADII, ARMS, EPS, DELTA, stroke)
    assert solved["value"] == pytest.approx(velocity / (EPS**2 * DELTA), rel=1e-9)
    # the same optimum as Oseen at SCALE delta (the limits do not involve the pair term; contact is not active)
    path = tmp_path / "oseen.toml"
    text = (tmp_path / "toy.toml").read_text().replace('model = "toy"', 'model = "oseen"')
    path.write_text(text.replace(f"delta = {DELTA}", f"delta = {toy_model.SCALE * DELTA}"))
    code, stdout, stderr = run_main(
        ["solve", str(path), "--out", str(tmp_path / "o"), "--no-figures", "--no-cross-check", "--json"]
    )
    assert code == 0, stderr
    oseen = json.loads(stdout)
    assert solved["value"] == pytest.approx(toy_model.SCALE * oseen["value"], rel=1e-8)
