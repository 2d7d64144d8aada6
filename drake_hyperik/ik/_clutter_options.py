"""The settings of IK among obstacles (``ClutterOptions``, SI units), checked when made."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.ik._solvers import GRADIENT_SOLVERS, SOLVE_TYPES
from drake_hyperik.scene._points import LinkPointModel

FORMULATIONS = ("penalty", "constraint")


@dataclasses.dataclass(frozen=True)
class ClutterOptions:
    """Settings of IK among obstacles (SI units).

    Attributes:
        method: ``penalty`` (Eq. 6 + Nelder-Mead) or ``constraint`` (distance
            constraints + SNOPT/IPOPT).
        solver: ``snopt`` or ``ipopt`` for ``constraint``; ``nelder-mead`` for
            ``penalty``.
        geometry: The constraint formulation's obstacles: ``boxes`` (the paper's
            bounding boxes) or ``exact`` (the true shapes).
        clearance_m: The constraint's least link-obstacle distance (m), > 0.
        influence_m: Distance above ``clearance_m`` at which a pair starts to
            count in the constraint (Drake's influence distance offset).
        self_collision: Also keep non-adjacent links ``clearance_m`` apart
            (constraint formulation only).
        point_model: The paper's link points (Table 2) for Eq. (6) and the screen.
        box_penalty: Eq. (6)'s C_i per link point inside a bounding box.
        time_budget_s: Wall-time safety net per target: counts decide the
            answer; a solve this stops says so (``checks["stopped_by"]``).
        max_attempts: Most local solves per target.
        penalty_attempts: Most Nelder-Mead solves per target of the penalty
            formulation (each takes 0.1-0.5 s; with ``max_attempts`` the
            smaller applies).
        solve_type: ``first`` (the first verified solution) or ``nearest``
            (the verified solution closest to the solve's ``q_seed`` after
            ``nearest_attempts`` local solves; the constraint formulation
            also minimises ||q - q_seed||^2 in each solve).
        nearest_attempts: Local solves of ``nearest`` mode (capped by
            ``max_attempts``, and by ``penalty_attempts`` for ``penalty``).
        approach_axis: Optional world direction the last link must point
            along (constraint formulation only: Nelder-Mead on Eq. 6 is
            unconstrained and refuses it).
        approach_angle_rad: Largest angle between the last link and
            ``approach_axis``.
        tolerance_m: Largest position error counted as success.
        screen_samples: Random configurations scored by Eq. (6) per start; the
            best one starts the local solve (1: plain random starts).
        nm_max_evals: Nelder-Mead evaluations per local solve.
        nm_xtol_rel: Nelder-Mead relative step tolerance.
        max_solver_iterations: Major-iteration cap of one SNOPT/IPOPT solve: a
            start that leads nowhere is abandoned early for a new one.
        stall_attempts: SNOPT/IPOPT restarts in a row that bring neither a
            verified answer nor progress (``ik._stall``: a lower error, or at the
            target less clearance missing) before a ``first`` solve gives up.
    """

    formulation: str = "constraint"
    solver: str = "snopt"
    geometry: str = "boxes"
    clearance_m: float = 0.5e-3
    influence_m: float = 5e-3
    self_collision: bool = False
    point_model: LinkPointModel = LinkPointModel()
    box_penalty: float = 100.0
    time_budget_s: float = 30.0
    max_attempts: int = 200
    penalty_attempts: int = 8
    solve_type: str = "first"
    nearest_attempts: int = 200
    approach_axis: tuple[float, float, float] | None = None
    approach_angle_rad: float = math.pi
    tolerance_m: float = 1e-9
    screen_samples: int = 64
    nm_max_evals: int = 20000
    nm_xtol_rel: float = 1e-10
    max_solver_iterations: int = 300
    stall_attempts: int = 20

    def __post_init__(self):
        if self.formulation not in FORMULATIONS:
            raise InputError("formulation", self.formulation, f"is not one of {list(FORMULATIONS)}")
        allowed = ("nelder-mead",) if self.formulation == "penalty" else GRADIENT_SOLVERS
        if self.solver not in allowed:
            raise InputError(
                "solver", self.solver, f"is not one of {list(allowed)} for the {self.formulation} formulation"
            )
        if self.geometry not in ("boxes", "exact"):
            raise InputError("geometry", self.geometry, "is not one of ['boxes', 'exact']")
        for name in ("clearance_m", "influence_m", "box_penalty", "time_budget_s", "tolerance_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise InputError(name, v, "must be finite and > 0")
        for name in (
            "max_attempts",
            "penalty_attempts",
            "nearest_attempts",
            "screen_samples",
            "nm_max_evals",
            "max_solver_iterations",
            "stall_attempts",
        ):
            if getattr(self, name) < 1:
                raise InputError(name, getattr(self, name), "must be >= 1")
        if self.solve_type not in SOLVE_TYPES:
            raise InputError("solve_type", self.solve_type, f"is not one of {list(SOLVE_TYPES)}")
        if self.approach_axis is not None:
            axis = np.asarray(self.approach_axis, dtype=float)
            if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) == 0:
                raise InputError("approach_axis", self.approach_axis, "must be a non-zero 3-vector")
            if not (0 <= self.approach_angle_rad <= math.pi):
                raise InputError("approach_angle_rad", self.approach_angle_rad, "must be in [0, pi]")
            if self.formulation == "penalty":
                raise Unsupported(
                    "approach_axis",
                    list(self.approach_axis),
                    "nelder-mead/penalty cannot take an approach constraint; use snopt or ipopt",
                )

    @property
    def required_clearance_m(self) -> float:
        """Least exact link-obstacle distance a verified answer must keep (0 for ``penalty``).

        The penalty formulation (Eq. 6) has no clearance: its answers need only
        be free of overlap with the true shapes.
        """
        return self.clearance_m if self.formulation == "constraint" else 0.0

    @property
    def attempt_limit(self) -> int:
        """The local solves one target may take (by count, never by time)."""
        n = self.nearest_attempts if self.solve_type == "nearest" else self.max_attempts
        return min(n, self.penalty_attempts) if self.formulation == "penalty" else n
