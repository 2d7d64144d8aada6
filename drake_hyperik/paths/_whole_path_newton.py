"""The whole-path program's solver: Newton's method on its KKT conditions, structure used, globalised.

    minimise  f(Q) = sum_k ||q_{k+1} - q_k||^2  (+ ||q_0 - q_home||^2)
    subject to  c_k = E(q_k) - P_k = 0,   m(q_k) >= 0 (optional clearance margin),
                lo <= q_k <= hi (the joint limits)

One iteration is a sequence of named steps:

1. ``_linearise``: c_k, J_k (the chain kernel, compiled: ``ik._chain_newton``), the
   cost gradient g, the exact Hessian of the Lagrangian W (block tridiagonal: the
   cost's 2/4 I and -2 I, plus each waypoint's sum_i lambda_i d^2 E_i/dq^2, exact
   from the axes and the Jacobian columns), and the active margins' rows dm/dq
   and the active joint bounds' rows (+-e_j: the joint held on its limit).
2. ``null_space_split`` (``paths._whole_path_problem``): per waypoint, the minimum-norm
   step dq_p = -A_k^+ c_k onto the linearised constraints and an orthonormal basis Z_k
   of their null space, by Householder QR (compiled: ``paths._newton_kernel``);
   ``_margin_curvature``: each active margin's curvature, by forward differences of
   Drake's gradient along Z_k and dq_p only (all the step uses of it).
3. ``_reduced_step``: y solves Z^T W Z y = -Z^T (g + W dq_p), block tridiagonal, by
   compiled block Cholesky in O(N), with a Levenberg shift mu I of at least
   ``SHIFT_FLOOR`` (a flat direction makes the matrix singular).  Where it is not
   positive definite (a saddle, or far from the solution) the shift grows: from half
   the last one, doubled until the factorisation succeeds and then narrowed
   (bisection) to within 2 % of the least shift that factors, so that at a saddle
   the step follows the negative curvature instead of creeping.  The shift is
   remembered between iterations and fades out; once the last step is below
   1e-2 rad only the floor is tried first (Newton's own rate).
4. Trust region: a step longer than ``radius`` (infinity norm) is shortened by a
   larger shift (``_fit_shift``: Levenberg-Marquardt, not a scaled Newton step, which
   near a singular matrix points along its one flat direction); the radius doubles
   after a full step and shrinks to the accepted fraction otherwise.
5. ``_line_search``: backtracking on the l1 merit f + mu sum |c| (+ active
   margins and bounds); a trial that fails it is tried again after a second-order
   correction (up to three Gauss-Newton sweeps back onto the waypoints, active
   margins and bounds); a trial that makes an inactive margin negative, or takes
   a joint past its limit, adds that margin or bound to the active set and the
   step is recomputed.  A step below 1e-6 rad may raise
   the merit by 1e-10 of itself, the rounding of the distances in it.
6. Multipliers by least squares on W dq + g + A^T lambda = 0 (step 2's QR); an
   active margin or bound whose multiplier has the wrong sign leaves the set.

Converged: the largest joint step below ``tolerance_rad`` with no margin leaving
the set (at a full Newton step near the solution this means the KKT conditions
hold to that order).
"""

from __future__ import annotations

import numpy as np

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.paths._newton_kernel import block_cholesky_solve, qr_multipliers
from drake_hyperik.paths._whole_path_problem import Problem, null_space_split, path_cost, path_cost_gradient


def block_tridiagonal_solve(D: list[np.ndarray], B: list[np.ndarray], r: list[np.ndarray]):
    """Solve the SPD block-tridiagonal system (diagonal D_k, super-diagonal B_k) by block Cholesky.

    The blocks may differ in size; the compiled kernel (``paths._newton_kernel``)
    does the work.  Raises ``np.linalg.LinAlgError`` when a pivot block is not
    positive definite.
    """
    sizes = np.array([len(d) for d in D], dtype=np.int64)
    N, s = len(D), int(sizes.max())
    Da, Ba, ra = np.zeros((N, s, s)), np.zeros((max(N - 1, 1), s, s)), np.zeros((N, s))
    for k in range(N):
        Da[k, : sizes[k], : sizes[k]] = D[k]
        ra[k, : sizes[k]] = r[k]
        if k < N - 1:
            Ba[k, : sizes[k], : sizes[k + 1]] = B[k]
    y = np.zeros((N, s))
    if not block_cholesky_solve(Da, Ba, ra, sizes, 0.0, y):
        raise np.linalg.LinAlgError("a pivot block is not positive definite")
    return [y[k, : sizes[k]] for k in range(N)]


