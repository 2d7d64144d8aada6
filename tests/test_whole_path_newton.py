"""The whole-path Newton solver: its block solve is exact, it keeps the joint limits, it converges on Fig. 20 and on an
arm with a flat direction, its trust-region shift and its margin curvature."""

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
    """A joint held by its limits (lo == hi, a model file's joint off the chain) keeps its value exactly (not a
    rounding past it, which the strict limit check rejects) at every waypoint of the Newton answer, which still
    reaches every waypoint."""
    arm, path, seq, q0 = _line_case()
    h = 3
    Q0 = seq.q.copy()
    Q0[:, h] = seq.q[0, h]
    lo, hi = np.full(arm.num_positions, -np.inf), np.full(arm.num_positions, np.inf)
    lo[h] = hi[h] = seq.q[0, h]
    Q, _ = newton_whole_path(dataclasses.replace(arm, q_lower=lo, q_upper=hi), path.waypoints_m, Q0, q0)
    assert np.all(Q[:, h] == seq.q[0, h])
    assert np.abs(arm.tip_position(Q) - path.waypoints_m).max() <= 1e-9


def test_newton_converges_on_an_arm_whose_tool_point_is_on_its_last_axis():
    """arm7_tool.urdf's tool point lies on joint 7's axis: without a home every waypoint may turn that joint alike at
    no cost (a singular reduced matrix); the solver still converges, on every waypoint, below the sequential cost."""
    from drake_hyperik.arm._model_file import ModelFileSpec
    from drake_hyperik.arm._plant import build_model
    from drake_hyperik.paths._tasks import line_path

    model = build_model(ModelFileSpec(path=str(resources.urdf_dir() / "arm7_tool.urdf"), tip_frame="tool0"))
    q0 = np.array([0.0, 0.5, 0.0, -1.0, 0.0, 0.8, 0.0])
    p0 = model.tip_position(q0)
    path = line_path(p0, p0 + np.array([0.0, 0.3, -0.1]), 20)
    seq = solve_path(model, path, q_home=q0, seed=0)
    assert seq.num_solved == path.num_waypoints
    Q, info = newton_whole_path(model, path.waypoints_m, seq.q, None)
    assert info["converged"] and info["iterations"] < 50
    assert max(model.position_error_m(Q[k], path.waypoints_m[k]) for k in range(len(Q))) < 1e-12
    assert path_cost(Q, None) < path_cost(seq.q, None)


def test_fit_shift_gives_the_shifted_solve_within_the_radius():
    """On a nearly singular system the fitted step is the exact solve of (M + shift I) y = r, with a shift above the
    least and the step within the radius, and it descends (r . y > 0) rather than following the near-null direction."""
    from drake_hyperik.paths._whole_path_newton import _fit_shift

    rng = np.random.default_rng(2)
    N, s = 3, 2
    M = np.diag([1.0, 1e-12, 2.0, 1.0, 3.0, 0.5])  # one direction of curvature 1e-12
    D = np.array([M[2 * k : 2 * k + 2, 2 * k : 2 * k + 2] for k in range(N)])
    B = np.zeros((N - 1, s, s))
    r = rng.normal(size=(N, s))
    Z = np.tile(np.eye(s), (N, 1, 1))
    dq, shift = _fit_shift(D, B, r, np.full(N, s, dtype=np.int64), Z, np.zeros((N, s)), 1e-12, 0.05)
    assert shift > 1e-12 and np.abs(dq).max() <= 0.05
    assert np.allclose(dq.ravel(), np.linalg.solve(M + shift * np.eye(2 * N), r.ravel()), rtol=1e-10, atol=1e-14)
    assert float(r.ravel() @ dq.ravel()) > 0


def test_margin_curvature_within_the_null_space_is_the_whole_hessian_there():
    """With a quadratic margin (exact differences), Z^T W Z gains Z^T nu H Z and the multipliers' product nu H dq is whole,
    from n - rows + 1 gradients instead of n."""
    from drake_hyperik.paths._whole_path_newton import _margin_curvature
    from drake_hyperik.paths._whole_path_problem import null_space_split

    rng = np.random.default_rng(4)
    n, N = 9, 2
    G = rng.normal(size=(n, n))
    H = G + G.T
    calls = []

    def margin(q, gradient=False):
        calls.append(gradient)
        m = 0.1 - 0.5 * q @ H @ q
        return (m, -H @ q) if gradient else m

    arm, path, seq, _ = _line_case()

    class Pb:
        pass

    pb = Pb()
    pb.margin = margin
    Q = seq.q[:N]
    A = np.zeros((N, 4, n))
    A[:, :3] = rng.normal(size=(N, 3, n))
    A[0, 3] = margin(Q[0], True)[1]
    calls.clear()
    rows = np.array([4, 3], dtype=np.int64)
    ce = rng.normal(size=(N, 4)) * 1e-3
    Z, sizes, dqp, _ = null_space_split(A, ce, rows)
    Wd = np.tile(np.eye(n), (N, 1, 1))
    curved = _margin_curvature(pb, Q, Wd, A, Z, sizes, dqp, {0}, {0: -0.7})
    assert len(calls) == n - 4 + 1  # the null space's 5 directions and dq_p's
    Zk = Z[0, :, : sizes[0]]
    assert np.allclose(Zk.T @ Wd[0] @ Zk, Zk.T @ (np.eye(n) - 0.7 * -H) @ Zk, atol=1e-6)
    dq = dqp[0] + Zk @ rng.normal(size=sizes[0])
    V, D = curved[0]
    assert np.allclose((Wd[0] - np.eye(n)) @ dq + D @ (V.T @ dq), -0.7 * -H @ dq, atol=1e-6)
