"""The compiled Newton pieces of the path programs (ik._chain_newton) on any serial chain.

Each is compared with an independent computation: the chain's own forward
kinematics and Jacobian (``Arm.tip_jacobian``), differences of the Jacobian,
and the waypoint Newton iteration written out in numpy.  No timing is asserted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import drake_hyperik.ik._chain_newton as chain_newton
from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.arm._plant import build_model
from drake_hyperik.ik._fast import pack_chain
from drake_hyperik.ik._solve import random_configurations

URDF = Path(__file__).resolve().parent.parent / "urdf"

_LINK = (
    '<link name="{0}"><inertial><mass value="0.5"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ixz="0" '
    'iyz="0"/></inertial></link>'
)
_JOINT = (
    '<joint name="{0}" type="{1}"><parent link="{2}"/><child link="{3}"/><origin xyz="{4}" rpy="{5}"/>'
    '<axis xyz="{6}"/><limit lower="-2" upper="2" effort="1" velocity="1"/></joint>'
)
_SLIDER_ARM = (
    "<robot name='slider'>"
    + "".join(_LINK.format(n) for n in ("base", "l1", "l2", "l3", "l4"))
    + _JOINT.format("j1", "revolute", "base", "l1", "0 0 0.1", "0 0 0", "0 0 1")
    + _JOINT.format("j2", "prismatic", "l1", "l2", "0.05 0 0.2", "0.3 0 0", "1 0 0")
    + _JOINT.format("j3", "revolute", "l2", "l3", "0.2 0 0", "0 0.4 0", "0 1 0")
    + _JOINT.format("j4", "revolute", "l3", "l4", "0 0.1 0.15", "0 0 0", "0.6 0 0.8")
    + '<link name="tool0"/><joint name="t" type="fixed"><parent link="l4"/><child link="tool0"/>'
    '<origin xyz="0.1 0.02 0" rpy="0 0 0"/></joint></robot>'
)


@pytest.fixture(scope="module")
def models(tmp_path_factory):
    folder = tmp_path_factory.mktemp("slider")
    (folder / "slider.urdf").write_text(_SLIDER_ARM)
    return {
        "paper": build_model(PAPER_ARM),
        "arm7": build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0")),
        "snake": build_model_from_file(ModelFileSpec(URDF / "snake_universal.urdf", tip_frame="tool0")),
        "slider": build_model_from_file(ModelFileSpec(folder / "slider.urdf", tip_frame="tool0")),
    }


def _packed(arm):
    cols = np.array(arm.chain.position_indices, dtype=np.int64)
    geom, _ = pack_chain(arm.chain, arm.q_lower[cols], arm.q_upper[cols])
    return geom, cols


def _kernel_fk(arm, Q):
    geom, cols = _packed(arm)
    p, J = np.zeros((len(Q), 3)), np.zeros((len(Q), 3, Q.shape[1]))
    chain_newton.positions_jacobians(geom, cols, np.ascontiguousarray(Q), p, J)
    return p, J


def test_the_test_arm_has_a_prismatic_axis(models):
    """The slider arm the Hessians are checked on holds a prismatic axis among revolute ones."""
    kinds = [ax.kind for ax in models["slider"].arm.chain.axes]
    assert "prismatic" in kinds and "revolute" in kinds


@pytest.mark.parametrize("name", ["paper", "arm7", "snake", "slider"])
def test_positions_and_jacobians_equal_the_chain(models, name):
    """On 30 random configurations the batched tool positions and Jacobians equal Arm.tip_jacobian's to 1e-12."""
    arm = models[name].arm
    Q = random_configurations(arm, np.random.default_rng(1), 30)
    p, J = _kernel_fk(arm, Q)
    p_ref, J_ref = arm.tip_jacobian(Q)
    assert np.abs(p - p_ref).max() <= 1e-12
    assert np.abs(J - J_ref).max() <= 1e-12


