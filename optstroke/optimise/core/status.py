"""Solver status: one small set of named values for IPOPT, cvxpy and the engine.

Rules (after cvxpy):

* ``optimal``: converged to the solver's tolerance; the point satisfies the bounds on
  the fine check grid (after a feasibility rescale, if one was needed).
* ``optimal_inaccurate``: converged to a looser tolerance; a warning is issued and the
  result is usable with care.
* ``not_converged``: the iteration or time limit was reached; the best feasible point is
  kept and labelled not converged.
* ``infeasible``: the bounds cannot all hold; reported as a status, not raised.
* ``solver_error``: the solver failed; the best feasible point, if any, is kept.
* ``interrupted``: stopped by SIGINT or SIGTERM; a partial result.

Only ``optimal`` and ``optimal_inaccurate`` count as success (exit status 0); every
other status gives exit status 3.
"""

from __future__ import annotations

from enum import StrEnum


class Status(StrEnum):
    """Named solver outcomes (see the module docstring for the rules)."""

    OPTIMAL = "optimal"
    OPTIMAL_INACCURATE = "optimal_inaccurate"
    NOT_CONVERGED = "not_converged"
    INFEASIBLE = "infeasible"
    SOLVER_ERROR = "solver_error"
    INTERRUPTED = "interrupted"

    @property
    def success(self) -> bool:
        """True for the statuses that count as a solved problem."""
        return self in (Status.OPTIMAL, Status.OPTIMAL_INACCURATE)


#: Severity order used to combine statuses: the best start decides.
_RANK = {
    Status.OPTIMAL: 0,
    Status.OPTIMAL_INACCURATE: 1,
    Status.NOT_CONVERGED: 2,
    Status.SOLVER_ERROR: 3,
    Status.INFEASIBLE: 4,
    Status.INTERRUPTED: 5,
}

_IPOPT = {
    "Solve_Succeeded": Status.OPTIMAL,
    "Solved_To_Acceptable_Level": Status.OPTIMAL_INACCURATE,
    "Feasible_Point_Found": Status.OPTIMAL_INACCURATE,
    "Maximum_Iterations_Exceeded": Status.NOT_CONVERGED,
    "Maximum_CpuTime_Exceeded": Status.NOT_CONVERGED,
    "Maximum_WallTime_Exceeded": Status.NOT_CONVERGED,
    "Search_Direction_Becomes_Too_Small": Status.OPTIMAL_INACCURATE,
    "Infeasible_Problem_Detected": Status.INFEASIBLE,
    "User_Requested_Stop": Status.INTERRUPTED,
}

_CVXPY = {
    "optimal": Status.OPTIMAL,
    "optimal_inaccurate": Status.OPTIMAL_INACCURATE,
    "infeasible": Status.INFEASIBLE,
    "infeasible_inaccurate": Status.INFEASIBLE,
    "user_limit": Status.NOT_CONVERGED,
}


def from_ipopt(return_status: str) -> Status:
    """Map an IPOPT ``return_status`` onto :class:`Status`."""
    return _IPOPT.get(return_status, Status.SOLVER_ERROR)


def from_cvxpy(status: str | None) -> Status:
    """Map a cvxpy problem status onto :class:`Status`."""
    return _CVXPY.get(str(status), Status.SOLVER_ERROR)


def best(statuses: list[Status]) -> Status:
    """The most successful of several statuses."""
    return min(statuses, key=_RANK.__getitem__) if statuses else Status.SOLVER_ERROR
