"""What an IK answer achieves for each constraint asked, recomputed from its joints.

The joint limits, the approach angle and the distance to the seed of
``nearest`` mode, from the returned joints by Drake forward kinematics
(``ik._acceptance`` decides success from these figures and the position).
"""

from __future__ import annotations

import math

import numpy as np

from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.ik._fast import fast_solver

# Numerical slack of the checks made from the returned joints: the solvers meet
# constraints to ~1e-6 and polishing moves the joints by ~1e-7 rad; an answer
# short by more than the slack is rejected and the solve goes on.
APPROACH_SLACK_RAD = 1e-8
LIMIT_SLACK_RAD = 1e-12


def approach_angle_rad(model: ArmModel, q, axis) -> float:
    """Angle between the tool axis (``Arm.tool_axis`` in the tool frame) and ``axis`` at ``q``, by Drake FK."""
    model.plant.SetPositions(model.plant_context, np.asarray(q, dtype=float))  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
    x_W = model.tip.CalcPoseInWorld(model.plant_context).rotation().matrix() @ model.arm.tool_axis
    axis = np.asarray(axis, dtype=float)
    return math.acos(max(-1.0, min(1.0, float(x_W @ axis) / np.linalg.norm(axis))))


def constraint_checks(
    model: ArmModel, q, *, approach_axis=None, approach_angle_rad_max: float = math.pi, q_ref: np.ndarray | None = None
) -> tuple[bool, dict]:
    """What ``q`` achieves for each constraint asked, recomputed from the joints.

    Returns ``(all hold, figures)``; the figures are ``joint_limits_respected``
    (with ``joint_limit_violation_deg``), with an approach constraint
    ``approach_angle_deg`` / ``approach_angle_limit_deg`` / ``approach_holds``,
    and with a reference ``q_ref`` (nearest mode) ``seed_distance_deg``
    (||q - q_ref||, unwrapped, the quantity ``nearest`` minimises).
    """
    q = np.asarray(q, dtype=float)
    values = q.tolist()
    if len(values) == model.arm.num_positions and all(map(math.isfinite, values)):
        ok, figures = limit_checks(model, values)
    else:
        violation = (
            float(np.max(np.maximum(model.arm.q_lower - q, q - model.arm.q_upper)))
            if np.all(np.isfinite(q))
            else math.inf
        )
        ok, figures = _limit_figures(violation)
    if approach_axis is not None:
        angle = approach_angle_rad(model, q, approach_axis) if np.all(np.isfinite(q)) else math.inf
        holds = angle <= approach_angle_rad_max + APPROACH_SLACK_RAD
        figures.update(
            {
                "approach_angle_deg": math.degrees(angle) if math.isfinite(angle) else None,
                "approach_angle_limit_deg": math.degrees(approach_angle_rad_max),
                "approach_holds": bool(holds),
            }
        )
        ok = ok and holds
    if q_ref is not None:
        figures["seed_distance_deg"] = math.degrees(float(np.linalg.norm(q - q_ref)))
    return bool(ok), figures


def _limit_figures(violation: float) -> tuple[bool, dict]:
    """Whether the largest limit excess ``violation`` is within the slack, and its figures."""
    ok = violation <= LIMIT_SLACK_RAD
    return ok, {
        "joint_limits_respected": ok,
        "joint_limit_violation_deg": max(0.0, math.degrees(violation)) if math.isfinite(violation) else None,
    }


def limit_checks(model, values: list[float], solver=None) -> tuple[bool, dict]:
    """The joint-limit part of ``constraint_checks`` for finite joints ``values`` (one plain float per position).

    The largest excess over the limits, in plain floats (a few numpy calls on
    9 joints cost more than the loop); -inf on an arm without limits.
    ``solver``: the model's ``fast_solver`` (its limits), when the caller has it.
    """
    solver = solver or fast_solver(model)
    if not solver.limited:  # every limit infinite: each joint's excess is -inf (_limit_figures(-inf))
        return True, {"joint_limits_respected": True, "joint_limit_violation_deg": None}
    violation = -math.inf
    for v, (lo, hi) in zip(values, solver.limit_pairs):
        if lo - v > violation:
            violation = lo - v
        if v - hi > violation:
            violation = v - hi
    return _limit_figures(violation)


def kernel_limit_checks(model, q) -> tuple[bool, dict]:
    """``constraint_checks`` of a verified kernel answer (no approach axis, no reference), in plain floats.

    The limits are recomputed from the joints; on an arm without limits only
    finite joints count, and a verified answer's are (its Drake FK error is finite).
    """
    return limit_checks(model, q.tolist())
