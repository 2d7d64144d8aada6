"""Pose errors at a configuration by Drake FK, and their Gauss-Newton polish (6 x N Jacobian)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import JacobianWrtVariable

from drake_hyperik.ik._pose_target import PoseTarget


def rotation_error_W(R_WE: RotationMatrix, R_WT: RotationMatrix) -> np.ndarray:
    """The world-frame rotation vector log(R_WE R_WT^T) (rad)."""
    quat = (R_WE @ R_WT.inverse()).ToQuaternion()
    v, w = quat.xyz(), quat.w()
    if w < 0:
        v, w = -v, -w
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        return 2.0 * v
    return (2.0 * math.atan2(n, w) / n) * v


def pose_errors(model, q, target: PoseTarget):
    """(position error vector (m), world rotation error vector (rad), R_WE) at ``q``."""
    model.plant.SetPositions(model.plant_context, q)
    X = model.tip.CalcPoseInWorld(model.plant_context)
    return X.translation() - target.p_W_m, rotation_error_W(X.rotation(), target.R_WT), X.rotation()


def polish_pose(model, q: np.ndarray, target: PoseTarget, *, steps: int = 8) -> np.ndarray:
    """Gauss-Newton refinement of the pose with minimum-norm least-squares steps on the 6 x N Jacobian.

    Held joints (equal limits) keep their value; a step that leaves the joint
    limits, or does not reduce the error |dp| + reach * |angle|, is not taken.
    """
    plant, ctx, world = model.plant, model.plant_context, model.plant.world_frame()
    lo, hi = model.arm.q_lower, model.arm.q_upper
    scale = model.arm.reach_m if math.isfinite(model.arm.reach_m) else 1.0
    q = np.array(q, dtype=float)
    dp, dw, _ = pose_errors(model, q, target)
    e = float(np.linalg.norm(dp) + scale * np.linalg.norm(dw))
    for _ in range(steps):
        if e <= 1e-15:
            break
        J = plant.CalcJacobianSpatialVelocity(ctx, JacobianWrtVariable.kQDot, model.tip, np.zeros(3), world, world)
        held = lo == hi
        J[:, held] = 0.0
        # Minimum-norm least-squares step (also for chains of fewer than 6 DOF).
        step = -np.linalg.lstsq(J, np.concatenate([dw, dp]), rcond=None)[0]
        step[held] = 0.0  # exactly: the SVD leaves ~1e-20 in zero columns
        q_new = q + step
        if np.any(q_new < lo) or np.any(q_new > hi):
            break
        dp_new, dw_new, _ = pose_errors(model, q_new, target)
        e_new = float(np.linalg.norm(dp_new) + scale * np.linalg.norm(dw_new))
        if e_new >= e:
            break
        q, dp, dw, e = q_new, dp_new, dw_new, e_new
    return q
