"""Redundancy resolution along paths (Eqs. 7-9): less joint motion, verified waypoints, honest failures."""

import base64
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from drake_hyperik.app.paths import run_paths
from drake_hyperik.arm.kinematics import PAPER_ARM, ee_jacobian, ee_position
from drake_hyperik.arm.plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.paths.baseline import solve_path_baseline
from drake_hyperik.paths.check import ObstacleCheck
from drake_hyperik.paths.options import PathOptions
from drake_hyperik.paths.redundancy import build_redundancy, solve_path
from drake_hyperik.paths.solution import PathSolution, joint_motion
from drake_hyperik.paths.tasks import line_path, semicircle_path
from drake_hyperik.paths.verify import verify_path
from drake_hyperik.paths.whole_path import newton_whole_path, solve_whole_path
from drake_hyperik.report.paths import motion_html, write_joints_csv
from drake_hyperik.scenario.load import load_scenario_text
from drake_hyperik.scenario.schema import ObstacleConfig
from drake_hyperik.scene.obstacles import build_scene
from drake_hyperik.scene.verify import filter_self_collisions

MM = 1e-3
# Tip at (45, -25, 25) mm, the start of LINE (the fig09_line scenario's home).
HOME = np.radians([-29.05, -51.11, 0, 23.76, 0, 57.83, 0, 48.22, 0])
LINE = line_path(np.array([45, -25, 25]) * MM, np.array([45, 25, 45]) * MM, 12)


@pytest.fixture(scope="module")
def line_solutions(paper_model):
    rr = verify_path(paper_model, solve_path(paper_model, LINE, q_home=HOME, seed=3))
    base = verify_path(paper_model, solve_path_baseline(paper_model, LINE, q_home=HOME, seed=3))
    return rr, base


