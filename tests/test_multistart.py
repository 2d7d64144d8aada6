"""Multi-start and global search find many distinct verified solutions, deterministically."""

import math

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM, tip_position
from drake_hyperik.ik._multistart import (
    MultiStartOptions,
    global_search,
    joint_distance,
    multistart,
)

P = np.array([0.018, 0.018, 0.02])


def test_ten_starts_give_ten_distinct_verified_solutions(paper_model):
    """As in Table 6, ten starts give ten distinct solutions of (18, 18, 20) mm, each verified."""
    r = multistart(paper_model, P, options=MultiStartOptions(starts=10, local_solver="snopt"), seed=6)
    assert len(r.starts) == 10 and len(r.solutions) == 10
    qs = np.array([s.q for s in r.solutions])
    for i in range(10):
        assert np.linalg.norm(tip_position(PAPER_ARM, qs[i]) - P) <= 1e-9
        others = np.delete(qs, i, axis=0)
        assert np.all(joint_distance(PAPER_ARM, others, qs[i]) > math.radians(5))


def test_basins_map_every_start_to_its_solution(paper_model):
    """Every verified start records the solution it reached, and that solution is where it ended."""
    r = multistart(paper_model, P, options=MultiStartOptions(starts=8, local_solver="nelder-mead"), seed=2)
    for rec in r.starts:
        if rec.solution >= 0:
            assert joint_distance(PAPER_ARM, rec.q_end, r.solutions[rec.solution].q) <= math.radians(5)


def test_duplicates_are_merged(paper_model):
    """A huge distinctness threshold merges every solution into one."""
    o = MultiStartOptions(starts=5, local_solver="snopt", distinct_rad=100.0)
    r = multistart(paper_model, P, options=o, seed=0)
    assert len(r.solutions) == 1
    assert all(rec.solution == 0 for rec in r.starts)


def test_critical_distance_filters_starts(paper_model):
    """No two starts of one run lie within the critical distance of each other."""
    o = MultiStartOptions(starts=10, local_solver="snopt", critical_distance_rad=4.0)
    r = multistart(paper_model, P, options=o, seed=1)
    s = np.array([rec.q_start for rec in r.starts])
    for i in range(len(s)):
        assert np.all(joint_distance(PAPER_ARM, np.delete(s, i, axis=0), s[i]) >= 4.0)


def test_multistart_is_deterministic(paper_model):
    """One seed, one answer."""
    o = MultiStartOptions(starts=6, local_solver="snopt")
    a = multistart(paper_model, P, options=o, seed=9)
    b = multistart(paper_model, P, options=o, seed=9)
    assert np.array_equal(np.array([s.q for s in a.solutions]), np.array([s.q for s in b.solutions]))


def test_global_search_reports_a_verified_global_minimum(paper_model):
    """Global search returns a best solution at the paper's precision, no worse than any it found."""
    r = global_search(
        paper_model,
        np.array([0.038, 0.035, 0.025]),
        options=MultiStartOptions(starts=6, local_solver="nelder-mead"),
        seed=7,
    )
    assert r.best is not None and r.best.success
    assert r.best.error_m <= 1e-12
    assert r.best.error_m <= min(s.error_m for s in r.solutions) + 1e-15


def test_multistart_records_the_objective_before_polishing(paper_model):
    """Each start records f = D^2 at the local solver's answer before polishing, and each solution's is in the JSON."""
    r = multistart(paper_model, P, options=MultiStartOptions(starts=4, local_solver="nelder-mead"), seed=3)
    for rec in r.starts:
        assert rec.f_converged_mm2 is not None and rec.f_converged_mm2 >= rec.f_end_mm2
    assert r.converged_f_mm2() == [(s.error_before_polish_m * 1000) ** 2 for s in r.solutions]
    assert r.to_json()["converged_f_mm2"] == r.converged_f_mm2()
    assert max(r.converged_f_mm2()) > 1e-20  # Nelder-Mead stops well above the polished ~1e-25


