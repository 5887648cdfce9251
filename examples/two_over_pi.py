"""The 2/pi optimum: the fastest stroke of three equal spheres under amplitude and speed limits.

Objective
    Maximise the velocity coefficient ``v`` (``V0 = eps^2 delta v``).
States
    None: the leading-order velocity is a quadratic form in the stroke coefficients.
Controls
    Fourier coefficients ``a[alpha, k]``, ``b[alpha, k]`` of the two arm oscillations, K = 1..15.
Parameters
    Equal radii and arms; amplitude ``|lt| <= 1``; actuator rate ``|d lt/d tau| <= 4/pi``.
Result
    The correlation ``<lt_1 d lt_2/d tau> = 18 v / 7`` approaches 2/pi as K grows (1/2 for the
    best harmonic stroke); the loop approaches the square run once at uniform speed.

Run from the project root: ``python examples/two_over_pi.py``.
"""

import math

from optstroke.app.problems import two_over_pi
from optstroke.optimise import optimise
from optstroke.physics.line.leading_order import correlation_matrix


def main() -> None:
    problem = two_over_pi(harmonics=15, ladder=[1, 3, 7, 15])
    result = optimise(problem.swimmer, problem.require_optimise())
    for rung in result.ladder:
        stroke = result.extra["rung_strokes"][rung["harmonics"]]
        corr = correlation_matrix(stroke)[0, 1]
        print(f"K = {rung['harmonics']:2d}  correlation {corr:.6f}  ratio to 2/pi {corr / (2 / math.pi):.5f}")
    print(f"status {result.status}, solver time {result.seconds:.2f} s")


if __name__ == "__main__":
    main()
