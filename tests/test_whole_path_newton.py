"""The whole-path Newton solver: its block solve is exact, it keeps the joint limits, and it converges on Fig. 20."""

import dataclasses

import numpy as np

from drake_hyperik import resources
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._tasks import path_from_config
from drake_hyperik.paths._whole_path import solve_whole_path
from drake_hyperik.paths._whole_path_newton import block_tridiagonal_solve, newton_whole_path, path_cost
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._options import path_options
from drake_hyperik.scenario._paths import build_path_scene


def test_block_tridiagonal_solve_equals_the_dense_solve():
    """Block Cholesky on a random SPD block-tridiagonal system gives numpy's dense solution."""
    rng = np.random.default_rng(0)
    sizes = [3, 4, 3, 5, 4]
    at = np.concatenate([[0], np.cumsum(sizes)])
    G = rng.normal(size=(at[-1], at[-1]))
    M = np.zeros_like(G)
    for k in range(len(sizes)):  # keep only the tridiagonal blocks of an SPD matrix, then make it dominant
        for j in (k - 1, k, k + 1):
            if 0 <= j < len(sizes):
                M[at[k] : at[k + 1], at[j] : at[j + 1]] = (G @ G.T)[at[k] : at[k + 1], at[j] : at[j + 1]]
    M += np.eye(len(M)) * 10 * np.abs(M).sum(axis=1).max()
    r = rng.normal(size=at[-1])
    D = [M[at[k] : at[k + 1], at[k] : at[k + 1]] for k in range(len(sizes))]
    B = [M[at[k] : at[k + 1], at[k + 1] : at[k + 2]] for k in range(len(sizes) - 1)]
    y = block_tridiagonal_solve(D, B, [r[at[k] : at[k + 1]] for k in range(len(sizes))])
    assert np.allclose(np.concatenate(y), np.linalg.solve(M, r), atol=1e-12)


def test_fig20_chamber_whole_path_converges_and_is_kept():
    """On the Fig. 20 chamber path the Newton solver converges before its cap and its verified answer replaces the sequential one."""
    sc = load_scenario(resources.scenario_dir() / "fig20_chamber.yaml")
    ps = build_path_scene(sc)
    cfg = sc.paths[0]
    path = path_from_config(cfg, num_positions=ps.model.arm.num_positions)
    opts = path_options(ps.scenario, cfg)
    home = np.radians(cfg.home_deg) if cfg.home_deg else None
    seq = solve_path(ps.model, path, q_home=home, options=opts, check=ps.check, seed=0)
    w = solve_whole_path(ps.model, seq, options=opts, check=ps.check)
    assert w.extra["whole_path_solver_result"] == "converged"
    assert w.extra["whole_path_iterations"] < 100
    assert "whole_path_kept_sequential" not in w.extra and w.extra["sum_squared_steps_saved_pct"] > 0


def _line_case():
    from drake_hyperik.arm._kinematics import PAPER_ARM
    from drake_hyperik.arm._plant import build_model
    from drake_hyperik.paths._tasks import line_path

    model = build_model(PAPER_ARM)
    q0 = np.full(model.arm.num_positions, 0.4)
    p0 = model.tip_position(q0)
    path = line_path(p0, p0 + np.array([0.0, 0.012, -0.004]), 12)
    seq = solve_path(model, path, q_home=q0, seed=0)
    assert seq.num_solved == path.num_waypoints
    return model.arm, path, seq, q0


def test_newton_keeps_a_joint_within_limits_it_would_otherwise_leave():
    """With a joint's limits set to the sequential answer's range, which the unlimited whole-path answer leaves,
    the Newton answer stays within them, reaches every waypoint and costs no more than the sequential answer."""
    arm, path, seq, q0 = _line_case()
    free, _ = newton_whole_path(arm, path.waypoints_m, seq.q, q0)
    lo_seq, hi_seq = seq.q.min(axis=0), seq.q.max(axis=0)
    past = np.maximum(lo_seq - free.min(axis=0), free.max(axis=0) - hi_seq)
    j = int(np.argmax(past))
    assert past[j] > 1e-3  # the case is one where the limits matter
    lo, hi = np.full(arm.num_positions, -np.inf), np.full(arm.num_positions, np.inf)
    lo[j], hi[j] = lo_seq[j], hi_seq[j]
    Q, info = newton_whole_path(dataclasses.replace(arm, q_lower=lo, q_upper=hi), path.waypoints_m, seq.q, q0)
    assert np.all(Q[:, j] >= lo[j] - 1e-12) and np.all(Q[:, j] <= hi[j] + 1e-12)
    assert np.abs(arm.tip_position(Q) - path.waypoints_m).max() <= 1e-9
    assert path_cost(Q, q0) <= path_cost(seq.q, q0) + 1e-12 and info["converged"]


def test_newton_leaves_a_held_joint_where_it_is():
    """A joint held by its limits (lo == hi, a model file's joint off the chain) keeps its value at every
    waypoint of the Newton answer, which still reaches every waypoint."""
    arm, path, seq, q0 = _line_case()
    h = 3
    Q0 = seq.q.copy()
    Q0[:, h] = seq.q[0, h]
    lo, hi = np.full(arm.num_positions, -np.inf), np.full(arm.num_positions, np.inf)
    lo[h] = hi[h] = seq.q[0, h]
    Q, _ = newton_whole_path(dataclasses.replace(arm, q_lower=lo, q_upper=hi), path.waypoints_m, Q0, q0)
    assert np.abs(Q[:, h] - seq.q[0, h]).max() <= 1e-12
    assert np.abs(arm.tip_position(Q) - path.waypoints_m).max() <= 1e-9
