"""The chain kernel (ik.chain_kernel) and the solvers on it (ik.fast, ik.fast_pose) on any serial arm.

Every success is re-checked here by Drake forward kinematics from the returned
joints.  No timing is asserted.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from pydrake.math import RollPitchYaw, RotationMatrix

import drake_hyperik.ik._chain_kernel as chain_kernel
from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec
from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.arm._plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._batch_fast import solve_ik_batch_fast
from drake_hyperik.ik._fast import fast_solver, lm_solve_many, solve_ik_fast
from drake_hyperik.ik._fast_pose import solve_pose_ik_fast
from drake_hyperik.ik._packed_chain import chain_of, pack_chain
from drake_hyperik.ik._pose import PoseTarget, orientation_error_rad
from drake_hyperik.ik._solve import random_configurations

URDF = Path(__file__).resolve().parent.parent / "urdf"
TOL_M = 1e-9
ARMS = ("paper", "arm7", "snake")


@pytest.fixture(scope="module")
def models():
    return {
        "paper": build_model(PAPER_ARM),
        "arm7": build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0")),
        "snake": build_model_from_file(ModelFileSpec(URDF / "snake_universal.urdf", tip_frame="tool0")),
    }


def _poses(model, count, seed):
    """Seeded reachable poses: Drake FK of random configurations within the limits."""
    Q = random_configurations(model.arm, np.random.default_rng(seed), count)
    out = []
    for q in Q:
        model.plant.SetPositions(model.plant_context, q)
        X = model.tip.CalcPoseInWorld(model.plant_context)
        out.append(PoseTarget(X.translation().copy(), X.rotation()))
    return out


def _drake_pose_errors(model, q, target):
    model.plant.SetPositions(model.plant_context, q)
    X = model.tip.CalcPoseInWorld(model.plant_context)
    return float(np.linalg.norm(X.translation() - target.p_W_m)), orientation_error_rad(X.rotation(), target.R_WT)


@pytest.mark.parametrize("name", ARMS)
def test_kernel_fk_and_jacobian_equal_the_chain(models, name):
    """On 50 random configurations the kernel's tool pose and 6 x n Jacobian equal KinematicChain's to 1e-12."""
    chain = chain_of(models[name])
    n, m = chain.num_positions, len(chain.axes)
    geom, _ = pack_chain(chain, np.full(n, -np.inf), np.full(n, np.inf))
    J, aw, ow, pose = np.zeros((6, n)), np.zeros((3, m)), np.zeros((3, m)), np.zeros(12)
    for q in np.random.default_rng(0).uniform(-3.0, 3.0, (50, n)):
        chain_kernel.fk_jacobian(geom, q, 6, 1.0, J, aw, ow, pose)
        p, R = chain.tip_pose(q)
        assert np.abs(pose[:3] - p[0]).max() < 1e-12
        assert np.abs(pose[3:].reshape(3, 3) - R[0]).max() < 1e-12
        assert np.abs(J - chain.jacobian(q)).max() < 1e-12


def test_rotation_log_is_exact_up_to_a_half_turn():
    """log(M) of rotations by 0 to pi about random axes returns angle * axis (to 1e-9), half turns included."""
    rng = np.random.default_rng(1)
    for angle in (0.0, 1e-9, 0.3, 2.0, math.pi - 1e-3, math.pi - 1e-7, math.pi):
        k = rng.normal(size=3)
        k /= np.linalg.norm(k)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        M = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * K @ K
        v = np.array(chain_kernel.rotation_log(*M.reshape(9)))
        if angle == math.pi:  # either sign of the axis is a half turn
            v = v if v @ k > 0 else -v
        np.testing.assert_allclose(v, angle * k, atol=1e-9)


@pytest.mark.parametrize("name", ARMS)
def test_position_solves_verify_by_drake(models, name):
    """On 40 seeded reachable targets every position solve succeeds, and success is the Drake-recomputed error."""
    model = models[name]
    for i, target in enumerate(_poses(model, 40, seed=2)):
        r = solve_ik_fast(model, target.p_W_m, seed=i)
        error = model.position_error_m(r.q, target.p_W_m)
        assert r.success and error <= TOL_M and r.solver == "lm" and r.seed == i
        assert r.q.shape == (model.num_positions,)


@pytest.mark.parametrize("name", ARMS)
def test_pose_solves_verify_by_drake(models, name):
    """On 40 seeded reachable poses every pose solve succeeds, both errors recomputed by Drake within tolerance."""
    model = models[name]
    for i, target in enumerate(_poses(model, 40, seed=3)):
        r = solve_pose_ik_fast(model, target, seed=i)
        err, ang = _drake_pose_errors(model, r.q, target)
        assert r.success and r.solver == "lm" and r.seed == i
        assert err <= TOL_M and ang <= target.orientation_tolerance_rad
        assert r.error_m == err and r.orientation_error_rad == ang


def test_limited_answers_stay_within_limits(models):
    """On the limited 7-DOF arm, answers from starts at (and beyond) the limits lie within the limits."""
    model = models["arm7"]
    lo, hi = model.arm.q_lower, model.arm.q_upper
    for i, target in enumerate(_poses(model, 20, seed=4)):
        start = lo if i % 2 else hi + 1.0  # at the lower limits, or beyond the upper ones (clamped)
        for r in (
            solve_ik_fast(model, target.p_W_m, seed=i, q_seed=start),
            solve_pose_ik_fast(model, target, seed=i, q_seed=start),
        ):
            assert r.success and np.all(r.q >= lo) and np.all(r.q <= hi)


def test_kernel_iterates_stay_in_the_box():
    """A limited paper arm's kernel answer from a start on the limits is feasible, and the local solve converges."""
    lim = math.radians(40)
    model = build_model(ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9))
    solver = fast_solver(model)
    rng = np.random.default_rng(5)
    solved = 0
    for i in range(30):
        target = _poses(model, 1, seed=100 + i)[0].p_W_m
        start = np.where(rng.random(9) < 0.5, -lim, lim)
        q, err, _, _ = solver.local(target, start, max_iterations=200, converge_m=1e-13)
        assert np.all(np.abs(q) <= lim)
        solved += err <= TOL_M
    assert solved >= 20


