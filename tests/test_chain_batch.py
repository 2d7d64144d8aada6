"""The chain kernel over many configurations (ik.chain_batch): tool positions, distances, background solves."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import drake_hyperik.ik._batch_kernel as batch_kernel
import drake_hyperik.ik._chain_batch as chain_batch
from drake_hyperik.arm._arm import wrap_angle
from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.ik._batch_fast import verify_positions
from drake_hyperik.ik._batch_order import space_filling_order
from drake_hyperik.ik._chain_batch import joint_distances, solve_in_background, tip_positions
from drake_hyperik.ik._fast import lm_solve_many
from drake_hyperik.ik._starts import random_configurations

URDF = Path(__file__).resolve().parent.parent / "urdf"


@pytest.fixture(scope="module")
def arm7():
    return build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0"))


def test_tip_positions_are_drakes(paper_model, arm7):
    """The compiled tool positions of 50 random configurations equal Drake FK's to 1e-15 m, paper arm and 7-DOF arm."""
    for model in (paper_model, arm7):
        Q = random_configurations(model.arm, np.random.default_rng(3), 50)
        ee, _ = verify_positions(model, Q, np.zeros((50, 3)))
        assert np.max(np.abs(tip_positions(model, Q) - ee)) <= 1e-15


def test_joint_distances_wrap_only_continuous_joints():
    """Distances wrap a joint without limits (2 pi - 0.1 apart is 0.1) and not one with limits."""
    A = np.array([[0.0, 0.0], [1.0, -3.0]])
    B = np.array([[2 * math.pi - 0.1, 2 * math.pi - 0.1]])
    d = joint_distances(A, B, np.array([True, False]))
    assert d.shape == (2, 1)
    assert d[0, 0] == pytest.approx(math.hypot(0.1, 2 * math.pi - 0.1), abs=1e-12)
    expected = math.hypot(float(wrap_angle(1.0 - B[0, 0])), -3.0 - B[0, 1])
    assert d[1, 0] == pytest.approx(expected, abs=1e-12)


def test_background_solves_hand_back_every_target_once_as_lm_solve_many(arm7):
    """Every target is handed back once, in order, with the joints, errors and steps of lm_solve_many."""
    rng = np.random.default_rng(8)
    P = tip_positions(arm7, random_configurations(arm7.arm, rng, 300))
    S = random_configurations(arm7.arm, rng, 300)
    parts = list(solve_in_background(arm7, P, S, max_iterations=30, converge_m=1e-13))
    assert [s for s, *_ in parts] == list(np.cumsum([0] + [len(q) for _, q, *_ in parts[:-1]]))
    Q = np.vstack([q for _, q, *_ in parts])
    err = np.concatenate([e for _, _, e, _, _ in parts])
    steps = np.concatenate([it for _, _, _, it, _ in parts])
    Q_ref, err_ref, steps_ref = lm_solve_many(arm7, P, S, max_iterations=30, converge_m=1e-13)
    assert np.array_equal(Q, Q_ref) and np.array_equal(err, err_ref) and np.array_equal(steps, steps_ref)
    assert all((starts == 1).all() for *_, starts in parts)


def test_background_runs_hold_at_least_the_asked_targets_but_the_blocks_last(arm7):
    """With ``least=32`` every handed run but each block's last holds >= 32 targets, and the answers are the same."""
    rng = np.random.default_rng(9)
    P = tip_positions(arm7, random_configurations(arm7.arm, rng, 203))
    S = random_configurations(arm7.arm, rng, 203)
    parts = list(solve_in_background(arm7, P, S, max_iterations=30, converge_m=1e-13, workers=2, least=32))
    ends = {s + len(q) for s, q, *_ in parts}
    block_ends = set(np.linspace(0, 203, 3).astype(int)[1:].tolist())  # the two workers' blocks, as cut
    assert all(len(q) >= 32 or s + len(q) in block_ends for s, q, *_ in parts) and block_ends <= ends
    got = np.empty_like(S)
    for s, q, *_ in parts:
        got[s : s + len(q)] = q
    Q_ref, _, _ = lm_solve_many(arm7, P, S, max_iterations=30, converge_m=1e-13)
    assert np.array_equal(got, Q_ref) and sum(len(q) for _, q, *_ in parts) == 203


