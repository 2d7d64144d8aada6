"""Drake FK of many configurations in one pydrake call (ik.fk_many): the model's own plant's tool points, exactly."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import drake_hyperik.ik._fk_many as fk_many
from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.ik._batch_fast import solve_batch, tool_points, verify_positions
from drake_hyperik.ik._fk_many import TipFk, tip_fk
from drake_hyperik.ik._starts import random_configurations

URDF = Path(__file__).resolve().parent.parent / "urdf"


def _two_calls(model, Q):
    """Tool points by ``SetPositions`` and ``CalcPointsPositions`` on a fresh context, one configuration at a time."""
    plant, ctx = model.plant, model.plant.CreateDefaultContext()
    out = []
    for q in Q:
        plant.SetPositions(ctx, q)
        out.append(plant.CalcPointsPositions(ctx, model.tip, np.zeros((3, 1)), plant.world_frame())[:, 0])
    return np.array(out)


def test_one_call_equals_the_two_calls_bit_for_bit(paper_model):
    """On the paper arm, the 7-DOF arm, the same arm from link3 (held joints) and the snake, 50 seeded random
    configurations' tool points in one call (and fewer than ONE_CALL_FROM, one Eval each) equal SetPositions +
    CalcPointsPositions exactly; built once per model."""
    models = [
        paper_model,
        build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0")),
        build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0", base_frame="link3")),
        build_model_from_file(ModelFileSpec(URDF / "snake_universal.urdf", tip_frame="tool0")),
    ]
    assert len(models[2].arm.held)
    for model in models:
        fk = tip_fk(model)
        assert fk is not None and tip_fk(model) is fk
        Q = random_configurations(model.arm, np.random.default_rng(4), 50)
        assert np.array_equal(fk.tip_positions(Q), _two_calls(model, Q))
        assert np.array_equal(tool_points(model, Q), _two_calls(model, Q))
        few = Q[: fk_many.ONE_CALL_FROM - 1]  # the constraint's Eval per configuration
        assert np.array_equal(fk.tip_positions(few), _two_calls(model, few))


def test_tool_points_land_in_a_given_3_by_n_array_and_none_is_empty(paper_model):
    """tool_points(Q, out=) fills out (3, N) and returns its transpose; no configuration gives (0, 3)."""
    Q = random_configurations(paper_model.arm, np.random.default_rng(7), 13)
    out = np.full((3, 13), np.nan)
    got = tool_points(paper_model, Q, out=out)
    assert np.shares_memory(got, out) and np.array_equal(got, _two_calls(paper_model, Q))
    assert tool_points(paper_model, np.zeros((0, 9))).shape == (0, 3)


def test_a_failed_check_leaves_the_model_on_two_calls_per_answer(monkeypatch):
    """When the one-call evaluator does not match the two calls at its check, tip_fk returns None and
    tool_points still gives the two calls' tool points."""
    model = build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0"))

    class Shifted(TipFk):
        def tip_positions(self, Q, out=None):
            return super().tip_positions(Q) + 1e-15

    monkeypatch.setattr(fk_many, "TipFk", Shifted)
    assert tip_fk(model) is None
    Q = random_configurations(model.arm, np.random.default_rng(8), 5)
    assert np.array_equal(tool_points(model, Q), _two_calls(model, Q))


def test_a_batch_is_verified_as_by_the_two_calls(paper_model):
    """solve_batch on 69 targets: every error_m equals the two calls' Drake FK error of its answer exactly."""
    rng = np.random.default_rng(9)
    P = verify_positions(paper_model, random_configurations(paper_model.arm, rng, 69), np.zeros((69, 3)))[0]
    for workers in (0, 1):
        batch = solve_batch(paper_model, P, seed=2, workers=workers)
        own = np.sqrt(np.sum((_two_calls(paper_model, batch.q) - P) ** 2, axis=1))
        assert np.array_equal(batch.error_m, own) and batch.success.all()
        assert np.array_equal(batch.tip_m, _two_calls(paper_model, batch.q))
