"""The whole-path program (paths.whole_path): KKT conditions met, agrees with IPOPT, never worse than sequential."""

from pathlib import Path

import numpy as np
from path_cases import HOME, LINE, MM

from drake_hyperik.arm._kinematics import PAPER_ARM, ee_jacobian
from drake_hyperik.paths._options import PathOptions
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._tasks import line_path
from drake_hyperik.paths._verify import verify_path
from drake_hyperik.paths._whole_path import newton_whole_path, solve_whole_path


def test_whole_path_never_reports_more_squared_motion_than_sequential(paper_model, line_solutions):
    """The whole-path answer is verified at every waypoint and its sum of squared steps is at most the sequential one."""
    rr, _ = line_solutions
    whole = verify_path(paper_model, solve_whole_path(paper_model, rr))
    assert whole.success
    assert whole.motion()["sum_sq_deg2"] <= rr.motion()["sum_sq_deg2"] + 1e-9
    assert "sum_squared_steps_saved_pct" in whole.extra and "motion_saved_deg" in whole.extra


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
    from drake_hyperik.scenario._load import load_scenario
    from drake_hyperik.scenario._paths import build_path_scene, solve_path_config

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
