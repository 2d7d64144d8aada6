"""Eqs. (7)-(8) at one waypoint by Newton steps on its KKT system (the D-H arm), before any SQP solve.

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
from the compiled chain kernel (``ik._chain_fk.fk_jacobian``), for any arm.

Nothing here decides success: the caller verifies the answer (Drake FK, joint
limits, exact clearance with obstacles) as it verifies an SQP answer, and runs
SQP when this returns None or the answer does not verify.
"""

from __future__ import annotations

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.ik._packed_chain import pack_chain


class WaypointNewton:
    """Newton's method on one waypoint's KKT system, for one arm (buffers reused; not thread-safe).

    Args:
        arm: The arm.
        max_iterations: Steps per waypoint before giving up (a count).
        step_tolerance_rad: Converged when the next step's largest joint move is below this ...
        error_tolerance_m: ... and the D-H position error is below this.
    """

    def __init__(
        self, arm: Arm, *, max_iterations: int = 30, step_tolerance_rad: float = 1e-10, error_tolerance_m: float = 1e-13
    ):
        arm = as_arm(arm)
        self.arm = arm
        self.n = arm.num_positions
        chain = arm.chain
        self.cols = np.array(chain.position_indices, dtype=np.int64)
        self.geom, _ = pack_chain(chain, arm.q_lower[self.cols], arm.q_upper[self.cols])
        self.lo, self.hi = arm.q_lower, arm.q_upper
        self.max_iterations = max_iterations
        self.step_tol = step_tolerance_rad
        self.err_tol = error_tolerance_m
        m = len(chain.axes)
        self._Jc = np.zeros((6, chain.num_positions))
        self._aw, self._ow = np.zeros((3, m)), np.zeros((3, m))
        self._pose = np.zeros(12)
        self._J = np.zeros((3, self.n))

    def _residual(self, q: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        qc = np.ascontiguousarray(q[self.cols])
        chain_kernel.fk_jacobian(self.geom, qc, 3, 1.0, self._Jc, self._aw, self._ow, self._pose)
        J = self._J
        J[:, self.cols] = self._Jc[:3]
        return self._pose[:3] - p, J.copy(), J @ J.T

    def solve(self, p_W: np.ndarray, q_prev: np.ndarray) -> tuple[np.ndarray | None, int]:
        """``(q, steps)``: the KKT point near ``q_prev`` for target ``p_W``, or ``(None, steps)``.

        None when the steps do not converge in ``max_iterations``, leave the
        joint limits, or meet a singular J J^T.
        """
        p = np.asarray(p_W, dtype=float)
        q_prev = np.asarray(q_prev, dtype=float)
        q = q_prev.copy()
        for it in range(1, self.max_iterations + 1):
            c, J, A = self._residual(q, p)
            r = q - q_prev
            try:
                w = np.linalg.solve(A, J @ r - c)
            except np.linalg.LinAlgError:
                return None, it
            dq = J.T @ w - r
            if float(np.abs(dq).max()) <= self.step_tol and float(np.linalg.norm(c)) <= self.err_tol:
                return q, it  # the KKT conditions hold at q to the tolerances
            q = q + dq
            if np.any(q < self.lo) or np.any(q > self.hi) or not np.all(np.isfinite(q)):
                return None, it
        return None, self.max_iterations
