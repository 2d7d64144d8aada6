"""Constraint figures recomputed from the joints (ik.checks)."""

import math

import numpy as np

from drake_hyperik.arm._kinematics import ArmSpec
from drake_hyperik.arm._plant import build_model
from drake_hyperik.ik._checks import constraint_checks


def test_limit_violation_is_the_largest_excess_over_either_limit():
    """The violation figure is max(lower - q, q - upper) in degrees; non-finite joints fail the limits."""
    lim = math.radians(40)
    model = build_model(ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9))
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-1.5 * lim, 1.5 * lim, 9)
        ok, figures = constraint_checks(model, q)
        excess = float(np.max(np.maximum(-lim - q, q - lim)))
        assert ok == (excess <= 1e-12)
        assert figures["joint_limit_violation_deg"] == max(0.0, math.degrees(excess))
    ok, figures = constraint_checks(model, np.array([0.0, math.nan] + [0.0] * 7))
    assert not ok and figures["joint_limit_violation_deg"] is None