SHIFT_FLOOR = 1e-8
"""The least Levenberg shift (the cost's Hessian has entries 2 to 4).  A program with a flat direction
(no home, and a joint that moves neither the tip nor a margin at any waypoint: the tool point on the
last joint's axis, as on ``arm7_tool.urdf``) has a singular reduced matrix; unshifted, rounding along
that direction makes steps of 1e-3 rad for ever (never converged).  The shift leaves the solution as it
is and slows Newton's rate only where the curvature is below ~1e-6."""


def _linearise(pb: Problem, Q, lam, active, nu, bounds=frozenset()):
    """Step 1: residuals, gradient, W's diagonal blocks, and the constraint rows per waypoint.

    Returns ``(c, g, Wd, A, ce, rows, labels)``: ``A`` (N, m, n) holds J_k, then for an active
    margin dm/dq and for each active joint bound its row; ``ce`` (N, m) the constraint values;
    ``rows`` how many count; ``labels`` maps ``(k, row)`` past the position's to its margin
    (``k``) or bound (``(k, j, side)``) (``Problem.constraint_rows``)."""
    c, J = pb.residual(Q)
    g = path_cost_gradient(Q, pb.home)
    n = Q.shape[1]
    Wd = pb.diag[:, None, None] * np.eye(n) + pb.hessians(Q, lam)
    A, ce, rows, labels = pb.constraint_rows(Q, c, J, active, bounds)
    return c, g, Wd, A, ce, rows, labels


def _margin_curvature(pb: Problem, Q, Wd, A, Z, sizes, dqp, active, nu) -> dict:
    """Step 2b: each active margin's curvature H = d^2 m/dq^2 where the step needs it, by forward
    differences of Drake's gradient along V_k = [Z_k, dq_p / |dq_p|] (n - rows + 1 of them, not n;
    n - rows once |dq_p| < 1e-13 rad).

    Step 3 uses H only as Z_k^T H Z_k and Z_k^T H dq_p: ``Wd[k]`` gains nu_k V_k sym(V_k^T H V_k) V_k^T,
    the same there as the whole symmetrised H.  Step 6 needs H dq_k, and dq_k = dq_p + Z_k y_k lies in
    V_k's span: H dq_k = (H V_k) V_k^T dq_k, from the same differences.  Returns ``{k: (V_k, D_k)}``,
    D_k = nu_k (H V_k - V_k sym(V_k^T H V_k)): what ``Wd[k]`` lacks of nu_k H dq_k is D_k V_k^T dq_k.
    """
    eps = 1e-4  # distance gradients are GJK-accurate to ~1e-6: a wide stencil
    out = {}
    for k in active:
        if nu.get(k, 0.0) == 0.0:
            continue
        V = Z[k, :, : sizes[k]]
        size = float(np.linalg.norm(dqp[k]))
        if size > 1e-13:  # below, the waypoint is on its constraints to rounding: H dq_p is nil
            V = np.column_stack([V, dqp[k] / size])
        HV = np.array([(pb.margin(Q[k] + eps * v, True)[1] - A[k, 3]) / eps for v in V.T]).T  # (n, p)
        S = V.T @ HV
        VS = V @ (0.5 * (S + S.T))
        Wd[k] = Wd[k] + nu[k] * (VS @ V.T)
        out[k] = (V, nu[k] * (HV - VS))
    return out


def _reduced_step(pb: Problem, Wd, Z, sizes, dqp, g, damping, radius=np.inf):
    """Step 3: dq = dq_p + Z y from the reduced Newton system, with the least Levenberg shift that
    factors (starting from half the last one), raised until the step fits the trust region
    (``_fit_shift``).  Returns ``(dq, shift)`` or ``(None, shift)``."""
    Wdqp = pb.w_times(Wd, dqp)
    Zt = np.transpose(Z, (0, 2, 1))
    r = -(Zt @ (g + Wdqp)[..., None])[..., 0]
    B = -2 * (Zt[:-1] @ Z[1:]) if pb.N > 1 else np.zeros((1,) + Z.shape[2:] * 2)
    ZWZ = Zt @ Wd @ Z
    y = np.zeros(r.shape)
    shift = max(damping / 2, SHIFT_FLOOR)
    failed = -1.0  # the largest shift known not to factor
    while not block_cholesky_solve(ZWZ, B, r, sizes, shift, y):
        failed = shift
        shift *= 2
        if shift > 1e6:
            return None, shift
    if failed >= 0.0:  # narrow the shift down to within 2 % of the least that factors
        ok = shift
        while ok - failed > 0.02 * ok:
            mid = 0.5 * (failed + ok)
            if block_cholesky_solve(ZWZ, B, r, sizes, mid, y):
                ok = mid
            else:
                failed = mid
        if ok != shift:
            shift = ok
        block_cholesky_solve(ZWZ, B, r, sizes, shift, y)
    dq = dqp + (Z @ y[..., None])[..., 0]
    if float(np.abs(dq).max()) > radius:
        return _fit_shift(ZWZ, B, r, sizes, Z, dqp, shift, radius)
    return dq, shift


