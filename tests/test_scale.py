"""Results scale exactly with the amplitude, and numbers beyond double precision are refused up front (16.5)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from test_fuzz import run_main
from toy_objectives import VELOCITY_PER_POWER

from optstroke import OptimiseSettings, ProblemError, Swimmer, optimise
from optstroke.optimise.core import objectives
from optstroke.optimise.leading.eigen import velocity_per_power_bound

RADII, ARMS = (1.0, 1.5, 0.8, 1.2), (1.0, 1.2, 0.9)
CASES = {
    "velocity": {"objective": "velocity", "harmonics": 2, "rate": 1.2},
    "efficiency": {"objective": "efficiency", "harmonics": 1},
    "power": {"objective": "power", "harmonics": 2, "rate": 1.2, "target_velocity": 0.25},
    "phase-only": {"objective": "velocity", "phase_only": True},
    "phase-only efficiency": {"objective": "efficiency", "phase_only": True},
    "power-budget": {"objective": "velocity", "harmonics": 1, "power": 0.05},
}
#: v and p are quadratic in the stroke, and so is e = rho v^2 / p (physics notes, "Structure").
DEGREE = {"velocity": 2, "efficiency": 2, "power": 2}


@pytest.mark.parametrize("name", list(CASES))
def test_value_and_stroke_scale_exactly_with_the_amplitude(name):
    given = CASES[name]
    values, strokes = {}, {}
    for a in (1e-12, 1.0, 3e13):
        settings = dict(given, amplitude=0.9 * a, starts=2)
        for key in ("rate",):
            if key in settings:
                settings[key] = settings[key] * a
        for key in ("target_velocity", "power"):  # quadratic in the stroke
            if key in settings:
                settings[key] = settings[key] * a**2
        # eps / a keeps the physical stroke eps lt, and so the no-contact bound (lt >= -1.05 a here), the same
        r = optimise(Swimmer(RADII, ARMS, 0.5 / a, 0.3), OptimiseSettings(**settings), workers=1)
        assert r.status.success, (a, r.status)
        values[a], strokes[a] = r.value / a ** DEGREE[given["objective"]], r.stroke.scaled(1 / a)
        # the result's limits are the ones given: a power budget scales like a^2, a rate like a
        assert r.limits.amplitude.tolist() == pytest.approx([0.9 * a] * 3, rel=1e-15)
        if "rate" in settings:
            assert r.limits.rate.tolist() == pytest.approx([settings["rate"]] * 3, rel=1e-15)
        assert (r.limits.power is None) is ("power" not in settings)
        if "power" in settings:
            assert r.limits.power == pytest.approx(settings["power"], rel=1e-15)
    for a in (1e-12, 3e13):
        assert values[a] == pytest.approx(values[1.0], rel=1e-12), (a, values)
        if "power" in given:  # a power budget alone leaves the time origin free: compare z z^H, z = cos - i sin
            z, z1 = strokes[a].cos - 1j * strokes[a].sin, strokes[1.0].cos - 1j * strokes[1.0].sin
            assert np.abs(z @ z.conj().T - z1 @ z1.conj().T).max() < 1e-12
        else:
            assert math.dist(strokes[a].cos.ravel(), strokes[1.0].cos.ravel()) < 1e-12


@pytest.mark.parametrize(
    "objective, ratio", [("velocity_per_power", 1.0), ("velocity", 49.0), ("efficiency", 49.0), ("power", 49.0)]
)
def test_the_value_scales_with_the_objectives_degree(objective, ratio):
    """Amplitude 7 against 1: v / p (degree 0) is the same, v, e and p (degree 2) 49 times; the scaling into units
    of the amplitude multiplied every value by s^2, which the degree-0 objective catches."""
    values, starts = {}, {}
    with objectives.registered(VELOCITY_PER_POWER):
        for a in (1.0, 7.0):
            settings = {"objective": objective, "harmonics": 2, "amplitude": a, "rate": 1.3 * a, "starts": 2}
            if objective == "power":
                settings["target_velocity"] = 0.1 * a**2
            r = optimise(Swimmer(RADII, ARMS), OptimiseSettings(**settings), workers=1)
            assert r.status.success, (a, r.status)
            values[a], starts[a] = r.value, [rec.value for rec in r.starts]
    assert values[7.0] == pytest.approx(ratio * values[1.0], rel=1e-12)
    assert starts[7.0] == pytest.approx([ratio * v for v in starts[1.0]], rel=1e-9)
    if objective == "velocity_per_power":  # the eigen bound of v / p, attained in the first harmonic
        assert values[1.0] == pytest.approx(velocity_per_power_bound(Swimmer(RADII, ARMS)).velocity_per_power, rel=1e-9)


def test_amplitudes_beyond_double_precision_are_refused(tmp_path):
    with pytest.raises(ProblemError, match="double precision"):
        OptimiseSettings(amplitude=1e-60)
    path = tmp_path / "big.toml"
    path.write_text(
        "[swimmer]\nradii = [1, 1.3, 0.9]\narms = [1, 1.1]\n[stroke]\nphases = [1.0, 0.0]\namplitudes = 1e200\n"
    )
    code, out, err = run_main(["evaluate", str(path), "--json"])
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and "double precision" in err
    path.write_text(
        "[swimmer]\nradii = [1, 1.3, 0.9]\narms = [1, 1.1]\n[stroke]\nphases = [1.0, 0.0]\namplitudes = 1e40\n"
    )
    code, out, err = run_main(["evaluate", str(path), "--json"])
    big = json.loads(out)["asymptotic"]
    path.write_text("[swimmer]\nradii = [1, 1.3, 0.9]\narms = [1, 1.1]\n[stroke]\nphases = [1.0, 0.0]\n")
    code, out, err = run_main(["evaluate", str(path), "--json"])
    unit = json.loads(out)["asymptotic"]
    for key in ("velocity_coefficient", "power_coefficient", "efficiency_coefficient"):
        assert big[key] == pytest.approx(unit[key] * 1e80, rel=1e-12)
