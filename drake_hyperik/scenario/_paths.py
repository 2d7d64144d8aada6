"""A scenario's paths solved by every method they ask for, each verified.

``build_path_scene`` makes, from a scenario, the plant the distance constraint
sees and the exact check; ``solve_path_config`` runs redundancy resolution
(Eqs. 7-8), the paper's penalty method (Eq. 9), the baseline and the
whole-path program on one path, each verified by ``verify_path``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import ArmModel, build_model
from drake_hyperik.paths._baseline import solve_path_baseline
from drake_hyperik.paths._check import ObstacleCheck
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._solution import PathSolution
from drake_hyperik.paths._tasks import TaskPath, path_from_config
from drake_hyperik.paths._verify import verify_path
from drake_hyperik.paths._whole_path import solve_whole_path
from drake_hyperik.scenario._model import arm_source
from drake_hyperik.scenario._options import (
    link_point_model,
    path_options,
    self_collision_on,
)
from drake_hyperik.scene._obstacles import Scene, build_scene
from drake_hyperik.scene._verify import (
    filter_fixed_links_from_obstacles,
    filter_pairs_touching_at_default,
    filter_self_collisions,
)
from drake_hyperik.units import MM


class PathScene:
    """A scenario's arm and obstacles, ready for paths.

    Attributes:
        arm: The arm.
        scene: The obstacles, or None.
        model: The plant whose obstacles the distance constraint sees (the
            scenario's ``collision.geometry``: bounding boxes or exact shapes),
            link-link pairs filtered unless ``collision.self_collision``.
        check: Exact clearance and the paper's point test (None without obstacles).
        clearance_m: The constraint formulation's least clearance.

    A runner that has built these already passes them (each plant once per
    scenario): ``model`` a plant of the scenario's arm with the obstacles of
    ``collision.geometry`` (a ``ClutterProblem``'s, or the free one without
    obstacles), ``verifier`` a ``CollisionVerifier`` of its exact shapes, and
    ``scene`` the obstacles they hold.
    """

    def __init__(self, sc, *, model: ArmModel | None = None, verifier=None, scene: Scene | None = None):
        self.scenario = sc
        own = self_collision_on(sc)
        self.scene: Scene | None = None
        if sc.obstacles or own:
            self.scene = scene if scene is not None else build_scene(sc.obstacles)
        if model is None:
            geometry = []
            if self.scene is not None:
                geometry = (
                    self.scene.box_geometry() if sc.collision.geometry == "boxes" else self.scene.exact_geometry()
                )
            model = build_model(arm_source(sc), geometry)  # the arm is read from it (no other plant)
        self.model: ArmModel = model
        self.arm: Arm = model.arm
        if own:
            filter_pairs_touching_at_default(self.model)
        elif self.scene is not None:
            filter_self_collisions(self.model)
        filter_fixed_links_from_obstacles(self.model)
        self.check = (
            ObstacleCheck(self.arm, self.scene, link_point_model(sc.collision), self_collision=own, verifier=verifier)
            if self.scene is not None
            else None
        )
        self.clearance_m = sc.collision.clearance_mm * MM
        self.tolerance_m = sc.solver.tolerance_mm * MM


def build_path_scene(sc, *, model: ArmModel | None = None, verifier=None, scene: Scene | None = None) -> PathScene:
    """The ``PathScene`` of a loaded ``Scenario`` (reusing ``model``, ``verifier``, ``scene`` if given)."""
    return PathScene(sc, model=model, verifier=verifier, scene=scene)


def solve_path_config(
    ps: PathScene, cfg, *, index: int = 0, seed: int = 0, quick: bool = False, methods: Sequence[str] | None = None
) -> tuple[TaskPath, dict[str, PathSolution]]:
    """Solve one ``PathConfig`` with every method it asks for, each verified.

    Args:
        ps: The scene.
        cfg: The path's config.
        index: Its index in the scenario (for error field paths).
        seed: Seed of every random start (recorded in each solution).
        quick: Cap the whole-path solve at 300 iterations.
        methods: Restrict to these methods (default: all the config enables).

    Returns:
        ``(path, {method: PathSolution})``.
    """
    path = path_from_config(cfg, prefix=f"paths[{index}]", num_positions=ps.arm.num_positions)
    q_home = np.radians(cfg.home_deg) if cfg.home_deg else None
    has_obs = ps.scene is not None and bool(ps.scene.parts)  # the penalty method (Eq. 9) is about obstacles
    wanted = set(methods) if methods is not None else {"redundancy", "penalty", "baseline", "whole_path"}
    out: dict[str, PathSolution] = {}
    res = math.radians(cfg.sample_resolution_deg)
    rr = solve_path(ps.model, path, q_home=q_home, options=path_options(ps.scenario, cfg), check=ps.check, seed=seed)
    out["redundancy"] = verify_path(ps.model, rr, check=ps.check, resolution_rad=res)
    if has_obs and cfg.penalty_method and "penalty" in wanted:
        pen = solve_path(
            ps.model, path, q_home=q_home, options=path_options(ps.scenario, cfg, "penalty"), check=ps.check, seed=seed
        )
        out["penalty"] = verify_path(ps.model, pen, check=ps.check, resolution_rad=res)
    if cfg.baseline and "baseline" in wanted:
        base = solve_path_baseline(
            ps.model, path, q_home=q_home, options=path_options(ps.scenario, cfg), check=ps.check, seed=seed
        )
        out["baseline"] = verify_path(ps.model, base, check=ps.check, resolution_rad=res)
    if cfg.whole_path and "whole_path" in wanted and rr.num_solved >= 2:
        whole = solve_whole_path(ps.model, rr, options=path_options(ps.scenario, cfg, quick=quick), check=ps.check)
        out["whole_path"] = verify_path(ps.model, whole, check=ps.check, resolution_rad=res)
    return path, out
