"""Every constraint asked is honoured or refused, checked from the returned joints; counts decide answers."""

import math
import subprocess
import sys
import threading

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec, tip_position
from drake_hyperik.arm._plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._clutter import ClutterOptions, build_clutter
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import solve_ik
from drake_hyperik.paths._check import ObstacleCheck, accept_waypoint
from drake_hyperik.paths._options import PathOptions
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._solution import PathSolution
from drake_hyperik.paths._tasks import line_path, semicircle_path
from drake_hyperik.paths._verify import verify_path
from drake_hyperik.scenario._load import load_scenario_text
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scenario._schema import ObstacleConfig
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._verify import CollisionVerifier, filter_self_collisions

MM = 1e-3
DOWN = (0.0, 0.0, -1.0)
FAR_BALL = [ObstacleConfig(name="far", kind="sphere", position_mm=[-60, -60, 60], radius_mm=5)]
SEED_Q = np.radians([10, 20, -10, 30, 0, -20, 10, 5, 0])


def last_link_angle_deg(model, q, axis):
    """Angle (deg) between the tip frame's x axis and ``axis``, by Drake FK (recomputed here)."""
    model.plant.SetPositions(model.plant_context, q)
    x_W = model.tip.CalcPoseInWorld(model.plant_context).rotation().matrix()[:, 0]
    return math.degrees(math.acos(np.clip(x_W @ np.asarray(axis) / np.linalg.norm(axis), -1, 1)))


@pytest.mark.parametrize("solver", ["snopt", "ipopt"])
def test_clutter_approach_constraint_holds_from_the_returned_joints(paper_model, solver):
    """In clutter the last link of every success lies within 20 deg of the approach axis, by Drake FK."""
    problem = build_clutter(
        PAPER_ARM,
        build_scene(FAR_BALL),
        ClutterOptions(solver=solver, approach_axis=DOWN, approach_angle_rad=math.radians(20)),
    )
    for target_mm in ([40, 0, 30], [30, -20, 15]):
        r = problem.solve(np.array(target_mm) * MM, seed=0)
        assert r.success, r.reason
        angle = last_link_angle_deg(paper_model, r.q, DOWN)
        assert angle <= 20 + 1e-6
        assert r.checks["approach_angle_deg"] == pytest.approx(angle, abs=1e-9)
        assert r.checks["approach_angle_limit_deg"] == pytest.approx(20) and r.checks["approach_holds"]


def test_penalty_formulation_refuses_an_approach_constraint():
    """The penalty formulation (unconstrained Nelder-Mead) refuses an approach axis with an InputError naming it."""
    with pytest.raises(InputError, match="approach_axis.*nelder-mead/penalty cannot take an approach"):
        ClutterOptions(formulation="penalty", solver="nelder-mead", approach_axis=DOWN, approach_angle_rad=0.3)
    sc = load_scenario_text(
        "solver: {approach_axis: [0, 0, -1], approach_angle_deg: 20}\n"
        "obstacles:\n  - {name: b, kind: sphere, position_mm: [-60, -60, 60], radius_mm: 5}\n"
        "targets_mm: [[40, 0, 30]]\n"
    )
    with pytest.raises(InputError, match="solver.approach_axis"):
        clutter_options(sc, formulation="penalty")
    assert clutter_options(sc).approach_axis == DOWN  # the constraint formulation takes it


@pytest.mark.parametrize("method,solver", [("constraint", "snopt"), ("penalty", "nelder-mead")])
def test_clutter_nearest_returns_the_closest_verified_solution_to_the_seed(method, solver):
    """Clutter's nearest mode returns a verified answer no farther from q_seed than first mode's, and records it."""
    scene = build_scene(FAR_BALL)
    target = np.array([0.04, 0.0, 0.03])
    first = build_clutter(PAPER_ARM, scene, ClutterOptions(formulation=method, solver=solver)).solve(target, seed=1)
    opts = ClutterOptions(
        formulation=method, solver=solver, solve_type="nearest", nearest_attempts=12, penalty_attempts=3
    )
    near = build_clutter(PAPER_ARM, scene, opts).solve(target, seed=1, q_seed=SEED_Q)
    assert first.success and near.success
    d = math.degrees(float(np.linalg.norm(near.q - SEED_Q)))
    assert near.checks["seed_distance_deg"] == pytest.approx(d)
    assert near.attempts == opts.attempt_limit and near.checks["stopped_by"] == "attempts"
    if method == "constraint":  # the seed cost pulls every solve towards the seed
        assert d < math.degrees(float(np.linalg.norm(first.q - SEED_Q)))


def test_clutter_and_ik_keep_the_joint_limits():
    """With joint limits, clutter and free-space answers lie within them, and the result says so."""
    arm = ArmSpec(q_lower_rad=(-math.pi,) + (-1.2,) * 8, q_upper_rad=(math.pi,) + (1.2,) * 8)
    target = np.array([0.04, 0.01, 0.03])
    r = build_clutter(arm, build_scene(FAR_BALL), ClutterOptions()).solve(target, seed=2)
    free = solve_ik(build_model(arm), target, seed=2)
    for res in (r, free):
        assert res.success
        assert np.all(res.q >= arm.q_lower) and np.all(res.q <= arm.q_upper)
        assert res.checks["joint_limits_respected"] is True


