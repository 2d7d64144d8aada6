"""Redundancy resolution per waypoint (paths.redundancy, baseline, check, options; Eqs. 7-9): less motion, honest failures."""

import math

import numpy as np
import pytest
from path_cases import HOME, LINE, MM

from drake_hyperik.arm._kinematics import PAPER_ARM, ee_jacobian
from drake_hyperik.errors import InputError
from drake_hyperik.paths._baseline import solve_path_baseline
from drake_hyperik.paths._options import PathOptions
from drake_hyperik.paths._redundancy import build_redundancy, solve_path
from drake_hyperik.paths._solution import joint_motion
from drake_hyperik.paths._tasks import line_path, semicircle_path
from drake_hyperik.paths._verify import verify_path


def test_redundancy_resolution_moves_the_joints_less_than_the_baseline(line_solutions):
    """Along the same line, Eqs. 7-8 turn the joints at most half as much as plain IK from fresh starts."""
    rr, base = line_solutions
    assert rr.complete and base.complete
    assert rr.motion()["total_deg"] <= 0.5 * base.motion()["total_deg"]
    assert rr.motion()["largest_step_deg"] < base.motion()["largest_step_deg"]


def test_each_step_satisfies_the_first_order_conditions_of_eq7(line_solutions):
    """The step from the previous waypoint has no component in the Jacobian's null space (a stationary point of Eq. 7 under Eq. 8)."""
    rr, _ = line_solutions
    prev = np.vstack([HOME[None], rr.q[:-1]])
    for q, q_prev in zip(rr.q, prev):
        _, J = ee_jacobian(PAPER_ARM, q)
        step = q - q_prev
        null_part = step - np.linalg.pinv(J) @ (J @ step)
        assert np.linalg.norm(null_part) <= 1e-4 * max(np.linalg.norm(step), 1e-3)


def test_baseline_is_reproducible_from_its_seed(paper_model):
    """The baseline's fresh starts come from the seed: the same seed gives the same joints, another seed others."""
    path = line_path(np.array([45, -25, 25]) * MM, np.array([45, 25, 45]) * MM, 3)
    a = solve_path_baseline(paper_model, path, seed=5)
    b = solve_path_baseline(paper_model, path, seed=5)
    c = solve_path_baseline(paper_model, path, seed=6)
    np.testing.assert_array_equal(a.q, b.q)
    assert not np.allclose(a.q, c.q)
    assert a.seed == 5


def test_unsolvable_waypoint_is_reported_and_the_solved_part_kept(paper_model):
    """A line leaving the workspace stops at its first unreachable waypoint, says why, and keeps the waypoints before it."""
    path = line_path(np.array([40, 0, 40]) * MM, np.array([40, 0, 130]) * MM, 10)  # z = 90 mm is 80.6 mm out
    s = verify_path(paper_model, solve_path(paper_model, path, q_home=np.radians([0, 20, 0, 20, 0, 20, 0, 20, 0])))
    assert s.failed_waypoint == 5
    assert s.num_solved == 5 and not s.complete and not s.success
    assert "waypoint 5" in s.reason and "beyond the arm's reach" in s.reason
    assert s.errors_m.max() <= 1e-9
    j = s.to_json()
    assert j["status"] == "partial" and j["failed_waypoint"] == 5 and len(j["q_deg"]) == 5


def test_constraint_formulation_keeps_the_clearance_at_every_waypoint(sphere_scene):
    """With a sphere in the way, every waypoint keeps the 0.5 mm clearance by exact distance and reaches its point."""
    model, check = sphere_scene
    path = semicircle_path(np.array([45, 0, 30]) * MM, 12 * MM, 10, normal=(1, 0, 0), start_direction=(0, 1, 0))
    home = np.radians([14.93, -48.97, 0, 26.47, 0, 62.09, 0, 51.69, 0])
    s = verify_path(model, solve_path(model, path, q_home=home, check=check), check=check)
    assert s.complete
    assert s.errors_m.max() <= 1e-9
    assert s.clearance_m.min() >= 0.5 * MM - 1e-6
    assert s.between["min_clearance_m"] > 0


def test_penalty_cost_is_1000_per_colliding_point(sphere_scene):
    """The Eq. (9) program adds 1000 for each link point in a bounding box and nothing elsewhere."""
    model, check = sphere_scene
    prog = build_redundancy(model, PathOptions(formulation="penalty"), check)
    assert prog.distance_binding is None
    ev = prog.penalty_binding.evaluator()
    inside = np.radians([0, 19.44, 0, 0, 0, 0, 0, 0, 0])  # links 2-5 through the sphere centre
    outside = np.radians([180, 0, 0, 0, 0, 0, 0, 0, 0])
    count = int(check.colliding_points(inside))
    assert count > 0
    assert ev.Eval(inside)[0] == pytest.approx(1000.0 * count)
    assert ev.Eval(outside)[0] == 0.0
    assert build_redundancy(model, PathOptions(), check).distance_binding is not None


def test_ipopt_resolves_the_same_path(paper_model):
    """IPOPT, the option beside SNOPT, also reaches every waypoint within tolerance."""
    path = line_path(np.array([45, -25, 25]) * MM, np.array([45, -15, 30]) * MM, 4)
    s = verify_path(paper_model, solve_path(paper_model, path, q_home=HOME, options=PathOptions(solver="ipopt")))
    assert s.success and s.solver == "ipopt"


def test_bad_path_options_raise_input_errors():
    """Unknown solvers or formulations and non-positive settings name the field."""
    with pytest.raises(InputError, match="'solver'"):
        PathOptions(solver="nelder-mead")
    with pytest.raises(InputError, match="'formulation'"):
        PathOptions(formulation="barrier")
    with pytest.raises(InputError, match="'baseline_solver'"):
        PathOptions(baseline_solver="simplex")
    with pytest.raises(InputError, match="'min_clearance_m'"):
        PathOptions(min_clearance_m=0.0)


def test_without_a_home_the_first_waypoint_is_solved_freely(paper_model):
    """With no home configuration the first waypoint is plain IK from the seed, and the motion counts from it."""
    s = verify_path(paper_model, solve_path(paper_model, LINE, seed=2))
    assert s.success and s.q_home is None
    assert s.motion()["total_deg"] == pytest.approx(joint_motion(s.q)["total_deg"])
    again = solve_path(paper_model, LINE, seed=2)
    np.testing.assert_array_equal(s.q, again.q)


def test_a_move_through_an_obstacle_does_not_verify(sphere_scene):
    """The constraint formulation's move check rejects a joint-space move that sweeps through the sphere, and passes one that does not."""
    from drake_hyperik.paths._check import move_is_clear

    _, check = sphere_scene
    qa = np.radians([-60, 19.44, 0, 0, 0, 0, 0, 0, 0])
    qb = np.radians([60, 19.44, 0, 0, 0, 0, 0, 0, 0])
    ok, why = move_is_clear(check, qa, qb, math.radians(1))
    assert not ok and "collides" in why
    assert move_is_clear(check, qa, np.radians([-50, 19.44, 0, 0, 0, 0, 0, 0, 0]), math.radians(1))[0]
