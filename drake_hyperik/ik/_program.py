"""The IK program: options, and the ``InverseKinematics`` program built once per model.

Two formulations (``build_ik`` builds, ``IkProgram.solve_once`` solves from
one start; ``ik._solve.solve_ik`` restarts, polishes and verifies):

* ``nelder-mead`` -- the paper's: minimise f = D^2 = ||E(theta) - P||^2
  (Eq. 5, Sect. 2.4.1), an ``InverseKinematics`` position cost (mm^2) solved
  by NLopt's ``LN_NELDERMEAD``.
* ``snopt`` / ``ipopt`` -- the constraint formulation: a position constraint
  E(theta) = P on the ``tip`` frame (a feasibility problem in ``first`` mode;
  plus the cost ||theta - theta_seed||^2 in ``nearest`` mode), solved by SQP
  (SNOPT) or interior point (IPOPT).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.multibody.inverse_kinematics import InverseKinematics

from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.ik._solvers import SOLVE_TYPES, SOLVERS, make_solver
from drake_hyperik.units import M_TO_MM


def check_approach(approach_axis, approach_angle_rad: float) -> None:
    """Refuse an approach axis that is not a non-zero finite 3-vector, or an angle outside [0, pi] (rad).

    Raises:
        InputError: naming ``approach_axis`` or ``approach_angle_rad`` and the bad value.
    """
    axis = np.asarray(approach_axis, dtype=float)
    if axis.shape != (3,) or not np.all(np.isfinite(axis)) or np.linalg.norm(axis) == 0:
        raise InputError("approach_axis", approach_axis, "must be a non-zero 3-vector")
    if not (0 <= approach_angle_rad <= math.pi):
        raise InputError("approach_angle_rad", approach_angle_rad, "must be in [0, pi]")


@dataclasses.dataclass
class IkOptions:
    """Settings of one IK solve (SI units).

    Attributes:
        solver: ``auto`` (default: the fastest verified method -- the chain
            kernel's Levenberg-Marquardt where the task allows it, else or when
            its answer does not verify SNOPT, then IPOPT; the result's
            ``solver`` says which one solved it), ``snopt``, ``ipopt``,
            ``nelder-mead`` (the paper's), or ``lm`` (the kernel, ``ik._fast``;
            ``first`` mode without an approach axis; SNOPT is its fallback).
        solve_type: ``first`` returns the first verified solution; ``nearest``
            makes ``nearest_attempts`` local solves and returns the verified
            solution closest to the seed configuration (as TRAC-IK, but by
            count, so the answer does not depend on the machine's speed).
        time_budget_s: Wall-time safety net per target, seconds: the counts
            (``max_attempts``, ``nearest_attempts``) decide the answer; a solve
            this stops says so (``checks["stopped_by"] == "time_budget"``).
        max_attempts: Most local solves per target in ``first`` mode
            (restarts included).
        nearest_attempts: Local solves per target in ``nearest`` mode.
        tolerance_m: Largest position error that counts as success (1e-9 m =
            1e-6 mm).
        polish: Refine each answer with Gauss-Newton steps.
        history: Record the objective value f = D^2 (mm^2) at every evaluation
            (the convergence plot of Fig. 5); slows the solve.  Only the
            ``MathematicalProgram`` formulations record it: an answer of the
            kernel (``auto``, ``lm``) has none.
        approach_axis: Optional world direction the last link must point along.
        approach_angle_rad: Largest angle between the last link and
            ``approach_axis``.
        nm_max_evals: Nelder-Mead evaluation cap per local solve.
        nm_xtol_rel: Nelder-Mead relative step tolerance.
    """

    solver: str = "auto"
    solve_type: str = "first"
    time_budget_s: float = 30.0
    max_attempts: int = 200
    nearest_attempts: int = 200
    tolerance_m: float = 1e-9
    polish: bool = True
    history: bool = False
    approach_axis: tuple[float, float, float] | None = None
    approach_angle_rad: float = math.pi
    nm_max_evals: int = 20000
    nm_xtol_rel: float = 1e-10

    def __post_init__(self):
        if self.solver not in SOLVERS:
            raise InputError("solver", self.solver, f"is not one of {list(SOLVERS)}")
        if self.solve_type not in SOLVE_TYPES:
            raise InputError("solve_type", self.solve_type, f"is not one of {list(SOLVE_TYPES)}")
        for name in ("time_budget_s", "tolerance_m"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InputError(name, v, "must be finite and > 0")
        for name in ("max_attempts", "nearest_attempts"):
            if getattr(self, name) < 1:
                raise InputError(name, getattr(self, name), "must be >= 1")
        if self.approach_axis is not None:
            check_approach(self.approach_axis, self.approach_angle_rad)
            if self.solver in ("nelder-mead", "lm"):
                raise Unsupported(
                    "solver",
                    self.solver,
                    "is unconstrained and cannot take an approach constraint; use snopt or ipopt",
                )
        if self.solver == "lm" and self.solve_type != "first":
            raise InputError("solver", self.solver, "solves solve_type 'first' only; use snopt or ipopt for 'nearest'")


class IkProgram:
    """An IK program for one arm model, built once and re-targeted per solve.

    Build it with ``build_ik``.  ``prog`` is the ``MathematicalProgram``;
    ``position_binding`` the position constraint (or cost, for Nelder-Mead);
    ``q`` its decision variables.  ``extra`` is a hook for callers (the
    obstacle work) that add constraints before solving.
    """

    def __init__(self, model: ArmModel, options: IkOptions, max_solver_iterations: int | None = None):
        self.model = model
        self.options = options
        plant = model.plant
        self.ik = InverseKinematics(plant, model.plant_context, with_joint_limits=model.arm.has_limits)
        self.prog = self.ik.get_mutable_prog()
        self.q = self.ik.q()
        self.target_m = np.zeros(3)
        world = plant.world_frame()
        self._held = model.arm.q_lower == model.arm.q_upper  # joints off the chain, held at their value
        if options.solver == "nelder-mead" and np.any(self._held):
            # NLopt refuses equal bounds ("invalid algorithm for constraints"): give the held
            # positions a sliver of room here and put them back on their value after each solve.
            held_vars = {self.q[i].get_id() for i in np.flatnonzero(self._held)}
            for coupler in list(self.prog.linear_equality_constraints()):
                # A coupler between held joints (a gripper's mimic finger) holds anyway.
                if all(v.get_id() in held_vars for v in coupler.variables()):
                    self.prog.RemoveConstraint(coupler)  # type: ignore[arg-type]  # pydrake stub: a binding of a subclass
            for box in self.prog.bounding_box_constraints():
                ev = box.evaluator()
                lo, hi = ev.lower_bound().copy(), ev.upper_bound().copy()
                equal = lo == hi
                if np.any(equal):
                    lo[equal] -= 1e-9
                    hi[equal] += 1e-9
                    ev.set_bounds(lo, hi)
        if options.solver == "nelder-mead":
            # Eq. (5), in mm^2 so the simplex tolerances act on the paper's scale.
            self.position_binding = self.ik.AddPositionCost(
                model.tip,
                np.zeros(3),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                world,
                self.target_m,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                np.eye(3) * M_TO_MM**2,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            )
        else:
            self.position_binding = self.ik.AddPositionConstraint(  # type: ignore[assignment]  # a cost or a constraint
                model.tip,
                np.zeros(3),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                world,
                self.target_m,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                self.target_m,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            )
        self.seed_cost = None
        if options.solve_type == "nearest" and options.solver != "nelder-mead":
            n = plant.num_positions()
            self.seed_cost = self.prog.AddQuadraticErrorCost(np.eye(n), np.zeros(n), self.q)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        if options.approach_axis is not None:
            axis = np.asarray(options.approach_axis, dtype=float)
            self.ik.AddAngleBetweenVectorsConstraint(
                world,
                axis / np.linalg.norm(axis),
                model.tip,
                model.arm.tool_axis,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                0.0,
                options.approach_angle_rad,
            )
        self._history: list[float] | None = None
        if options.history:
            self.prog.AddVisualizationCallback(self._record, self.q)
        # ``auto`` and ``lm`` run outside Drake first (ik.fast); their program is SNOPT's, the fallback.
        self.solver, self.solver_options = make_solver(
            options.solver,
            max_iterations=max_solver_iterations,
            nm_max_evals=options.nm_max_evals,
            nm_xtol_rel=options.nm_xtol_rel,
        )

    def _record(self, q):
        if self._history is not None:
            e = self.model.tip_position(q) - self.target_m
            self._history.append(float(e @ e) * M_TO_MM**2)

    def set_target(self, p_W_target: np.ndarray, q_seed: np.ndarray | None = None):
        """Re-target the program to P (and the nearest-mode cost to ``q_seed``)."""
        self.target_m = np.array(p_W_target, dtype=float)
        ev = self.position_binding.evaluator()
        if self.options.solver == "nelder-mead":
            # A PositionCost cannot be re-targeted: replace it.
            self.prog.RemoveCost(self.position_binding)
            self.position_binding = self.ik.AddPositionCost(
                self.model.tip,
                np.zeros(3),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                self.model.plant.world_frame(),
                self.target_m,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                np.eye(3) * M_TO_MM**2,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
            )
        else:
            ev.set_bounds(self.target_m, self.target_m)  # type: ignore[attr-defined]  # this binding's evaluator has bounds
        if self.seed_cost is not None and q_seed is not None:
            q_seed = np.asarray(q_seed, dtype=float)
            self.seed_cost.evaluator().UpdateCoefficients(
                2 * np.eye(len(q_seed)),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                -2 * q_seed,  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                float(q_seed @ q_seed),
            )

    def solve_once(self, q_start: np.ndarray):
        """One local solve from ``q_start``: ``(q, result, history)``."""
        if self.options.history:
            self._history = []
        result = self.solver.Solve(self.prog, np.asarray(q_start, dtype=float), self.solver_options)
        history, self._history = self._history, None
        q = result.GetSolution(self.q)
        if np.any(self._held):
            q = np.where(self._held, self.model.arm.q_lower, q)  # held joints exactly on their value
        return q, result, history


def build_ik(
    model: ArmModel, options: IkOptions | None = None, *, max_solver_iterations: int | None = None
) -> IkProgram:
    """Build the IK program of ``model`` (not yet targeted or solved).

    Args:
        max_solver_iterations: Optional SNOPT/IPOPT iteration cap.
    """
    return IkProgram(model, options or IkOptions(), max_solver_iterations)