def test_clutter_keeps_the_clearance_asked_by_exact_distance():
    """A 2 mm clearance is kept by the answer's exact distances to the true shapes, and recorded beside the ask."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[30, 0, 30], radius_mm=6)])
    r = build_clutter(PAPER_ARM, scene, ClutterOptions(clearance_m=2e-3)).solve(np.array([0.045, 0.0, 0.03]), seed=0)
    assert r.success, r.reason
    d = CollisionVerifier(PAPER_ARM, scene).check(r.q).min_distance_m  # recomputed, not trusted
    assert d >= 2e-3 - 1e-9
    assert r.checks["clearance_requested_mm"] == pytest.approx(2.0) and r.checks["clearance_holds"]
    assert r.checks["clearance_mm"] == pytest.approx(d / MM)


def near_miss_scene(gap_mm: float):
    """A sphere ``gap_mm`` above the stretched arm's last link (q = 0: links level along x at z = 20 mm)."""
    z = 20 + 2 + 3 + gap_mm  # link axis + link radius + sphere radius + gap
    return build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[70, 0, z], radius_mm=3)])


def test_a_waypoint_closer_than_the_clearance_asked_does_not_verify():
    """A waypoint 0.15 mm from an obstacle verifies for a 0.1 mm clearance and not for the 0.5 mm asked."""
    scene = near_miss_scene(0.15)
    model = build_model(PAPER_ARM, scene.exact_geometry())
    check = ObstacleCheck(PAPER_ARM, scene)
    q = np.zeros(PAPER_ARM.num_positions)
    assert check.clearance_m(q) == pytest.approx(0.15 * MM, abs=1e-9)
    p = tip_position(PAPER_ARM, q)
    ok, _, why = accept_waypoint(model, check, PathOptions(min_clearance_m=0.5 * MM), "constraint", q, p)
    assert not ok and "below the 0.5 mm asked" in why
    assert accept_waypoint(model, check, PathOptions(min_clearance_m=0.1 * MM), "constraint", q, p)[0]


def test_path_solution_below_the_clearance_is_not_solved():
    """A path whose waypoint keeps less than the required clearance is not a success: status not_verified, reason."""
    scene = near_miss_scene(0.15)
    model = build_model(PAPER_ARM, scene.exact_geometry())
    check = ObstacleCheck(PAPER_ARM, scene)
    q0 = np.zeros(PAPER_ARM.num_positions)
    q1 = q0.copy()
    q1[0] = 1e-3  # a hair's turn about the base: still ~0.15 mm from the ball
    path = line_path(tip_position(PAPER_ARM, q0), tip_position(PAPER_ARM, q1), 2)
    sol = PathSolution(
        method="redundancy",
        path=path,
        q=np.array([q0, q1]),
        q_home=None,
        solver="snopt",
        formulation="constraint",
        required_clearance_m=0.5 * MM,
        requested_clearance_m=0.5 * MM,
    )
    verify_path(model, sol, check=check)
    js = sol.to_json()
    assert not sol.success and js["status"] == "not_verified" and "below the 0.5 mm required" in js["reason"]
    assert js["clearance_required_mm"] == pytest.approx(0.5) and js["clearance_holds"] is False
    assert "points_in_boxes" in js and "colliding_points" not in js


