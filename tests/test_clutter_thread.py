"""Starts threaded through the free space (ik._clutter_thread): the laid skeleton, the fit, and what LM makes of them."""

import numpy as np
import pytest

from drake_hyperik.bench._clutter import paper_scene_files, user_scene_files
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._skeleton_fit import FIT_TOLERANCE_M
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scene._free_grid import free_segment
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._point_kernel import skeleton_walk

SCENES = {p.stem: p for p in paper_scene_files() + user_scene_files()}


def _problem(name):
    sc = load_scenario(SCENES[name])
    return sc, build_clutter(sc.load_arm(), build_scene(sc.obstacles), clutter_options(sc))


@pytest.mark.parametrize("name", ["fig16_duct", "fig17_frame", "fig13_mixed", "snake_cell"])
def test_laid_skeleton_keeps_the_link_lengths_and_its_segments_cross_free_cells(name):
    """Each laid point is its link's length from the next (the tip at the target), and the segment between them is free."""
    sc, problem = _problem(name)
    free = problem._screen.free
    cells = free.grids()
    S = len(free.lengths) - 1
    laid = 0
    for p in sc.targets_m():
        Q = problem._screen.random_starts(np.random.default_rng(0), 1)
        low = free.thread(p, Q, 0, 0)
        if low == S:
            continue
        laid += 1
        P = free.points
        assert np.allclose(P[S], p, atol=1e-15)
        for s in range(low, S):
            assert np.linalg.norm(P[s + 1] - P[s]) == pytest.approx(free.lengths[s + 1], rel=1e-9)
            # Every laid segment is free in the grid without erosion (beyond the first link's skip near the target).
            skip = free._skips[-1] + 3 * free.h if s == S - 1 else 0.0
            seg = (*P[s + 1], *P[s]) if s == S - 1 else (*P[s], *P[s + 1])
            assert free_segment(cells[-1], free.n, free.origin, free.h, *seg, skip)
        if low == free.s0 + 1:  # the link next to the shoulder joins it
            assert np.linalg.norm(P[low] - free.shoulder) == pytest.approx(free.lengths[low], rel=1e-9)
    assert laid > 0


@pytest.mark.parametrize("name", ["fig16_duct", "fig17_frame"])
def test_fitted_starts_reach_the_laid_points_within_the_limits(name):
    """Some of the threaded rows fit the laid points within the fit's tolerance, and every row stays within the limits."""
    sc, problem = _problem(name)
    screen = problem._screen
    free, c = screen.free, screen.counter
    lo, hi = screen.solver.limits
    Q = screen.random_starts(np.random.default_rng(1), 8)
    low = free.thread(sc.targets_m()[0], Q, 0, 8)
    fits = []
    for q in Q:
        assert np.all(q >= lo) and np.all(q <= hi)
        skeleton_walk(c.geom, c.skel, q, c.C, c.aw, c.ow)
        fits.append(np.sqrt(np.sum((c.C[low:] - free.points[low:]) ** 2)))
    assert min(fits) <= FIT_TOLERANCE_M * (1 + 1e-9)


@pytest.mark.parametrize("name", ["fig16_duct", "fig17_frame"])
def test_threaded_starts_find_clear_answers_where_random_ones_do_not(name):
    """Through a duct or a window, two threaded starts give LM an answer clear of the grown boxes for more seeds than two random ones."""
    sc, problem = _problem(name)
    screen, p = problem._screen, sc.targets_m()[0]
    threaded = random = 0
    for seed in range(10):
        Q = screen.random_starts(np.random.default_rng(seed), 2)
        R = Q.copy()
        screen.thread(p, Q, 0, 2)
        for rows, count in ((Q, "t"), (R, "r")):
            out = np.zeros((2, 3))
            for r in range(2):
                screen.run(p, rows, r, r + 1, out)
            clear = bool(np.any((out[:, 2] == 0) & (out[:, 0] <= screen.tol2)))
            threaded += clear and count == "t"
            random += clear and count == "r"
    assert threaded >= 8 and threaded > random


def test_a_target_in_free_sight_of_the_shoulder_leaves_the_starts_random():
    """Nothing is laid toward a target the shoulder sees through free cells: the rows are left as drawn."""
    sc, problem = _problem("fig16_duct")
    screen = problem._screen
    p = screen.free.shoulder + np.array([-0.03, -0.03, 0.02])  # away from the duct, in the open
    Q = screen.random_starts(np.random.default_rng(2), 3)
    R = Q.copy()
    assert screen.free.thread(p, Q, 0, 3) == len(screen.free.lengths) - 1
    assert np.array_equal(Q, R)


def test_threaded_solves_are_deterministic_and_verified():
    """The same target and seed give the same verified joints, from this problem and from a new one."""
    sc, problem = _problem("fig16_duct")
    _, again = _problem("fig16_duct")
    p = sc.targets_m()[0]
    for seed in (0, 7):
        a, b, c = problem.solve(p, seed=seed), problem.solve(p, seed=seed), again.solve(p, seed=seed)
        assert a.success and a.checks["clearance_holds"]
        assert np.array_equal(a.q, b.q) and np.array_equal(a.q, c.q)


@pytest.mark.parametrize("name", ["snake_cell", "arm7_cell", "fig16_duct"])
def test_laid_bends_stay_within_what_the_joints_allow(name):
    """Every bend of a laid skeleton is one the arm's joints reach: no sharper than the least cosine seen within the limits."""
    sc, problem = _problem(name)
    free = problem._screen.free
    S = len(free.lengths) - 1
    for p in sc.targets_m():
        low = free.thread(p, problem._screen.random_starts(np.random.default_rng(0), 1), 0, 0)
        P = free.points
        for s in range(low + 1, S):  # the bends between laid points
            a, b = P[s] - P[s - 1], P[s + 1] - P[s]
            assert a @ b / np.linalg.norm(a) / np.linalg.norm(b) >= free.cosmin[s] - 1e-9


def test_no_grid_without_boxes_and_the_solve_stays_verified():
    """Without obstacles no free-space grid is built (every target is in free sight) and a solve is still verified."""
    from drake_hyperik.scene._obstacles import Scene

    sc = load_scenario(SCENES["fig16_duct"])
    problem = build_clutter(sc.load_arm(), Scene(), clutter_options(sc))
    assert problem._screen.free is None
    r = problem.solve(sc.targets_m()[0], seed=3)
    assert r.success and r.checks["error_mm"] <= problem.options.tolerance_m * 1e3
