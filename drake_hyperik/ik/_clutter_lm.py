"""The latency stage of the constraint formulation among obstacles: the position task first, by LM.

Most targets of the paper's scenes have collision-free solutions all around, so
the constraint formulation's SNOPT solve (position constraint + minimum-distance
constraint, Sect. 3.3) is usually more than is needed.  ``lm_candidates`` solves
the position task alone, E(theta) = P, by Levenberg-Marquardt on the D-H Jacobian
(``ik._fast.lm_solve_many``, compiled) from a batch of seeded random starts, and
ranks the answers by the paper's Eq. (6) (points in bounding boxes, Table 2):
answers with no link point in a box come first.  The caller verifies those exactly
as it verifies a SNOPT answer (Drake FK, exact SceneGraph distances >= the
clearance asked, the formulation's own clearance, the joint limits) and falls back
to SNOPT with the distance constraint, warm-started from the best-ranked answer,
when none passes.  Nothing here decides success.
"""

from __future__ import annotations

import numpy as np

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.ik._fast import lm_solve_many
from drake_hyperik.ik._solve import random_configurations
from drake_hyperik.scene._box_count import BoxIndex
from drake_hyperik.scene._points import LinkPointModel, link_points_from_centres

# Starts per batch, and batches before SNOPT takes over (a count, never a time).
LM_BATCH = 16
LM_ROUNDS = 8


def eq6_values_mm2(
    arm: Arm, Q: np.ndarray, p_W_target: np.ndarray, boxes: BoxIndex, *, point_model: LinkPointModel, box_penalty: float
) -> np.ndarray:
    """Eq. (6), f = D^2 (mm^2) + C m, as ``scene.points.penalty_objective_mm2``, m counted near pairs only."""
    arm = as_arm(arm)
    centres = arm.joint_centres(Q)  # the last one is the tip E
    e = (centres[..., -1, :] - np.asarray(p_W_target, dtype=float)) * 1000.0
    f = np.sum(e * e, axis=-1)
    if len(boxes.lower):
        pts, _ = link_points_from_centres(arm, centres, point_model)
        f = f + box_penalty * boxes.count(pts)
    return f


def lm_candidates(
    arm: Arm,
    p_W_target: np.ndarray,
    rng: np.random.Generator,
    *,
    count: int,
    boxes: BoxIndex,
    point_model: LinkPointModel,
    box_penalty: float,
    model=None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position-only LM answers from ``count`` seeded random starts, best Eq. (6) value first.

    ``model`` (the arm's ``ArmModel``, e.g. the verifier's) runs the kernel on that plant;
    default: the arm's own model, built once.

    Returns:
        ``(Q, f, err)``: joints ``(count, n)``, their Eq. (6) values (mm^2, the
        points-in-boxes penalty included) and D-H position errors (m), sorted by
        ``f`` (ties in start order).
    """
    arm = as_arm(arm)
    p = np.asarray(p_W_target, dtype=float)
    starts = random_configurations(arm, rng, count)
    Q, err, _ = lm_solve_many(model if model is not None else arm, np.tile(p, (count, 1)), starts)
    f = eq6_values_mm2(arm, Q, p, boxes, point_model=point_model, box_penalty=box_penalty)
    order = np.argsort(f, kind="stable")
    return Q[order], f[order], err[order]
