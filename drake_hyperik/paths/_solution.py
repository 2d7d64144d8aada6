"""A solved path: joints per waypoint, what was verified, and its JSON (mm, degrees)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_hyperik.arm._arm import wrap_angle
from drake_hyperik.paths._check import clearance_holds
from drake_hyperik.paths._held_tool import HeldTool
from drake_hyperik.paths._tasks import TaskPath
from drake_hyperik.units import MM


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
        colliding_points: Per solved waypoint, the link points inside the paper's
            bounding boxes (Table 2; ``points_in_boxes`` in the JSON: a point in
            a box is not a collision with the true shape).  None: no obstacles.
        between: Figures of the joint-space segments (``verify_path``).
        extra: Method-specific figures (whole-path saving ...).
        required_clearance_m: The least exact clearance each waypoint must keep
            to count as success (the clearance asked, for the constraint
            formulation and the baseline's collision check; 0 -- no overlap --
            for the penalty formulation, which has no clearance).  Between
            waypoints no overlap is required.
        requested_clearance_m: The clearance the options asked (None: no obstacles).
        q_lower: Lower joint limits the answer must respect (rad; None: unchecked).
        q_upper: Upper joint limits (rad; None: unchecked).
        held_tool: The tool orientation the path holds (``HeldTool``), or None.
        orientation_error_rad: Per solved waypoint, the angle between the tool
            frame and the held orientation by Drake FK (None: not held or not verified).
        approach_angle_rad: Per solved waypoint, the angle between the tool axis
            and the held approach axis by Drake FK (None: not held or not verified).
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
    required_clearance_m: float = 0.0
    requested_clearance_m: float | None = None
    q_lower: np.ndarray | None = None
    q_upper: np.ndarray | None = None
    held_tool: HeldTool | None = None
    orientation_error_rad: np.ndarray | None = None
    approach_angle_rad: np.ndarray | None = None

    @property
    def num_solved(self) -> int:
        return int(self.q.shape[0])

    @property
    def complete(self) -> bool:
        return self.failed_waypoint is None and self.num_solved == self.path.num_waypoints

    @property
    def joint_limits_respected(self) -> bool | None:
        """Whether every solved waypoint is within the joint limits (None: not given)."""
        if self.q_lower is None and self.q_upper is None:
            return None
        lo = -np.inf if self.q_lower is None else self.q_lower
        hi = np.inf if self.q_upper is None else self.q_upper
        return bool(np.all(self.q >= lo) and np.all(self.q <= hi))

    def failed_checks(self) -> list[str]:
        """Why the solution is not a success, one item per check that does not hold (empty: success).

        Every figure is the one recomputed from the returned joints by ``verify_path``.
        """
        out = []
        if not self.complete:
            out.append(self.reason or f"only {self.num_solved} of {self.path.num_waypoints} waypoints solved")
        if self.errors_m is None:
            out.append("not verified (verify_path not run)")
            return out
        if len(self.errors_m) and not np.all(self.errors_m <= self.tolerance_m):
            out.append(
                f"position error {float(self.errors_m.max()) / MM:.3g} mm above the tolerance "
                f"{self.tolerance_m / MM:g} mm"
            )
        if self.joint_limits_respected is False:
            out.append("a waypoint is outside the joint limits")
        if self.clearance_m is not None and len(self.clearance_m):
            worst = float(self.clearance_m.min())
            if not clearance_holds(worst, self.required_clearance_m):
                out.append(
                    f"clearance {worst / MM:.4g} mm at a waypoint, "
                    + (
                        f"below the {self.required_clearance_m / MM:g} mm required"
                        if self.required_clearance_m > 0
                        else "in collision"
                    )
                )
        between = self.between.get("min_clearance_m", math.inf)
        if self.clearance_m is not None and not between > 0:
            out.append(f"collision between waypoints (clearance {between / MM:.4g} mm)")
        if self.held_tool is not None:
            out.extend(self._held_tool_failures())
        return out

    def _held_tool_failures(self) -> list[str]:
        """The held orientation / approach checks at and between waypoints that do not hold."""
        held = self.held_tool
        assert held is not None  # called only for a path that holds a tool
        o_rad, a_rad = self.orientation_error_rad, self.approach_angle_rad
        if (held.orientation_rpy_rad is not None and o_rad is None) or (
            held.approach_axis is not None and a_rad is None
        ):
            return ["the held tool orientation was not verified"]
        worst_o = float(o_rad.max()) if o_rad is not None and len(o_rad) else None
        worst_a = float(a_rad.max()) if a_rad is not None and len(a_rad) else None
        out = held.violations(worst_o, worst_a, "at a waypoint")
        out += held.violations(
            self.between.get("max_orientation_error_rad"),
            self.between.get("max_approach_angle_rad"),
            "between waypoints",
        )
        return out

    @property
    def success(self) -> bool:
        """Every waypoint solved and, from the returned joints, within tolerance, within the joint
        limits, keeping the required clearance at waypoints and free of collision between them."""
        return not self.failed_checks()

    @property
    def converged(self) -> bool:
        """False when the method's optimisation stopped at its iteration cap unconverged (the whole path)."""
        return self.extra.get("whole_path_solver_result") not in ("not converged", "IterationLimit", "kIterationLimit")

    @property
    def status(self) -> str:
        """``solved`` (a success), ``not_converged`` (a success, but its optimisation stopped at the
        iteration cap: verified, not optimal), ``partial`` (a waypoint failed) or ``not_verified``
        (every waypoint solved, a check fails)."""
        if self.success:
            return "solved" if self.converged else "not_converged"
        return "partial" if not self.complete else "not_verified"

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
            "status": self.status,
            "solved_waypoints": self.num_solved,
            "failed_waypoint": self.failed_waypoint,
            "reason": "; ".join(self.failed_checks())
            or ("" if self.converged else "verified, but its optimisation stopped at the iteration cap unconverged"),
            "seed": self.seed,
            "solve_time_s": self.solve_time_s,
            "verify_time_s": self.verify_time_s,
            "q_deg": np.degrees(self.q).tolist(),
            "error_mm": None if self.errors_m is None else (self.errors_m / MM).tolist(),
            "max_error_mm": None
            if self.errors_m is None or not len(self.errors_m)
            else float(self.errors_m.max() / MM),
            "total_joint_motion_deg": m["total_deg"],
            "largest_step_deg": m["largest_step_deg"],
            "sum_squared_steps_deg2": m["sum_sq_deg2"],
            "attempts": list(self.attempts),
            "joint_limits_respected": self.joint_limits_respected,
        }
        if self.clearance_m is not None:
            out["clearance_mm"] = (self.clearance_m / MM).tolist()
            out["min_clearance_mm_at_waypoints"] = float(self.clearance_m.min() / MM) if len(self.clearance_m) else None
            assert self.colliding_points is not None  # verify_path sets it with clearance_m
            out["points_in_boxes"] = self.colliding_points.tolist()
            out["clearance_requested_mm"] = (
                None if self.requested_clearance_m is None else self.requested_clearance_m / MM
            )
            out["clearance_required_mm"] = self.required_clearance_m / MM
            out["clearance_holds"] = (
                bool(clearance_holds(float(self.clearance_m.min()), self.required_clearance_m))
                if len(self.clearance_m)
                else None
            )
        if self.held_tool is not None:
            out.update(self._held_tool_json())
        for key, value in self.between.items():
            if key.endswith("_m"):  # inf (nothing sampled) is not JSON: None
                ok = value is not None and math.isfinite(value)
                out[key[:-2] + "_mm_between"] = value / MM if ok else None
            elif key.endswith("_rad"):
                ok = value is not None and math.isfinite(value)
                out[key[:-4] + "_deg_between"] = math.degrees(value) if ok else None
            else:
                out[key] = value
        out.update(self.extra)
        return out

    def _held_tool_json(self) -> dict:
        """What the path holds of the tool, and what the waypoints achieve (degrees)."""
        held, out = self.held_tool, {}
        assert held is not None  # called only for a path that holds a tool
        if held.orientation_rpy_rad is not None:
            o = self.orientation_error_rad
            out.update(
                {
                    "orientation_rpy_deg": np.degrees(held.orientation_rpy_rad).tolist(),
                    "orientation_tolerance_deg": math.degrees(held.orientation_tolerance_rad),
                    "orientation_error_deg": None if o is None else np.degrees(o).tolist(),
                    "max_orientation_error_deg": None if o is None or not len(o) else math.degrees(float(o.max())),
                }
            )
        if held.approach_axis is not None:
            a = self.approach_angle_rad
            out.update(
                {
                    "approach_axis": list(held.approach_axis),
                    "approach_angle_limit_deg": math.degrees(held.approach_angle_rad),
                    "approach_angle_deg": None if a is None else np.degrees(a).tolist(),
                    "max_approach_angle_deg": None if a is None or not len(a) else math.degrees(float(a.max())),
                }
            )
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