@pytest.fixture(scope="module")
def sphere_scene():
    """A sphere between the base and a semicircle behind it (as fig19, smaller and closer)."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[34, 0, 32], radius_mm=7)])
    model = build_model(PAPER_ARM, scene.exact_geometry())
    filter_self_collisions(model)
    return model, ObstacleCheck(PAPER_ARM, scene)


def test_redundancy_resolution_moves_the_joints_less_than_the_baseline(line_solutions):
    """Along the same line, Eqs. 7-8 turn the joints at most half as much as plain IK from fresh starts."""
    rr, base = line_solutions
    assert rr.complete and base.complete
    assert rr.motion()["total_deg"] <= 0.5 * base.motion()["total_deg"]
    assert rr.motion()["largest_step_deg"] < base.motion()["largest_step_deg"]


def test_every_waypoint_is_verified_by_forward_kinematics(line_solutions, paper_model):
    """Each waypoint's recorded error is Drake's FK error, within tolerance, and the D-H model agrees."""
    for s in line_solutions:
        assert s.success
        for k, q in enumerate(s.q):
            p = LINE.waypoints_m[k]
            assert s.errors_m[k] == pytest.approx(paper_model.position_error_m(q, p), abs=1e-15)
            assert np.linalg.norm(ee_position(PAPER_ARM, q) - p) <= 1e-9
        assert s.errors_m.max() <= 1e-9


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


def test_run_paths_writes_results_of_a_partly_solved_path(tmp_path):
    """run_paths returns JSON-ready results and writes CSV, PNG and HTML even when a waypoint fails."""
    sc = load_scenario_text(
        "paths:\n"
        "  - {name: out, kind: line, points_mm: [[40, 0, 40], [40, 0, 130]], waypoints: 10,"
        " home_deg: [0, 20, 0, 20, 0, 20, 0, 20, 0], whole_path: false}\n"
        "seed: 4\n",
        file="partial.yaml",
    )
    res = run_paths(sc, tmp_path, log=lambda msg: None)
    entry = json.loads(json.dumps(res))["paths"][0]
    rr = entry["methods"]["redundancy"]
    assert rr["failed_waypoint"] == 5 and rr["solved_waypoints"] == 5
    assert entry["seed"] == 4 and len(entry["waypoints_mm"]) == 10
    rows = (tmp_path / entry["files"]["redundancy_csv"]).read_text().strip().splitlines()
    assert len(rows) == 1 + 5
    assert rows[0].startswith("waypoint,x_mm,y_mm,z_mm,q1_deg")
    for key in ("joints_png", "configurations_png", "motion_html"):
        assert (tmp_path / entry["files"][key]).stat().st_size > 0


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


def test_segment_check_finds_a_collision_between_collision_free_waypoints(sphere_scene):
    """Two waypoints clear of a sphere whose joint-space segment sweeps through it: only the segment check sees it."""
    model, check = sphere_scene
    qa = np.radians([-60, 19.44, 0, 0, 0, 0, 0, 0, 0])
    qb = np.radians([60, 19.44, 0, 0, 0, 0, 0, 0, 0])
    pa, pb = ee_position(PAPER_ARM, qa), ee_position(PAPER_ARM, qb)
    sol = PathSolution(method="redundancy", path=line_path(pa, pb, 2), q=np.array([qa, qb]), q_home=None,
                       solver="snopt", formulation="constraint")
    verify_path(model, sol, check=check, resolution_rad=math.radians(1))
    assert sol.clearance_m.min() > 0
    assert sol.between["min_clearance_m"] < 0
    assert sol.between["worst_clearance_segment"] == 0
    assert not sol.success
    # The tip swings on a circle about the z axis: at the middle it is r (1 - cos 60 deg) off the chord.
    r = np.linalg.norm(pa[:2])
    assert sol.between["max_deviation_m"] == pytest.approx(r * (1 - math.cos(math.radians(60))), rel=1e-9)


def test_whole_path_never_reports_more_squared_motion_than_sequential(paper_model, line_solutions):
    """The whole-path answer is verified at every waypoint and its sum of squared steps is at most the sequential one."""
    rr, _ = line_solutions
    whole = verify_path(paper_model, solve_whole_path(paper_model, rr))
    assert whole.success
    assert whole.motion()["sum_sq_deg2"] <= rr.motion()["sum_sq_deg2"] + 1e-9
    assert "sum_squared_steps_saved_pct" in whole.extra and "motion_saved_deg" in whole.extra


def test_ipopt_resolves_the_same_path(paper_model):
    """IPOPT, the option beside SNOPT, also reaches every waypoint within tolerance."""
    path = line_path(np.array([45, -25, 25]) * MM, np.array([45, -15, 30]) * MM, 4)
    s = verify_path(paper_model, solve_path(paper_model, path, q_home=HOME, options=PathOptions(solver="ipopt")))
    assert s.success and s.solver == "ipopt"


def test_joint_motion_counts_the_shorter_way_round():
    """A joint going from 0 to 350 deg counts as a 10 deg rotation."""
    m = joint_motion(np.radians([[350.0, 0.0]]), np.zeros(2))
    assert m["total_deg"] == pytest.approx(10.0)
    assert m["largest_step_deg"] == pytest.approx(10.0)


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


def _meshcat_messages(html: str) -> list[bytes]:
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [base64.b64decode(b) for b in blobs]


def test_motion_html_holds_a_recorded_animation_and_the_path(tmp_path, line_solutions):
    """The motion page carries a Meshcat animation of each method's links and the path line."""
    rr, base = line_solutions
    out = motion_html(PAPER_ARM, {"redundancy": rr, "baseline": base}, tmp_path / "m.html")
    msgs = _meshcat_messages(out.read_text())
    anim = [m for m in msgs if b"set_animation" in m]
    assert len(anim) == 1
    assert b"/drake/motion/redundancy/link5" in anim[0] and b"/drake/motion/baseline/link2" in anim[0]
    assert any(b"/drake/path/line" in m for m in msgs)


