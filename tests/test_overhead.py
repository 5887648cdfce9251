"""What the main command spends besides the solve (issue 17, item 1): imports kept lean, checks unchanged."""

from __future__ import annotations

import subprocess
import sys

LEAN = """
import sys
from optstroke.optimise.lazy_cvxpy import cvxpy
cp = cvxpy()
assert "scipy.stats" not in sys.modules, "scipy.stats loaded with cvxpy"
x = cp.Variable(2)
problem = cp.Problem(cp.Maximize(x[0] + x[1]), [cp.abs(x) <= 1])
problem.solve(solver=cp.CLARABEL)
assert abs(problem.value - 2) < 1e-7, problem.value
entropy = sys.modules["cvxpy.atoms.quantum_rel_entr"].entropy  # the stand-in forwards to scipy's
assert abs(entropy([0.5, 0.5]) - 0.6931471805599453) < 1e-12
import scipy.stats
assert scipy.stats.entropy is not entropy and abs(scipy.stats.norm.cdf(0) - 0.5) < 1e-15
print("ok")
"""


def test_cvxpy_loads_without_scipy_stats_and_scipy_stats_still_loads_later():
    done = subprocess.run([sys.executable, "-c", LEAN], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr
