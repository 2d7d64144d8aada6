"""The benchmark peers, checked by an independent numpy D-H forward kinematics.

Each peer is optional: its test is skipped when the package is not installed.
No timing is asserted.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import drake_hyperik.bench._peer_models as peer_models
import drake_hyperik.bench._peers as peers

# Table 1 of the paper: (a, alpha_deg, d) per link, all links 0.02 m.
_TABLE = [
    (0, 90, 0.02),
    (0, -90, 0),
    (0.02, 90, 0),
    (0, -90, 0),
    (0.02, 90, 0),
    (0, -90, 0),
    (0.02, 90, 0),
    (0, -90, 0),
    (0.02, 0, 0),
]
A = np.array([r[0] for r in _TABLE], float)
ALPHA = np.radians([r[1] for r in _TABLE])
D = np.array([r[2] for r in _TABLE], float)
DH = (A, ALPHA, D)
TOL_M = 1e-9
ROT_TOL_DEG = 0.01
N = 50


def fk(Q: np.ndarray) -> np.ndarray:
    """(N, 9) joints -> (N, 4, 4) tip poses; each link Rz(theta) Tz(d) Tx(a) Rx(alpha)."""
    Q = np.atleast_2d(Q)
    T = np.tile(np.eye(4), (len(Q), 1, 1))
    for i in range(len(A)):
        c, s = np.cos(Q[:, i]), np.sin(Q[:, i])
        ca, sa = math.cos(ALPHA[i]), math.sin(ALPHA[i])
        L = np.zeros((len(Q), 4, 4))
        L[:, 0, 0], L[:, 0, 1], L[:, 0, 2], L[:, 0, 3] = c, -s * ca, s * sa, A[i] * c
        L[:, 1, 0], L[:, 1, 1], L[:, 1, 2], L[:, 1, 3] = s, c * ca, -c * sa, A[i] * s
        L[:, 2, 1], L[:, 2, 2], L[:, 2, 3], L[:, 3, 3] = sa, ca, D[i], 1.0
        T = T @ L
    return T


def _problem(seed=0, n=N):
    rng = np.random.default_rng(seed)
    T = fk(rng.uniform(-np.pi, np.pi, (n, 9)))
    starts = rng.uniform(-np.pi, np.pi, (n, 9))
    return T, starts


def _ok(q, T, pose):
    F = fk(q)
    good = np.linalg.norm(F[:, :3, 3] - T[:, :3, 3], axis=1) <= TOL_M
    if pose:
        c = (np.trace(np.swapaxes(F[:, :3, :3], 1, 2) @ T[:, :3, :3], axis1=1, axis2=2) - 1) / 2
        good &= np.degrees(np.arccos(np.clip(c, -1, 1))) <= ROT_TOL_DEG
    return good


_MODULE = {"rtb": "roboticstoolbox", "pinocchio": "pinocchio", "tracik": "pytracik"}
# TRAC-IK stops on wall time (5 ms per call by default): on a loaded CI machine that is a
# speed figure, not accuracy, so the accuracy tests give it a generous budget.
_OPTS = {"tracik": {"timeout_s": 0.1}}


def test_fk_matches_known_pose():
    """The independent D-H FK puts the tip at (80, 0, 20) mm at q = 0."""
    # q = 0: the arm stands along +x after the shoulder at z = l1 (4 links of 0.02 m).
    T = fk(np.zeros((1, 9)))[0]
    np.testing.assert_allclose(T[:3, 3], [0.08, 0.0, 0.02], atol=1e-15)


@pytest.mark.parametrize("name", sorted(_MODULE))
def test_peer_positions_meet_1e_9_m(name):
    """Each installed peer reaches at least 95 % of the position targets within 1e-9 m by the D-H FK."""
    pytest.importorskip(_MODULE[name])
    T, starts = _problem()
    r = peers.run_peer(name, DH, T[:, :3, 3], starts, **_OPTS.get(name, {}))
    assert r.available, r.reason
    assert r.q.shape == (N, 9) and r.times_s.shape == (N,)
    assert r.config
    assert _ok(r.q, T, pose=False).mean() >= 0.95, r.config


@pytest.mark.parametrize("name", sorted(_MODULE))
def test_peer_poses_meet_accuracy(name):
    """Each installed peer reaches at least 95 % of the pose targets within our position and orientation bars."""
    pytest.importorskip(_MODULE[name])
    T, starts = _problem(seed=1, n=20)
    r = peers.run_peer(name, DH, T, starts, **_OPTS.get(name, {}))
    assert _ok(r.q, T, pose=True).mean() >= 0.95, r.config


@pytest.mark.parametrize("name", sorted(_MODULE))
def test_peer_on_urdf_of_the_same_chain(name, tmp_path):
    """The generic URDF entry point: same answers' accuracy, checked by the D-H FK."""
    pytest.importorskip(_MODULE[name])
    path = tmp_path / "arm.urdf"
    path.write_text(peer_models.dh_to_urdf(DH))
    T, starts = _problem(seed=2, n=20)
    r = peers.run_peer(name, peers.UrdfModel(str(path), "tip"), T[:, :3, 3], starts, **_OPTS.get(name, {}))
    assert r.available, r.reason
    assert _ok(r.q, T, pose=False).mean() >= 0.95, r.config


