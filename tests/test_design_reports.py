"""The computed readings of the co-design reproductions say what the numbers say."""

from __future__ import annotations

from optstroke.reproductions.design_reports import GAIN_K, gain_verdict


def _rows(objective: str, gains_by_n: dict[int, float], accuracy: float = 1e-6) -> list[dict]:
    return [
        {
            "N": n,
            "objective": objective,
            "gain": {str(k): g * k / GAIN_K[-1] for k in GAIN_K},
            "gain_accuracy": {str(k): accuracy for k in GAIN_K},
            "values": {},
        }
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
    # a dip counts as a decrease only beyond the accuracies of the two gains, which the rows carry (not a fixed
    # tolerance): at K = 9 the dip is 0.05 points; with each gain uncertain by 0.026 points (sum 0.052) it is
    # within the accuracy, with 0.024 points (sum 0.048) it is a fall
    small = _rows("velocity", {3: 0.2, 4: 0.25, 5: 0.2495, 6: 0.26}, accuracy=0.026e-2)
    assert gain_verdict(small + rising)["holds"]["velocity"] is True
    assert gain_verdict(small + rising)["by_case"]["velocity-K9"]["steps_within_accuracy"] == 1
    tight = _rows("velocity", {3: 0.2, 4: 0.25, 5: 0.2495, 6: 0.26}, accuracy=0.024e-2)
    assert gain_verdict(tight + rising)["holds"]["velocity"] is False


def test_gain_verdict_says_growth_stops_only_within_the_accuracy() -> None:
    # the last four steps add 0.08 points at K = 9: "still grows" with accuracies of 0.01 points, "cannot be told"
    # with 0.05 points (0.1 > 0.08), and never "stops"
    gains = {n: 0.2 + 0.01 * min(n, 8) + 0.0002 * (n - 8) * (n > 8) for n in range(3, 13)}
    still = gain_verdict(_rows("velocity", gains, accuracy=0.01e-2))
    assert still["by_case"]["velocity-K9"]["still_growing"] is True
    assert "still grows by more than the accuracy" in still["lines"][0]
    vague = gain_verdict(_rows("velocity", gains, accuracy=0.05e-2))
    assert vague["by_case"]["velocity-K9"]["still_growing"] is False
    assert "cannot be told" in vague["lines"][0] and "stops" not in " ".join(vague["lines"])
