"""An unequal four-sphere swimmer at finite amplitude: leading order against the RPY model.

Objective
    Maximise the velocity: first the leading-order ``v``, then ``V / (eps^2 delta)`` on the
    Rotne-Prager-Yamakawa model, started from the leading-order optimum.
States
    Sphere positions ``x_i(t)``; the rigid velocity follows from force balance at each time.
Controls
    Fourier coefficients of the three arm oscillations, K = 3.
Parameters
    Radii (1.4, 0.8, 1.0, 0.8), arms (1.0, 0.8, 1.2), eps = delta = 0.3; amplitude 1,
    rate 1.5, and no contact between neighbouring spheres.

Run from the project root: ``python examples/unequal_swimmer_rpy.py``.
"""

from dataclasses import replace

from optstroke.io.problem import load_problem
from optstroke.optimise import optimise
from optstroke.physics.line.exact import exact


def main() -> None:
    problem = load_problem("problems/unequal-four-sphere.toml")
    settings = replace(problem.require_optimise(), harmonics=3, starts=2)
    leading = optimise(problem.swimmer, settings)
    on_rpy = exact(problem.swimmer, leading.stroke, "rpy")
    print(f"leading-order optimum v = {leading.value:.5f}; on RPY V = {on_rpy.velocity:.6g}")
    model = optimise(problem.swimmer, replace(settings, model="rpy", samples=48))
    gain = model.extra["leading_order"]["gain_on_model"]
    print(f"RPY optimum V/(eps^2 delta) = {model.value:.5f} ({100 * gain:+.2f} % over the leading-order stroke)")


if __name__ == "__main__":
    main()
