"""The Python API and the command line answer the same question the same way (issue 16.2).

Same numbers for the same swimmer given in any units (the one normalisation is :class:`Swimmer`'s), the same
error class and message for the same bad setting, and ``from optstroke import optimise`` is the function.
"""

from __future__ import annotations

import json

import pytest
from test_fuzz import run_main

import optstroke
from optstroke import OptimiseSettings, ProblemError, Swimmer, harmonic_stroke, velocity_coefficient
from optstroke.io.problem import problem_from_dict
from optstroke.physics.line.leading_order import power_coefficient

# three unequal swimmers, none in the engine's units (radii and arms of mean != 1)
SWIMMERS = [
    ((1.0, 2.0, 1.0), (1.0, 1.5)),
    ((0.5, 0.9, 1.7, 0.6), (2.0, 1.1, 1.4)),
    ((3.0, 1.0, 2.0, 2.5, 1.5), (0.7, 0.9, 0.6, 1.2)),
]
LIMITS = {"objective": "velocity", "harmonics": 2, "amplitude": 0.8, "rate": 1.0, "starts": 1}


def _toml(radii, arms, optimise: dict) -> str:
    lines = ["[swimmer]", f"radii = {list(radii)}", f"arms = {list(arms)}", "[optimise]"]
    lines += [f"{k} = {json.dumps(v)}" for k, v in optimise.items()]
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("radii, arms", SWIMMERS)
def test_api_and_cli_give_identical_numbers_for_unequal_swimmers(tmp_path, radii, arms):
    path = tmp_path / "p.toml"
    path.write_text(_toml(radii, arms, LIMITS))
    code, out, err = run_main(
        [
            "solve",
            str(path),
            "--out",
            str(tmp_path / "o"),
            "--json",
            "--no-figures",
            "--no-cross-check",
            "--workers",
            "1",
        ]
    )
    assert code == 0, err
    data = json.loads(out)
    swimmer = Swimmer(radii, arms)
    result = optstroke.optimise(swimmer, OptimiseSettings(**LIMITS), workers=1)
    assert list(swimmer.radii) == data["swimmer"]["radii"] and list(swimmer.arms) == data["swimmer"]["arms"]
    assert result.value == pytest.approx(data["value"], rel=1e-12, abs=0)
    assert result.stroke.to_dict() == data["stroke"]
    v, p = velocity_coefficient(swimmer, result.stroke), power_coefficient(swimmer, result.stroke)
    assert v == pytest.approx(data["asymptotic"]["velocity_coefficient"], rel=1e-12)
    assert p == pytest.approx(data["asymptotic"]["power_coefficient"], rel=1e-12)
    # the same stroke evaluated both ways, for the swimmer given in its raw units
    stroke = harmonic_stroke([0.0, -1.1, 0.4, 2.0][: len(arms)], [0.7] * len(arms))
    problem = problem_from_dict({"swimmer": {"radii": list(radii), "arms": list(arms)}})
    assert velocity_coefficient(problem.swimmer, stroke) == velocity_coefficient(Swimmer(radii, arms), stroke)


def test_the_normalisation_is_recorded_and_idempotent():
    sw = Swimmer((1.0, 2.0, 1.0), (1.0, 1.5))
    assert sw.radii == (0.75, 1.5, 0.75) and sw.arms == (0.8, 1.2)
    assert sw.radius_scale == pytest.approx(4 / 3) and sw.arm_scale == 1.25 and sw.radii_as_given == (1.0, 2.0, 1.0)
    again = Swimmer(sw.radii, sw.arms)
    assert again == sw and again.radius_scale == 1.0 and again.arm_scale == 1.0
    stored = Swimmer((1.0, 2.0, 1.0), (1.0, 1.5), units="as_given")
    assert stored.radii == (1.0, 2.0, 1.0)
    volume = Swimmer((1.0, 2.0, 1.0), (1.0, 1.5), units="volume")
    assert sum(r**3 for r in volume.radii) == pytest.approx(3, rel=1e-14)
    with pytest.raises(ProblemError, match=r"swimmer\.units"):
        Swimmer((1.0, 2.0, 1.0), (1.0, 1.5), units="metres")


BAD = [
    ({"objective": "velocty"}, "did you mean 'velocity'?"),
    ({"objective": "banana"}, "must be one of velocity, efficiency, power"),
    ({"model": "rpi"}, "did you mean 'rpy'?"),
    ({"amplitude": [1.0, 2.0, 3.0]}, "needs one value per arm (2), got 3"),
    ({"rate": [1.0, 2.0, 3.0]}, "needs one value per arm (2), got 3"),
    ({"amplitude": -1.0}, "must be positive"),
    ({"harmonics": 0}, "must be an integer from 1"),
    ({"harmonics": 3, "rate": 1.0, "ladder": [1, 3], "continuation": False}, "optimise.continuation"),
    ({"objective": "power"}, "needs the velocity to reach"),
    ({"target_velocity": 0.1}, "only applies to objective = 'power'"),
    ({"method": "slp", "power": 1.0}, "'slp' solves"),
    ({"starts": 0}, "optimise.starts"),
]


@pytest.mark.parametrize("bad, fragment", BAD)
def test_api_refuses_what_the_problem_file_refuses_with_the_same_message(bad, fragment):
    table = {"objective": "velocity", "harmonics": 1, "starts": 1, **bad}
    with pytest.raises(ProblemError) as from_file:
        problem_from_dict({"swimmer": {"radii": [1, 2, 1], "arms": [1, 1.5]}, "optimise": table})
    kwargs = {k: tuple(v) if isinstance(v, list) else v for k, v in table.items()}
    with pytest.raises(ProblemError) as from_api:
        optstroke.optimise(Swimmer((1, 2, 1), (1, 1.5)), OptimiseSettings(**kwargs), workers=1)
    assert type(from_api.value) is type(from_file.value)
    assert str(from_api.value) == str(from_file.value)
    assert fragment in str(from_api.value)


def test_a_scalar_amplitude_means_every_arm():
    sw = Swimmer.equal(4)
    one = optstroke.optimise(sw, OptimiseSettings(amplitude=0.7), workers=1)
    per_arm = optstroke.optimise(sw, OptimiseSettings(amplitude=(0.7, 0.7, 0.7)), workers=1)
    assert one.value == per_arm.value and one.limits.amplitude.tolist() == [0.7] * 3


def test_from_optstroke_import_optimise_is_the_function():
    from optstroke import optimise
    from optstroke.optimise.dispatch import optimise as function

    assert callable(optimise)
    r = optimise(Swimmer.equal(3), OptimiseSettings(), workers=1)
    assert r.value == function(Swimmer.equal(3), OptimiseSettings(), workers=1).value
    assert r.value == pytest.approx(7 / 36, rel=1e-9)  # v = (7/36) sin(phi) at amplitude 1 (physics notes)


def test_docs_units_page_examples_run():
    from clihelp import ROOT

    text = (ROOT / "docs" / "units.md").read_text()
    blocks = text.split("```python\n")[1:]
    assert len(blocks) == 2
    for block in blocks:
        exec(compile(block.split("```")[0], "docs/units.md", "exec"), {})
