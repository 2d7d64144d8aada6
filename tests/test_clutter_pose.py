"""6-D poses among obstacles (``ik._clutter_pose``): the kernel's pose LM first, then the program."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import drake_hyperik.ik._clutter_pose as clutter_pose
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._pose_target import PoseTarget, orientation_error_rad
from drake_hyperik.resources import bundled_scenario
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._verify import CollisionVerifier

POSE = PoseTarget.from_mm_deg([550, -150, 450], [180, 0, 90], orientation_tolerance_deg=0.1)  # arm7_cell's first pose


@pytest.fixture(scope="module")
def arm7_cell():
    sc = load_scenario(bundled_scenario("arm7_cell"))
    return sc, build_clutter(sc.load_arm(), build_scene(sc.obstacles), clutter_options(sc))


def test_a_free_pose_is_the_kernels_answer_verified_independently(arm7_cell):
    """A pose with free answers around it is answered by the pose LM stage; Drake FK and a fresh exact check agree."""
    sc, problem = arm7_cell
    r = problem.solve_pose(POSE, seed=3)
    assert r.success and r.solver == "lm" and r.checks["stage"] == "lm"
    model = problem.verifier.model
    assert model.position_error_m(r.q, POSE.p_W_m) <= 1e-9
    model.plant.SetPositions(model.plant_context, r.q)
    R = model.tip.CalcPoseInWorld(model.plant_context).rotation()
    assert orientation_error_rad(R, POSE.R_WT) <= POSE.orientation_tolerance_rad
    fresh = CollisionVerifier(sc.load_arm(), build_scene(sc.obstacles), self_collision=True)
    report = fresh.check(r.q, count_points=False)
    assert report.collision_free and report.min_distance_m >= problem.options.clearance_m
    assert np.all(r.q >= model.arm.q_lower - 1e-12) and np.all(r.q <= model.arm.q_upper + 1e-12)
    again = problem.solve_pose(POSE, seed=3)
    assert np.array_equal(again.q, r.q) and again.attempts == r.attempts


def test_without_a_clear_kernel_answer_the_program_solves_it(arm7_cell, monkeypatch):
    """With the stage's exact checks at 0 the program (SNOPT) answers, through the same acceptance."""
    _, problem = arm7_cell
    monkeypatch.setattr(clutter_pose, "POSE_EXACT_CHECKS", 0)
    r = problem.solve_pose(POSE, seed=3)
    assert r.success and r.solver != "lm" and r.checks.get("stage") != "lm"
    assert r.checks["clearance_holds"] and r.checks["orientation_holds"]


def test_nearest_mode_skips_the_kernel_stage(arm7_cell):
    """In nearest mode (every solve made, the answer nearest the seed kept) the kernel's first answer is not taken."""
    sc, _ = arm7_cell
    options = dataclasses.replace(clutter_options(sc), solve_type="nearest", max_attempts=2)
    problem = build_clutter(sc.load_arm(), build_scene(sc.obstacles), options)
    r = problem.solve_pose(POSE, seed=3)
    assert r.solver != "lm"


def test_a_pose_beyond_the_reach_bound_makes_no_kernel_solve(arm7_cell, monkeypatch):
    """A pose 5 m away is left to the program at once: the stage returns None without one kernel solve."""
    from drake_hyperik.ik._fast import FastSolver

    _, problem = arm7_cell
    calls = []
    original = FastSolver.local
    monkeypatch.setattr(FastSolver, "local", lambda self, *a, **k: calls.append(1) or original(self, *a, **k))
    far = PoseTarget.from_mm_deg([5000, 0, 450], [180, 0, 90])
    r = clutter_pose._pose_lm_stage(problem, far, problem.task(far.p_W_m, R_WT=far.R_WT.matrix()), 0, None, 0.0)
    assert r is None and calls == []
