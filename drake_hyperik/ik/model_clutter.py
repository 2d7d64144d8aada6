"""IK among obstacles for an arm read from a model file, with the model's own collision geometry.

The constraint formulation of ``ik.clutter`` (Sect. 3.3 without the paper's
link points): ``InverseKinematics`` on a plant holding the model file's arm
(its collision geometry, converted meshes or capsules, see
``arm.model_file``) and the obstacles (their bounding boxes, or the exact
shapes) as SceneGraph geometry, with the position constraint E(theta) = P
(and, for a pose, the orientation constraint) and a minimum-distance lower
bound ``clearance_m`` between the arm and the obstacles; solved by SNOPT or
IPOPT from seeded random starts until verified.  Pairs within the arm are
filtered out, as in the paper.

Verification is independent of the formulation: the model is rebuilt with
the exact solids, and SceneGraph's signed distances between every arm
geometry and every solid, from the returned joints, must be >= 0; the
formulation's own clearance must hold too.  The paper's penalty method
(Eq. 6) needs the built-in arm's link points and is refused here.
"""

from __future__ import annotations

import math
import time

import numpy as np

from drake_hyperik.arm.model_arm import ModelFileArmModel, build_model_from_file
from drake_hyperik.arm.model_file import ModelFileSpec
from drake_hyperik.arm.plant import exclude_collisions_within
from drake_hyperik.errors import InputError
from drake_hyperik.ik.clutter import ClutterOptions
from drake_hyperik.ik.pose import PoseResult, PoseTarget, build_pose_ik, solve_pose_ik
from drake_hyperik.ik.program import IkOptions, build_ik
from drake_hyperik.ik.result import IkResult
from drake_hyperik.ik.solve import solve_ik
from drake_hyperik.scene.obstacles import Scene
from drake_hyperik.units import M_TO_MM

__all__ = ["ModelClutterProblem", "build_model_clutter", "arm_geometry_ids"]


def arm_geometry_ids(model: ModelFileArmModel) -> list:
    """Collision geometry ids of every body of the model file (base included)."""
    plant = model.plant
    return [gid for instance in model.loaded.model_instances for index in plant.GetBodyIndices(instance)
            for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index))]


def _exclude_arm_pairs(model: ModelFileArmModel) -> None:
    """Exclude every pair of the arm's own geometries (self-collision is not checked here)."""
    exclude_collisions_within(model, arm_geometry_ids(model))


