"""The whole-path Newton solver: its block solve is exact, and it converges on the paper's Fig. 20 path."""

import numpy as np

from drake_hyperik import resources
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._tasks import path_from_config
from drake_hyperik.paths._whole_path import solve_whole_path
from drake_hyperik.paths._whole_path_newton import block_tridiagonal_solve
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
