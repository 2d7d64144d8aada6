"""Settings of redundancy resolution along paths, and the path solvers' set-up.
"""

from __future__ import annotations

import dataclasses
import math

from drake_hyperik.errors import InputError
from drake_hyperik.ik.solvers import SOLVERS, make_gradient_solver

__all__ = ["PATH_SOLVERS", "WHOLE_PATH_SOLVERS", "FORMULATIONS", "PAPER_POINT_PENALTY", "PathOptions", "make_path_solver"]


PATH_SOLVERS = ("snopt", "ipopt")


WHOLE_PATH_SOLVERS = ("newton", "ipopt", "snopt")


FORMULATIONS = ("constraint", "penalty")


PAPER_POINT_PENALTY = 1000.0  # Eq. (9), Sect. 2.3


@dataclasses.dataclass
class PathOptions:
    """Settings of redundancy resolution along a path (SI).

    Attributes:
        solver: ``snopt`` (SQP, the paper's) or ``ipopt``.
        formulation: With obstacles, ``constraint`` (minimum-distance lower
            bound) or ``penalty`` (Eq. 9).
        tolerance_m: Largest verified position error counted as reached.
        min_clearance_m: Lower bound on the exact distance to every obstacle
            (constraint formulation) at each waypoint.
        influence_m: Obstacle pairs farther than ``min_clearance_m + influence_m``
            are ignored by the distance constraint.
        point_penalty: Eq. (9)'s penalty C_i per link point inside a bounding box.
        retries: Seeded restarts of a waypoint whose warm start fails.
        penalty_retries: Restarts in the penalty formulation (its SQP sees no
            gradient of the penalty, so restarts are its only way out).
        sample_resolution_rad: Largest joint change between two samples of a
            joint-space segment in ``verify_path``.
        baseline_solver: Solver of the baseline's plain IK: ``nelder-mead``
            minimises the paper's Eq. 5 (the default); ``snopt`` / ``ipopt``
            solve the constraint form of the same IK (faster).
        baseline_time_budget_s: Time budget of each baseline waypoint.
        whole_path_solver: Solver of the whole-path program: ``newton`` (the
            default; a structured Newton method, see ``whole_path``), ``ipopt``
            or ``snopt`` (on 900 variables their quasi-Newton Hessians need
            thousands of iterations: seconds to minutes).
        whole_path_max_iterations: Iteration cap of the whole-path solve.
    """

    solver: str = "snopt"
    formulation: str = "constraint"
    tolerance_m: float = 1e-9
    min_clearance_m: float = 0.5e-3
    influence_m: float = 10e-3
    point_penalty: float = PAPER_POINT_PENALTY
    retries: int = 30
    penalty_retries: int = 5
    sample_resolution_rad: float = math.radians(1.0)
    baseline_solver: str = "nelder-mead"
    baseline_time_budget_s: float = 1.0
    whole_path_solver: str = "newton"
    whole_path_max_iterations: int = 3000

    def __post_init__(self):
        if self.solver not in PATH_SOLVERS:
            raise InputError("solver", self.solver, f"is not one of {list(PATH_SOLVERS)}")
        if self.formulation not in FORMULATIONS:
            raise InputError("formulation", self.formulation, f"is not one of {list(FORMULATIONS)}")
        for name in ("tolerance_m", "min_clearance_m", "influence_m", "sample_resolution_rad"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InputError(name, v, "must be finite and > 0")
        if self.whole_path_solver not in WHOLE_PATH_SOLVERS:
            raise InputError("whole_path_solver", self.whole_path_solver,
                             f"is not one of {list(WHOLE_PATH_SOLVERS)}")
        if self.baseline_solver not in SOLVERS:
            raise InputError("baseline_solver", self.baseline_solver, f"is not one of {list(SOLVERS)}")
        if self.retries < 0:
            raise InputError("retries", self.retries, "must be >= 0")


def make_path_solver(name: str, max_iterations: int | None = None):
    """SNOPT or IPOPT for the path programs (IPOPT looser when capped)."""
    if name not in PATH_SOLVERS:
        raise InputError("solver", name, f"is not one of {list(PATH_SOLVERS)}")
    return make_gradient_solver(name, max_iterations=max_iterations,
                                ipopt_tol=1e-10 if max_iterations is None else 1e-7)
