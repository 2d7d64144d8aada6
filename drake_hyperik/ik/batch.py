"""Many targets at once: a vectorised Levenberg-Marquardt on the D-H model, then Drake verification.

For throughput (workspace sweeps, thousands of targets), ``solve_ik_batch``
runs damped least squares on every target together: one batched forward
kinematics and Jacobian per iteration (the D-H chain in structure-of-arrays
layout), the step ``dq = J^T (J J^T + lambda^2 I)^-1 e`` with a per-target
adaptive damping, joint limits by projection.  Targets still unsolved after
``max_iterations`` are restarted from new seeded random points.  Every answer
is then verified by Drake forward kinematics like any other; a target that
fails verification falls back to ``solve_ik`` (SNOPT with restarts), so the
batch is never less reliable than the single-target path.

The time reported per target is the batch's wall time divided by its size.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from drake_hyperik.arm.kinematics import dh_table
from drake_hyperik.arm.plant import ArmModel
from drake_hyperik.ik.program import IkOptions, build_ik
from drake_hyperik.ik.solve import IkResult, random_configurations, solve_ik

__all__ = ["BatchOptions", "solve_ik_batch", "lm_batch"]


@dataclasses.dataclass
class BatchOptions:
    """Settings of the batched solver.

    Attributes:
        tolerance_m: Success threshold of the position error (1e-9 m = 1e-6 mm).
        converge_m: Error at which a target stops iterating (polished far below
            ``tolerance_m``, to the paper's precision).
        max_iterations: Iterations per restart round.
        restarts: Rounds of fresh random starts for targets not yet converged.
        fallback: Solve targets that fail verification with ``solve_ik`` (SNOPT).
    """

    tolerance_m: float = 1e-9
    converge_m: float = 1e-15
    max_iterations: int = 40
    restarts: int = 3
    fallback: bool = True


def _fk_jacobian(a, ca, sa, d, qT):
    """End-effector positions (3, N) and Jacobians (n, 3, N) of configurations qT (n, N)."""
    n, N = qT.shape
    ct, st = np.cos(qT), np.sin(qT)
    x = np.zeros((3, N))
    y = np.zeros((3, N))
    z = np.zeros((3, N))
    x[0] = y[1] = z[2] = 1.0
    p = np.zeros((3, N))
    zs = np.empty((n, 3, N))
    ps = np.empty((n, 3, N))
    for i in range(n):
        zs[i] = z
        ps[i] = p
        c, s = ct[i], st[i]
        xr = c * x + s * y
        yr = c * y - s * x
        if a[i]:
            p = p + a[i] * xr
        if d[i]:
            p = p + d[i] * z
        x, y, z = xr, ca[i] * yr + sa[i] * z, ca[i] * z - sa[i] * yr
    J = np.cross(zs, p[None] - ps, axis=1)
    return p, J


def _solve_damped(J, e, lam2):
    """w = (J J^T + lam2 I)^-1 e for every column, by the closed-form symmetric 3x3 inverse."""
    a = np.einsum("nb,nb->b", J[:, 0], J[:, 0]) + lam2
    b = np.einsum("nb,nb->b", J[:, 0], J[:, 1])
    c = np.einsum("nb,nb->b", J[:, 0], J[:, 2])
    d = np.einsum("nb,nb->b", J[:, 1], J[:, 1]) + lam2
    f = np.einsum("nb,nb->b", J[:, 1], J[:, 2])
    g = np.einsum("nb,nb->b", J[:, 2], J[:, 2]) + lam2
    # Cofactors of [[a, b, c], [b, d, f], [c, f, g]].
    A00, A01, A02 = d * g - f * f, c * f - b * g, b * f - c * d
    A11, A12, A22 = a * g - c * c, b * c - a * f, a * d - b * b
    det = a * A00 + b * A01 + c * A02
    x, y, z = e
    return np.stack([A00 * x + A01 * y + A02 * z, A01 * x + A11 * y + A12 * z, A02 * x + A12 * y + A22 * z]) / det


def lm_batch(arm, P: np.ndarray, q0: np.ndarray, *, max_iterations: int = 40,
             converge_m: float = 1e-15) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Damped least squares on all targets at once.

    Args:
        arm: The arm.
        P: Targets, shape (N, 3), metres.
        q0: Start configurations, shape (N, n).

    Returns:
        ``(q, err, iterations)``: final joints (N, n), D-H position errors (N,),
        and iterations used per target.
    """
    a, alpha, d = dh_table(arm)
    ca, sa = np.cos(alpha), np.sin(alpha)
    lo, hi = arm.q_lower[:, None], arm.q_upper[:, None]
    qT = np.array(q0, dtype=float).T.copy()
    PT = np.asarray(P, dtype=float).T
    p, J = _fk_jacobian(a, ca, sa, d, qT)
    e = PT - p
    err = np.sqrt(np.sum(e * e, axis=0))
    lam = np.full(len(err), 1e-3 * max(arm.reach_m, 1e-3))
    iters = np.zeros(len(err), dtype=int)
    for _ in range(max_iterations):
        act = np.flatnonzero(err > converge_m)
        if not len(act):
            break
        iters[act] += 1
        Ja, ea, la = J[:, :, act], e[:, act], lam[act]
        w = _solve_damped(Ja, ea, la**2)
        dq = np.einsum("nib,ib->nb", Ja, w)
        qn = np.clip(qT[:, act] + dq, lo, hi)
        pn, Jn = _fk_jacobian(a, ca, sa, d, qn)
        en = PT[:, act] - pn
        errn = np.sqrt(np.sum(en * en, axis=0))
        better = errn < err[act]
        good, bad = act[better], act[~better]
        qT[:, good] = qn[:, better]
        J[:, :, good] = Jn[:, :, better]
        e[:, good] = en[:, better]
        err[good] = errn[better]
        lam[good] *= 0.3
        lam[bad] *= 10.0
    return qT.T.copy(), err, iters


def solve_ik_batch(
    model: ArmModel,
    targets_m: np.ndarray,
    *,
    seed: int = 0,
    options: BatchOptions | None = None,
    q_starts: np.ndarray | None = None,
) -> list[IkResult]:
    """Solve IK for many targets at once; every answer verified by Drake FK.

    Args:
        model: The arm model.
        targets_m: Targets, shape (N, 3), metres.
        seed: Seed of the random starts (recorded in each result).
        options: Settings.
        q_starts: Optional first starts, shape (N, n).

    Returns:
        One ``IkResult`` per target, in order (``solver`` is ``batch-lm``, or
        ``snopt`` where the fallback solved it).
    """
    options = options or BatchOptions()
    t0 = time.perf_counter()
    arm = model.arm
    P = np.asarray(targets_m, dtype=float).reshape(-1, 3)
    N = len(P)
    rng = np.random.default_rng(seed)
    q = random_configurations(arm, rng, N) if q_starts is None else np.array(q_starts, dtype=float)
    q, err, iters = lm_batch(arm, P, q, max_iterations=options.max_iterations, converge_m=options.converge_m)
    for _ in range(options.restarts):
        todo = np.flatnonzero(err > options.tolerance_m)
        if not len(todo):
            break
        q2, err2, it2 = lm_batch(arm, P[todo], random_configurations(arm, rng, len(todo)),
                                 max_iterations=options.max_iterations, converge_m=options.converge_m)
        q[todo], err[todo], iters[todo] = q2, err2, iters[todo] + it2
    share = (time.perf_counter() - t0) / max(N, 1)
    results = []
    fallback_program = None
    for i in range(N):
        ee = model.ee_position(q[i])
        e = float(np.linalg.norm(ee - P[i]))
        if e <= options.tolerance_m:
            results.append(IkResult(target_m=P[i], q=q[i], success=True, error_m=e, ee_m=ee, solver="batch-lm",
                                    iterations=int(iters[i]), attempts=1, solve_time_s=share, seed=seed,
                                    checks={"time_is_batch_share": True, "batch_size": N}))
            continue
        if options.fallback:
            if fallback_program is None:
                fallback_program = build_ik(model, IkOptions())
            r = solve_ik(model, P[i], program=fallback_program, seed=seed + i)
            r.solve_time_s += share
            results.append(r)
        else:
            results.append(IkResult(target_m=P[i], q=q[i], success=False, error_m=e, ee_m=ee, solver="batch-lm",
                                    iterations=int(iters[i]), attempts=1 + options.restarts, solve_time_s=share,
                                    seed=seed, status="not_solved",
                                    reason=f"batch LM did not converge (error {e * 1000:.3g} mm)"))
    return results
