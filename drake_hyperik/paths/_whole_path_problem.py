"""The whole-path program's data and pieces (``paths._whole_path_newton``'s problem).

``Problem`` holds one solve's arm, waypoints, home, clearance margin and joint bounds, and evaluates
its pieces: the residuals c_k = E(q_k) - P_k and Jacobians, the exact position Hessians, the margins,
the bounds, the l1 merit, the constraint rows of every waypoint and the second-order correction.
``null_space_split`` is the Newton iteration's step 2 (module docstring of ``_whole_path_newton``).
"""

from __future__ import annotations

import numpy as np

import drake_hyperik.ik._chain_newton as chain_newton
from drake_hyperik.arm._plant import ArmModel, as_arm
from drake_hyperik.paths._newton_kernel import min_norm_steps, null_space_qr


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


def null_space_split(A, ce, rows):
    """Step 2: per waypoint an orthonormal null-space basis of A_k, padded with zero columns to n - 3
    (``Z``, (N, n, n - 3); ``sizes`` its columns that count), and the minimum-norm dq_p = -A_k^+ c_k,
    by Householder QR (``paths._newton_kernel.null_space_qr``).  Returns ``(Z, sizes, dqp, (Q, R))``
    or None when some A_k is rank deficient."""
    N, m, n = A.shape
    Qf, R, Z, dqp = np.zeros((N, n, n)), np.zeros((N, m, m)), np.zeros((N, n, n - 3)), np.zeros((N, n))
    if not null_space_qr(A, rows, ce, Qf, R, Z, dqp):
        return None
    return Z, n - rows, dqp, (Qf, R)


class _Remembered:
    """A margin function that remembers its last few answers, keyed by the joints' bytes: the merit at the
    line search's start asks for the values whose gradients the linearisation just took, and the correction
    may ask twice at the same joints (a value is served from a remembered gradient's answer, which holds it)."""

    def __init__(self, margin, size: int = 8):
        self.margin, self.size = margin, size
        self.kept: dict[bytes, tuple] = {}

    def __call__(self, q, gradient=False):
        key = q.tobytes()
        hit = self.kept.get(key)
        if hit is None or (gradient and hit[1] is None):
            hit = self.margin(q, True) if gradient else (self.margin(q, False), None)
            if len(self.kept) >= self.size:
                del self.kept[next(iter(self.kept))]
            self.kept[key] = hit
        return hit if gradient else hit[0]


