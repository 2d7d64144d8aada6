"""The fast LM solver (ik.fast, ik.batch_fast): verified precision, limits, unreachable targets, determinism.

Every success is re-checked here by Drake forward kinematics from the returned
joints.  No timing is asserted.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import drake_hyperik.ik._chain_kernel as chain_kernel
from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec, tip_position
from drake_hyperik.arm._plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._batch_fast import solve_ik_batch_fast, verify_positions
from drake_hyperik.ik._fast import lm_solve_many, solve_ik_fast
from drake_hyperik.ik._starts import random_configurations

TOL_M = 1e-9
ROOT = Path(__file__).resolve().parent.parent


def _targets(arm, seed, count):
    rng = np.random.default_rng(seed)
    return tip_position(arm, random_configurations(arm, rng, count))


def _verified_rate(model, targets, seed):
    ok = 0
    for i, p in enumerate(targets):
        r = solve_ik_fast(model, p, seed=seed + i)
        drake_err = model.position_error_m(r.q, p)
        assert r.success == (drake_err <= TOL_M)
        assert r.solver == "lm" and r.seed == seed + i
        ok += drake_err <= TOL_M
    return ok / len(targets)


def test_paper_arm_reaches_paper_precision_on_random_targets(paper_model):
    """On 300 seeded random reachable targets of the 9-DOF arm, >= 99 % reach 1e-6 mm by Drake FK."""
    assert _verified_rate(paper_model, _targets(PAPER_ARM, 10, 300), seed=100) >= 0.99


def test_33_dof_arm_reaches_paper_precision():
    """On 50 seeded random reachable targets of a 33-DOF arm, >= 99 % reach 1e-6 mm by Drake FK."""
    arm = ArmSpec.uniform(16)
    assert _verified_rate(build_model(arm), _targets(arm, 11, 50), seed=200) >= 0.99


def test_joint_limits_are_respected():
    """With joint limits of +-50 deg, every returned configuration is within them, and most targets are solved."""
    lim = math.radians(50)
    arm = ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9)
    model = build_model(arm)
    targets = _targets(arm, 12, 60)
    rng = np.random.default_rng(3)
    ok = 0
    for i, p in enumerate(targets):
        # Starts outside the limits too: they are clamped first.
        r = solve_ik_fast(model, p, seed=i, q_seed=rng.uniform(-2 * lim, 2 * lim, 9))
        assert np.all(r.q >= -lim) and np.all(r.q <= lim)
        ok += model.position_error_m(r.q, p) <= TOL_M
    assert ok >= 0.9 * len(targets)


def test_unreachable_target_is_not_success(paper_model):
    """A target beyond the reach fails with status "unreachable" and the closest configuration (stretched out)."""
    p = np.array([0.2, 0.0, 0.02])
    r = solve_ik_fast(paper_model, p, seed=0)
    assert not r.success
    assert r.status == "unreachable"
    assert "reach" in r.reason
    assert r.error_m == pytest.approx(0.2 - PAPER_ARM.reach_m, abs=1e-6)
    assert r.error_m == pytest.approx(paper_model.position_error_m(r.q, p), abs=1e-15)


def test_same_seed_gives_identical_joints(paper_model):
    """Two calls with the same seed (random first start) return bit-identical joints; another seed may differ."""
    p = np.array([0.018, 0.018, 0.02])
    a = solve_ik_fast(paper_model, p, seed=5)
    b = solve_ik_fast(paper_model, p, seed=5)
    c = solve_ik_fast(paper_model, p, seed=6)
    assert a.success and b.success and c.success
    assert np.array_equal(a.q, b.q)
    assert not np.array_equal(a.q, c.q)


def test_bad_inputs_raise_input_error(paper_model):
    """A non-finite target, or a start of the wrong length or not finite, is an InputError naming the field."""
    with pytest.raises(InputError, match="target"):
        solve_ik_fast(paper_model, [0.01, math.nan, 0.02])
    with pytest.raises(InputError, match="q_seed"):
        solve_ik_fast(paper_model, [0.01, 0.01, 0.02], q_seed=np.zeros(5))
    with pytest.raises(InputError, match="q_seed"):
        solve_ik_fast(paper_model, [0.01, 0.01, 0.02], q_seed=[math.inf] + [0.0] * 8)


def test_lm_solve_many_matches_the_batch_contract():
    """lm_solve_many returns (q, chain error, steps) per target, and its errors are those of the D-H reference FK."""
    rng = np.random.default_rng(7)
    P = _targets(PAPER_ARM, 7, 100)
    Q0 = random_configurations(PAPER_ARM, rng, 100)
    q, err, it = lm_solve_many(PAPER_ARM, P, Q0)
    assert q.shape == Q0.shape and err.shape == (100,) and it.shape == (100,)
    assert np.mean(err <= TOL_M) >= 0.95
    assert np.allclose(np.linalg.norm(tip_position(PAPER_ARM, q) - P, axis=1), err, atol=1e-15)


def test_batch_fast_solves_every_random_target(paper_model):
    """300 random reachable targets in one fast batch: all verified with error <= 1e-6 mm by Drake FK."""
    P = _targets(PAPER_ARM, 4, 300)
    results = solve_ik_batch_fast(paper_model, P, seed=1)
    assert len(results) == 300
    _, errs = verify_positions(paper_model, np.array([r.q for r in results]), P)
    for r, e, p in zip(results, errs, P):
        assert r.success and e <= TOL_M and r.seed == 1
        assert paper_model.position_error_m(r.q, p) == pytest.approx(e, abs=1e-15)


def test_batch_fast_reports_unconverged_targets():
    """Without fallback, an out-of-reach target in the fast batch is unsolved and the others solved; limits hold."""
    lim = math.radians(50)
    arm = ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9)
    model = build_model(arm)
    P = np.vstack([_targets(arm, 5, 2), [[0.5, 0.0, 0.0]]])
    results = solve_ik_batch_fast(model, P, seed=0, fallback=False)
    assert [r.success for r in results] == [True, True, False]
    assert results[2].status == "not_solved"
    assert all(np.all(np.abs(r.q) <= lim) for r in results)


@pytest.mark.skipif(chain_kernel.BACKEND != "numba", reason="numba not installed: the fallback is what ran above")
def test_plain_python_fallback_gives_the_compiled_answers(paper_model, tmp_path):
    """With numba disabled, the same kernel source runs as plain Python and returns the compiled joints (to 1e-12 rad)."""
    out = tmp_path / "q.npy"
    code = (
        "import sys, numpy as np\n"
        "from drake_hyperik.arm._kinematics import PAPER_ARM, tip_position\n"
        "from drake_hyperik.arm._plant import build_model\n"
        "import drake_hyperik.ik._chain_kernel as chain_kernel\n"
        "from drake_hyperik.ik._fast import solve_ik_fast\n"
        "from drake_hyperik.ik._starts import random_configurations\n"
        "assert chain_kernel.BACKEND == 'python'\n"
        "m = build_model(PAPER_ARM)\n"
        "P = tip_position(PAPER_ARM, random_configurations(PAPER_ARM, np.random.default_rng(1), 30))\n"
        "np.save(sys.argv[1], np.array([solve_ik_fast(m, p, seed=i).q for i, p in enumerate(P)]))\n"
    )
    env = dict(os.environ, DRAKE_HYPERIK_NO_NUMBA="1", PYTHONPATH=str(ROOT))
    subprocess.run([sys.executable, "-c", code, str(out)], env=env, check=True)
    q_python = np.load(out)
    P = tip_position(PAPER_ARM, random_configurations(PAPER_ARM, np.random.default_rng(1), 30))
    q_numba = np.array([solve_ik_fast(paper_model, p, seed=i).q for i, p in enumerate(P)])
    assert np.max(np.abs(q_python - q_numba)) <= 1e-12
    assert all(paper_model.position_error_m(q, p) <= TOL_M for q, p in zip(q_python, P))


def test_targets_at_the_shoulder_and_at_full_reach_are_solved(paper_model):
    """Targets at the shoulder and exactly at full reach (the singular stretched pose) reach 1e-6 mm by Drake FK."""
    rng = np.random.default_rng(9)
    for frac in (0.0, 1.0):
        for i in range(20):
            u = rng.normal(size=3)
            p = PAPER_ARM.shoulder_m + frac * PAPER_ARM.reach_m * u / np.linalg.norm(u)
            r = solve_ik_fast(paper_model, p, seed=i)
            assert r.success and paper_model.position_error_m(r.q, p) <= TOL_M


def test_solve_batch_arrays_are_verified_and_match_the_list_form(paper_model):
    """solve_batch's arrays: success exactly where the Drake-FK error is <= 1e-6 mm, and the list form says the same."""
    from drake_hyperik.ik._batch_fast import solve_batch

    P = np.vstack([_targets(PAPER_ARM, 11, 60), [[0.5, 0.0, 0.0]]])
    batch = solve_batch(paper_model, P, seed=4)
    _, errs = verify_positions(paper_model, batch.q, P)
    assert np.array_equal(batch.success, errs <= TOL_M) and np.allclose(batch.error_m, errs, rtol=0, atol=1e-18)
    # The unreachable target: a warm start, its own start, then 5 restarts.
    assert batch.success[:-1].all() and not batch.success[-1] and batch.attempts[-1] == 7
    results = solve_ik_batch_fast(paper_model, P, seed=4, fallback=False)
    assert [r.success for r in results] == batch.success.tolist()
    assert results[-1].status == "not_solved" and all(r.seed == 4 for r in results)