def _fit_shift(ZWZ, B, r, sizes, Z, dqp, least, radius, halvings: int = 6):
    """The step of a larger shift, fitted to the trust region: ``(dq, shift)`` with ``|dq|_inf <= radius``.

    The least shift that factors leaves the shifted matrix nearly singular wherever the program is flat
    or barely indefinite (every waypoint free to turn a joint that moves neither the tip nor the cost,
    an arm without a home); its step there is huge (1e11 rad) and points along that one direction, and
    scaling it down to the radius discards the rest.  A larger shift (Levenberg-Marquardt) bends the step
    toward the gradient instead: the shift is quadrupled from twice the least until the step fits the
    radius, then bisected ``halvings`` times toward the largest step that still fits.
    """
    y = np.zeros(r.shape)
    lo, hi = least, max(2 * least, 1e-6)
    while True:
        block_cholesky_solve(ZWZ, B, r, sizes, hi, y)
        dq = dqp + (Z @ y[..., None])[..., 0]
        if float(np.abs(dq).max()) <= radius or hi > 1e6:
            break
        lo, hi = hi, 4 * hi
    for _ in range(halvings):
        mid = 0.5 * (lo + hi)
        block_cholesky_solve(ZWZ, B, r, sizes, mid, y)
        trial = dqp + (Z @ y[..., None])[..., 0]
        if float(np.abs(trial).max()) <= radius:
            hi, dq = mid, trial
        else:
            lo = mid
    return dq, hi


def _multipliers(pb: Problem, Wd, factors, rows, labels, g, dq, curved):
    """Step 6: least-squares multipliers of W dq + g + A^T lambda = 0 (from step 2's QR factors), the
    margins' curvature times dq whole (``_margin_curvature``); those of the active margins and joint
    bounds (by ``labels``); the merit's weight mu = 2 max |multiplier|."""
    v = g + pb.w_times(Wd, dq)
    for k, (V, D) in curved.items():  # Wd[k] holds nu V sym(V^T H V) V^T: D (V^T dq) turns it into nu H dq
        v[k] += D @ (V.T @ dq[k])
    lam = np.zeros((pb.N, factors[1].shape[1]))
    qr_multipliers(factors[0], factors[1], rows, v, lam)
    of = {label: float(lam[k, r]) for (k, r), label in labels.items()}
    mu = 2.0 * float(np.abs(lam).max()) + 1e-9
    return lam[:, :3].copy(), of, mu


def _line_search(pb: Problem, Q, dq, mu, active, bounds=frozenset()):
    """Step 5: ``(accepted Q or None, alpha, blocking)``: ``blocking`` the waypoints whose inactive
    margin and the ``(k, j, side)`` joint bounds the step would cross."""
    m0 = pb.merit(Q, mu, active, bounds)
    # A step below 1e-6 rad is in Newton's quadratic range, where the merit's change is below the
    # rounding of the distances it holds: such a step may raise it by 1e-10 of itself.
    slack = 1e-10 * (1.0 + abs(m0)) if float(np.abs(dq).max()) < 1e-6 else 1e-15
    alpha, blocking = 1.0, set()
    while alpha > 1e-8:
        for corrected in (False, True):  # the plain step, then (only if it fails) its correction
            trial = pb.corrected(Q + alpha * dq, active, bounds) if corrected else Q + alpha * dq
            if not np.all(np.isfinite(trial)) or pb.merit(trial, mu, active, bounds) > m0 + slack:
                continue
            crossed = {b for b in pb.bounds_at(trial, -1e-12) if b not in bounds}
            if crossed:
                blocking |= crossed
                continue
            if pb.margin is not None:
                mt = pb.margins(trial, skip=active)
                blocked = {k for k in range(pb.N) if k not in active and mt[k] < 0}
                if blocked:
                    blocking |= blocked
                    continue
            return trial, alpha, blocking
        if blocking:
            return None, alpha, blocking
        alpha *= 0.5
    return None, alpha, blocking


