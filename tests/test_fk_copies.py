"""The verification plant of K arm copies (ik.fk_copies): Drake FK of many configurations, equal to the model's own."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import drake_hyperik.ik._fk_copies as fk_copies_module
from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.ik._batch_fast import COPIES_FROM, solve_batch, verify_positions
from drake_hyperik.ik._fk_copies import COPIES, MATCH_M, FkCopies, fk_copies
from drake_hyperik.ik._starts import random_configurations

URDF = Path(__file__).resolve().parent.parent / "urdf"


def _own_plant(model, Q):
    """Tool points by Drake FK on the model's own plant, one configuration at a time."""
    return np.array([model.tip_position(q) for q in Q])


def test_copies_match_the_models_own_plant(paper_model):
    """On the paper arm and the 7-DOF arm, each of 3 K + 3 configurations' tool point by the copies equals the model's own FK to 1e-12 m."""
    arm7 = build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0"))
    for model in (paper_model, arm7):
        copies = fk_copies(model)
        assert copies is not None and copies.copies == COPIES
        Q = random_configurations(model.arm, np.random.default_rng(4), 3 * COPIES + 3)
        assert np.max(np.abs(copies.tip_positions(Q) - _own_plant(model, Q))) <= MATCH_M
        assert fk_copies(model) is copies  # built once per model


def test_copies_keep_held_joints_where_the_model_holds_them():
    """On arm7 from link3 (held joints), the copies' tool points equal the model's own at configurations with the held values."""
    model = build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0", base_frame="link3"))
    assert len(model.arm.held)
    Q = random_configurations(model.arm, np.random.default_rng(6), 20)
    copies = FkCopies(model, copies=4)
    assert np.max(np.abs(copies.tip_positions(Q) - _own_plant(model, Q))) <= MATCH_M


def test_a_failed_check_leaves_the_model_on_its_own_plant(monkeypatch):
    """When the copies do not match the model's plant at the check, fk_copies returns None (verification stays on the own plant)."""
    model = build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0"))

    class Shifted(FkCopies):
        def tip_positions(self, Q):
            return super().tip_positions(Q) + 1e-9

    monkeypatch.setattr(fk_copies_module, "FkCopies", Shifted)
    assert fk_copies(model) is None


def test_a_large_batch_is_verified_on_the_copies_as_on_the_own_plant(paper_model):
    """solve_batch on COPIES_FROM + 5 targets: every error_m equals the own plant's Drake FK error of the answer to 1e-12 m."""
    rng = np.random.default_rng(9)
    n = COPIES_FROM + 5
    P = verify_positions(paper_model, random_configurations(paper_model.arm, rng, n), np.zeros((n, 3)))[0]
    batch = solve_batch(paper_model, P, seed=2)
    _, own = verify_positions(paper_model, batch.q, P)
    assert np.max(np.abs(batch.error_m - own)) <= MATCH_M and batch.success.all()
    assert np.array_equal(batch.success, own <= batch.tolerance_m)


def test_tool_points_can_land_in_a_given_3_by_n_array(paper_model):
    """tip_positions(Q, out=) fills out (3, N) with the copies' tool points and returns its transpose, 13 rows (a part chunk)."""
    copies = fk_copies(paper_model)
    assert copies is not None
    Q = random_configurations(paper_model.arm, np.random.default_rng(7), 13)
    out = np.full((3, 13), np.nan)
    got = copies.tip_positions(Q, out=out)
    assert np.shares_memory(got, out) and np.array_equal(got, copies.tip_positions(Q))
    assert np.max(np.abs(got - _own_plant(paper_model, Q))) <= MATCH_M