def test_solve_batch_calls_no_answer_outside_the_joint_limits_a_success(monkeypatch):
    """An answer on its target by Drake FK but past a joint limit is not a success of solve_batch (the acceptance's limit rule)."""
    import drake_hyperik.ik._batch_fast as batch_fast
    from drake_hyperik.arm._model_arm import build_model_from_file
    from drake_hyperik.arm._model_file import ModelFileSpec

    model = build_model_from_file(ModelFileSpec(ROOT / "urdf" / "arm7_tool.urdf", tip_frame="tool0"))
    Q = random_configurations(model.arm, np.random.default_rng(5), 3)
    Q[1, 0] = model.arm.q_upper[0] + 0.05  # past the first joint's upper limit
    P = verify_positions(model, Q, np.zeros((3, 3)))[0]  # every answer exactly on its target
    rows = np.column_stack([np.zeros((3, 2)), np.ones((3, 2))])  # |e_p|^2, |e_R|^2, steps, starts
    monkeypatch.setattr(batch_fast, "chained_rows", lambda *a, **k: (Q.copy(), rows.copy()))
    batch = batch_fast.solve_batch(model, P, seed=0, q_starts=Q, restarts=0, segment=1)
    assert np.all(batch.error_m <= TOL_M) and batch.success.tolist() == [True, False, True]
    assert batch.results()[1].reason == "batch LM answer outside the joint limits"


