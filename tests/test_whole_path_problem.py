"""The whole-path program's pieces (paths._whole_path_problem): the correction and the joints put on their bounds."""

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.arm._plant import build_model
from drake_hyperik.paths._whole_path_problem import Problem


def _problem(margin=None):
    """The paper arm, six waypoints at the tip of q0 + 0.01 k rad, the problem over them, and those joints."""
    model = build_model(PAPER_ARM)
    Q = np.full(model.arm.num_positions, 0.4) + 0.01 * np.arange(6)[:, None]
    P = np.array([model.tip_position(q) for q in Q])
    return model, Problem(model, P, None, margin, 6), Q


def test_corrected_brings_perturbed_waypoints_back_onto_the_path():
    """Three Gauss-Newton sweeps from joints 1e-3 rad off bring every waypoint back within 1e-12 m (Drake FK)."""
    model, pb, Q0 = _problem()
    rng = np.random.default_rng(1)
    out = pb.corrected(Q0 + 1e-3 * rng.normal(size=Q0.shape), set())
    assert max(model.position_error_m(out[k], pb.P[k]) for k in range(6)) < 1e-12


def test_corrected_puts_an_active_margin_and_bound_on_their_boundary():
    """With an active margin (a plane the tip keeps) and an active joint bound, the sweeps land on both and on the waypoint."""

    def margin(q, gradient=False):  # m(q) = q_2 - 0.4 (a linear margin: its gradient is exact)
        return (q[2] - 0.4, np.eye(len(q))[2]) if gradient else q[2] - 0.4

    model, pb, Q0 = _problem(margin)
    pb.lo = np.full(Q0.shape[1], 0.39)
    Q = Q0 + 2e-3
    Q[1, 0] = 0.391
    out = pb.corrected(Q, {1}, {(1, 0, -1)})
    assert abs(out[1, 2] - 0.4) < 1e-12 and abs(out[1, 0] - 0.39) < 1e-12
    assert model.position_error_m(out[1], pb.P[1]) < 1e-12


def test_on_bounds_puts_joints_within_rounding_exactly_on_their_limit():
    """A joint 4e-28 past a held value or 1e-13 inside a limit is put exactly on it; one 1e-9 off is left as it is."""
    _, pb, Q0 = _problem()
    n = Q0.shape[1]
    pb.lo, pb.hi, pb.held_at = np.full(n, -1.0), np.full(n, 1.0), np.zeros(n)
    Q = np.zeros((6, n))
    Q[0, 8], Q[1, 2], Q[2, 3] = -4.4e-28, 1.0 - 1e-13, -1.0 + 1e-9
    out = pb.on_bounds(Q, {(0, 8, 0), (1, 2, 1), (2, 3, -1)})
    assert out[0, 8] == 0.0 and out[1, 2] == 1.0 and out[2, 3] == -1.0 + 1e-9
    assert Q[0, 8] == -4.4e-28  # the input is left as it was
