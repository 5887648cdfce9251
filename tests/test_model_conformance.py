"""Every registered hydrodynamic model passes the conformance check, and the check rejects broken ones.

The check itself is :func:`optstroke.physics.hydro.conformance.check_model`; here it runs over the registry, on
deliberately broken models (each must be rejected with a message naming what broke), and beside it the round
trip through result.json that a model must survive (a solve on the model, then ``evaluate RESULT.json``).
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from test_fuzz import run_main

from optstroke.errors import ProblemError
from optstroke.io.describe import model_text
from optstroke.optimise.core.settings import OptimiseSettings, model_names
from optstroke.physics.hydro import conformance, oseen, registry, rpy
from optstroke.physics.hydro.conformance import ConformanceError, check_model
from optstroke.physics.hydro.matrices import line_normalised, normalised_grand
from optstroke.physics.hydro.model import arm_unit_radii

OSEEN = oseen.MODEL


@pytest.mark.parametrize("name", registry.names())
def test_every_registered_model_conforms(name):
    check_model(registry.lookup(name))


def _oseen_like(scale_i=0.75, scale_rr=0.75):
    def pair(r2, a_i, a_j):
        g = (a_i * a_j) ** 0.5
        return scale_i * g * r2**-0.5, scale_rr * g * r2**-0.5

    return pair


def _asymmetric(r2, a_i, a_j):
    return 0.75 * a_i * r2**-0.5, 0.75 * a_i * r2**-0.5  # depends on sphere i alone


def _casadi_differs(r2, a_i, a_j):
    if isinstance(r2, (np.ndarray, float, complex)):
        return oseen.pair(r2, a_i, a_j)
    return _oseen_like(0.7, 0.7)(r2, a_i, a_j)  # a second formula for CasADi, not the same one


def _abs(x):
    """|x| on numpy and on CasADi alike (abs() of an SX needs casadi 3.8)."""
    import casadi as ca

    return ca.fabs(x) if isinstance(x, ca.SX | ca.MX) else np.abs(x)


def _uses_abs(r2, a_i, a_j):
    g = (a_i * a_j) ** 0.5
    return 0.75 * g * _abs(r2) ** -0.5, 0.75 * g * _abs(r2) ** -0.5  # abs drops the complex step's imaginary part


BROKEN = {
    "asymmetric pair term": (dataclasses.replace(OSEEN, name="broken", pair=_asymmetric), "symmetry: the grand"),
    "CasADi formula differs": (
        dataclasses.replace(OSEEN, name="broken", pair=_casadi_differs),
        "the pair term on CasADi SX differs from numpy's",
    ),
    "missing label": (dataclasses.replace(OSEEN, name="broken", label=""), "label is empty"),
    "abs in the formula": (dataclasses.replace(OSEEN, name="broken", pair=_uses_abs), "complex step: its derivative"),
    "no far field": (
        dataclasses.replace(OSEEN, name="broken", pair=lambda r2, a_i, a_j: (0.01 + 0 * r2, 0 * r2)),
        "far field",
    ),
    "false claim of positive definiteness": (
        dataclasses.replace(OSEEN, name="broken", positive_definite=True),
        "positive definiteness: the model claims it",
    ),
    "threshold of 1": (dataclasses.replace(OSEEN, name="broken", validity_threshold=1.0), "validity threshold 1.0"),
    "the name leading": (dataclasses.replace(OSEEN, name="leading"), "name 'leading'"),
}


@pytest.mark.parametrize("case", list(BROKEN))
def test_check_model_rejects_a_broken_model_naming_what_broke(case):
    model, says = BROKEN[case]
    with pytest.raises(ConformanceError, match=r"model '.*' does not conform") as info:
        check_model(model)
    assert says in str(info.value), str(info.value)
    # and only that: the other checks pass, so the message points at the defect
    assert len(conformance.failures(model)) == (2 if case == "CasADi formula differs" else 1), str(info.value)


def test_the_line_reductions_are_the_physics_notes_formulas():
    # independent of the pair terms' code: the line models as the physics notes write them
    radii = np.array([0.7, 1.4, 0.9, 1.0])
    delta = 0.3
    x = np.array([0.0, 1.1, 2.05, 3.3])
    d = np.abs(x[:, None] - x[None, :]) + np.eye(4)
    a = arm_unit_radii(radii, delta)
    coupling = delta * np.sqrt(np.outer(radii, radii)) / d * (1 - np.eye(4))
    expected = {
        "oseen": np.eye(4) + coupling,
        "rpy": np.eye(4) + coupling * (1 - (a[:, None] ** 2 + a[None, :] ** 2) / (3 * d**2)),
        "friction": np.eye(4) - coupling,
    }
    for name, matrix in expected.items():
        assert np.allclose(line_normalised(registry.lookup(name), radii, x, delta), matrix, rtol=1e-14, atol=0)


def test_friction_is_the_first_order_truncation_of_the_oseen_resistance():
    radii, xs = conformance.configurations(np.random.default_rng(3), 5)
    b_oseen = normalised_grand(OSEEN, xs, radii, 0.3)
    b_friction = normalised_grand(registry.lookup("friction"), xs, radii, 0.3)
    # (I + X)^-1 truncated after the first order is I - X
    assert np.array_equal(b_friction, 2 * np.eye(b_oseen.shape[-1]) - b_oseen)


def test_rpy_is_oseen_plus_the_finite_size_term():
    r2, a_i, a_j = 2.3, 0.2, 0.15
    (oi, orr), (ri, rrr) = oseen.pair(r2, a_i, a_j), rpy.pair(r2, a_i, a_j)
    s = (a_i**2 + a_j**2) / r2
    assert ri == pytest.approx(oi * (1 + s / 3), rel=1e-15)
    assert rrr == pytest.approx(orr * (1 - s), rel=1e-15)


def test_unknown_names_fail_with_the_names_and_a_close_match():
    with pytest.raises(ProblemError) as info:
        registry.lookup("rpx")
    assert ", ".join(registry.names()) in str(info.value) and "did you mean 'rpy'" in str(info.value)
    with pytest.raises(ProblemError, match=r"optimise\.model.*did you mean 'oseen'"):
        OptimiseSettings(objective="efficiency", harmonics=1, amplitude=(1.0,), model="osen")
    code, _, stderr = run_main(["solve", "problems/rpy-five-sphere-K5.toml", "--model", "rpx", "--out", "/nowhere"])
    assert code == 2 and "invalid choice: 'rpx'" in stderr and "'rpy'" in stderr


def test_every_list_of_names_is_the_registry():
    assert model_names() == ("leading", *registry.names())
    assert registry.names() == ("friction", "oseen", "rpy")
    with pytest.raises(ValueError, match="registered already"):
        registry.register(OSEEN)
    with pytest.raises(ValueError, match="not 'leading'"):
        registry.register(dataclasses.replace(OSEEN, name="leading"))
    with pytest.raises(ValueError, match="built-in"):
        registry.unregister("rpy")


PROBLEM = """
[swimmer]
radii = [1.2, 0.8, 1.0]
arms = [1.1, 0.9]
eps = 0.2
delta = 0.2
[optimise]
objective = "velocity"
harmonics = 1
amplitude = 1.0
rate = 1.3
starts = 1
samples = 32
model = "{model}"
"""


def round_trip(tmp_path, name: str) -> tuple[dict, dict]:
    """Solve on the model (named in the problem file), then ``evaluate RESULT.json``: both JSON outputs."""
    path = tmp_path / f"{name}.toml"
    path.write_text(PROBLEM.format(model=name))
    out = tmp_path / f"out-{name}"
    code, stdout, stderr = run_main(
        ["solve", str(path), "--out", str(out), "--no-figures", "--no-cross-check", "--workers", "1", "--json"]
    )
    assert code == 0, stderr
    solved = json.loads(stdout)
    code, stdout, stderr = run_main(["evaluate", str(out / "result.json"), "--json"])
    assert code == 0, stderr
    return solved, json.loads(stdout)


def check_round_trip(solved: dict, evaluated: dict, name: str) -> None:
    """The model's name survives, and evaluate gives back the values solve reported on it."""
    hydro = registry.lookup(name)
    assert solved["model"] == solved["settings"]["model"] == name
    assert model_text(solved["model"], solved["swimmer"]).startswith(hydro.label + " at eps = 0.2")  # figure titles
    assert solved["model_validity"]["eigenvalue_threshold"] == hydro.validity_threshold
    assert evaluated["exact"][name]["eigenvalue_threshold"] == hydro.validity_threshold
    for key in ("velocity", "power", "efficiency"):
        assert evaluated["exact"][name][key] == pytest.approx(solved["exact"][name][key], rel=1e-12), key
    eps, delta = solved["swimmer"]["eps"], solved["swimmer"]["delta"]
    # the optimiser's value (on its 32-point quadrature) is the model's velocity coefficient of the stored stroke
    assert solved["value"] == pytest.approx(evaluated["exact"][name]["velocity"] / (eps**2 * delta), rel=1e-9)


@pytest.mark.parametrize("name", registry.names())
def test_a_result_json_written_on_the_model_round_trips(tmp_path, name):
    solved, evaluated = round_trip(tmp_path, name)
    check_round_trip(solved, evaluated, name)


def test_the_table_of_models_in_the_docs_is_the_registry():
    from clihelp import ROOT

    text = (ROOT / "docs" / "models.md").read_text()
    table = text.split("<!-- models -->", 1)[1].split("<!-- /models -->", 1)[0].strip().splitlines()[2:]
    rows = [
        f"| `{m.name}` | {m.label} | {m.kind} | {'spheres on one line' if m.collinear_only else 'any swimmer'}"
        f" | {m.validity_threshold:g} |"
        for m in registry.models()
    ]
    assert table == rows
