"""The runner of scenarios with a model-file arm (``arm.model``) or 6-D ``poses``.

``app.run.run_scenario`` hands such a scenario here.  In a straight line:
build the model (``scenario.model.build_scenario_model``), solve every
position target (``ik.solve.solve_ik``: the constraint formulation with
snopt/ipopt, or Eq. 5 with nelder-mead), solve every pose
(``ik.pose.solve_pose_ik``), each verified from the returned joints by Drake
forward kinematics, then write ``results.json``, a PNG of the solutions and a
Meshcat HTML view.  With obstacles (model-file arms only) targets and poses
are solved by ``ik.model_clutter`` and verified by exact SceneGraph distances
too.  One bad target is reported and the run goes on.  Sections this runner
does not run (multistart, paths) are refused when the scenario is loaded
(``scenario.model.validate_model_arm``).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from drake_hyperik.errors import HyperIkError
from drake_hyperik.ik.model_clutter import build_model_clutter
from drake_hyperik.ik.pose import solve_pose_ik
from drake_hyperik.ik.program import build_ik
from drake_hyperik.ik.solve import solve_ik
from drake_hyperik.scenario.model import (
    build_scenario_model,
    model_file_spec,
    pose_targets,
)
from drake_hyperik.scenario.options import clutter_options
from drake_hyperik.scene.obstacles import build_scene
from drake_hyperik.units import M_TO_MM, rad_to_deg

__all__ = ["run_model_scenario"]


def _log(msg: str):
    print(msg, flush=True)


def _arm_summary(sc, model) -> dict:
    spec = model_file_spec(sc)
    if spec is None:
        arm = model.arm
        return {"modules": arm.modules, "dof": arm.num_joints,
                "link_lengths_mm": [x * M_TO_MM for x in arm.link_lengths_m],
                "reach_mm": arm.reach_m * M_TO_MM, "joint_names": list(model.joint_names)}
    loaded = model.loaded
    return {"model": str(spec.path), "base_frame": loaded.base_frame, "tip_frame": loaded.tip_frame,
            "tip_offset_mm": [x * M_TO_MM for x in loaded.tip_offset_m],
            "dof": loaded.num_positions, "joint_names": list(model.joint_names),
            "held_joints": list(loaded.held_joint_names),
            "reach_bound_mm": model.arm.reach_m * M_TO_MM, "collision": loaded.collision_mode,
            "notes": list(loaded.notes)}


def _error_entry(key: str, value, error: Exception) -> dict:
    return {key: value, "success": False, "status": "error", "reason": str(error)}


def _solve_targets(sc, model, clutter, options, q_seed, results: dict, shown: list) -> None:
    """Position targets, each verified; one failure never stops the others.

    Appends each target's JSON entry to ``results["targets"]`` and each
    verified answer to ``shown`` as ``(label, q, target_m, None)``.
    """
    program = build_ik(model, options) if sc.targets_mm and clutter is None else None
    for i, p in enumerate(sc.targets_m()):
        label = f"{np.round(p * M_TO_MM, 3).tolist()} mm"
        try:
            if clutter is not None:
                r = clutter.solve(p, seed=sc.seed + i)
            else:
                r = solve_ik(model, p, options=options, program=program, seed=sc.seed + i, q_seed=q_seed)
        except HyperIkError as e:
            results["targets"].append(_error_entry("target_mm", (p * M_TO_MM).tolist(), e))
            _log(f"  target {label}: error: {e}")
            continue
        results["targets"].append(r.to_json())
        if r.success:
            shown.append((label, r.q, r.target_m, None))
        _log(f"  target {label}: {'ok' if r.success else r.status}, error {r.error_m * M_TO_MM:.2e} mm, "
             f"{r.solve_time_s * 1000:.2f} ms" + (f" ({r.reason})" if r.reason else ""))


def _solve_poses(sc, model, clutter, options, q_seed, results: dict, shown: list) -> None:
    """Poses: position and orientation, both verified; entries appended as in ``_solve_targets``."""
    for j, target in enumerate(pose_targets(sc)):
        label = (f"{np.round(target.p_W_m * M_TO_MM, 3).tolist()} mm, "
                 f"rpy {np.round(target.rpy_deg, 2).tolist()} deg")
        try:
            seed = sc.seed + len(sc.targets_mm) + j
            if clutter is not None:
                r = clutter.solve_pose(target, seed=seed)
            else:
                r = solve_pose_ik(model, target, options=options, seed=seed, q_seed=q_seed)
        except HyperIkError as e:
            results["targets"].append(_error_entry("target_mm", (target.p_W_m * M_TO_MM).tolist(), e))
            _log(f"  pose {label}: error: {e}")
            continue
        results["targets"].append(r.to_json())
        if r.success:
            shown.append((label, r.q, r.target_m, target.R_WT))
        _log(f"  pose {label}: {'ok' if r.success else r.status}, error {r.error_m * M_TO_MM:.2e} mm "
             f"{rad_to_deg(r.orientation_error_rad):.2e} deg, {r.solve_time_s * 1000:.2f} ms"
             + (f" ({r.reason})" if r.reason else ""))


def _write_views(model, shown: list, out_dir: Path, scene, html: bool) -> None:
    """The verified solutions drawn from their returned joints: a PNG and, with ``html``, a 3-D view."""
    if not shown:
        return
    from drake_hyperik.report.model_views import plot_arm_configurations

    plot_arm_configurations(model, shown, out_dir / "configurations.png", scene=scene)
    if html:
        from drake_hyperik.report.model_views import arm_solutions_html

        arm_solutions_html(model, [(f"target{k}", q) for k, (_, q, _, _) in enumerate(shown)],
                           out_dir / "view.html", targets=[t for _, _, t, _ in shown],
                           obstacles=scene.drawing_geometry() if scene else ())


def run_model_scenario(sc, *, name: str, out_dir: Path, html: bool = True, quick: bool = False) -> dict:
    """Run one loaded scenario with a model-file arm or poses; write its results into ``out_dir``.

    Args:
        quick: Accepted for the same call as ``app.run.run_scenario``; this
            runner has no sweeps to shorten.

    Returns:
        The JSON-ready results (also written to ``out_dir/results.json``).
    """
    t_start = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    # 1. Model: the built-in arm or the model file; with obstacles (model files only), the
    # constraint formulation on the model's own collision geometry (ik.model_clutter).
    scene = build_scene(sc.obstacles) if sc.obstacles else None
    clutter = build_model_clutter(model_file_spec(sc), scene, clutter_options(sc)) if scene else None
    model = clutter.verify_model if clutter else build_scenario_model(sc)
    options = sc.ik_options()
    q_seed = None if sc.arm.model else sc.q_seed()
    results: dict = {"scenario": name, "description": sc.description, "seed": sc.seed,
                     "arm": _arm_summary(sc, model), "solver": sc.solver.method, "targets": []}
    if clutter is not None:
        results["obstacles"] = [{"name": ob.name, "kind": ob.kind} for ob in scene.obstacles]
        o = clutter.options
        results["clutter"] = {"method": o.method, "solver": o.solver, "geometry": o.geometry,
                              "clearance_mm": o.clearance_m * M_TO_MM, "arm_geometry": model.loaded.collision_mode}
    shown = []  # (label, q, target_m, R_WT or None) of every verified answer
    # 2. Position targets, each verified; one failure never stops the others.
    _solve_targets(sc, model, clutter, options, q_seed, results, shown)
    # 3. Poses: position and orientation, both verified.
    _solve_poses(sc, model, clutter, options, q_seed, results, shown)
    # 4. Report: the solutions drawn from the returned joints.
    _write_views(model, shown, out_dir, scene, html)
    results["elapsed_s"] = time.perf_counter() - t_start
    (out_dir / "results.json").write_text(json.dumps(results, indent=2))
    return results