def test_a_kernel_round_matches_one_solve_ik_per_start(paper_model):
    """The kernel round (one batched LM call, one Drake FK pass) keeps the same solutions, in order, as solve_ik per start."""
    from drake_hyperik.ik._multistart import _default_score
    from drake_hyperik.ik._multistart_solves import Collector
    from drake_hyperik.ik._starts import random_configurations

    o = MultiStartOptions(starts=12, local_solver="lm")
    starts = random_configurations(PAPER_ARM, np.random.default_rng(5), 12)
    cols = []
    for kernel in (True, False):
        col = Collector(paper_model, P, o, 5, _default_score(paper_model, P), None, None)
        col.kernel = kernel
        f = col.score(starts)
        col.solve_round(starts[:6], f[:6])
        col.solve_round(starts[6:], f[6:])
        cols.append(col)
    batched, single = cols
    assert [r.solution for r in batched.records] == [r.solution for r in single.records]
    assert np.allclose(batched.found(), single.found(), atol=1e-12)
    assert all(s.checks["error_mm"] <= 1e-6 and s.checks["joint_limits_respected"] for s in batched.solutions)


def test_an_answer_the_caller_rejects_is_never_kept(paper_model):
    """With an accept hook refusing q[0] > 0, every kept solution of an lm multi-start has q[0] <= 0."""

    def accept_q(q):
        return bool(q[0] <= 0), {"hook": True}

    r = multistart(paper_model, P, options=MultiStartOptions(starts=8, local_solver="lm"), seed=4, accept=accept_q)
    assert len(r.starts) == 8
    assert all(s.q[0] <= 0 and s.checks["hook"] for s in r.solutions)
    assert all(rec.solution == -1 or r.solutions[rec.solution].q[0] <= 0 for rec in r.starts)


def test_the_compiled_start_filter_follows_the_critical_distance_rule():
    """pick_starts chooses, in score order, exactly the points no better point, solution, earlier start or chosen
    point lies within the critical distance of (the rule computed from full distance matrices)."""
    from drake_hyperik.ik._chain_batch import joint_distances
    from drake_hyperik.ik._multistart_solves import pick_starts

    rng = np.random.default_rng(11)
    wrap = np.array([True, False, True, True, False, True])
    for trial in range(40):
        X = rng.uniform(-1.0, 1.0, (40, 6)) * (1 + trial % 3)
        f = np.sort(rng.integers(0, 30, 40).astype(float))  # ties included
        found, started = rng.uniform(-2, 2, (trial % 3, 6)), rng.uniform(-2, 2, (trial % 2, 6))
        r, room = 1.2 + 0.3 * (trial % 5), 1 + trial % 12
        near = joint_distances(X, X, wrap) < r
        blocked = np.any(near & (f[None, :] < f[:, None]), axis=1)
        for other in (found, started):
            if len(other):
                blocked |= np.any(joint_distances(X, other, wrap) < r, axis=1)
        expected: list[int] = []
        for i in np.flatnonzero(~blocked):
            if len(expected) < room and not any(near[i, j] for j in expected):
                expected.append(int(i))
        assert pick_starts(X, f, found, started, wrap, r, room) == expected


def test_among_obstacles_a_colliding_answer_is_solved_again_clear_of_them(paper_model):
    """Among three spheres round (14, 14, 14) mm (Fig. 12), an obstacle-blind local answer that collides is solved
    again from its start by the clutter problem's own local solve, and every kept solution keeps the clearance."""
    from drake_hyperik.ik._clutter import build_clutter
    from drake_hyperik.ik._clutter_options import ClutterOptions
    from drake_hyperik.scenario._schema import ObstacleConfig
    from drake_hyperik.scene._obstacles import build_scene

    spheres = [
        ObstacleConfig(name=n, kind="sphere", position_mm=c, radius_mm=7.5)
        for n, c in (("above", (14, 14, 27)), ("beyond_x", (27, 14, 14)), ("beyond_y", (14, 27, 14)))
    ]
    problem = build_clutter(PAPER_ARM, build_scene(spheres), ClutterOptions(geometry="exact", clearance_m=1e-3))
    p = np.array([0.014, 0.014, 0.014])
    score, accept, local = problem.multistart_hooks(p)
    calls = []

    def counted(q_start, seed):
        calls.append(seed)
        return local(q_start, seed)

    r = multistart(
        paper_model, p, options=MultiStartOptions(starts=10), seed=1, score=score, accept=accept, local=counted
    )
    assert calls, "some obstacle-blind answer collided: the local solve among the obstacles ran"
    assert len(r.solutions) >= 8  # 9 measured; without the local hook 4, in nine times the time
    for s in r.solutions:
        ok, figures = accept(s.q)
        assert ok and figures["min_distance_mm"] >= 1.0 - 1e-6