@pytest.mark.parametrize("name", ["paper", "arm7", "snake", "slider"])
def test_position_hessians_equal_differences_of_the_jacobian(models, name):
    """sum_i lambda_i d2E_i/dq2 equals central differences of the kernel's Jacobian to 1e-7 (relative)."""
    arm = models[name].arm
    rng = np.random.default_rng(2)
    Q = random_configurations(arm, rng, 10)
    lam = rng.normal(size=(len(Q), 3))
    geom, cols = _packed(arm)
    H = np.zeros((len(Q), Q.shape[1], Q.shape[1]))
    chain_newton.position_hessians(geom, cols, np.ascontiguousarray(Q), lam, H)
    eps = 1e-6
    for j in range(Q.shape[1]):
        e = np.zeros(Q.shape[1])
        e[j] = eps
        _, Jp = _kernel_fk(arm, Q + e)
        _, Jm = _kernel_fk(arm, Q - e)
        column = np.einsum("kiq,ki->kq", (Jp - Jm) / (2 * eps), lam)  # d/dq_j of lambda . J: row j of H
        assert np.abs(H[:, j, :] - column).max() <= 1e-7 * max(1.0, np.abs(H).max())
    assert np.abs(H - np.transpose(H, (0, 2, 1))).max() <= 1e-15 * max(1.0, np.abs(H).max())


def _reference_newton(arm, P, q_start, max_iterations=30):
    """The waypoint Newton iteration of paths._waypoint_newton written out in numpy (Arm.tip_jacobian)."""
    rows, q_prev = [], np.array(q_start, dtype=float)
    for p in P:
        q = q_prev.copy()
        for _ in range(max_iterations):
            e, J = arm.tip_jacobian(q)
            c, r = e - p, q - q_prev
            dq = J.T @ np.linalg.solve(J @ J.T, J @ r - c) - r
            if np.abs(dq).max() <= 1e-10 and np.linalg.norm(c) <= 1e-13:
                break
            q = q + dq
        else:
            return rows
        rows.append(q)
        q_prev = q
    return rows


@pytest.mark.parametrize("name", ["paper", "arm7"])
def test_kkt_newton_path_equals_the_waypoint_iteration(models, name):
    """Along a 40-waypoint line every row equals the numpy iteration's answer (1e-10 rad) and reaches its waypoint."""
    arm = models[name].arm
    q0 = arm.clip(arm.q_default + 0.3)
    p0 = arm.tip_position(q0)
    P = p0 + np.linspace(0, 1, 40)[:, None] * (0.02 * arm.reach_m * np.array([1.0, -0.5, 0.3]))
    geom, cols = _packed(arm)
    Q, steps = np.zeros((40, arm.num_positions)), np.zeros(40, dtype=np.int64)
    count = chain_newton.kkt_newton_path(geom, cols, arm.q_lower, arm.q_upper, P, q0, Q, steps, 30, 1e-10, 1e-13)
    ref = _reference_newton(arm, P, q0)
    assert count == len(ref) == 40
    assert np.abs(Q - np.array(ref)).max() <= 1e-10
    assert np.abs(arm.tip_position(Q) - P).max() <= 1e-12
    assert steps.max() < 30


def test_kkt_newton_path_stops_at_the_first_waypoint_out_of_reach(models):
    """A path whose sixth waypoint is beyond reach is solved up to it: five rows, each reaching its waypoint."""
    arm = models["paper"].arm
    q0 = np.radians([-29.05, -51.11, 0, 23.76, 0, 57.83, 0, 48.22, 0])
    P = arm.tip_position(q0) + np.linspace(0, 0.002, 10)[:, None] * np.array([1.0, 0.0, 0.0])
    P[5] = arm.shoulder_m + np.array([0.0, 0.0, 2 * arm.reach_m])
    geom, cols = _packed(arm)
    Q, steps = np.zeros((10, arm.num_positions)), np.zeros(10, dtype=np.int64)
    count = chain_newton.kkt_newton_path(geom, cols, arm.q_lower, arm.q_upper, P, q0, Q, steps, 30, 1e-10, 1e-13)
    assert count == 5
    assert np.abs(arm.tip_position(Q[:5]) - P[:5]).max() <= 1e-12