def test_sequential_path_keeps_the_clearance_asked_at_every_waypoint():
    """Redundancy resolution past a sphere keeps a 1 mm clearance at every waypoint, by exact distance."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[34, 0, 32], radius_mm=7)])
    model = build_model(PAPER_ARM, scene.exact_geometry())
    filter_self_collisions(model)
    check = ObstacleCheck(PAPER_ARM, scene)
    path = semicircle_path(np.array([45, 0, 30]) * MM, 12 * MM, 8, normal=(1, 0, 0), start_direction=(0, 1, 0))
    home = np.radians([14.93, -48.97, 0, 26.47, 0, 62.09, 0, 51.69, 0])
    s = verify_path(
        model, solve_path(model, path, q_home=home, check=check, options=PathOptions(min_clearance_m=1e-3)), check=check
    )
    assert s.success, s.failed_checks()
    assert min(check.clearance_m(q) for q in s.q) >= 1e-3 - 1e-9  # recomputed here
    js = s.to_json()
    assert js["clearance_requested_mm"] == pytest.approx(1.0) and js["clearance_holds"]
    assert js["status"] == "solved" and js["joint_limits_respected"] is True


def test_sequential_path_keeps_the_joint_limits():
    """On an arm with joint limits every waypoint answer lies within them, recomputed from the joints."""
    arm = ArmSpec(q_lower_rad=(-math.pi,) + (-1.2,) * 8, q_upper_rad=(math.pi,) + (1.2,) * 8)
    model = build_model(arm)
    home = np.radians([-29.05, -51.11, 0, 23.76, 0, 57.83, 0, 48.22, 0])
    path = line_path(np.array([45, -25, 25]) * MM, np.array([45, 25, 45]) * MM, 8)
    s = verify_path(model, solve_path(model, path, q_home=home, seed=3))
    assert s.success, s.failed_checks()
    assert np.all(s.q >= arm.q_lower) and np.all(s.q <= arm.q_upper)
    assert s.to_json()["joint_limits_respected"] is True


@pytest.mark.parametrize("target_mm", [[500, 0, 0], [-30, 70, 90], [0, 0, 200]])
def test_out_of_reach_gives_the_true_closest_configuration(paper_model, target_mm):
    """An out-of-reach target is unreachable with error |P - shoulder| - reach, the least possible."""
    p = np.array(target_mm) * MM
    r = solve_ik(paper_model, p, seed=0)
    least = float(np.linalg.norm(p - PAPER_ARM.shoulder_m)) - PAPER_ARM.reach_m
    assert r.status == "unreachable" and not r.success
    assert np.linalg.norm(tip_position(PAPER_ARM, r.q) - p) == pytest.approx(least, abs=1e-12)
    assert r.error_m == pytest.approx(least, abs=1e-12)
    if target_mm == [500, 0, 0]:
        assert r.error_m / MM == pytest.approx(420.39984, abs=1e-5)


def test_an_iteration_capped_failure_is_not_converged(paper_model):
    """A solve that only stops at its iteration cap is labelled not_converged, with the reason."""
    opts = IkOptions(solver="snopt", max_attempts=2, polish=False)
    prog = build_ik(paper_model, opts, max_solver_iterations=1)
    r = solve_ik(paper_model, np.array([0.03, 0.02, 0.05]), options=opts, program=prog, seed=0)
    assert not r.success and r.status == "not_converged" and "iteration cap" in r.reason
    assert r.attempts == 2 and r.checks["stopped_by"] == "attempts"


def test_nearest_mode_is_decided_by_a_count(paper_model):
    """Free-space nearest mode makes exactly nearest_attempts local solves and says the count stopped it."""
    opts = IkOptions(solve_type="nearest", nearest_attempts=7)
    r = solve_ik(paper_model, np.array([0.04, 0.0, 0.03]), options=opts, q_seed=SEED_Q, seed=4)
    assert r.success and r.attempts == 7 and r.checks["stopped_by"] == "attempts"
    assert r.checks["seed_distance_deg"] == pytest.approx(math.degrees(float(np.linalg.norm(r.q - SEED_Q))))


def test_a_solve_stopped_by_the_time_budget_says_so():
    """When the wall-time safety net ends a solve before its count, the result records stopped_by time_budget."""
    opts = ClutterOptions(
        formulation="penalty", solver="nelder-mead", time_budget_s=1e-6, penalty_attempts=3, solve_type="nearest"
    )
    r = build_clutter(PAPER_ARM, build_scene(FAR_BALL), opts).solve(np.array([0.04, 0.0, 0.03]), seed=0)
    assert r.attempts == 1 and r.checks["stopped_by"] == "time_budget"


def _clutter_figures():
    """Both formulations on a small scene: everything but timings, per target."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[30, 0, 35], radius_mm=6)])
    out = []
    for opts in (
        ClutterOptions(formulation="penalty", solver="nelder-mead", penalty_attempts=2, nm_max_evals=3000),
        ClutterOptions(solve_type="nearest", nearest_attempts=5),
    ):
        problem = build_clutter(PAPER_ARM, scene, opts)
        for i, t in enumerate(([40, 0, 20], [30, -20, 15], [20, 25, 40])):
            js = problem.solve(np.array(t) * MM, seed=i, q_seed=SEED_Q).to_json()
            js.pop("solve_time_s")
            assert js["stopped_by"] != "time_budget"
            out.append(js)
    return out


def test_clutter_answers_are_identical_across_runs_even_under_load():
    """The same clutter solves give identical results (timings aside) alone and beside CPU-burning work."""
    quiet = _clutter_figures()
    stop = threading.Event()
    burner = threading.Thread(target=lambda: [None for _ in iter(stop.is_set, True)], daemon=True)
    proc = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    burner.start()
    try:
        loaded = _clutter_figures()
    finally:
        stop.set()
        proc.kill()
        proc.wait()
        burner.join()
    assert loaded == quiet


def test_a_whole_path_stopped_at_its_iteration_cap_is_labelled_not_converged(paper_model):
    """A verified path whose optimisation stopped at the iteration cap has status not_converged and says why."""
    home = np.radians([-29.05, -51.11, 0, 23.76, 0, 57.83, 0, 48.22, 0])
    path = line_path(np.array([45, -25, 25]) * MM, np.array([45, 25, 45]) * MM, 5)
    s = verify_path(paper_model, solve_path(paper_model, path, q_home=home, seed=3))
    assert s.success and s.to_json()["status"] == "solved"
    s.extra["whole_path_solver_result"] = "not converged"
    js = s.to_json()
    assert js["success"] and js["status"] == "not_converged" and "iteration cap" in js["reason"]
