"""What a path's waypoint must satisfy: exact clearance, the paper's point test, reach.

``ObstacleCheck`` holds the exact verifier and the paper's boxes; ``accept_waypoint``
is the one verification of a waypoint answer used by every path method.
"""

from __future__ import annotations

import math

import numpy as np

from drake_hyperik.arm._arm import Arm, wrap_angle
from drake_hyperik.arm._plant import ArmModel, as_arm
from drake_hyperik.ik._acceptance import clearance_figures
from drake_hyperik.paths._held_tool import HeldTool, tool_angles_rad
from drake_hyperik.scene._obstacles import Scene
from drake_hyperik.scene._points import LinkPointModel, colliding_points
from drake_hyperik.scene._verify import CollisionVerifier
from drake_hyperik.units import MM


class ObstacleCheck:
    """The two collision tests of a scene: exact clearance and the paper's point test.

    ``clearance_m(q)`` is the least exact signed distance between a link and a
    true solid (``verify.CollisionVerifier``: SceneGraph, link-link pairs left
    out; negative is penetration); ``colliding_points(q)`` counts the (link
    point, bounding box) pairs of Table 2 (``collision.colliding_points``), the
    count Eq. (9) penalises.

    With ``self_collision`` the arm's own link pairs count as well (those joined
    by a joint, or touching at the default configuration, filtered): the
    clearance is then the least distance to a solid or to another link, held to
    the same clearance asked (as Drake's minimum-distance constraint holds it).

    Args:
        arm: The arm.
        scene: The obstacles (``obstacles.build_scene``; may be empty with ``self_collision``).
        point_model: The paper's link points (default: 20 on a 20 mm link).
        self_collision: Also check the arm's own links.
        verifier: A ``CollisionVerifier`` of the same arm, scene, point model and
            self-collision setting to check with (default: one is built).
    """

    def __init__(
        self,
        arm: Arm,
        scene: Scene,
        point_model: LinkPointModel = LinkPointModel(),
        *,
        self_collision: bool = False,
        verifier: CollisionVerifier | None = None,
    ):
        arm = as_arm(arm)
        self.arm = arm
        self.scene = scene
        self.point_model = point_model
        self.self_collision = bool(self_collision)
        self.verifier = (
            verifier
            if verifier is not None
            else CollisionVerifier(arm, scene, point_model=point_model, self_collision=self_collision)
        )
        self.lower_m, self.upper_m = scene.box_bounds_m()

    @property
    def has_obstacles(self) -> bool:
        """Whether there is anything to collide with (obstacles, or the arm itself with self-collision)."""
        return bool(self.scene.parts) or self.self_collision

    def clearance_m(self, q: np.ndarray) -> float:
        """Least exact distance (m) from a link to a true solid (or another link) at ``q`` (inf: none)."""
        d = [t[2] for t in self.verifier.distances(np.asarray(q, dtype=float))]
        if self.self_collision:
            d += [t[2] for t in self.verifier.self_distances(np.asarray(q, dtype=float))]
        return min(d) if d else math.inf

    def colliding_points(self, q: np.ndarray) -> np.ndarray:
        """(link point, bounding box) pairs in collision (Table 2), per configuration."""
        return colliding_points(self.arm, q, self.lower_m, self.upper_m, self.point_model)


def unreachable_reason(model: ArmModel, p: np.ndarray) -> str | None:
    arm = model.arm
    if arm.distance_to_workspace_m(p) > 0:
        dist = float(np.linalg.norm(p - arm.shoulder_m))
        return f"target is {dist / MM:.3f} mm from the shoulder, beyond the arm's reach of {arm.reach_m / MM:.3f} mm"
    return None


def required_clearance_m(options, formulation: str) -> float:
    """The least exact clearance a waypoint answer must keep (0: only no overlap).

    The constraint formulation and the baseline's collision check keep the
    clearance asked (``options.min_clearance_m``); the penalty formulation
    (Eq. 9) has no clearance and the obstacle-free case no obstacles.
    """
    return options.min_clearance_m if formulation in ("constraint", "collision-check") else 0.0


def clearance_holds(clearance_m: float, required_m: float) -> bool:
    """Whether an exact clearance meets ``required_m``: the one acceptance's rule (``ik._acceptance``)."""
    return clearance_figures(clearance_m, required_m=required_m)["clearance_holds"]


def within_limits(arm, q) -> bool:
    """Whether every configuration of ``q`` (one or a batch) is within the joint limits."""
    q = np.asarray(q, dtype=float)
    return bool(np.all(q >= arm.q_lower) and np.all(q <= arm.q_upper))


def accept_waypoint(model, check, options, formulation, q, p):
    """Verify one waypoint answer from its joints: (ok, error_m, why-not).

    The position error by Drake FK within ``options.tolerance_m``, the joint
    limits, and with obstacles: for ``penalty`` no link point in a bounding box,
    otherwise (``constraint``, ``collision-check``) an exact clearance of at
    least ``options.min_clearance_m`` (``required_clearance_m``); when the
    options hold the tool (``options.held_tool``), the orientation error and
    the approach angle by Drake FK within their limits.
    """
    err = model.position_error_m(q, p)
    if not np.all(np.isfinite(q)) or err > options.tolerance_m:
        return False, err, f"position error {err / MM:.3g} mm"
    if not within_limits(model.arm, q):
        return False, err, "outside the joint limits"
    held = getattr(options, "held_tool", None)
    if held is not None:
        bad = held.violations(*tool_angles_rad(model, q, held), "at the waypoint")
        if bad:
            return False, err, bad[0]
    if check is not None and check.has_obstacles:
        if formulation == "penalty":
            count = int(check.colliding_points(q))
            if count:
                return False, err, f"{count} link points inside bounding boxes"
            if check.self_collision and check.clearance_m(q) < 0:
                return False, err, "two links of the arm overlap"
        else:
            c = check.clearance_m(q)
            need = required_clearance_m(options, formulation)
            if not clearance_holds(c, need):
                return False, err, f"clearance {c / MM:.3g} mm, below the {need / MM:g} mm asked"
    return True, err, ""


def move_is_clear(check: ObstacleCheck, q_a: np.ndarray, q_b: np.ndarray, resolution_rad: float):
    """Whether the joint-space move q_a -> q_b is collision-free at ``verify_path``'s samples."""
    delta = wrap_angle(q_b - q_a)
    m = max(2, int(math.ceil(float(np.abs(delta).max()) / resolution_rad)))
    for t in np.arange(1, m) / m:
        c = check.clearance_m(q_a + t * delta)
        if c <= 0:
            return False, f"the move from the previous configuration collides (clearance {c / MM:.3g} mm)"
    return True, ""


def move_keeps_tool(model: ArmModel, held: HeldTool, q_a: np.ndarray, q_b: np.ndarray, resolution_rad: float):
    """Whether the move q_a -> q_b keeps the held tool orientation at ``verify_path``'s samples: ``(ok, why)``."""
    delta = wrap_angle(q_b - q_a)
    m = max(2, int(math.ceil(float(np.abs(delta).max()) / resolution_rad)))
    for t in np.arange(1, m) / m:
        bad = held.violations(
            *tool_angles_rad(model, q_a + t * delta, held), "on the move from the previous configuration"
        )
        if bad:
            return False, bad[0]
    return True, ""
