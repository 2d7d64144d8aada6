"""The whole-path program's solver: Newton's method on its KKT conditions, structure used, globalised.

    minimise  f(Q) = sum_k ||q_{k+1} - q_k||^2  (+ ||q_0 - q_home||^2)
    subject to  c_k = E(q_k) - P_k = 0,   m(q_k) >= 0 (optional clearance margin)

One iteration is a sequence of named steps:

1. ``_linearise``: c_k, J_k (D-H model), the cost gradient g, the exact Hessian of
   the Lagrangian W (block tridiagonal: the cost's 2/4 I and -2 I, plus each
   waypoint's sum_i lambda_i d^2 E_i/dq^2 by central differences of the Jacobian),
   and the active margins' rows dm/dq (and their curvature).
2. ``_null_space_split``: per waypoint, the minimum-norm step dq_p = -A_k^+ c_k onto
   the linearised constraints and a basis Z_k of their null space.
3. ``_reduced_step``: y solves Z^T W Z y = -Z^T (g + W dq_p), block tridiagonal, by
   block Cholesky in O(N).  Where it is not positive definite (a saddle, or far from
   the solution) a Levenberg shift mu I is added; mu is remembered between
   iterations (halved, then doubled until the factorisation succeeds), so a
   shift that is no longer needed fades out and Newton's quadratic rate returns.
4. Trust region: the joint step dq = dq_p + Z y is scaled to at most ``radius``
   (infinity norm); the radius doubles after a full step and shrinks to the
   accepted fraction otherwise.
5. ``_line_search``: backtracking on the l1 merit f + mu sum |c| (+ active
   margins), each trial also with a second-order correction back onto the
   waypoints; a trial that makes an inactive margin negative adds that waypoint to
   the active set and the step is recomputed.
6. Multipliers by least squares on W dq + g + A^T lambda = 0; an active margin whose
   multiplier has the wrong sign leaves the set.

Converged: the largest joint step below ``tolerance_rad`` with no margin leaving
the set (at a full Newton step near the solution this means the KKT conditions
hold to that order).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm


def path_cost(Q: np.ndarray, q_home: np.ndarray | None) -> float:
    """f(Q) = sum_k ||q_{k+1} - q_k||^2 (+ ||q_0 - q_home||^2)."""
    d = np.diff(Q, axis=0)
    f = float(np.sum(d * d))
    if q_home is not None:
        f += float(np.sum((Q[0] - q_home) ** 2))
    return f


def path_cost_gradient(Q: np.ndarray, q_home: np.ndarray | None) -> np.ndarray:
    """df/dQ, shape of ``Q``."""
    g = np.zeros_like(Q)
    d = np.diff(Q, axis=0)
    g[1:] += 2 * d
    g[:-1] -= 2 * d
    if q_home is not None:
        g[0] += 2 * (Q[0] - q_home)
    return g


def _constraint_hessians(arm: Arm, Q: np.ndarray, lam: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    """sum_i lambda_ki d^2 E_i(q_k) / dq^2 per waypoint, by central differences of the D-H Jacobian."""
    arm = as_arm(arm)
    n = Q.shape[1]
    E = np.eye(n) * eps
    _, Jp = arm.tip_jacobian(Q[:, None, :] + E[None])  # (N, n, 3, n)
    _, Jm = arm.tip_jacobian(Q[:, None, :] - E[None])
    H = np.einsum("kjiq,ki->kjq", Jp - Jm, lam) / (2 * eps)
    return 0.5 * (H + np.transpose(H, (0, 2, 1)))


def block_tridiagonal_solve(D: list[np.ndarray], B: list[np.ndarray], r: list[np.ndarray]):
    """Solve the SPD block-tridiagonal system (diagonal D_k, super-diagonal B_k) by block Cholesky.

    Raises ``np.linalg.LinAlgError`` when a pivot block is not positive definite.
    """
    N = len(D)
    # The blocks are small (n - 3 unknowns): L_k^{-1} once per block is cheaper than three solves.
    Linv: list[np.ndarray]
    z: list[np.ndarray]
    X: list[Any]  # X[0] stays None: the first block has none above it
    Linv, z, X = [], [], [None] * N
    for k in range(N):
        M = D[k]
        rk = r[k]
        if k:
            X[k] = Linv[k - 1] @ B[k - 1]  # L_{k-1}^{-1} M_{k-1,k}
            M = M - X[k].T @ X[k]
            rk = rk - X[k].T @ z[k - 1]
        Linv.append(np.linalg.inv(np.linalg.cholesky(M)))
        z.append(Linv[k] @ rk)
    y: list[Any] = [None] * N  # every block filled, last to first
    for k in range(N - 1, -1, -1):
        rhs = z[k]
        if k < N - 1:
            rhs = rhs - X[k + 1] @ y[k + 1]
        y[k] = Linv[k].T @ rhs
    return y


class _Problem:
    """The data of one whole-path solve and its pieces (residuals, margins, W products)."""

    def __init__(self, arm, P, home, margin, N):
        arm = as_arm(arm)
        self.arm, self.P, self.home, self.margin, self.N = arm, P, home, margin, N
        self.diag = np.full(N, 4.0)  # W's cost part: diagonal blocks diag_k I, off-diagonal -2 I
        self.diag[0] = 2.0 + (2.0 if home is not None else 0.0)
        self.diag[-1] = 2.0 if N > 1 else self.diag[-1]
        if N == 1:
            self.diag[0] = 2.0 if home is not None else 0.0

    def residual(self, Qx):
        p, J = self.arm.tip_jacobian(Qx)
        return p - self.P, J

    def margins(self, Qx):
        return np.array([self.margin(q, False) for q in Qx]) if self.margin is not None else np.zeros(self.N)

    @staticmethod
    def w_times(Wd, X):
        """W X for the block-tridiagonal W (diagonal blocks ``Wd``, off-diagonal -2 I)."""
        out = np.einsum("kij,kj->ki", Wd, X)
        out[1:] -= 2 * X[:-1]
        out[:-1] -= 2 * X[1:]
        return out

    def merit(self, Qx, mu, active):
        f = path_cost(Qx, self.home) + mu * float(np.abs(self.arm.tip_position(Qx) - self.P).sum())
        if active:
            f += mu * float(sum(abs(self.margin(Qx[k], False)) for k in active))
        return f

    def corrected(self, Qx, active):
        """Second-order correction: one minimum-norm Gauss-Newton step back onto every waypoint and
        active margin (avoids the Maratos effect that stalls l1-merit steps)."""
        cx, Jx = self.residual(Qx)
        out = Qx - np.einsum("kqi,ki->kq", np.linalg.pinv(Jx), cx)
        for k in active:
            m_k, dm_k = self.margin(Qx[k], True)
            Ak = np.vstack([Jx[k], dm_k[None]])
            out[k] = Qx[k] - np.linalg.pinv(Ak) @ np.append(cx[k], m_k)
        return out


def _linearise(pb: _Problem, Q, lam, active, nu):
    """Step 1: residuals, gradient, W's diagonal blocks, and the constraint rows (A_k, c_k) per waypoint."""
    c, J = pb.residual(Q)
    g = path_cost_gradient(Q, pb.home)
    n = Q.shape[1]
    Wd = pb.diag[:, None, None] * np.eye(n) + _constraint_hessians(pb.arm, Q, lam)
    A, ce = list(J), list(c)
    for k in active:
        m_k, dm_k = pb.margin(Q[k], True)
        A[k] = np.vstack([J[k], dm_k[None]])
        ce[k] = np.append(c[k], m_k)
        if nu.get(k, 0.0) != 0.0:  # the margin's curvature, by central differences of its gradient
            eps = 1e-4  # distance gradients are GJK-accurate to ~1e-6: a wider stencil
            Hm = np.array(
                [
                    (pb.margin(Q[k] + eps * e, True)[1] - pb.margin(Q[k] - eps * e, True)[1]) / (2 * eps)
                    for e in np.eye(n)
                ]
            )
            Wd[k] = Wd[k] + nu[k] * 0.5 * (Hm + Hm.T)
    return c, g, Wd, A, ce