def test_the_callers_own_targets_are_whole_segments_handed_first_with_the_same_answers(arm7):
    """With ``here=20`` and segments of 16 the caller's thread solves targets 0-31 (two segments), handed first,
    and every answer, error and step count equals solve_chained's in one thread."""
    rng = np.random.default_rng(11)
    P = tip_positions(arm7, random_configurations(arm7.arm, rng, 150))
    P = P[space_filling_order(P)]
    S = random_configurations(arm7.arm, rng, 150)
    parts = list(
        solve_in_background(arm7, P, S, max_iterations=30, converge_m=1e-13, workers=2, segment=16, least=8, here=20)
    )
    assert parts[0][0] == 0 and len(parts[0][1]) == 32
    got_q, got_e, got_it = np.empty_like(S), np.empty(150), np.empty(150, dtype=np.int64)
    for s, q, e, it, _ in parts:
        got_q[s : s + len(q)], got_e[s : s + len(q)], got_it[s : s + len(q)] = q, e, it
    Q, err, steps, _ = chain_batch.solve_chained(arm7, P, S, max_iterations=30, converge_m=1e-13, segment=16)
    assert np.array_equal(got_q, Q) and np.array_equal(got_e, err) and np.array_equal(got_it, steps)
    assert sum(len(q) for _, q, *_ in parts) == 150


def test_an_error_in_the_worker_is_raised_in_the_caller(paper_model, monkeypatch):
    """An exception inside the worker thread's solve ends the generator by raising it in the caller's thread."""

    def boom(*args):
        raise FloatingPointError("kernel failed")

    monkeypatch.setattr(chain_batch, "solve_block", boom)
    with pytest.raises(FloatingPointError, match="kernel failed"):
        list(solve_in_background(paper_model, np.zeros((2, 3)), np.zeros((2, 9)), max_iterations=5, converge_m=1e-13))


def test_background_solves_keep_held_joints_at_their_value():
    """On an arm with held joints (arm7 from link3), two worker threads return lm_solve_many's plant joints, held ones fixed."""
    model = build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0", base_frame="link3"))
    held = model.arm.held
    rng = np.random.default_rng(2)
    P = tip_positions(model, random_configurations(model.arm, rng, 40))
    S = random_configurations(model.arm, rng, 40)
    Q = np.empty_like(S)
    for s, q, *_ in solve_in_background(model, P, S, max_iterations=30, converge_m=1e-13, workers=2):
        Q[s : s + len(q)] = q
    assert np.array_equal(Q, lm_solve_many(model, P, S, max_iterations=30, converge_m=1e-13)[0])
    assert np.all(Q[:, held] == model.arm.q_lower[held])


def test_chained_solves_start_from_the_last_converged_answer_in_their_segment(arm7):
    """With segments of 8, each segment's first target is lm_solve_many's from its own start; every later
    target is lm_solve_many's from the previous converged answer, or from its own start (2 starts) if that failed."""
    rng = np.random.default_rng(5)
    P = tip_positions(arm7, random_configurations(arm7.arm, rng, 40))
    P = P[space_filling_order(P)]
    S = random_configurations(arm7.arm, rng, 40)
    Q, err, steps, starts = chain_batch.solve_chained(arm7, P, S, max_iterations=30, converge_m=1e-13, segment=8)
    last = None
    for k in range(40):
        if k % 8 == 0:
            last = None
        start = S[k] if last is None else Q[last]
        q1, e1, it1 = lm_solve_many(arm7, P[k : k + 1], start[None], max_iterations=30, converge_m=1e-13)
        if last is not None and not e1[0] <= 1e-13:
            assert starts[k] == 2
            q1, e1, it2 = lm_solve_many(arm7, P[k : k + 1], S[k : k + 1], max_iterations=30, converge_m=1e-13)
            it1 = it1 + it2
        else:
            assert starts[k] == 1
        assert np.array_equal(Q[k], q1[0]) and err[k] == e1[0] and steps[k] == it1[0]
        if e1[0] <= 1e-13:
            last = k
    assert np.sum(steps) < np.sum(lm_solve_many(arm7, P, S, max_iterations=30, converge_m=1e-13)[2])