def test_rtb_tol_from_accuracy():
    """The RTB tolerance derived from 1e-9 m implies |e| < 1e-9 m under its 0.5*|e|^2 < tol rule."""
    # RTB stops when 0.5*|e|^2 < tol: the derived tol must imply |e| < 1e-9 m.
    tol = peers.rtb_tol_from_accuracy(TOL_M)
    assert math.sqrt(2 * tol) < TOL_M
    assert math.sqrt(2 * 1e-18) > TOL_M  # the old tol=1e-18 stopped at 1.41e-9 m


def test_rtb_reported_success_is_within_1e_9_m():
    """Every success RTB reports is within 1e-9 m by the D-H FK, and it reports at least 95 %."""
    pytest.importorskip("roboticstoolbox")
    T, starts = _problem(seed=3)
    r = peers.rtb_ik_lm(DH, T[:, :3, 3], starts)
    err = np.linalg.norm(fk(r.q)[:, :3, 3] - T[:, :3, 3], axis=1)
    assert r.reported_success.mean() >= 0.95
    assert np.all(err[r.reported_success] <= TOL_M)
    assert np.all(r.attempts >= 1)


def test_missing_peer_is_reported_not_raised(monkeypatch):
    """A peer whose package cannot be imported comes back unavailable with a reason, never an ImportError."""
    import builtins

    real = builtins.__import__

    def fake(name, *args, **kwargs):
        if name in ("roboticstoolbox", "pinocchio", "pytracik"):
            raise ImportError(f"no {name}")
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", fake)
    T, starts = _problem(n=2)
    for name in _MODULE:
        r = peers.run_peer(name, DH, T[:, :3, 3], starts, **_OPTS.get(name, {}))
        assert not r.available and "ImportError" in r.reason


def _report(n: int = 200) -> None:
    """``python tests/test_peers.py``: success and median ms per target on n targets."""
    T, starts = _problem(seed=0, n=n)
    print(
        f"{n} seeded random reachable targets (FK of U[-pi,pi]^9), starts U[-pi,pi]^9, "
        f"success = |e| <= 1e-9 m by the test's own numpy D-H FK"
    )
    for name in sorted(_MODULE):
        r = peers.run_peer(name, DH, T[:, :3, 3], starts, **_OPTS.get(name, {}))
        if not r.available:
            print(f"{name}: not available ({r.reason})")
            continue
        err = np.linalg.norm(fk(r.q)[:, :3, 3] - T[:, :3, 3], axis=1)
        ok = err <= TOL_M
        att = "" if r.attempts is None else (f", attempts mean {r.attempts.mean():.2f} max {r.attempts.max()}")
        its = "" if r.iterations is None else f", iterations median {np.median(r.iterations):.0f}"
        print(
            f"{r.name:<14} success {100 * ok.mean():6.2f}% (claimed {100 * r.reported_success.mean():.2f}%, "
            f"claimed but > 1e-9 m: {int(np.sum(r.reported_success & ~ok))}), "
            f"median {1e3 * np.median(r.times_s):.3f} ms, p95 {1e3 * np.percentile(r.times_s, 95):.3f} ms, "
            f"max err {err[ok].max():.2e} m{att}{its}"
        )
        print(f"    config: {r.config}")


if __name__ == "__main__":
    _report()


def test_universal_joints_become_revolute_pairs_for_the_peers(tmp_path):
    """The peers' copy of a URDF with drake:joint universal has the same forward kinematics in Drake."""
    from pathlib import Path

    from drake_hyperik.arm._model_arm import build_model_from_file
    from drake_hyperik.arm._model_file import ModelFileSpec
    from drake_hyperik.bench._peer_models import urdf_without_drake_joints

    src = Path(__file__).resolve().parent.parent / "urdf" / "snake_universal.urdf"
    text, count = urdf_without_drake_joints(str(src))
    (tmp_path / "pairs.urdf").write_text(text)
    a = build_model_from_file(ModelFileSpec(src, "tool0"))
    b = build_model_from_file(ModelFileSpec(tmp_path / "pairs.urdf", "tool0"))
    assert count == 6 and a.num_positions == b.num_positions == 13
    for q in np.random.default_rng(0).uniform(-1, 1, (5, 13)):
        assert np.linalg.norm(a.tip_position(q) - b.tip_position(q)) < 1e-15
    assert urdf_without_drake_joints(str(src.parent / "arm7_tool.urdf")) is None


def test_rtb_with_joint_limits_keeps_its_answers_inside_them():
    """rtb ik_LM with joint_limits on (as ours on a limited arm) returns only answers within qlim."""
    pytest.importorskip("roboticstoolbox")
    lim = 1.0
    rng = np.random.default_rng(4)
    Q = rng.uniform(-lim, lim, (10, len(A)))
    T = fk(Q)
    import roboticstoolbox as rtb

    ets = rtb.DHRobot([rtb.RevoluteDH(a=A[i], alpha=ALPHA[i], d=D[i], qlim=[-lim, lim]) for i in range(len(A))]).ets()
    r = peers.rtb_ik_lm(None, T[:, :3, 3], rng.uniform(-lim, lim, (10, len(A))), _ets=ets, joint_limits=True)
    assert "joint_limits=True" in r.config
    assert np.all(np.abs(r.q[r.reported_success]) <= lim + 1e-12)