class ModelClutterProblem:
    """One scene's IK for a model-file arm, built once, solved per target or pose.

    Attributes:
        model: The plant the solver sees (obstacles as boxes or exact shapes).
        verify_model: The plant of the exact solids, for verification.
        program: The position program (``IkProgram``) with ``distance_binding``.
    """

    def __init__(self, spec: ModelFileSpec, scene: Scene, options: ClutterOptions):
        if options.method != "constraint":
            raise InputError("method", options.method, "is not available for a model-file arm: the "
                             "paper's penalty method needs the built-in arm's link points; use constraint")
        if options.self_collision:
            raise InputError("self_collision", True, "is not supported for a model-file arm yet")
        self.scene, self.options = scene, options
        geometry = scene.box_geometry() if options.geometry == "boxes" else scene.exact_geometry()
        self.model = build_model_from_file(spec, geometry)
        _exclude_arm_pairs(self.model)
        self.verify_model = build_model_from_file(spec, scene.exact_geometry())
        _exclude_arm_pairs(self.verify_model)
        self._arm_ids = set(arm_geometry_ids(self.verify_model))
        self._obstacle_ids = set(self.verify_model.obstacle_geometry_ids)
        inspector = self.verify_model.query_object(np.zeros(self.model.arm.num_joints)).inspector()
        plant = self.verify_model.plant
        self._names = {gid: inspector.GetName(gid) for gid in self._obstacle_ids}
        self._names.update({gid: plant.GetBodyFromFrameId(inspector.GetFrameId(gid)).name()
                            for gid in self._arm_ids})
        self.ik_options = IkOptions(solver=options.solver, time_budget_s=options.time_budget_s,
                                    max_attempts=options.max_attempts, tolerance_m=options.tolerance_m)
        self.program = build_ik(self.model, self.ik_options, max_solver_iterations=options.max_solver_iterations)
        self.distance_binding = None
        if geometry:
            self.distance_binding = self.program.ik.AddMinimumDistanceLowerBoundConstraint(
                options.clearance_m, options.influence_m)

    def min_distance(self, q: np.ndarray) -> tuple[float, tuple[str, str] | None]:
        """Least exact signed distance (m) between the arm and a solid at ``q``, and the pair."""
        query = self.verify_model.query_object(np.asarray(q, dtype=float))
        best, pair_names = math.inf, None
        for pair in query.ComputeSignedDistancePairwiseClosestPoints():
            a, b = pair.id_A, pair.id_B
            if a in self._obstacle_ids:
                a, b = b, a
            if a in self._arm_ids and b in self._obstacle_ids and pair.distance < best:
                best, pair_names = float(pair.distance), (self._names[a], self._names[b])
        return best, pair_names

    def constraint_holds(self, q: np.ndarray) -> bool:
        """Whether ``q`` keeps the formulation's own clearance (a solver may stop infeasible)."""
        if self.distance_binding is None:
            return True
        ev = self.distance_binding.evaluator()
        return bool(np.all(ev.Eval(np.asarray(q, dtype=float)) <= ev.upper_bound() + 1e-6))

    def accept(self, q: np.ndarray) -> tuple[bool, dict]:
        """The solvers' hook: ``(collision free and clearance kept, figures for results.json)``."""
        d, pair = self.min_distance(q)
        holds = self.constraint_holds(q)
        figures = {"min_distance_mm": d * M_TO_MM if math.isfinite(d) else None,
                   "collision_free": bool(d >= 0.0), "closest_pair": list(pair) if pair else None,
                   "clearance_constraint_holds": holds}
        return d >= 0.0 and holds, figures

    def _infeasible(self, p: np.ndarray) -> str:
        hits = self.scene.parts_containing(p, margin_m=self.options.clearance_m)
        if not hits and self.options.geometry == "boxes":
            boxes = self.scene.boxes_containing(p)
            if boxes:
                return (f"target lies inside the bounding box of {', '.join(boxes)} "
                        "(not the shape itself: try geometry: exact)")
        return f"target {np.round(p * M_TO_MM, 3).tolist()} mm lies inside obstacle {', '.join(hits)}" if hits else ""

    def _finish(self, result, t0: float):
        result.solve_time_s = time.perf_counter() - t0
        if not result.checks:
            result.checks = self.accept(result.q)[1]
        result.checks.update({"method": "constraint", "geometry": self.options.geometry})
        return result

    def solve(self, p_W_target, *, seed: int = 0) -> IkResult:
        """Solve one position target among the obstacles; verified (``checks``: collision figures)."""
        p = np.asarray(p_W_target, dtype=float)
        t0 = time.perf_counter()
        reason = self._infeasible(p)
        if reason:
            q = np.clip(np.zeros(self.model.arm.num_joints), self.model.arm.q_lower, self.model.arm.q_upper)
            ee = self.model.ee_position(q)
            result = IkResult(target_m=p, q=q, success=False, error_m=float(np.linalg.norm(ee - p)), ee_m=ee,
                              solver=self.options.solver, seed=seed, status="infeasible", reason=reason,
                              joint_names=self.model.joint_names)
            return self._finish(result, t0)
        result = solve_ik(self.model, p, options=self.ik_options, seed=seed, program=self.program,
                          accept=self.accept)
        return self._finish(result, t0)

    def solve_pose(self, target: PoseTarget, *, seed: int = 0) -> PoseResult:
        """Solve one pose among the obstacles; verified in position, orientation and collisions."""
        t0 = time.perf_counter()
        reason = self._infeasible(target.p_W_m)
        prog = build_pose_ik(self.model, target, self.ik_options,
                             max_solver_iterations=self.options.max_solver_iterations)
        if self.distance_binding is not None:
            prog.ik.AddMinimumDistanceLowerBoundConstraint(self.options.clearance_m, self.options.influence_m)
        options = self.ik_options if not reason else IkOptions(
            solver=self.options.solver, max_attempts=1, tolerance_m=self.options.tolerance_m)
        result = solve_pose_ik(self.model, target, options=options, seed=seed, program=prog, accept=self.accept)
        if reason:
            result.success, result.status, result.reason = False, "infeasible", reason
        return self._finish(result, t0)


def build_model_clutter(spec: ModelFileSpec, scene: Scene,
                        options: ClutterOptions | None = None) -> ModelClutterProblem:
    """Build one scene's IK problem for a model-file arm (models, program); not yet solved."""
    return ModelClutterProblem(spec, scene, options or ClutterOptions())
