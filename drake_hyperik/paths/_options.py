"""Settings of redundancy resolution along paths, and the path solvers' set-up."""

from __future__ import annotations

import dataclasses
import math
from typing import cast

import numpy as np

from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.ik._solvers import SOLVERS, make_gradient_solver
from drake_hyperik.paths._held_tool import HeldTool

PATH_SOLVERS = ("snopt", "ipopt")


WHOLE_PATH_SOLVERS = ("newton", "ipopt", "snopt")


FORMULATIONS = ("constraint", "penalty")


PAPER_POINT_PENALTY = 1000.0  # Eq. (9), Sect. 2.3


@dataclasses.dataclass
class PathOptions:
    """Settings of redundancy resolution along a path (SI).

    Attributes:
        solver: ``snopt`` (SQP, the paper's) or ``ipopt``.
        formulation: With obstacles, ``constraint`` (minimum-distance lower
            bound) or ``penalty`` (Eq. 9).
        tolerance_m: Largest verified position error counted as reached.
        min_clearance_m: Lower bound on the exact distance to every obstacle
            (constraint formulation) at each waypoint.
        influence_m: Obstacle pairs farther than ``min_clearance_m + influence_m``
            are ignored by the distance constraint.
        point_penalty: Eq. (9)'s penalty C_i per link point inside a bounding box.
        retries: Seeded restarts of a waypoint whose warm start fails.
        penalty_retries: Restarts in the penalty formulation (its SQP sees no
            gradient of the penalty, so restarts are its only way out).
        sample_resolution_rad: Largest joint change between two samples of a
            joint-space segment in ``verify_path``.
        baseline_solver: Solver of the baseline's plain IK: ``nelder-mead``
            minimises the paper's Eq. 5 (the default); ``snopt`` / ``ipopt``
            solve the constraint form of the same IK (faster).
        baseline_time_budget_s: Time budget of each baseline waypoint.
        whole_path_solver: Solver of the whole-path program: ``newton`` (the
            default; a structured Newton method, see ``whole_path``), ``ipopt``
            or ``snopt`` (on 900 variables their quasi-Newton Hessians need
            thousands of iterations: seconds to minutes).
        whole_path_max_iterations: Iteration cap of the whole-path solve.
        orientation_rpy_rad: Orientation of the tool frame held along the path,
            roll-pitch-yaw about the world's x, y, z (rad); None: free.
        orientation_tolerance_rad: Largest angle (rad) between the tool frame
            and ``orientation_rpy_rad``, at and between waypoints.
        approach_axis: World direction (unitless, non-zero) the arm's tool axis
            (``Arm.tool_axis``) keeps along the path; None: free.
        approach_angle_rad: Largest angle (rad) between the tool axis and
            ``approach_axis``, at and between waypoints.

    Only redundancy resolution in the constraint formulation honours a held
    orientation or approach axis; ``formulation="penalty"`` with either is
    refused here, and the baseline and the whole-path program refuse it too.
    """

    solver: str = "snopt"
    formulation: str = "constraint"
    tolerance_m: float = 1e-9
    min_clearance_m: float = 0.5e-3
    influence_m: float = 10e-3
    point_penalty: float = PAPER_POINT_PENALTY
    retries: int = 30
    penalty_retries: int = 5
    sample_resolution_rad: float = math.radians(1.0)
    baseline_solver: str = "nelder-mead"
    baseline_time_budget_s: float = 1.0
    whole_path_solver: str = "newton"
    whole_path_max_iterations: int = 3000
    orientation_rpy_rad: tuple[float, float, float] | None = None
    orientation_tolerance_rad: float = math.radians(1.0)
    approach_axis: tuple[float, float, float] | None = None
    approach_angle_rad: float = math.pi

    def __post_init__(self):
        if self.solver not in PATH_SOLVERS:
            raise InputError("solver", self.solver, f"is not one of {list(PATH_SOLVERS)}")
        if self.formulation not in FORMULATIONS:
            raise InputError("formulation", self.formulation, f"is not one of {list(FORMULATIONS)}")
        for name in ("tolerance_m", "min_clearance_m", "influence_m", "sample_resolution_rad"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InputError(name, v, "must be finite and > 0")
        if self.whole_path_solver not in WHOLE_PATH_SOLVERS:
            raise InputError("whole_path_solver", self.whole_path_solver, f"is not one of {list(WHOLE_PATH_SOLVERS)}")
        if self.baseline_solver not in SOLVERS:
            raise InputError("baseline_solver", self.baseline_solver, f"is not one of {list(SOLVERS)}")
        if self.retries < 0:
            raise InputError("retries", self.retries, "must be >= 0")
        self._check_held_tool()

    def _check_held_tool(self):
        if self.orientation_rpy_rad is not None:
            rpy = np.asarray(self.orientation_rpy_rad, dtype=float)
            if rpy.shape != (3,) or not np.all(np.isfinite(rpy)):
                raise InputError(
                    "orientation_rpy_rad",
                    list(np.ravel(self.orientation_rpy_rad)),
                    "must be three finite numbers [roll, pitch, yaw]",
                )
        tol = self.orientation_tolerance_rad
        if not (math.isfinite(tol) and 0 < tol <= math.pi):
            raise InputError("orientation_tolerance_rad", tol, "must be in (0, pi]")
        if self.approach_axis is not None:
            axis = np.asarray(self.approach_axis, dtype=float)
            if axis.shape != (3,) or not np.all(np.isfinite(axis)) or not np.linalg.norm(axis) > 0:
                raise InputError("approach_axis", list(np.ravel(self.approach_axis)), "must be a non-zero [x, y, z]")
        angle = self.approach_angle_rad
        if not (math.isfinite(angle) and 0 < angle <= math.pi):
            raise InputError("approach_angle_rad", angle, "must be in (0, pi]")
        if self.formulation == "penalty":
            for name in ("orientation_rpy_rad", "approach_axis"):
                if getattr(self, name) is not None:
                    raise Unsupported(
                        name,
                        list(getattr(self, name)),
                        "cannot be combined with formulation "
                        "penalty: the paper's Eq. (9) program holds the position only (use the "
                        "constraint formulation)",
                    )

    @property
    def held_tool(self) -> HeldTool | None:
        """The tool orientation held along the path (``HeldTool``), or None when neither is asked."""
        if self.orientation_rpy_rad is None and self.approach_axis is None:
            return None
        axis = None
        if self.approach_axis is not None:
            a = np.asarray(self.approach_axis, dtype=float)
            axis = tuple((a / np.linalg.norm(a)).tolist())
        rpy = (
            None
            if self.orientation_rpy_rad is None
            else cast("tuple[float, float, float]", tuple(float(x) for x in self.orientation_rpy_rad))
        )
        return HeldTool(
            orientation_rpy_rad=rpy,
            orientation_tolerance_rad=self.orientation_tolerance_rad,
            approach_axis=axis,
            approach_angle_rad=self.approach_angle_rad,
        )


def refuse_held_tool(options: "PathOptions", method: str) -> None:
    """Raise ``InputError`` naming the field when ``options`` hold the tool and ``method`` cannot."""
    for name in ("orientation_rpy_rad", "approach_axis"):
        value = getattr(options, name)
        if value is not None:
            raise Unsupported(
                name,
                list(value),
                f"cannot be combined with {method}: it holds the position "
                "only (only redundancy resolution in the constraint formulation holds the tool)",
            )


def make_path_solver(name: str, max_iterations: int | None = None):
    """SNOPT or IPOPT for the path programs (IPOPT looser when capped)."""
    if name not in PATH_SOLVERS:
        raise InputError("solver", name, f"is not one of {list(PATH_SOLVERS)}")
    return make_gradient_solver(
        name, max_iterations=max_iterations, ipopt_tol=1e-10 if max_iterations is None else 1e-7
    )
