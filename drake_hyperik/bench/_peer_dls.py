"""Pinocchio DLS, the benchmark peer's loop: damped least squares with restarts on a Pinocchio model.

``bench._peers.pinocchio_dls`` configures it; here are its task (position or
pose error and frame Jacobian), one start and one target.
"""

from __future__ import annotations

import math

import numpy as np


def restart_box(model) -> tuple[np.ndarray, np.ndarray]:
    """The box of ``pinocchio_dls``'s random restarts: the joint limits within [-pi, pi]."""
    lo = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -math.pi)
    hi = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, math.pi)
    return np.maximum(lo, -math.pi), np.minimum(hi, math.pi)


def pin_task(pin, model, fid, P, R):
    """``(err, jacobian)`` of ``pinocchio_dls``'s task: position (R None) or pose of frame ``fid``.

    ``err(q, i)`` returns ``(e, e_p, |e_p|, |e_r|)`` with ``e = [p* - p, log3(R* R^T)]``
    (position only: ``e = e_p``); ``jacobian(q)`` the 3xn or 6xn
    ``LOCAL_WORLD_ALIGNED`` frame Jacobian.
    """
    data = model.createData()
    pose = R is not None

    def err(q, i):
        pin.framesForwardKinematics(model, data, q)
        M = data.oMf[fid]
        ep = P[i] - M.translation
        if not pose:
            return ep, ep, float(np.linalg.norm(ep)), 0.0
        er = pin.log3(R[i] @ M.rotation.T)
        return np.concatenate([ep, er]), ep, float(np.linalg.norm(ep)), float(np.linalg.norm(er))

    def jacobian(q):
        pin.computeJointJacobians(model, data, q)
        J = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J[:3] if not pose else J

    return err, jacobian


def dls_target(err, jacobian, start, *, rng, lo, hi, max_restarts, **step):
    """One target of ``pinocchio_dls``: ``start``, then uniform restarts; ``(q, done, attempts, steps)``."""
    q = start.copy()
    done = False
    attempts = steps = 0
    for attempt in range(1 + max_restarts):
        if attempt:
            q = rng.uniform(lo, hi)
        attempts = attempt + 1
        q, done, k = dls_start(err, jacobian, q, **step)
        steps += k
        if done:
            break
    return q, done, attempts, steps


def dls_start(err, jacobian, q, *, tol_p, tol_r, max_iter, damping, adaptive, m, box=None):
    """One start of ``pinocchio_dls``: at most ``max_iter`` damped steps; ``(q, done, steps)``.

    ``box``: ``(lower, upper)`` joint limits that every step is projected into, or None.
    """
    eye = np.eye(m)
    e, _, np_, nr = err(q)
    steps = 0
    for _ in range(max_iter):
        if np_ <= tol_p and nr <= tol_r:
            return q, True, steps
        steps += 1
        J = jacobian(q)
        ee = float(e @ e)
        lam = damping + (ee if adaptive else 0.0)
        JJt = J @ J.T
        for _ in range(8):
            dq = J.T @ np.linalg.solve(JJt + lam * eye, e)
            qn = q + dq if box is None else np.clip(q + dq, box[0], box[1])
            en, _, npn, nrn = err(qn)
            if float(en @ en) < ee:
                break
            lam *= 10.0
        q, e, np_, nr = qn, en, npn, nrn
    return q, bool(np_ <= tol_p and nr <= tol_r), steps
