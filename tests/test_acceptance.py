"""The one acceptance (ik._acceptance): every figure from the joints, the same rules on every entry."""

import math

import numpy as np

from drake_hyperik.arm._kinematics import ArmSpec
from drake_hyperik.arm._plant import build_model
from drake_hyperik.ik._acceptance import Task, accept, accept_at, accept_position


def _cases(model, rng):
    """Joints answering a target, near misses, out-of-limit and non-finite ones, with the target each is judged by."""
    lim = math.radians(40)
    for _ in range(30):
        q = rng.uniform(-1.3 * lim, 1.3 * lim, 9)
        p = model.tip_position(q) + rng.choice([0.0, 5e-10, 2e-9]) * rng.standard_normal(3)
        yield q, p
    yield np.array([0.0, math.nan] + [0.0] * 7), np.zeros(3)
    yield np.zeros(8), np.zeros(3)


def test_every_entry_gives_accepts_verdict_and_figures():
    """accept_at and accept_position give accept's verdict and figures for a position task, and the Drake FK tip."""
    lim = math.radians(40)
    model = build_model(ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9))
    verdicts = set()
    for q, p in _cases(model, np.random.default_rng(3)):
        ok, figures = accept(model, q, Task(p, tolerance_m=1e-9))
        at = accept_at(model, q, Task(p, tolerance_m=1e-9))
        pos = accept_position(model, q, p, 1e-9)
        assert at[:2] == (ok, figures) and pos[:2] == (ok, figures)
        verdicts.add((ok, figures["joint_limits_respected"]))
        if at[2] is not None:
            assert np.allclose(at[2], model.tip_position(q), atol=1e-15)
            assert math.isclose(at[3] * 1000, figures["error_mm"])
            assert ok == (at[3] <= 1e-9 and figures["joint_limits_respected"])
    assert verdicts == {(True, True), (False, True), (False, False)}  # every rule was exercised


def test_an_arm_without_limits_reports_no_violation():
    """On an arm without limits every finite configuration respects them and no violation figure is given."""
    model = build_model(ArmSpec())
    q = np.random.default_rng(0).uniform(-3, 3, 9)
    ok, figures = accept(model, q, Task(model.tip_position(q)))
    assert ok and figures["joint_limits_respected"] and figures["joint_limit_violation_deg"] is None
