"""The paper's Eq. (6) as a ``MathematicalProgram``, for Nelder-Mead (the penalty formulation of ``ik._clutter``).

f = D^2 + sum_i C_i: D the end-effector's distance to the target in mm, and a
fixed C_i (``options.box_penalty``) per link point inside a bounding box
(Table 2); NLopt's ``LN_NELDERMEAD`` through Drake's ``NloptSolver``.
"""

from __future__ import annotations

import numpy as np
from pydrake.autodiffutils import AutoDiffXd, ExtractValue
from pydrake.solvers import MathematicalProgram, SolutionResult

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.ik._solvers import make_nelder_mead_solver
from drake_hyperik.scene._obstacles import Scene
from drake_hyperik.scene._points import penalty_objective_mm2


class PenaltyProgram:
    """Eq. (6) as a ``MathematicalProgram`` with a Python cost, solved by Nelder-Mead."""

    def __init__(self, arm: Arm, scene: Scene, options):
        arm = as_arm(arm)
        self.arm = arm
        self.options = options
        self.lower, self.upper = scene.box_bounds_m()
        self.target_m = np.zeros(3)
        self.prog = MathematicalProgram()
        self.q = self.prog.NewContinuousVariables(arm.num_positions, "q")
        self.prog.AddCost(self._cost, self.q)
        if arm.has_limits:
            self.prog.AddBoundingBoxConstraint(arm.q_lower, arm.q_upper, self.q)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        self.solver, self.solver_options = make_nelder_mead_solver(
            max_evals=options.nm_max_evals, xtol_rel=options.nm_xtol_rel
        )
        self._zero = np.zeros(arm.num_positions)

    def value(self, q: np.ndarray) -> float:
        return float(
            penalty_objective_mm2(
                self.arm,
                q,
                self.target_m,
                self.lower,
                self.upper,
                model=self.options.point_model,
                penalty=self.options.box_penalty,
            )
        )

    def _cost(self, q):
        # NLopt evaluates costs with AutoDiffXd; Nelder-Mead needs no gradient.
        if q.dtype == object:
            return AutoDiffXd(self.value(ExtractValue(q).ravel()), self._zero)
        return self.value(q)

    def solve_once(self, q_start: np.ndarray) -> tuple[np.ndarray, bool]:
        """One Nelder-Mead solve: ``(q, whether it stopped at the evaluation cap)``."""
        result = self.solver.Solve(self.prog, np.asarray(q_start, dtype=float), self.solver_options)
        capped = result.get_solution_result() == SolutionResult.kIterationLimit
        return result.GetSolution(self.q), capped