def test_same_seed_gives_identical_joints(models):
    """Position and pose solves with the same seed return bit-identical joints on the 7-DOF arm."""
    model = models["arm7"]
    target = _poses(model, 1, seed=6)[0]
    for solve in (
        lambda s: solve_ik_fast(model, target.p_W_m, seed=s),
        lambda s: solve_pose_ik_fast(model, target, seed=s),
    ):
        a, b, c = solve(5), solve(5), solve(6)
        assert a.success and b.success and c.success
        assert np.array_equal(a.q, b.q) and not np.array_equal(a.q, c.q)


def test_held_joints_keep_their_value():
    """With base_frame link3 the three held joints stay at their value in position, pose and batch solves."""
    model = build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0", base_frame="link3"))
    held = model.arm.held
    assert held.tolist() == [True] * 3 + [False] * 4
    q = np.array([0.0, 0.0, 0.0, 0.5, 0.4, -0.3, 0.8])
    model.plant.SetPositions(model.plant_context, q)
    X = model.tip.CalcPoseInWorld(model.plant_context)
    target = PoseTarget(X.translation(), X.rotation())
    seed_q = np.array([0.3, -0.2, 0.1, 0.0, 0.0, 0.0, 0.0])  # wrong held values: replaced by the held ones
    results = [solve_ik_fast(model, target.p_W_m, seed=1, q_seed=seed_q), solve_pose_ik_fast(model, target, seed=1)]
    results += solve_ik_batch_fast(model, np.array([target.p_W_m] * 3), seed=2)
    for r in results:
        assert r.success and np.array_equal(r.q[held], model.arm.q_lower[held])


def test_lm_solve_many_on_a_model_file(models):
    """lm_solve_many on the snake returns plant joints whose Drake FK meets 1e-6 mm for >= 95 % of 50 targets."""
    model = models["snake"]
    rng = np.random.default_rng(7)
    P = np.array([t.p_W_m for t in _poses(model, 50, seed=8)])
    Q, err, it = lm_solve_many(model, P, random_configurations(model.arm, rng, 50))
    drake = np.array([model.position_error_m(q, p) for q, p in zip(Q, P)])
    assert Q.shape == (50, model.num_positions) and it.shape == (50,)
    assert np.mean(drake <= TOL_M) >= 0.95
    np.testing.assert_allclose(drake, err, atol=1e-12)


def test_unreachable_pose_is_not_success(models):
    """A pose beyond the 7-DOF arm's reach fails with status unreachable."""
    model = models["arm7"]
    r = solve_pose_ik_fast(model, PoseTarget(np.array([5.0, 0.0, 0.5]), RotationMatrix(RollPitchYaw(0.1, 0.2, 0.3))))
    assert not r.success and r.status == "unreachable"


def test_bad_pose_inputs_raise_input_error(models):
    """A start of the wrong length, or a weight <= 0, is an InputError naming the field."""
    model = models["arm7"]
    target = _poses(model, 1, seed=9)[0]
    with pytest.raises(InputError, match="q_seed"):
        solve_pose_ik_fast(model, target, q_seed=np.zeros(3))
    with pytest.raises(InputError, match="q_seed"):
        solve_pose_ik_fast(model, target, q_seed=[math.nan] * 7)
    with pytest.raises(InputError, match="orientation_weight_m"):
        solve_pose_ik_fast(model, target, orientation_weight_m=0.0)
