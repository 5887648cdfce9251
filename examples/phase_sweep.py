"""Phase landscape of the paper's four-sphere swimmer.

Objective
    Map ``v`` and ``e`` of harmonic strokes over the phase differences ``(phi, psi)`` and
    refine their maxima.
States
    None (leading order).
Controls
    Phase differences ``phi = phi_1 - phi_2``, ``psi = phi_2 - phi_3``.
Parameters
    Four equal spheres, unit amplitudes, 96 points per axis.

Run from the project root: ``python examples/phase_sweep.py``.
"""

from optstroke.app.problems import paper_sweep
from optstroke.app.sweep import run_sweep


def main() -> None:
    problem = paper_sweep(4)
    result = run_sweep(problem.swimmer, problem.require_sweep())
    for objective, m in result.maxima.items():
        print(f"max {objective}: {m['value']:.6f} at {[round(x, 4) for x in m['phase_differences']]}")
    print(f"{result.velocity.size} strokes in {result.seconds:.3f} s")


if __name__ == "__main__":
    main()
