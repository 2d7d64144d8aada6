"""IK in a cluttered workspace: the paper's penalty method and Drake's distance constraints.

Two formulations of one problem (Sect. 2.2, Sect. 3.3), built once per scene
(``build_clutter``) and solved per target (``ClutterProblem.solve``):

* ``penalty`` -- the paper's Eq. (6): minimise f = D^2 + sum_i C_i (D in mm, a
  fixed C_i = 100 per link point inside a bounding box, Table 2), with NLopt's
  Nelder-Mead (``LN_NELDERMEAD`` through Drake's ``NloptSolver``) restarted
  from new start points until a verified solution is found.
* ``constraint`` -- ``InverseKinematics`` on a plant whose obstacles are the
  bounding boxes (or, optionally, the exact shapes) as SceneGraph collision
  geometry: the position constraint E(theta) = P and a minimum-distance lower
  bound (a clearance, 0.5 mm by default) between the links and the obstacles,
  solved by SNOPT (default) or IPOPT, restarted until verified.

Both start each local solve from the best of a batch of seeded random
configurations scored by Eq. (6) with the vectorised point test, and both are
verified the same way (``verify.CollisionVerifier``): the position error by
Drake forward kinematics, and exact signed distances to the true shapes.
Self-collision between non-adjacent links is off by default, as in the paper.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import ArmModel, as_arm, build_model
from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.ik._acceptance import Task, accept, clearance_figures, clearance_shortfall
from drake_hyperik.ik._clutter_lm import LmScreen, eq6_values_mm2, solve_lm_first
from drake_hyperik.ik._clutter_options import FORMULATIONS, ClutterOptions  # noqa: F401 -- FORMULATIONS with the problem
from drake_hyperik.ik._penalty_program import PenaltyProgram
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solve import (
    random_configurations,
    solve_ik,
)
from drake_hyperik.scene._obstacles import Scene
from drake_hyperik.scene._point_kernel import PointCounter
from drake_hyperik.scene._verify import (
    CollisionVerifier,
    filter_fixed_links_from_obstacles,
    filter_pairs_touching_at_default,
    filter_self_collisions,
)
from drake_hyperik.units import M_TO_MM


class ClutterProblem:
    """One scene's IK, built once, solved per target with either formulation.

    Build it with ``build_clutter``.  Attributes: ``arm``, ``scene``,
    ``options``, ``verifier`` (exact shapes), and for the constraint
    formulation ``model`` (the plant whose obstacles are the boxes or shapes)
    and ``program`` (its ``IkProgram``, with the minimum-distance constraint
    in ``distance_binding``).
    """

    def __init__(self, arm: Arm, scene: Scene | None, options: ClutterOptions):
        own = arm if isinstance(arm, ArmModel) else None  # a user's own diagram: its geometry is the scene
        if own is not None and options.geometry == "boxes" and options.formulation == "constraint":
            raise Unsupported(
                "geometry",
                "boxes",
                "does not apply to a model made from your own plant: its "
                "obstacles are its own shapes; use geometry exact",
            )
        arm = own.arm if own is not None else as_arm(arm)
        scene = scene if scene is not None else Scene()
        self.arm = arm
        self.scene = scene
        self.options = options
        self.verifier = CollisionVerifier(
            arm, scene, point_model=options.point_model, self_collision=options.self_collision, model=own
        )
        self.model: ArmModel | None = None
        self.program = None
        self.distance_binding = None
        self._distance_bound: tuple | None = None  # (evaluator, upper bound + slack) of distance_binding
        self.penalty_program: PenaltyProgram | None = None
        if options.formulation == "constraint":
            geometry = scene.box_geometry() if options.geometry == "boxes" else scene.exact_geometry()
            self.model = own if own is not None else build_model(arm, geometry)
            geometry = geometry or (own.obstacle_geometry_ids if own is not None else [])
            if options.self_collision:
                filter_pairs_touching_at_default(self.model)
            else:
                filter_self_collisions(self.model)
            filter_fixed_links_from_obstacles(self.model)
            self.ik_options = IkOptions(
                solver=options.solver,
                solve_type=options.solve_type,
                time_budget_s=options.time_budget_s,
                max_attempts=options.max_attempts,
                nearest_attempts=min(options.nearest_attempts, options.max_attempts),
                tolerance_m=options.tolerance_m,
                approach_axis=options.approach_axis,
                approach_angle_rad=options.approach_angle_rad,
                stall_attempts=options.stall_attempts,
            )
            self._local_ik_options = dataclasses.replace(
                self.ik_options, solve_type="first", max_attempts=1, nearest_attempts=1
            )
            self.program = build_ik(self.model, self.ik_options, max_solver_iterations=options.max_solver_iterations)
            if geometry or options.self_collision:
                self.distance_binding = self.program.ik.AddMinimumDistanceLowerBoundConstraint(
                    options.clearance_m, options.influence_m
                )
        else:
            self.penalty_program = PenaltyProgram(arm, scene, options)
        self._lower, self._upper = scene.box_bounds_m()
        # The formulation's own obstacles are the exact shapes, with the exact check's pairs: its
        # constraint then holds whenever the exact distances keep the clearance (they are the same
        # SceneGraph distances, and the exact check's slack is the tighter).
        self._constraint_is_exact = (
            options.formulation == "constraint"
            and not options.self_collision
            and own is None
            and (options.geometry == "exact" or _boxes_are_exact(scene))
        )
        self._counter = PointCounter(arm, self._lower, self._upper, options.point_model)  # Eq. (6)'s m, compiled
        far = np.full(3, 1e3)  # a point in no solid: only the base link's test can fire
        self._base_blocked = bool(scene.parts) and bool(scene.infeasibility(arm, far))
        # The position task by LM first (first mode, no approach or self-collision constraint).
        self._lm_first = (
            options.formulation == "constraint" and options.solve_type == "first" and options.approach_axis is None
        )
        self._screen = (
            LmScreen(
                arm,
                self.verifier.model,
                self._lower,
                self._upper,
                point_model=options.point_model,
                margin_m=arm.link_radius_m + options.clearance_m,
                tolerance_m=options.tolerance_m,
            )
            if self._lm_first
            else None
        )

    def screened_start(self, p_W_target: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """The best of ``screen_samples`` random configurations by Eq. (6)."""
        qs = random_configurations(self.arm, rng, self.options.screen_samples)
        f = eq6_values_mm2(self.arm, qs, p_W_target, self._counter, box_penalty=self.options.box_penalty)
        return qs[int(np.argmin(f))]

    def infeasible_result(self, p: np.ndarray, reason: str, seed: int) -> IkResult:
        q = np.zeros(self.arm.num_positions)
        ee = self.verifier.model.tip_position(q)
        return IkResult(
            target_m=p,
            q=q,
            success=False,
            error_m=float(np.linalg.norm(ee - p)),
            tip_m=ee,
            solver=self.options.solver,
            attempts=0,
            seed=seed,
            status="infeasible",
            reason=reason,
            checks={"formulation": self.options.formulation, "geometry": self.options.geometry},
        )

    def solve(
        self, p_W_target, *, seed: int = 0, q_seed: np.ndarray | None = None, q_start: np.ndarray | None = None
    ) -> IkResult:
        """Solve one target; the answer is verified (``checks`` holds the figures).

        Verified means, from the returned joints: the position error within
        ``tolerance_m`` (Drake FK), exact distances to the true shapes of at
        least ``options.required_clearance_m`` (the clearance asked, for the
        constraint formulation; no overlap for the penalty one), the joint
        limits, and the approach angle if asked.  ``checks`` records each
        figure beside what was asked (``clearance_mm`` / ``clearance_required_mm``,
        ``approach_angle_deg`` / ``approach_angle_limit_deg``,
        ``seed_distance_deg`` in nearest mode, ``joint_limits_respected``) and
        which limit ended the solve (``stopped_by``).

        Args:
            p_W_target: The target P (m).
            seed: Seed of the random starts (recorded).
            q_seed: The reference configuration of ``nearest`` mode (default:
                the zero configuration); unused in ``first`` mode.  The first
                start is always the screened random one (a seed may collide).
            q_start: One local solve from this start instead (a multi-start's
                local solve among the obstacles: the constraint program, or
                Eq. 6 by Nelder-Mead, from ``q_start`` alone, no restarts).

        A target inside a true solid (or within the clearance of one, for the
        constraint formulation), or a base link inside one, gives status
        ``infeasible`` with the reason, without solving.
        """
        p = np.asarray(p_W_target, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise InputError("target", p_W_target, "must be three finite numbers")
        o = self.options
        for name, q in (("q_seed", q_seed), ("q_start", q_start)):
            q = None if q is None else np.asarray(q, dtype=float)
            if q is not None and (q.shape != (self.arm.num_positions,) or not np.all(np.isfinite(q))):
                raise InputError(name, q.tolist(), f"must be {self.arm.num_positions} finite angles")
        t0 = time.perf_counter()  # the solve's time: the feasibility test, the solves and the acceptance
        margin = o.clearance_m if o.formulation == "constraint" else 0.0
        # A solid can hold the target only if its bounding box grown by the margin does; the
        # base link's test does not depend on the target (made once, in __init__).
        boxed = (p >= self._lower - margin) & (p <= self._upper + margin)
        near = bool(np.any(np.all(boxed, axis=1)))
        reason = self.scene.infeasibility(self.arm, p, clearance_m=margin) if near or self._base_blocked else ""
        if not reason and near and o.formulation == "constraint" and o.geometry == "boxes":
            inside = self.scene.boxes_containing(p)
            if inside:
                reason = (
                    f"target lies inside the bounding box of {', '.join(inside)} "
                    "(not the shape itself: try geometry: exact)"
                )
        if reason:
            infeasible = self.infeasible_result(p, reason, seed)
            infeasible.solve_time_s = time.perf_counter() - t0
            return infeasible
        # The LM stage's generator is reset from the seed alone (``FastSolver.generator``: no SeedSequence).
        rng = self._screen.solver.generator(seed) if self._screen is not None else np.random.default_rng(seed)
        if o.formulation == "constraint":
            local = q_start is not None  # one local solve from the caller's start: no LM stage, no restarts
            result, q_lm = self._solve_lm_first(p, rng, seed) if self._lm_first and not local else (None, None)
            if result is None:  # SNOPT/IPOPT with the distance constraint, warm-started from LM's best
                assert self.model is not None  # built for the constraint method
                result = solve_ik(
                    self.model,
                    p,
                    options=self._local_ik_options if local else self.ik_options,
                    seed=seed,
                    q_seed=q_seed,
                    q_start=q_start if local else self.screened_start(p, rng) if q_lm is None else q_lm,
                    program=self.program,
                    accept=self._accept_constraint,
                )
        else:
            result = self._solve_penalty(p, rng, seed, q_seed, q_start)
        # The one acceptance, from the returned joints whatever was tried (ik.acceptance).
        ok, figures = accept(self.verifier.model, result.q, self.task(p), self.verifier)
        figures = {**result.checks, **figures}
        figures.update(
            self._clearance_figures(
                figures.get("min_distance_mm", math.inf) / M_TO_MM
                if figures.get("min_distance_mm") is not None
                else math.inf
            )
        )
        figures.update(
            {"formulation": o.formulation, "geometry": o.geometry if o.formulation == "constraint" else "boxes"}
        )
        result.checks = figures
        # Success only if every figure recomputed here from the returned joints holds.
        result.success = bool(result.success and ok)
        err_mm = figures.get("error_mm")
        if not result.success and result.reason and err_mm is not None and err_mm <= o.tolerance_m * M_TO_MM:
            result.reason += clearance_shortfall(figures)  # at the target, but not clear: say which clearance
        result.solve_time_s = time.perf_counter() - t0
        return result

    def multistart_hooks(self, p_W_target: np.ndarray):
        """``(score, accept, local)`` for ``ik._multistart`` among these obstacles (Table 3 / 7 in clutter).

        ``score`` screens start points by Eq. (6) (the boxes' penalty included);
        ``accept`` is the one acceptance with this problem's clearance, so every
        distinct solution kept is verified collision free; ``local(q_start)``
        is a local solve that keeps clear of the obstacles (:meth:`solve` from
        that start), run where an obstacle-blind answer collides.
        """
        p = np.asarray(p_W_target, dtype=float)
        o, task = self.options, self.task(p)

        def score(q):
            return eq6_values_mm2(self.arm, q, p, self._counter, box_penalty=o.box_penalty)

        def accept_q(q):
            return accept(self.verifier.model, q, task, self.verifier)

        def local(q_start, seed):
            return self.solve(p, seed=seed, q_start=q_start)

        return score, accept_q, local

    def task(self, p: np.ndarray, *, R_WT=None, orientation_tolerance_rad: float = 0.0) -> Task:
        """What an answer for target ``p`` must achieve (``ik._acceptance``)."""
        o = self.options
        return Task(
            np.asarray(p, dtype=float),
            tolerance_m=o.tolerance_m,
            R_WT=R_WT,
            orientation_tolerance_rad=orientation_tolerance_rad,
            approach_axis=None if o.approach_axis is None else np.asarray(o.approach_axis, dtype=float),
            approach_angle_rad=o.approach_angle_rad,
            clearance_m=o.required_clearance_m,
        )

    def _solve_lm_first(self, p: np.ndarray, rng: np.random.Generator, seed: int):
        """The position task by LM first (``ik._clutter_lm.solve_lm_first``): ``(verified IkResult or None, start)``."""
        return solve_lm_first(self, p, rng, seed)

    def _clearance_figures(self, min_distance_m: float) -> dict:
        return clearance_figures(
            min_distance_m, required_m=self.options.required_clearance_m, requested_m=self.options.clearance_m
        )

    def constraint_holds(self, q: np.ndarray) -> bool:
        """Whether ``q`` keeps the formulation's own clearance (a solver may stop infeasible)."""
        if self.distance_binding is None or self._constraint_is_exact:
            return True
        if self._distance_bound is None:  # the evaluator and its bound, read once (each read is a binding call)
            ev = self.distance_binding.evaluator()
            self._distance_bound = (ev, np.asarray(ev.upper_bound(), dtype=float) + 1e-6)
        ev, bound = self._distance_bound
        return bool(np.all(ev.Eval(np.asarray(q, dtype=float)) <= bound))

    def _accept_constraint(self, q: np.ndarray) -> tuple[bool, dict]:
        # Verified = its own constraint holds (clearance to the boxes or shapes it was
        # given) and, independently, exact distances to the true shapes keep the
        # clearance asked (boxes enclose the shapes, so both agree for either geometry).
        # The paper's box count waits for the answer's final check (the same joints).
        report = self.verifier.check(q, count_points=False)
        figures = report.to_json()
        figures.pop("points_in_boxes")
        clearance = self._clearance_figures(report.min_distance_m)
        figures.update(clearance)
        holds = self.constraint_holds(q)
        figures["clearance_constraint_holds"] = holds
        return report.collision_free and clearance["clearance_holds"] and holds, figures

    def _solve_penalty(self, p: np.ndarray, rng: np.random.Generator, seed: int, q_seed, q_start) -> IkResult:
        """Eq. (6) by Nelder-Mead from screened starts, or from ``q_start`` alone (``ik._clutter_penalty``)."""
        from drake_hyperik.ik._clutter_penalty import solve_penalty

        return solve_penalty(self, p, rng, seed, q_seed, q_start=q_start)

    def solve_pose(self, target, *, seed: int = 0, q_seed: np.ndarray | None = None):
        """Solve one 6-D pose among the obstacles (the constraint formulation: pose LM first, then SNOPT/IPOPT).

        ``ik._clutter_pose.solve_pose``.  Verified as :meth:`solve`: position and orientation from the returned
        joints by Drake FK, the joint limits, exact distances to the true
        shapes of at least the clearance asked.
        """
        from drake_hyperik.ik._clutter_pose import solve_pose

        return solve_pose(self, target, seed=seed, q_seed=q_seed)


def _boxes_are_exact(scene: Scene) -> bool:
    """Whether every solid of ``scene`` is its own bounding box (an axis-aligned box): boxes geometry = exact."""
    for ob in scene.obstacles:
        for part, box in zip(ob.parts, ob.boxes):
            if part.kind != "box" or not np.array_equal(part.R_WG, np.eye(3)):
                return False
            half = np.asarray(part.size_m, dtype=float) / 2
            c = part.centre_m
            if not (
                np.allclose(box.lower_m, c - half, rtol=0, atol=1e-15)
                and np.allclose(box.upper_m, c + half, rtol=0, atol=1e-15)
            ):
                return False
    return True


def build_clutter(arm, scene: Scene | None, options: ClutterOptions | None = None) -> ClutterProblem:
    """Build one scene's IK problem (models, programs, verifier); not yet solved.

    Args:
        arm: An ``Arm`` (or ``ArmSpec`` / ``ModelFileSpec``), built again with the
            scene's shapes; or an ``ArmModel`` of a user's own diagram
            (``arm._own_plant.model_from_plant``), solved in place with its own
            geometry as the obstacles (``scene`` None).
        scene: The obstacles (None: none beyond a user's own geometry).
        options: The formulation and its settings.
    """
    return ClutterProblem(arm, scene, options or ClutterOptions())
