"""The animation (issue 17, item 6): static parts drawn once, the mean drift magnified by a factor it states."""

from __future__ import annotations

import numpy as np
import pytest

from optstroke.io.output import to_json
from optstroke.io.plots.animation import drift_magnification, magnified
from optstroke.physics.line.swimmer import Swimmer
from optstroke.physics.stroke import FourierStroke


@pytest.mark.parametrize("drift", [3e-5, 4.6e-3, 0.02, 0.4, 2.0])
def test_drift_magnification_makes_the_drift_a_fraction_of_the_swimmer(drift):
    tau = np.linspace(0, 6 * np.pi, 50)
    weights = np.array([1.0, 2.0, 1.0])
    x = np.array([0.0, 1.0, 2.0])[:, None] + drift * tau / tau[-1]  # every sphere moves by `drift`
    got, factor = drift_magnification(x, weights, 2.0)
    assert got == pytest.approx(drift, rel=1e-12)
    mantissa = factor / 10 ** np.floor(np.log10(factor))
    assert factor >= 1 and min(abs(mantissa - m) for m in (1, 2, 5)) < 1e-9
    if factor > 1:  # the drawn drift is a visible part of the swimmer's length, never more than 0.35 of it
        assert 0.35 / 2.5 * 2.0 - 1e-12 <= factor * drift <= 0.35 * 2.0 + 1e-12
    shown = magnified(tau, x, got, factor)
    np.testing.assert_allclose(shown[:, -1] - shown[:, 0], factor * got, rtol=1e-12)
    np.testing.assert_allclose(shown[:, 0], x[:, 0], rtol=0, atol=0)  # the start is where it was


def test_animation_frames_move_and_the_caption_says_the_magnification(tmp_path):
    from PIL import Image

    from optstroke.io.plots.animation import animate

    stroke = FourierStroke(np.array([[1.0], [0.0]]), np.array([[0.0], [-1.0]]))
    swimmer = Swimmer.equal(3)
    result = tmp_path / "result.json"
    data = {
        "version": "test",
        "swimmer": swimmer.to_dict(),
        "stroke": stroke.to_dict(),
        "model": "leading",
    }
    result.write_text(to_json(data))
    texts: list[str] = []
    from matplotlib.figure import Figure

    original = Figure.text

    def record(self, x, y, s, *args, **kwargs):
        texts.append(s)
        return original(self, x, y, s, *args, **kwargs)

    Figure.text = record
    try:
        gif = animate(result, tmp_path / "a.gif", periods=1.0)
    finally:
        Figure.text = original
    assert any("times magnified" in t for t in texts)
    with Image.open(gif) as im:
        assert im.n_frames == 40
        first = np.asarray(im.convert("RGB"))
        im.seek(10)
        later = np.asarray(im.convert("RGB"))
    assert first.shape == later.shape and (first != later).any()  # the spheres moved
