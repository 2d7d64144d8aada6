"""A solved path: joints per waypoint, what was verified, and its JSON (mm, degrees).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_hyperik.arm.kinematics import wrap_angle
from drake_hyperik.paths.tasks import TaskPath
from drake_hyperik.units import MM

__all__ = ["PathSolution", "joint_motion", "failure_reason"]




@dataclasses.dataclass
class PathSolution:
    """One method's answer along a path (SI), with its verification.

    Attributes:
        method: ``redundancy``, ``penalty``, ``baseline`` or ``whole_path``.
        path: The task path.
        q: Joint angles at the solved waypoints, shape ``(K, n)`` (rad); K < N
            when a waypoint failed (the solved part is kept).
        q_home: Home configuration the motion starts from, or None.
        solver: Solver name.
        formulation: ``none`` (no obstacles), ``constraint``, ``penalty``, or
            ``collision-check`` (the baseline, which rejects colliding answers).
        solve_time_s: Wall time of the solve.
        failed_waypoint: Index of the first waypoint not solved, or None.
        reason: Why it failed.
        seed: Seed of every random start.
        attempts: Local solves per waypoint.
        errors_m: Verified position error per solved waypoint (Drake FK).
        clearance_m: Exact clearance per solved waypoint (None: no obstacles).
        colliding_points: Point-test count per solved waypoint (None: no obstacles).
        between: Figures of the joint-space segments (``verify_path``).
        extra: Method-specific figures (whole-path saving ...).
    """

    method: str
    path: TaskPath
    q: np.ndarray
    q_home: np.ndarray | None
    solver: str
    formulation: str
    solve_time_s: float = 0.0
    failed_waypoint: int | None = None
    reason: str = ""
    seed: int | None = None
    attempts: list[int] = dataclasses.field(default_factory=list)
    errors_m: np.ndarray | None = None
    clearance_m: np.ndarray | None = None
    colliding_points: np.ndarray | None = None
    between: dict = dataclasses.field(default_factory=dict)
    extra: dict = dataclasses.field(default_factory=dict)
    verify_time_s: float = 0.0
    tolerance_m: float = 1e-9

    @property
    def num_solved(self) -> int:
        return int(self.q.shape[0])

    @property
    def complete(self) -> bool:
        return self.failed_waypoint is None and self.num_solved == self.path.num_waypoints

    @property
    def success(self) -> bool:
        """Every waypoint solved, verified within tolerance, and collision-free at and between waypoints."""
        if not self.complete or self.errors_m is None:
            return False
        ok = bool(np.all(self.errors_m <= self.tolerance_m))
        if self.clearance_m is not None:
            ok = ok and bool(np.all(self.clearance_m > 0))
            ok = ok and self.between.get("min_clearance_m", math.inf) > 0
        return ok

    def motion(self) -> dict:
        return joint_motion(self.q, self.q_home)

    def to_json(self) -> dict:
        """A JSON-ready dict in mm and degrees."""
        m = self.motion()
        out = {
            "method": self.method,
            "solver": self.solver,
            "formulation": self.formulation,
            "success": self.success,
            "status": "solved" if self.complete else "partial",
            "solved_waypoints": self.num_solved,
            "failed_waypoint": self.failed_waypoint,
            "reason": self.reason,
            "seed": self.seed,
            "solve_time_s": self.solve_time_s,
            "verify_time_s": self.verify_time_s,
            "q_deg": np.degrees(self.q).tolist(),
            "error_mm": None if self.errors_m is None else (self.errors_m / MM).tolist(),
            "max_error_mm": None if self.errors_m is None or not len(self.errors_m)
            else float(self.errors_m.max() / MM),
            "total_joint_motion_deg": m["total_deg"],
            "largest_step_deg": m["largest_step_deg"],
            "sum_squared_steps_deg2": m["sum_sq_deg2"],
            "attempts": list(self.attempts),
        }
        if self.clearance_m is not None:
            out["clearance_mm"] = (self.clearance_m / MM).tolist()
            out["min_clearance_mm_at_waypoints"] = (
                float(self.clearance_m.min() / MM) if len(self.clearance_m) else None
            )
            out["colliding_points"] = self.colliding_points.tolist()
        for key, value in self.between.items():
            if key.endswith("_m"):  # inf (nothing sampled) is not JSON: None
                ok = value is not None and math.isfinite(value)
                out[key[:-2] + "_mm_between"] = value / MM if ok else None
            else:
                out[key] = value
        out.update(self.extra)
        return out


def joint_motion(q: np.ndarray, q_home: np.ndarray | None = None) -> dict:
    """Joint motion along a sequence of configurations (from ``q_home`` when given).

    Every step is the wrapped joint difference (the shorter way round; joints
    without limits turn freely).  ``total_deg`` is the sum of the individual
    joint rotations (the quantity Eq. (7) keeps small), ``largest_step_deg``
    the largest single-joint rotation between consecutive configurations, and
    ``sum_sq_deg2`` the whole-path objective sum_k ||q_{k+1} - q_k||^2 in deg^2.
    """
    q = np.asarray(q, dtype=float).reshape(-1, np.shape(q)[-1])
    seq = q if q_home is None else np.vstack([np.asarray(q_home, dtype=float)[None], q])
    if len(seq) < 2:
        return {"total_deg": 0.0, "largest_step_deg": 0.0, "sum_sq_deg2": 0.0}
    steps = np.degrees(np.abs(wrap_angle(np.diff(seq, axis=0))))
    return {
        "total_deg": float(steps.sum()),
        "largest_step_deg": float(steps.max()),
        "sum_sq_deg2": float(np.sum(steps**2)),
    }


def failure_reason(result) -> str:
    """``solve_ik``'s reason for a failed waypoint (a path keeps no closest configuration)."""
    return (result.reason or result.status).replace("; closest configuration reported", "")
