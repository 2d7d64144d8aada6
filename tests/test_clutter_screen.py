"""The LM stage's compiled loop (ik._clutter_screen): one call per solve, the same rows as one call per step."""

import numpy as np
import pytest

from drake_hyperik.bench._clutter import paper_scene_files
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._clutter_lm import LM_RANDOM_FIRST, LM_THREADED
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scene._obstacles import build_scene

SCENES = {p.stem: p for p in paper_scene_files()}


def _screen(name):
    sc = load_scenario(SCENES[name])
    return sc, build_clutter(sc.load_arm(), build_scene(sc.obstacles), clutter_options(sc))._screen


def _stepwise(screen, p, Qc, last, out):
    """The stage as separate calls: random rows, then the threaded ones laid, then LM on, stopping at g = 0."""
    k = 0
    while k < last:
        if k == LM_RANDOM_FIRST:
            screen.thread(p, Qc, k, k + LM_THREADED)
        k = screen.run(p, Qc, k, LM_RANDOM_FIRST if k < LM_RANDOM_FIRST else last, out)
        if out[k - 1, 0] <= screen.tol2 and out[k - 1, 2] == 0:
            return k
    return k


@pytest.mark.parametrize("name", ["fig16_duct", "fig17_frame", "fig13_mixed"])
def test_one_call_gives_the_rows_and_scores_of_one_call_per_step(name):
    """lm_stage stops at the same row as the stepwise calls, with the same joints and the same (error, m, g) per row."""
    sc, screen = _screen(name)
    for p in sc.targets_m():
        for seed in range(4):
            Qa = screen.random_starts(screen.solver.generator(seed), 16)
            Qb = Qa.copy()
            oa, ob = np.zeros((16, 3)), np.zeros((16, 3))
            ka = screen.stage(p, Qa, 0, 16, LM_RANDOM_FIRST, oa)
            kb = _stepwise(screen, p, Qb, 16, ob)
            assert ka == kb
            assert np.array_equal(Qa[:ka], Qb[:kb]) and np.array_equal(oa[:ka], ob[:kb])


def test_a_clear_answer_before_the_threaded_rows_returns_there_untouched():
    """When a random row is clear the stage returns just past it and the threaded rows stay as drawn."""
    sc, screen = _screen("fig12_three_spheres")
    p = sc.targets_m()[0]
    for seed in range(20):
        Q = screen.random_starts(screen.solver.generator(seed), 16)
        drawn = Q.copy()
        out = np.zeros((16, 3))
        k = screen.stage(p, Q, 0, 16, LM_RANDOM_FIRST, out)
        if k <= LM_RANDOM_FIRST:
            assert out[k - 1, 0] <= screen.tol2 and out[k - 1, 2] == 0
            assert np.array_equal(Q[LM_RANDOM_FIRST:], drawn[LM_RANDOM_FIRST:])
            return
    pytest.fail("no seed found a clear random row before the threaded ones")


def test_no_threading_asked_is_the_plain_screen():
    """A negative thread_at runs the rows as LmScreen.run does: same stop, same rows."""
    sc, screen = _screen("fig17_frame")
    p = sc.targets_m()[0]
    Qa = screen.random_starts(screen.solver.generator(3), 32)
    Qb = Qa.copy()
    oa, ob = np.zeros((32, 3)), np.zeros((32, 3))
    ka, kb = screen.stage(p, Qa, 0, 32, -1, oa), screen.run(p, Qb, 0, 32, ob)
    assert ka == kb and np.array_equal(Qa, Qb) and np.array_equal(oa, ob)