def _hold_on(pb: Problem, blocking, active: set, bounds: set) -> bool:
    """Add the margins (waypoint ``k``) and joint bounds (``(k, j, side)``) of ``blocking`` to the active sets,
    each only while its waypoint keeps a free direction (fewer constraint rows than joints: with as many,
    the rows are near dependent and the step blows up); whether any was added."""
    rows = 3 + np.zeros(pb.N, dtype=np.int64)
    for k in active:
        rows[k] += 1
    for b in bounds:
        rows[b[0]] += 1
    added = False
    for x in sorted(
        blocking, key=lambda x: x if isinstance(x, tuple) else (x, -1, 0)
    ):  # a margin first, at its waypoint
        k = x[0] if isinstance(x, tuple) else x
        if rows[k] + 1 < pb.arm.num_positions:
            (bounds if isinstance(x, tuple) else active).add(x)
            rows[k] += 1
            added = True
    return added


def newton_whole_path(
    arm: Arm | ArmModel,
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
        arm: The arm, or its model (``ArmModel``: its cached kernel layout is used).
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
    Q = np.array(Q0, dtype=float)
    N = Q.shape[0]
    home = None if q_home is None else np.asarray(q_home, dtype=float)
    pb = Problem(arm, np.asarray(waypoints_m, dtype=float), home, margin, N)
    active = set(np.flatnonzero(pb.margins(Q) <= 1e-4).tolist()) if margin is not None else set()
    _, J = pb.residual(Q)
    g = path_cost_gradient(Q, home)
    lam = -np.linalg.solve(J @ np.transpose(J, (0, 2, 1)), (J @ g[..., None]))[..., 0]  # least squares J^T lam = -g
    nu: dict[int, float] = {}  # multipliers of the active margins
    bounds = pb.bounds_at(Q, 1e-10) | pb.holds  # the active joint bounds (k, j, side): the joints held on them
    converged, it, replans, shift, radius, step = False, 0, 0, 0.0, 0.2, np.inf

    def done(ok):
        return Q, {
            "iterations": it,
            "converged": ok,
            "cost": path_cost(Q, home),
            "active": sorted(active),
            "bounds_active": len(bounds - pb.holds),
        }

    while it < max_iterations:
        it += 1
        _, g, Wd, A, ce, rows, labels = _linearise(pb, Q, lam, active, nu, bounds)
        if int(rows.max()) > Q.shape[1]:
            return done(False)  # more active constraints at a waypoint than joints
        split = null_space_split(A, ce, rows)
        if split is None:
            return done(False)
        Z, sizes, dqp, factors = split
        curved = _margin_curvature(pb, Q, Wd, A, Z, sizes, dqp, active, nu)
        # Near the solution (a step below 1e-2 rad) the remembered shift is dropped (to the floor).
        dq, shift = _reduced_step(pb, Wd, Z, sizes, dqp, g, shift if step >= 1e-2 else 0.0, radius)
        if dq is None:
            return done(False)
        big = float(np.abs(dq).max())
        if big > radius:  # step 4: the trust region (a step that no shift up to 1e6 fitted)
            dq *= radius / big
        lam_new, of, mu = _multipliers(pb, Wd, factors, rows, labels, g, dq, curved)
        nu_new = {k: of[k] for k in active}
        release = {k for k in active if nu_new[k] > 1e-12}  # m >= 0 needs a multiplier <= 0
        release_bounds = {b for b in bounds if b[2] != 0 and of[b] > 1e-12}  # as h >= 0; holds stay
        accepted, alpha, blocking = _line_search(pb, Q, dq, mu, active, bounds)
        if accepted is None and blocking and replans < 10 * N and _hold_on(pb, blocking, active, bounds):
            replans += 1  # the step ran into these margins and joint bounds: now kept on the boundary
            it -= 1
            continue
        if accepted is None:
            break  # no descent: the start is already (numerically) stationary
        radius = min(2 * radius, 1.0) if alpha == 1.0 else max(alpha * radius, 1e-6)
        step = float(np.abs(accepted - Q).max())
        Q = pb.on_bounds(accepted, bounds)
        lam = lam + alpha * (lam_new - lam)
        nu = {k: nu.get(k, 0.0) + alpha * (v - nu.get(k, 0.0)) for k, v in nu_new.items() if k not in release}
        active -= release
        bounds -= release_bounds
        if step < tolerance_rad and not release and not release_bounds:
            converged = True
            break
    return done(converged)
