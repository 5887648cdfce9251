"""The computed readings of the co-design reproductions say what the numbers say."""

from __future__ import annotations

from optstroke.studies.design_reports import GAIN_K, gain_verdict


def _rows(objective: str, gains_by_n: dict[int, float]) -> list[dict]:
    return [
        {"N": n, "objective": objective, "gain": {str(k): g * k / GAIN_K[-1] for k in GAIN_K}, "values": {}}
        for n, g in gains_by_n.items()
    ]


def testgain_verdict_follows_the_data() -> None:
    rising = _rows("efficiency", {3: 0.1, 4: 0.2, 5: 0.3})
    dip = _rows("velocity", {3: 0.2, 4: 0.25, 5: 0.24})
    verdict = gain_verdict(rising + dip)
    assert verdict["holds"] == {"efficiency": True, "velocity": False}
    assert "velocity: the claim does not hold" in verdict["lines"][0]
    assert "efficiency: the claim holds" in verdict["lines"][1]
    assert verdict["by_case"]["velocity-K9"]["increases_with_N"] is False
    # a dip within the accuracy of the optima (0.05 points) does not count as a decrease
    small = _rows("velocity", {3: 0.2, 4: 0.25, 5: 0.2495, 6: 0.26})
    assert gain_verdict(small + rising)["holds"]["velocity"] is True