def _null_space_split(A, ce):
    """Step 2: per waypoint the null-space basis Z_k of A_k and the minimum-norm dq_p = -A_k^+ c_k."""
    Z, dqp = [None] * len(A), [None] * len(A)
    for rows in {len(c) for c in ce}:  # one batched SVD per row count (3, or 4 with a margin)
        ks = [k for k in range(len(A)) if len(ce[k]) == rows]
        U, S, Vt = np.linalg.svd(np.array([A[k] for k in ks]))
        C = np.array([ce[k] for k in ks])
        step = -np.einsum("kji,kj->ki", Vt[:, :rows], np.einsum("kji,kj->ki", U, C) / S)
        for i, k in enumerate(ks):
            Z[k] = Vt[i, rows:].T
            dqp[k] = step[i]
    return Z, np.array(dqp)


def _reduced_step(pb: _Problem, Wd, Z, dqp, g, damping):
    """Step 3: dq = dq_p + Z y from the reduced Newton system, with the least Levenberg shift that
    factors (starting from half the last one).  Returns ``(dq, shift)`` or ``(None, shift)``."""
    N = pb.N
    Wdqp = pb.w_times(Wd, dqp)
    r = [-Z[k].T @ (g[k] + Wdqp[k]) for k in range(N)]
    B = [-2 * Z[k].T @ Z[k + 1] for k in range(N - 1)]
    ZWZ = [Z[k].T @ Wd[k] @ Z[k] for k in range(N)]
    shift = damping / 2 if damping > 0 else 0.0
    while True:
        D = [ZWZ[k] + shift * np.eye(len(ZWZ[k])) for k in range(N)] if shift else ZWZ
        try:
            y = block_tridiagonal_solve(D, B, r)
            break
        except np.linalg.LinAlgError:
            shift = 1e-8 if shift == 0.0 else shift * 2
            if shift > 1e6:
                return None, shift
    return dqp + np.array([Z[k] @ y[k] for k in range(N)]), shift