def test_solve_batch_answers_do_not_depend_on_the_worker_threads():
    """solve_batch with 0, 1 and 3 worker threads returns identical joints, errors and attempts on the 7-DOF arm."""
    from drake_hyperik.arm._model_arm import build_model_from_file
    from drake_hyperik.arm._model_file import ModelFileSpec
    from drake_hyperik.ik._batch_fast import solve_batch

    model = build_model_from_file(ModelFileSpec(ROOT / "urdf" / "arm7_tool.urdf", tip_frame="tool0"))
    rng = np.random.default_rng(12)
    P = verify_positions(model, random_configurations(model.arm, rng, 120), np.zeros((120, 3)))[0]
    runs = [solve_batch(model, P, seed=3, workers=w) for w in (0, 1, 3)]
    for r in runs[1:]:
        assert np.array_equal(r.q, runs[0].q) and np.array_equal(r.error_m, runs[0].error_m)
        assert np.array_equal(r.attempts, runs[0].attempts) and np.array_equal(r.iterations, runs[0].iterations)
    assert runs[0].success.all() and runs[0].attempts.max() > 1  # some targets needed a restart


def test_solve_batch_clamps_starts_outside_the_limits_the_same_with_a_worker():
    """Own starts outside the joint limits (segments on, 100 targets: the copies' plant) give identical answers,
    tool points and successes with 0 and 1 worker, and the caller's starts are left as they were."""
    from drake_hyperik.ik._batch_fast import solve_batch

    lim = math.radians(50)
    model = build_model(ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9))
    rng = np.random.default_rng(13)
    P = verify_positions(model, rng.uniform(-lim, lim, (100, 9)), np.zeros((100, 3)))[0]
    S = rng.uniform(-2 * lim, 2 * lim, (100, 9))
    kept = S.copy()
    a, b = (solve_batch(model, P, q_starts=S, seed=1, workers=w) for w in (0, 1))
    assert np.array_equal(S, kept)
    for f in ("q", "tip_m", "error_m", "error_before_polish_m", "success", "iterations", "attempts"):
        assert np.array_equal(getattr(a, f), getattr(b, f)), f
    assert a.success.all() and np.all(np.abs(a.q) <= lim + 1e-12)


def test_the_solvers_random_configurations_are_the_starts_module_draws(paper_model):
    """FastSolver.random_configurations draws exactly ik._starts.random_configurations' numbers (limits and none)."""
    from drake_hyperik.ik._fast import fast_solver
    from drake_hyperik.ik._starts import random_configurations

    lim = math.radians(50)
    for model in (paper_model, build_model(ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9))):
        a = fast_solver(model).random_configurations(np.random.default_rng(4), 30)
        b = random_configurations(model.arm, np.random.default_rng(4), 30)
        assert np.array_equal(a, b)
