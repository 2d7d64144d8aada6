"""Eqs. (7)-(8) at one waypoint by Newton steps on its KKT system (any arm), before any SQP solve.

    minimise ||q - q_prev||^2  subject to  E(q) = P

From q = q_prev, each step solves the problem linearised at q (Hessian of the
Lagrangian taken as the cost's, 2 I): with r = q - q_prev, c = E(q) - P and
J = dE/dq,

    dq = -r + J^T (J J^T)^-1 (J r - c),

the minimum-norm move that keeps the linearised constraint and removes the
part of r outside range(J^T).  At a fixed point c = 0 and r lies in range(J^T):
exactly the KKT conditions of Eqs. (7)-(8).  The neglected curvature term
lambda^T d^2E/dq^2 is of the order of the step, so near q_prev the iteration
contracts fast (a few steps for the paper's 0.4-degree steps).  E and J come
from the compiled chain kernel, for any arm; ``solve_many`` runs a whole path of
waypoints in one compiled call (``ik._chain_newton.kkt_newton_path``).

Nothing here decides success: the caller verifies the answer (Drake FK, joint
limits, exact clearance with obstacles) as it verifies an SQP answer, and runs
SQP when this returns None or the answer does not verify.
"""

from __future__ import annotations

import numpy as np

import drake_hyperik.ik._chain_newton as chain_newton
from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import ArmModel, as_arm


class WaypointNewton:
    """Newton's method on one waypoint's KKT system, for one arm (buffers reused; not thread-safe).

    Args:
        arm: The arm, or its model (``ArmModel``: the chain's packed layout is then its cached one).
        max_iterations: Steps per waypoint before giving up (a count).
        step_tolerance_rad: Converged when the next step's largest joint move is below this ...
        error_tolerance_m: ... and the D-H position error is below this.
    """

    def __init__(
        self,
        arm: Arm | ArmModel,
        *,
        max_iterations: int = 30,
        step_tolerance_rad: float = 1e-10,
        error_tolerance_m: float = 1e-13,
    ):
        self.geom, self.cols = chain_newton.packed_chain(arm)
        arm = arm.arm if isinstance(arm, ArmModel) else as_arm(arm)
        self.arm = arm
        self.n = arm.num_positions
        self.lo = np.ascontiguousarray(arm.q_lower, dtype=float)
        self.hi = np.ascontiguousarray(arm.q_upper, dtype=float)
        self.max_iterations = max_iterations
        self.step_tol = step_tolerance_rad
        self.err_tol = error_tolerance_m

    def solve_many(self, waypoints_m: np.ndarray, q_start: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
        """``(Q, steps, count)``: the KKT points waypoint after waypoint, each from the one before.

        Row k of ``Q`` answers ``waypoints_m[k]`` from q_prev = row k - 1
        (``q_start`` for the first), all in one compiled call
        (``ik._chain_newton.kkt_newton_path``); ``count`` leading rows are
        solved: the first row past them did not converge in ``max_iterations``
        steps, left the joint limits or met a singular J J^T.  ``steps`` counts
        the steps of every row tried.
        """
        P = np.ascontiguousarray(np.asarray(waypoints_m, dtype=float).reshape(-1, 3))
        q0 = np.ascontiguousarray(np.asarray(q_start, dtype=float))
        Q = np.zeros((len(P), self.n))
        steps = np.zeros(len(P), dtype=np.int64)
        count = chain_newton.kkt_newton_path(
            self.geom, self.cols, self.lo, self.hi, P, q0, Q, steps, self.max_iterations, self.step_tol, self.err_tol
        )
        return Q[:count], steps, int(count)

    def solve(self, p_W: np.ndarray, q_prev: np.ndarray) -> tuple[np.ndarray | None, int]:
        """``(q, steps)``: the KKT point near ``q_prev`` for target ``p_W``, or ``(None, steps)``.

        None when the steps do not converge in ``max_iterations``, leave the
        joint limits, or meet a singular J J^T.
        """
        Q, steps, count = self.solve_many(np.asarray(p_W, dtype=float)[None], q_prev)
        return (Q[0] if count else None), int(steps[0])