def _multipliers(pb: _Problem, Wd, A, g, dq, active):
    """Step 6: least-squares multipliers of W dq + g + A^T lambda = 0; those of the active margins."""
    Wdq = pb.w_times(Wd, dq)
    v = g + Wdq
    lam_ext: list[Any] = [None] * pb.N  # every waypoint filled by its row count's batch
    for rows in {len(a) for a in A}:  # least squares, batched: lambda = -(A A^T)^-1 A v (A has full row rank)
        ks = [k for k in range(pb.N) if len(A[k]) == rows]
        Ak = np.array([A[k] for k in ks])
        sol = -np.linalg.solve(Ak @ np.transpose(Ak, (0, 2, 1)), np.einsum("kij,kj->ki", Ak, v[ks])[..., None])
        for i, k in enumerate(ks):
            lam_ext[k] = sol[i, :, 0]
    lam_new = np.array([v[:3] for v in lam_ext])
    nu_new = {k: float(lam_ext[k][3]) for k in active}
    mu = 2.0 * float(max(np.abs(v).max() for v in lam_ext)) + 1e-9
    return lam_new, nu_new, mu


def _line_search(pb: _Problem, Q, dq, mu, active):
    """Step 5: ``(accepted Q or None, alpha, waypoints whose inactive margin the step would cross)``."""
    m0 = pb.merit(Q, mu, active)
    alpha, blocking = 1.0, set()
    while alpha > 1e-8:
        for trial in (Q + alpha * dq, pb.corrected(Q + alpha * dq, active)):
            if not np.all(np.isfinite(trial)) or pb.merit(trial, mu, active) > m0 + 1e-15:
                continue
            if pb.margin is not None:
                mt = pb.margins(trial)
                blocked = {k for k in range(pb.N) if k not in active and mt[k] < 0}
                if blocked:
                    blocking |= blocked
                    continue
            return trial, alpha, blocking
        if blocking:
            return None, alpha, blocking
        alpha *= 0.5
    return None, alpha, blocking


