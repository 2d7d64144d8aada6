"""Newton steps on one waypoint's KKT system (Eqs. 7-8) give the SQP's answer."""

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM, ee_jacobian, tip_position
from drake_hyperik.paths._waypoint_newton import WaypointNewton


def test_answer_meets_the_kkt_conditions_of_eqs_7_8():
    """From q_prev to a nearby target the answer reaches it and q - q_prev lies in the range of J^T."""
    rng = np.random.default_rng(0)
    newton = WaypointNewton(PAPER_ARM)
    for _ in range(20):
        q_prev = rng.uniform(-1.5, 1.5, PAPER_ARM.num_positions)
        p = tip_position(PAPER_ARM, q_prev) + rng.normal(0, 1e-3, 3)
        q, steps = newton.solve(p, q_prev)
        if q is None:
            continue
        assert np.linalg.norm(tip_position(PAPER_ARM, q) - p) <= 1e-12
        _, J = ee_jacobian(PAPER_ARM, q)
        r = q - q_prev
        lam = np.linalg.lstsq(J.T, r, rcond=None)[0]
        assert np.linalg.norm(J.T @ lam - r) <= 1e-9 * max(1.0, np.linalg.norm(r))
        assert steps < newton.max_iterations


def test_nonconvergence_returns_none():
    """With one step allowed, a far target is not reached and the solver says so (None) instead of guessing."""
    newton = WaypointNewton(PAPER_ARM, max_iterations=1)
    q_prev = np.full(PAPER_ARM.num_positions, 0.3)
    q, _ = newton.solve(tip_position(PAPER_ARM, q_prev) + 0.01, q_prev)
    assert q is None
