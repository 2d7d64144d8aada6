"""The null-space push out of the grown boxes (ik.clutter_push): the target held, the penetration lowered."""

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM, tip_position
from drake_hyperik.bench._clutter import paper_scene_files
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.ik._clutter_push import null_project
from drake_hyperik.ik._starts import random_configurations
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._point_kernel import skeleton_walk

SCENES = {p.stem: p for p in paper_scene_files()}


def _duct():
    sc = load_scenario(SCENES["fig16_duct"])
    problem = build_clutter(sc.arm_spec(), build_scene(sc.obstacles), clutter_options(sc))
    return problem, sc.targets_m()[0]


def test_null_projection_leaves_the_tool_point_still():
    """After the projection a joint step moves the tool point by second order only (J_E dq ~ 0)."""
    problem, _ = _duct()
    c = problem._screen.counter
    rng = np.random.default_rng(2)
    q = c.chain_q(random_configurations(PAPER_ARM, rng, 1)[0])
    skeleton_walk(c.geom, c.skel, q, c.C, c.aw, c.ow)
    dq = rng.normal(size=q.shape)
    null_project(c.geom, c.C, c.aw, c.ow, dq, 1e-12)
    h = 1e-6
    tip = tip_position(PAPER_ARM, [problem._screen.to_plant(q + s * h * dq) for s in (-1.0, 1.0)])
    assert np.linalg.norm(tip[1] - tip[0]) / (2 * h) < 1e-6 * np.linalg.norm(dq)


def test_push_keeps_the_target_and_never_adds_grown_box_points():
    """Every pushed answer still reaches the target by D-H FK, with no more grown-box points than before; some clear."""
    problem, p = _duct()
    screen = problem._screen
    Qc = screen.random_starts(np.random.default_rng(7), 48)
    out = np.zeros((48, 3))
    k = 0
    while k < 48:
        k = screen.run(p, Qc, k, 48, out)
    rows = np.flatnonzero((out[:, 0] <= screen.tol2) & (out[:, 2] > 0))
    assert len(rows) >= 10
    cleared = 0
    for j in rows[:10]:
        q = Qc[j].copy()
        left = screen.push(p, q)
        q_plant = screen.to_plant(q)
        assert np.linalg.norm(tip_position(PAPER_ARM, q_plant) - p) <= 1e-9
        assert left == screen.grown.counts(q_plant) <= out[j, 2]
        cleared += left == 0
    assert cleared >= 1
