"""Co-design of a four-sphere swimmer: the radii and arms that swim fastest, and the speed-power curve.

Objective
    Maximise the velocity coefficient ``v`` (``V0 = eps^2 delta v``) over the stroke and the
    geometry together; then the least power coefficient ``p`` for each target velocity.
States
    None (leading order): ``v`` and ``p`` are quadratic in the stroke coefficients, with weights
    that are rational functions of the radii and arms.
Controls
    Fourier coefficients of the three arm oscillations (K = 1), the radii ``R_i`` in [0.5, 2]
    and the mean arms ``L_alpha`` in [0.5, 1.5].
Parameters
    Mean radius 1 (``sum R_i = 4``), mean arm 1 (``sum L = 3``), amplitude ``|lt| <= 1``.

Run from the project root: ``python examples/co_design.py``.
"""

from optstroke.app.frontier import power_frontier
from optstroke.optimise.core.settings import OptimiseSettings
from optstroke.optimise.design.settings import DesignSettings
from optstroke.optimise.dispatch import optimise_design
from optstroke.physics.line.swimmer import Swimmer


def main() -> None:
    settings = OptimiseSettings(objective="velocity", harmonics=1, amplitude=(1.0,) * 3, starts=2)
    design = DesignSettings(radii=((0.5, 2.0),) * 4, arms=((0.5, 1.5),) * 3, size="mean_radius", starts=2)
    co = optimise_design(Swimmer.equal(4), settings, design)
    print(f"radii {[round(r, 3) for r in co.swimmer.radii]}, arms {[round(a, 3) for a in co.swimmer.arms]}")
    print(f"v = {co.result.value:.5f}, x{co.gain:.3f} over the homogeneous swimmer; active: {co.active_bounds}")
    curve = power_frontier(co.swimmer, settings, points=5)
    for v, p in zip(curve.velocity, curve.power, strict=True):
        print(f"  v = {v:.4f}  least p = {p:.4f}")
    print(f"p = v / {curve.velocity_per_power:.5f} exactly up to v = {curve.limit_velocity:.4f}")


if __name__ == "__main__":
    main()