@pytest.mark.skipif(chain_batch.chain_kernel.BACKEND != "numba", reason="numba not installed: nothing to compare")
def test_compiled_chained_solves_equal_the_plain_python_kernel_bit_for_bit(paper_model, tmp_path):
    """The compiled chained LM (no reference counts) returns the plain-Python kernel's joints, errors, steps and starts
    bit for bit, seeded restarts of unreachable targets included (the restart stream's integers on both)."""
    code = (
        "import sys, numpy as np\n"
        "from drake_hyperik.arm._kinematics import PAPER_ARM\n"
        "from drake_hyperik.arm._plant import build_model\n"
        "import drake_hyperik.ik._chain_kernel as chain_kernel\n"
        "from drake_hyperik.ik._chain_batch import solve_chained\n"
        "assert chain_kernel.BACKEND == 'python'\n"
        "P, S = np.load(sys.argv[1]), np.load(sys.argv[2])\n"
        "q, e, it, st = solve_chained(build_model(PAPER_ARM), P, S, max_iterations=30, converge_m=1e-13, segment=8,\n"
        "                             restarts=3, tolerance_m=1e-9, seed=2**63 + 5)\n"
        "np.save(sys.argv[3], np.column_stack([q, e, it, st]))\n"
    )
    rng = np.random.default_rng(3)
    P = verify_positions(paper_model, random_configurations(paper_model.arm, rng, 40), np.zeros((40, 3)))[0]
    P[::9] *= 10.0  # out of reach: every restart runs
    S = random_configurations(paper_model.arm, rng, 40)
    files = [tmp_path / f for f in ("P.npy", "S.npy", "out.npy")]
    np.save(files[0], P)
    np.save(files[1], S)
    env = dict(os.environ, DRAKE_HYPERIK_NO_NUMBA="1", PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    subprocess.run([sys.executable, "-c", code, *map(str, files)], env=env, check=True)
    q, e, it, st = chain_batch.solve_chained(
        paper_model, P, S, max_iterations=30, converge_m=1e-13, segment=8, restarts=3, tolerance_m=1e-9, seed=2**63 + 5
    )
    assert np.array_equal(np.load(files[2]), np.column_stack([q, e, it, st]))
    # Each far target: its warm start and own start (one at a segment's first row), then the 3 restarts.
    assert np.array_equal(st[::9], np.where(np.arange(0, 40, 9) % 8 == 0, 4, 5)) and np.all(e[::9] > 1e-3)


def test_a_start_is_clamped_as_np_clip_does_edge_values_too():
    """clamp of NaN, infinities, signed zeros and an inverted box equals np.clip of starts (rows of 9) to per-joint
    bounds, as the batch called it, sign bit included."""
    values = [-0.0, 0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 0.5]
    boxes = [(-0.0, 0.0), (0.0, -0.0), (-1.0, 1.0), (-math.inf, math.inf), (1.0, -1.0), (-1e300, 1e300)]
    for lo, hi in boxes:
        for v in values:
            want = float(np.clip(np.full((4, 9), v), np.full(9, lo), np.full(9, hi))[3, 8])
            got = batch_kernel.clamp(v, lo, hi)
            assert (math.isnan(got) and math.isnan(want)) or (
                got == want and math.copysign(1, got) == math.copysign(1, want)
            )


def test_background_solve_in_order_takes_each_target_and_its_clamped_start_itself(arm7):
    """BackgroundSolve given an order solves row k for target order[k] from its start clamped to the limits, as
    solve_chained on the gathered and clipped rows, with targets in solving order in P; each run a new range."""
    rng = np.random.default_rng(22)
    P0 = tip_positions(arm7, random_configurations(arm7.arm, rng, 150))
    S = random_configurations(arm7.arm, rng, 150) * 1.3  # some starts outside the limits
    order = space_filling_order(P0)
    solve = chain_batch.BackgroundSolve(
        arm7, P0, S, max_iterations=30, converge_m=1e-13, workers=2, segment=16, here=20, order=order
    )
    runs = list(solve.runs(8))
    assert runs[0] == (0, 32) and all(e > s for s, e in runs)
    assert sorted(k for s, e in runs for k in range(s, e)) == list(range(150))
    Q0 = np.clip(S[order], arm7.arm.q_lower, arm7.arm.q_upper)
    Q, err, steps, starts = chain_batch.solve_chained(
        arm7, P0[order], Q0, max_iterations=30, converge_m=1e-13, segment=16
    )
    assert np.array_equal(solve.P, P0[order]) and np.array_equal(solve.q, Q)
    assert np.array_equal(np.sqrt(solve.out[:, 0]), err) and np.array_equal(solve.out[:, 2], steps)
    assert np.array_equal(solve.out[:, 3], starts)


def test_a_late_worker_leaves_its_blocks_last_segments_to_the_caller_with_the_same_answers(arm7, monkeypatch):
    """With the worker held back 50 ms, ``steal`` has the caller's thread solve the last segments of its block
    (the worker begins none of them: no overlap); every row is handed over once and equals solve_chained's."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    class Late(ThreadPoolExecutor):
        def submit(self, fn, *args, **kwargs):
            return super().submit(lambda: (threading.Event().wait(0.05), fn(*args, **kwargs))[1])

    late = Late(max_workers=1)
    monkeypatch.setattr(chain_batch, "_pool", lambda workers: late)
    rng = np.random.default_rng(23)
    P0 = tip_positions(arm7, random_configurations(arm7.arm, rng, 300))
    S = random_configurations(arm7.arm, rng, 300)
    order = space_filling_order(P0)
    solve = chain_batch.BackgroundSolve(arm7, P0, S, max_iterations=30, converge_m=1e-13, segment=16, order=order)
    runs = list(solve.runs(32, steal=True))
    late.shutdown()
    assert solve.stolen >= 16 and solve.overlap == 0
    assert sorted(k for s, e in runs for k in range(s, e)) == list(range(300))
    Q0 = np.clip(S[order], arm7.arm.q_lower, arm7.arm.q_upper)
    Q, err, steps, starts = chain_batch.solve_chained(
        arm7, P0[order], Q0, max_iterations=30, converge_m=1e-13, segment=16
    )
    assert np.array_equal(solve.q, Q) and np.array_equal(np.sqrt(solve.out[:, 0]), err)
    assert np.array_equal(solve.out[:, 2], steps) and np.array_equal(solve.out[:, 3], starts)


def test_a_targets_restarts_depend_on_the_seed_and_its_index_alone(arm7):
    """Each from its own start (segment 1), an out-of-reach target's restarts give the same answer alone or beside
    other targets when its index is the same, another answer with another index or seed, and every start used."""
    rng = np.random.default_rng(31)
    P = tip_positions(arm7, random_configurations(arm7.arm, rng, 3))
    P[1] *= 20.0  # out of reach: every restart runs
    S = random_configurations(arm7.arm, rng, 3)
    kw = {"max_iterations": 30, "converge_m": 1e-13, "segment": 1, "restarts": 3, "tolerance_m": 1e-9}
    q3, err3, _, starts3 = chain_batch.solve_chained(arm7, P, S, seed=5, ids=np.array([4, 9, 2]), **kw)
    q1, err1, _, starts1 = chain_batch.solve_chained(arm7, P[1:2], S[1:2], seed=5, ids=np.array([9]), **kw)
    assert np.array_equal(q3[1], q1[0]) and err3[1] == err1[0] and starts3[1] == starts1[0] == 4
    for other in ({"seed": 5, "ids": np.array([8])}, {"seed": 6, "ids": np.array([9])}):
        q, _, _, _ = chain_batch.solve_chained(arm7, P[1:2], S[1:2], **other, **kw)
        assert not np.array_equal(q[0], q1[0])
    assert np.all(err3[[0, 2]] <= 1e-9) and np.all(starts3[[0, 2]] == 1)