def newton_whole_path(
    arm: Arm,
    waypoints_m: np.ndarray,
    Q0: np.ndarray,
    q_home: np.ndarray | None = None,
    *,
    margin=None,
    max_iterations: int = 50,
    tolerance_rad: float = 1e-11,
) -> tuple[np.ndarray, dict]:
    """Newton's method on the whole-path KKT conditions (the module's steps 1-6), from ``Q0``.

    Args:
        arm: The arm.
        waypoints_m: The waypoints P_k, shape ``(N, 3)``.
        Q0: Start configurations, shape ``(N, n)`` (the sequential answer,
            which must satisfy every margin).
        q_home: Home configuration (cost term ||q_0 - q_home||^2), or None.
        margin: Optional ``margin(q, gradient) -> m`` or ``(m, dm/dq)``.
        max_iterations: Iteration cap.
        tolerance_rad: Stop when the largest joint step is below this.

    Returns:
        ``(Q, info)``; ``info`` has ``iterations``, ``converged``, ``cost`` and
        ``active`` (waypoints on their margin's boundary).
    """
    arm = as_arm(arm)
    Q = np.array(Q0, dtype=float)
    N = Q.shape[0]
    home = None if q_home is None else np.asarray(q_home, dtype=float)
    pb = _Problem(arm, np.asarray(waypoints_m, dtype=float), home, margin, N)
    active = set(np.flatnonzero(pb.margins(Q) <= 1e-4).tolist()) if margin is not None else set()
    _, J = pb.residual(Q)
    g = path_cost_gradient(Q, home)
    lam = np.array([-np.linalg.lstsq(J[k].T, g[k], rcond=None)[0] for k in range(N)])
    nu: dict[int, float] = {}  # multipliers of the active margins
    converged, it, replans, shift, radius = False, 0, 0, 0.0, 0.2

    def done(ok):
        return Q, {"iterations": it, "converged": ok, "cost": path_cost(Q, home), "active": sorted(active)}

    while it < max_iterations:
        it += 1
        _, g, Wd, A, ce = _linearise(pb, Q, lam, active, nu)
        Z, dqp = _null_space_split(A, ce)
        dq, shift = _reduced_step(pb, Wd, Z, dqp, g, shift)
        if dq is None:
            return done(False)
        big = float(np.abs(dq).max())
        if big > radius:  # step 4: the trust region
            dq *= radius / big
        lam_new, nu_new, mu = _multipliers(pb, Wd, A, g, dq, active)
        release = {k for k in active if nu_new[k] > 1e-12}  # m >= 0 needs a multiplier <= 0
        accepted, alpha, blocking = _line_search(pb, Q, dq, mu, active)
        if accepted is None and blocking and replans < 10 * N:
            active |= blocking  # the step ran into these margins: keep them on the boundary
            replans += 1
            it -= 1
            continue
        if accepted is None:
            break  # no descent: the start is already (numerically) stationary
        radius = min(2 * radius, 1.0) if alpha == 1.0 else max(alpha * radius, 1e-6)
        step = float(np.abs(accepted - Q).max())
        Q = accepted
        lam = lam + alpha * (lam_new - lam)
        nu = {k: nu.get(k, 0.0) + alpha * (v - nu.get(k, 0.0)) for k, v in nu_new.items() if k not in release}
        active -= release
        if step < tolerance_rad and not release:
            converged = True
            break
    return done(converged)
