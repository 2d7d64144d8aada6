"""One target's verified answer, as every IK method returns it."""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_hyperik.arm._arm import wrap_angle
from drake_hyperik.units import M_TO_MM


@dataclasses.dataclass
class IkResult:
    """One target's answer, verified.

    Attributes:
        target_m: The target P (m).
        q: Joint angles theta (rad), as returned (not wrapped).
        success: Verified: error within tolerance (and every other check).
        error_m: ||E(q) - P|| recomputed by Drake forward kinematics (m).
        tip_m: E(q) by Drake forward kinematics (m).
        solver: The method that produced the answer (``lm``, ``snopt``,
            ``ipopt``, ``nelder-mead``).
        solver_requested: The method asked for (``auto``: the fastest verified
            one), when it differs from the name of a single method; else None.
        iterations: Objective/constraint evaluations of the successful local
            solve when ``history`` is on (the solvers report no iteration count
            through Drake), else None.
        attempts: Local solves made.
        solve_time_s: Wall time of the whole solve (restarts included).
        seed: The random seed of the restarts.
        history_mm2: f = D^2 (mm^2) per evaluation, when recorded.
        status: ``solved``, ``unreachable``, ``infeasible``, ``not_solved``
            or ``not_converged`` (the best attempt's solve hit its iteration or
            evaluation cap unconverged).
        reason: Human-readable reason when not solved.
        error_before_polish_m: The solver's own error, before polishing.
        checks: What the answer achieves for each constraint asked, from its
            joints (``constraint_checks``: joint limits, approach angle, seed
            distance; collision clearance in clutter) and which limit ended the
            solve (``stopped_by``: ``first_verified``, ``attempts``,
            ``unreachable`` or ``time_budget``).
    """

    target_m: np.ndarray
    q: np.ndarray
    success: bool
    error_m: float
    tip_m: np.ndarray
    solver: str
    iterations: int | None = None
    attempts: int = 0
    solve_time_s: float = 0.0
    seed: int | None = None
    history_mm2: list[float] | None = None
    status: str = "solved"
    reason: str = ""
    error_before_polish_m: float | None = None
    checks: dict = dataclasses.field(default_factory=dict)
    joint_names: tuple[str, ...] = ()  # one per entry of q, Drake's position order
    solver_requested: str | None = None

    @property
    def q_deg_wrapped(self) -> np.ndarray:
        return np.degrees(wrap_angle(self.q))

    def to_json(self) -> dict:
        """A JSON-ready dict in the edge units (mm, degrees)."""
        out = {
            "target_mm": (self.target_m * M_TO_MM).tolist(),
            "success": bool(self.success),
            "status": self.status,
            "q_rad": self.q.tolist(),
            "q_deg": self.q_deg_wrapped.tolist(),
            "tip_mm": (self.tip_m * M_TO_MM).tolist(),
            "error_mm": self.error_m * M_TO_MM,
            "solve_time_s": self.solve_time_s,
            "solver": self.solver,
            "solver_requested": self.solver_requested or self.solver,
            "iterations": self.iterations,
            "attempts": self.attempts,
            "seed": self.seed,
        }
        if self.error_before_polish_m is not None:
            out["error_before_polish_mm"] = self.error_before_polish_m * M_TO_MM
        if self.reason:
            out["reason"] = self.reason
        if self.history_mm2 is not None:
            out["history_mm2"] = self.history_mm2
        if self.joint_names:
            out["joint_names"] = list(self.joint_names)
        out.update(self.checks)
        return out
