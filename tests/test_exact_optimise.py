"""Optimisation on the finite-amplitude models."""

from __future__ import annotations

import json

import numpy as np
import pytest
from clihelp import assert_refused, run_cli, run_here

from optstroke import FourierStroke, Swimmer
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.core.status import Status
from optstroke.optimise.finite.line import model_coefficient, optimise_exact, stroke_distance
from optstroke.physics.line.exact import exact
from optstroke.physics.stroke import sample_times


@pytest.mark.parametrize(("model", "h"), [("friction", 0.2), ("rpy", 0.3)])
def test_model_optimum_beats_leading_order_stroke_on_its_model(model, h):
    # (at 0.3 the friction form is outside its range of validity for this swimmer: tests/test_model_validity.py)
    sw = Swimmer((1.0, 1.4, 0.8), (1.0, 0.8), h, h)
    settings = OptimiseSettings(
        objective="velocity", harmonics=2, amplitude=(1.0, 1.0), rate=(1.3, 1.3), starts=1, model=model, samples=48
    )
    r = optimise_exact(sw, settings)
    assert r.status == Status.OPTIMAL
    # the sequential LP on the quadrature and IPOPT's warm re-solve reach the same KKT point
    assert r.method in ("slp", "slp+ipopt") and r.method_check is not None
    assert r.method_check["agrees"] and r.method_check["kkt_residual"] <= 1e-8
    lead = r.extra["leading_order"]
    assert lead["valid_on_model"]
    assert r.value > lead["value_on_model"] * (1 + 1e-5)  # it really moved at finite eps = delta
    # the reported value is the model's own, recomputed independently
    direct = exact(sw, r.stroke, model, 2048).velocity / (h**2 * h)
    assert r.value == pytest.approx(direct, rel=1e-9)
    # and the stroke obeys the limits and the no-contact condition
    lt, dlt = r.stroke.evaluate(sample_times(2000))
    assert np.abs(lt).max() <= 1 + 1e-9 and np.abs(dlt).max() <= 1.3 * (1 + 1e-9)
    q = r.extra["quadrature_check"]
    assert q["value_at_samples"] == pytest.approx(q["value_at_1024"], rel=1e-8)


def test_model_optimum_tends_to_leading_order_as_parameters_shrink():
    moves = []
    for h in (0.2, 0.05):
        sw = Swimmer.equal(3, h, h)
        settings = OptimiseSettings(
            objective="velocity", harmonics=1, amplitude=(1.0, 1.0), starts=1, model="oseen", samples=32
        )
        r = optimise_exact(sw, settings)
        moves.append(r.extra["leading_order"]["stroke_distance"])
    assert moves[1] < moves[0]


def test_stroke_distance_ignores_time_shift():
    rng = np.random.default_rng(0)
    s = FourierStroke(rng.normal(size=(3, 3)), rng.normal(size=(3, 3)))
    # shift by a quarter period: coefficients of lt(tau + pi/2)
    k = np.arange(1, 4)
    c, si = np.cos(k * np.pi / 2), np.sin(k * np.pi / 2)
    shifted = FourierStroke(s.cos * c + s.sin * si, s.sin * c - s.cos * si)
    assert not np.allclose(shifted.cos, s.cos)
    assert stroke_distance(shifted, s) < 1e-10
    assert stroke_distance(s.scaled(1.1), s) == pytest.approx(0.1, rel=1e-9)


def test_model_coefficient_efficiency_matches_exact():
    sw = Swimmer.equal(4, 0.1, 0.1)
    rng = np.random.default_rng(1)
    s = FourierStroke(rng.normal(size=(3, 2)) * 0.5, rng.normal(size=(3, 2)) * 0.5)
    e = model_coefficient(sw, s, "rpy", "efficiency")
    assert e == pytest.approx(exact(sw, s, "rpy").efficiency / 1e-4, rel=1e-12)


def test_cli_solve_model_rpy(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text(
        "[swimmer]\nradii=[1.0,1.0,1.0]\narms=[1.0,1.0]\neps=0.2\ndelta=0.2\n"
        "[optimise]\nobjective='efficiency'\nharmonics=2\nstarts=1\nsamples=32\n"
    )
    out = tmp_path / "out"
    proc = run_cli("solve", str(path), "--out", str(out), "--model", "rpy", "--json", "--no-figures")  # JSON tested
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["model"] == "rpy"
    assert data["value"] >= data["leading_order_comparison"]["value_on_model"]
    assert data["value"] == pytest.approx(data["exact"]["rpy"]["efficiency"] / 0.2**4, rel=1e-9)
    assert data["solver"]["method"] in ("slp", "slp+ipopt") and data["solver"]["method_check"]["status"] == "optimal"


def test_cli_model_without_scales_is_refused(tmp_path):
    path = tmp_path / "p.toml"
    path.write_text("[swimmer]\nradii=[1.0,1.0,1.0]\narms=[1.0,1.0]\n[optimise]\nobjective='efficiency'\n")
    assert_refused(run_here("solve", str(path), "--out", str(tmp_path / "o"), "--model", "rpy"), "swimmer.eps")
    assert not (tmp_path / "o").exists()