def test_joints_csv_has_one_row_per_solved_waypoint(tmp_path, line_solutions):
    """The CSV lists every solved waypoint with its joints in degrees."""
    rr, _ = line_solutions
    rows = write_joints_csv(rr, tmp_path / "j.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + rr.num_solved
    first = rows[1].split(",")
    np.testing.assert_allclose([float(v) for v in first[4:13]], np.degrees(rr.q[0]), atol=1e-6)


def test_newton_whole_path_meets_the_kkt_conditions(line_solutions):
    """At the Newton answer every waypoint is reached and the cost gradient has no component along any waypoint's null space."""
    rr, _ = line_solutions
    Q, info = newton_whole_path(PAPER_ARM, LINE.waypoints_m, rr.q, HOME)
    assert info["converged"] and info["iterations"] < 20
    p, J = ee_jacobian(PAPER_ARM, Q)
    assert np.abs(p - LINE.waypoints_m).max() < 1e-12
    seq = np.vstack([HOME[None], Q])
    g = 2 * (Q - seq[:-1])  # d/dq_k of ||q_k - q_{k-1}||^2 ...
    g[:-1] -= 2 * (Q[1:] - Q[:-1])  # ... and of ||q_{k+1} - q_k||^2
    for k in range(len(Q)):
        Z = np.linalg.svd(J[k])[2][3:].T
        assert np.abs(Z.T @ g[k]).max() < 1e-9


def test_newton_and_ipopt_reach_the_same_whole_path_optimum(paper_model):
    """On a short path the structured Newton solver and IPOPT on the Drake program agree to 1e-5 rad."""
    path = line_path(np.array([45, -25, 25]) * MM, np.array([45, -5, 33]) * MM, 5)
    rr = solve_path(paper_model, path, q_home=HOME)
    newton = solve_whole_path(paper_model, rr)
    ipopt = solve_whole_path(paper_model, rr, options=PathOptions(whole_path_solver="ipopt"))
    assert "whole_path_kept_sequential" not in newton.extra
    assert "whole_path_kept_sequential" not in ipopt.extra
    np.testing.assert_allclose(newton.q, ipopt.q, atol=1e-5)


def test_whole_path_in_the_chamber_keeps_the_clearance_and_moves_less():
    """In the Fig. 20 chamber the whole-path answer keeps 0.5 mm clearance at every waypoint, collides nowhere between them, and beats the sequential motion."""
    from drake_hyperik.scenario.load import load_scenario
    from drake_hyperik.scenario.paths import build_path_scene, solve_path_config

    sc = load_scenario(Path(__file__).resolve().parent.parent / "scenarios" / "fig20_chamber.yaml")
    sc.paths[0].waypoints = 20
    ps = build_path_scene(sc)
    _, sols = solve_path_config(ps, sc.paths[0], seed=sc.seed, methods=["redundancy", "whole_path"])
    rr, whole = sols["redundancy"], sols["whole_path"]
    assert rr.success and whole.success
    assert "whole_path_kept_sequential" not in whole.extra
    assert whole.clearance_m.min() >= 0.5 * MM - 1e-6
    assert whole.between["min_clearance_m"] > 0
    assert whole.motion()["sum_sq_deg2"] < rr.motion()["sum_sq_deg2"]


def test_without_a_home_the_first_waypoint_is_solved_freely(paper_model):
    """With no home configuration the first waypoint is plain IK from the seed, and the motion counts from it."""
    s = verify_path(paper_model, solve_path(paper_model, LINE, seed=2))
    assert s.success and s.q_home is None
    assert s.motion()["total_deg"] == pytest.approx(joint_motion(s.q)["total_deg"])
    again = solve_path(paper_model, LINE, seed=2)
    np.testing.assert_array_equal(s.q, again.q)


def test_a_move_through_an_obstacle_does_not_verify(sphere_scene):
    """The constraint formulation's move check rejects a joint-space move that sweeps through the sphere, and passes one that does not."""
    from drake_hyperik.paths.check import move_is_clear

    _, check = sphere_scene
    qa = np.radians([-60, 19.44, 0, 0, 0, 0, 0, 0, 0])
    qb = np.radians([60, 19.44, 0, 0, 0, 0, 0, 0, 0])
    ok, why = move_is_clear(check, qa, qb, math.radians(1))
    assert not ok and "collides" in why
    assert move_is_clear(check, qa, np.radians([-50, 19.44, 0, 0, 0, 0, 0, 0, 0]), math.radians(1))[0]


def test_motion_pages_do_not_inherit_obstacles(tmp_path, line_solutions, sphere_scene):
    """A motion page written after one with obstacles shows none of them (everything lives under /drake and is cleared)."""
    rr, _ = line_solutions
    _, check = sphere_scene
    first = motion_html(PAPER_ARM, {"redundancy": rr}, tmp_path / "a.html", obstacles=check.scene.drawing_geometry())
    assert any(b"obstacles/ball" in m for m in _meshcat_messages(first.read_text()))
    second = motion_html(PAPER_ARM, {"redundancy": rr}, tmp_path / "b.html")
    assert not any(b"obstacles" in m for m in _meshcat_messages(second.read_text()))
