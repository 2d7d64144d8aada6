"""The one acceptance: do these joints answer this task?  Every figure recomputed from the joints.

Every producer of an answer (single IK, clutter IK, poses, multi-start
candidates, reach maps, path waypoints) asks :func:`accept` before it calls a
configuration a success, so the rules cannot drift between them:

- position error by Drake forward kinematics <= ``task.tolerance_m``;
- orientation error (angle of R_WT^T R_WE) <= the pose's tolerance, when a pose;
- joint limits (to ``LIMIT_SLACK_RAD``);
- approach angle between the arm's tool axis and the asked axis, when asked;
- exact SceneGraph distance to the true shapes >= the clearance asked
  (``CLEARANCE_SLACK_M`` below it is numerical noise), when there are obstacles;
- no overlap between the arm's own links, when the verifier checks self-collision.

The figures returned use the names ``results.json`` records (mm, degrees).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_hyperik.ik._checks import constraint_checks, limit_checks
from drake_hyperik.ik._fast import fast_solver
from drake_hyperik.ik._fk_many import tip_fk
from drake_hyperik.units import M_TO_MM

# Exact distances this far below the clearance asked still count (GJK/EPA noise).
CLEARANCE_SLACK_M = 1e-9


@dataclasses.dataclass(frozen=True)
class Task:
    """What an answer must achieve (SI units).

    Attributes:
        p_W_m: Target position of the tool point in the world (m).
        tolerance_m: Largest position error (m).
        R_WT: Target orientation of the tool frame (a 3x3 matrix), or None.
        orientation_tolerance_rad: Largest orientation error with ``R_WT``.
        approach_axis: World direction the tool axis must point along, or None.
        approach_angle_rad: Largest angle between the tool axis and ``approach_axis``.
        clearance_m: Least exact distance to every obstacle (m); 0 means no overlap.
    """

    p_W_m: np.ndarray
    tolerance_m: float = 1e-9
    R_WT: np.ndarray | None = None
    orientation_tolerance_rad: float = 0.0
    approach_axis: np.ndarray | None = None
    approach_angle_rad: float = math.pi
    clearance_m: float = 0.0


def clearance_figures(min_distance_m: float, *, required_m: float, requested_m: float | None = None) -> dict:
    """``clearance_mm`` beside what was asked, and whether it holds (>= required, or no overlap when 0)."""
    requested_m = required_m if requested_m is None else requested_m
    holds = min_distance_m >= required_m - CLEARANCE_SLACK_M if required_m > 0 else min_distance_m >= 0
    return {
        "clearance_mm": min_distance_m * M_TO_MM if math.isfinite(min_distance_m) else None,
        "clearance_requested_mm": requested_m * M_TO_MM,
        "clearance_required_mm": required_m * M_TO_MM,
        "clearance_holds": bool(holds),
    }


def clearance_shortfall(figures: dict) -> str:
    """Why an answer failed on clearance ("" when it did not): the distance kept, the pair, the clearance asked.

    ``figures`` are :func:`accept`'s (with ``clearance_figures``): the text names
    the least exact distance kept, the closest (link, obstacle) pair and the
    clearance asked, e.g. ``"; it keeps 0.2 mm from the obstacles (link_3 to
    ball), below the 0.5 mm clearance asked"``.
    """
    if figures.get("clearance_holds", True):
        return ""
    kept, pair = figures.get("clearance_mm"), figures.get("closest_pair")
    where = f" ({pair[0]} to {pair[1]})" if pair else ""
    kept_text = f"{kept:.3g} mm" if kept is not None else "no distance"
    return (
        f"; it keeps {kept_text} from the obstacles{where}, below the "
        f"{figures['clearance_required_mm']:g} mm clearance asked"
    )


class DistancesOnly:
    """A verifier that leaves out the paper's box count (a figure, never a check): ``accept`` decides the same.

    ``CollisionVerifier.check`` counts the link points inside bounding boxes (Table 2) by default,
    a figure ``accept`` reports but never tests; producers that record no such figure (the maps)
    pass this wrapper and spare its cost.
    """

    def __init__(self, verifier):
        self.verifier = verifier

    def check(self, q):
        return self.verifier.check(q, count_points=False)


def accept(model, q, task: Task, verifier=None) -> tuple[bool, dict]:
    """Whether joints ``q`` answer ``task`` on ``model``; ``(holds, figures)``, all from ``q``.

    Args:
        model: The arm's model (``ArmModel``) for forward kinematics.
        q: Joint positions (the arm's ``joint_names`` order).
        task: What is asked.
        verifier: A ``scene._verify.CollisionVerifier`` of the scene's true
            shapes, or None without obstacles.
    """
    ok, figures, _, _ = accept_at(model, q, task, verifier)
    return ok, figures


def accept_at(model, q, task: Task, verifier=None) -> tuple[bool, dict, np.ndarray | None, float]:
    """:func:`accept` with what its Drake FK found: ``(holds, figures, tip p_WE (m), position error (m))``.

    The tip is None (and the error inf) when ``q`` is not one finite value per
    position; producers that record the tip (``IkResult.tip_m``) take it from
    here rather than run forward kinematics twice.
    """
    return _judge(model, q, task.p_W_m, task.tolerance_m, task, verifier)


def accept_position(model, q, p_W_m: np.ndarray, tolerance_m: float) -> tuple[bool, dict, np.ndarray | None, float]:
    """:func:`accept_at` of ``Task(p_W_m, tolerance_m)`` (a position and nothing else), without building the Task.

    The latency path of one IK (``ik._solve``): the same rules, the same figures.
    """
    return _judge(model, q, p_W_m, tolerance_m, None, None)


def _judge(model, q, p, tolerance_m, task: Task | None, verifier):
    """The rules of :func:`accept`: ``task`` None is a position target ``p`` within ``tolerance_m`` alone."""
    q = np.asarray(q, dtype=float)
    values = q.tolist() if q.ndim == 1 else []
    solver = fast_solver(model)
    if len(values) != solver.nq or not all(map(math.isfinite, values)):
        return False, {"error_mm": None, "joint_limits_respected": False}, None, math.inf
    if task is None or task.R_WT is None:
        # Drake FK of the tool point alone, one pydrake call (``ik._fk_many``: the same numbers).
        fk = tip_fk(model)
        tip = fk.tip_point(q) if fk is not None else solver.tip_transform(q).translation()
    else:
        X = solver.tip_transform(q)  # Drake FK (on a bare plant context of the model's plant)
        tip = X.translation()
    x, y, z = tip.tolist()
    px, py, pz = p.tolist() if type(p) is np.ndarray else np.asarray(p, dtype=float).tolist()
    # Plain floats: numpy's norm of three numbers costs more than the rest of the test.
    err = math.sqrt((x - px) ** 2 + (y - py) ** 2 + (z - pz) ** 2)
    ok = err <= tolerance_m
    if task is None or task.approach_axis is None:  # constraint_checks' limits, on the plain floats already here
        held, figures = limit_checks(model, values, solver)
    else:
        held, figures = constraint_checks(
            model, q, approach_axis=task.approach_axis, approach_angle_rad_max=task.approach_angle_rad
        )
    figures["error_mm"] = err * M_TO_MM
    ok = ok and held
    if task is None:
        return bool(ok), figures, tip, err
    if task.R_WT is not None:
        R = X.rotation().matrix()
        c = (np.trace(np.asarray(task.R_WT, dtype=float).T @ R) - 1.0) / 2.0
        angle = math.acos(max(-1.0, min(1.0, c)))
        holds = angle <= task.orientation_tolerance_rad + 1e-12
        figures.update({"orientation_error_deg": math.degrees(angle), "orientation_holds": bool(holds)})
        ok = ok and holds
    if verifier is not None:
        report = verifier.check(q)
        figures.update(report.to_json())
        figures.update(clearance_figures(report.min_distance_m, required_m=task.clearance_m))
        # collision_free: no overlap with a true shape, nor (self-collision on) between the arm's own links.
        ok = ok and report.collision_free and report.min_distance_m >= 0 and figures["clearance_holds"]
    return bool(ok), figures, tip, err