class Problem:
    """The data of one whole-path solve and its pieces (residuals, margins, W products)."""

    def __init__(self, arm, P, home, margin, N):
        self.geom, self.cols = chain_newton.packed_chain(arm)
        arm = arm.arm if isinstance(arm, ArmModel) else as_arm(arm)
        self.arm, self.P, self.home, self.N = arm, P, home, N
        self.margin = None if margin is None else _Remembered(margin)
        # Joint bounds as inequalities h >= 0; a joint held at lo == hi (a model file's joint off the
        # chain) is an equality (k, j, 0) at every waypoint, never released.
        moves = arm.q_lower < arm.q_upper
        self.lo = np.where(moves, arm.q_lower, -np.inf)
        self.hi = np.where(moves, arm.q_upper, np.inf)
        self.held_at = np.asarray(arm.q_lower, dtype=float)
        self.holds = {(k, int(j), 0) for k in range(N) for j in np.flatnonzero(~moves)}
        self.diag = np.full(N, 4.0)  # W's cost part: diagonal blocks diag_k I, off-diagonal -2 I
        self.diag[0] = 2.0 + (2.0 if home is not None else 0.0)
        self.diag[-1] = 2.0 if N > 1 else self.diag[-1]
        if N == 1:
            self.diag[0] = 2.0 if home is not None else 0.0

    def residual(self, Qx):
        """c_k = E(q_k) - P_k and J_k = dE/dq (N, 3, n), by the compiled chain kernel."""
        Qx = np.ascontiguousarray(Qx)
        p, J = np.zeros((len(Qx), 3)), np.zeros((len(Qx), 3, Qx.shape[1]))
        chain_newton.positions_jacobians(self.geom, self.cols, Qx, p, J)
        return p - self.P, J

    def hessians(self, Qx, lam):
        """sum_i lambda_ki d^2 E_i(q_k) / dq^2 per waypoint (exact, ``ik._chain_newton``)."""
        H = np.zeros((len(Qx), Qx.shape[1], Qx.shape[1]))
        chain_newton.position_hessians(self.geom, self.cols, np.ascontiguousarray(Qx), np.ascontiguousarray(lam), H)
        return H

    def margins(self, Qx, skip=()):
        """m(q_k) per waypoint (0 where there is no margin, and for the waypoints in ``skip``)."""
        if self.margin is None:
            return np.zeros(self.N)
        return np.array([0.0 if k in skip else self.margin(q, False) for k, q in enumerate(Qx)])

    @staticmethod
    def w_times(Wd, X):
        """W X for the block-tridiagonal W (diagonal blocks ``Wd``, off-diagonal -2 I)."""
        out = (Wd @ X[..., None])[..., 0]
        out[1:] -= 2 * X[:-1]
        out[:-1] -= 2 * X[1:]
        return out

    def bound(self, Qx, b):
        """``(h, row)`` of joint bound ``b = (k, j, side)``: h = q_kj - lo_j (side -1), hi_j - q_kj (side +1),
        or for a held joint q_kj - lo_j = 0 (side 0)."""
        k, j, side = b
        row = np.zeros(Qx.shape[1])
        row[j] = 1.0 if side <= 0 else -1.0
        if side == 0:
            return Qx[k, j] - self.held_at[j], row
        return (Qx[k, j] - self.lo[j] if side < 0 else self.hi[j] - Qx[k, j]), row

    def on_bounds(self, Qx, bounds):
        """``Qx`` with each joint of ``bounds`` that is within 1e-12 rad of its limit (or held value) put
        exactly on it: the Newton rows leave it a rounding off (-4e-28 past a held 0), which the
        acceptance's strict limit check rejects."""
        out = Qx.copy()
        for k, j, side in bounds:
            v = self.held_at[j] if side == 0 else (self.lo[j] if side < 0 else self.hi[j])
            if abs(out[k, j] - v) <= 1e-12:
                out[k, j] = v
        return out

    def bounds_at(self, Qx, tol: float) -> set:
        """The joint bounds that ``Qx`` is within ``tol`` of, or beyond (as ``(k, j, side)``)."""
        below = np.argwhere(Qx < self.lo + tol)
        above = np.argwhere(Qx > self.hi - tol)
        return {(int(k), int(j), -1) for k, j in below} | {(int(k), int(j), 1) for k, j in above}

    def merit(self, Qx, mu, active, bounds=frozenset()):
        f = path_cost(Qx, self.home) + mu * float(np.abs(self.residual(Qx)[0]).sum())
        if active:
            f += mu * float(sum(abs(self.margin(Qx[k], False)) for k in active))
        if bounds:
            f += mu * float(sum(abs(self.bound(Qx, b)[0]) for b in bounds))
        return f

    def constraint_rows(self, Qx, c, J, active, bounds):
        """``(A, ce, rows, labels)``: per waypoint the rows J_k (values c_k), then an active margin's dm/dq
        (m) and each active joint bound's row (h), in ``bounds``' sorted order; ``rows`` how many count;
        ``labels`` maps ``(k, row)`` past the position's to its margin (``k``) or bound (``(k, j, side)``)."""
        N, n = Qx.shape
        per = np.zeros(N, dtype=np.int64)
        for b in bounds:
            per[b[0]] += 1
        A, ce = np.zeros((N, 4 + int(per.max(initial=0)), n)), np.zeros((N, 4 + int(per.max(initial=0))))
        A[:, :3], ce[:, :3] = J, c
        rows = np.full(N, 3, dtype=np.int64)
        labels: dict = {}
        for k in active:
            ce[k, 3], A[k, 3] = self.margin(Qx[k], True)
            rows[k] = 4
            labels[(k, 3)] = k
        for b in sorted(bounds):  # the joint bounds' rows after the position's and the margin's
            k = b[0]
            ce[k, rows[k]], A[k, rows[k]] = self.bound(Qx, b)
            labels[(k, int(rows[k]))] = b
            rows[k] += 1
        return A, ce, rows, labels

    def corrected(self, Qx, active, bounds=frozenset(), sweeps: int = 3):
        """Second-order correction: minimum-norm Gauss-Newton steps back onto every waypoint, active
        margin and active joint bound (avoids the Maratos effect that stalls l1-merit steps); up to
        ``sweeps`` of them, fewer once every one of them is back within 1e-13 (m, or rad for a bound).
        The steps are -A_k^+ c_k of the constraint rows (``constraint_rows``), compiled (``min_norm_steps``)."""
        out = Qx
        for _ in range(sweeps):
            cx, Jx = self.residual(out)
            A, ce, rows, _ = self.constraint_rows(out, cx, Jx, active, bounds)
            if float(np.abs(ce).max()) < 1e-13:
                break
            dq, ok = np.zeros_like(out), np.zeros(self.N, dtype=np.bool_)
            min_norm_steps(A, rows, ce, dq, ok)
            for k in np.flatnonzero(~ok):  # a row is zero or in the others' span: the pseudo-inverse
                dq[k] = -np.linalg.pinv(A[k, : rows[k]]) @ ce[k, : rows[k]]
            out = out + dq
        return out
