"""Benchmark peers behind one interface, each at its best and at OUR accuracy.

Every peer solves the same targets from the same starts and is configured so
that when it stops on success its answer already meets our bar:

* position error <= ``tol_m`` (default 1e-9 m = 1e-6 mm);
* for pose targets (4x4), also orientation error <= ``rot_tol_deg``
  (default 0.01 deg).

Each stopping rule is set with a 10 % margin (``MARGIN``), because a peer's own
error may be measured slightly differently from ours.  The benchmark must still
recompute the error of every returned ``q`` with its own forward kinematics;
``PeerResult.reported_success`` is the peer's claim, nothing more.

Peers (each imported inside its function; a missing package gives
``available=False`` and the reason, never an ImportError):

``rtb_ik_lm``
    Robotics Toolbox for Python, C++ ``ETS.ik_LM``.  Its stopping rule (read
    in ``roboticstoolbox/ets/cpp-extensions/ik.cpp``, ``_IK_loop``) is
    ``*E = 0.5 * e.transpose() * We * e; if (*E < tol)`` with ``We =
    diag(mask)``: with mask [1,1,1,0,0,0] that is ``0.5*|e_p|^2 < tol``, so
    ``tol`` is set to ``0.5*(MARGIN*tol_m)^2``.  ``slimit`` restarts from
    random configurations within ``qlim`` (C ``rand()``, seeded here with
    ``srand(seed)``); the number of searches it used is returned as
    ``attempts``.

``pinocchio_dls``
    Pinocchio model (``JointModelRZ`` with fixed placements) and a damped
    least-squares / Levenberg-Marquardt loop in Python on the 3xN (or 6xN)
    ``LOCAL_WORLD_ALIGNED`` frame Jacobian, adaptive damping, random restarts.

``tracik``
    TRAC-IK through ``pytracik``.  ``pytracik.ik`` passes no ``bounds`` (the
    C++ ``CartToJnt(q_init, p_in, q_out, bounds=KDL::Twist::Zero())`` default
    is used), so a position-only task cannot be told to ignore orientation.
    For position targets the URDF gets a zero-offset 3-joint wrist
    (z, y, x revolute) after the tip and the target orientation is the
    identity: the wrist absorbs any orientation without moving the tip, and
    only the arm's joints are returned.  TRAC-IK's test is KDL
    ``Equal(twist, Twist::Zero(), eps)``, per component ``|e_i| < eps``, so
    ``eps = MARGIN*min(tol_m, tol_rad)/sqrt(3)`` bounds the norm.

Models: a D-H table ``(a, alpha, d)`` (standard D-H, each link
``Rz(theta) Tz(d) Tx(a) Rx(alpha)``), or a :class:`UrdfModel` (URDF file, tip
link, optional base link) so benchmarks can run peers on a user's robot.
"""

from __future__ import annotations

import math
import os
import time
from typing import Any, Callable, cast

import numpy as np

from drake_hyperik.bench._peer_dls import dls_target, pin_task, restart_box
from drake_hyperik.bench._peer_models import (
    MARGIN,
    ROT_TOL_DEG,
    TOL_M,
    PeerResult,
    UrdfModel,
    dh_fixed,
    rtb_tol_from_accuracy,
    seed_c_rand,
    split_targets,
    unavailable,
    urdf_without_drake_joints,
    write_temp_urdf,
)
from drake_hyperik.bench._peer_tracik import tracik

# ----------------------------------------------------------------------------- RTB


def rtb_ik_lm(
    dh,
    targets,
    starts,
    *,
    tol_m: float = TOL_M,
    rot_tol_deg: float = ROT_TOL_DEG,
    ilimit: int = 30,
    slimit: int = 100,
    method: str = "wampler",
    k: float = 1e-6,
    seed: int = 0,
    joint_limits: bool = False,
    _ets=None,
    _label: str = "D-H",
) -> PeerResult:
    """Robotics Toolbox C++ ``ETS.ik_LM`` on a ``DHRobot`` of the D-H table.

    Position targets: mask [1,1,1,0,0,0], so E = 0.5*|e_p|^2.  Pose targets:
    mask all ones, E = 0.5*(|e_p|^2 + |e_r|^2): ``tol`` from the tighter of
    ``tol_m`` and the rotation tolerance in rad bounds both.  ``tol =
    0.5*(MARGIN*min)^2``.  Restarts: up to ``slimit`` searches in total, each
    of ``ilimit`` iterations, the first from the given start; ``attempts`` is
    RTB's ``searches``.  ``joint_limits``: reject an answer outside ``qlim``
    (RTB's default; then the next search) -- on when our arm has limits, so both
    solve the same problem; off on the paper's D-H arm, which has none, where
    ``qlim`` = [-pi, pi] only bounds the random restarts.
    """
    name = "rtb ik_LM"
    try:
        import roboticstoolbox as rtb
    except Exception as exc:  # noqa: BLE001 - any import failure means unavailable
        return unavailable(name, exc)
    P, R = split_targets(targets)
    if _ets is None:
        a, alpha, d = (np.asarray(v, dtype=float) for v in dh)
        ets = rtb.DHRobot(
            [rtb.RevoluteDH(a=a[i], alpha=alpha[i], d=d[i], qlim=[-math.pi, math.pi]) for i in range(len(a))]
        ).ets()
    else:
        ets = _ets
    if R is None:
        mask = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
        bound = tol_m
    else:
        mask = np.ones(6)
        bound = min(tol_m, math.radians(rot_tol_deg))
    tol = rtb_tol_from_accuracy(bound)
    starts = np.asarray(starts, dtype=float)
    seed_c_rand(seed)
    N = len(P)
    qs = np.empty((N, ets.n))
    ok = np.zeros(N, bool)
    times = np.empty(N)
    att = np.empty(N, int)
    its = np.empty(N, int)
    for i in range(N):
        T = np.eye(4)
        T[:3, 3] = P[i]
        if R is not None:
            T[:3, :3] = R[i]
        t0 = time.perf_counter()
        sol = ets.ik_LM(
            T,
            q0=starts[i],
            ilimit=ilimit,
            slimit=slimit,
            tol=tol,
            mask=mask,
            joint_limits=joint_limits,
            k=k,
            method=cast(Any, method),
        )  # rtb types it as a Literal
        times[i] = time.perf_counter() - t0
        qs[i] = np.asarray(sol.q, dtype=float)
        ok[i] = bool(sol.success)
        att[i] = int(sol.searches)
        its[i] = int(sol.iterations)
    task = "position (mask 1,1,1,0,0,0)" if R is None else "pose (mask all 1)"
    config = (
        f"rtb {rtb.__version__} C++ ETS.ik_LM on {_label}, {task}, method={method}, k={k}, "
        f"tol={tol:.3g} (0.5*({MARGIN}*{bound:.3g})^2; stop 0.5*e'We e < tol), "
        f"ilimit={ilimit}, slimit={slimit} searches (random restarts in qlim, srand({seed})), "
        f"joint_limits={joint_limits}"
        + (" (answers outside qlim rejected)" if joint_limits else " (the arm has no limits)")
    )
    return PeerResult(name, True, config=config, q=qs, reported_success=ok, times_s=times, attempts=att, iterations=its)


# ----------------------------------------------------------------------------- Pinocchio


def pin_model_from_dh(dh):
    import pinocchio as pin

    a, alpha, d = (np.asarray(v, dtype=float) for v in dh)
    model = pin.Model()
    parent = 0
    placement = pin.SE3.Identity()
    for i in range(len(a)):
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, f"q{i + 1}")
        F = dh_fixed(a[i], alpha[i], d[i])
        placement = pin.SE3(F[:3, :3], F[:3, 3])
    fid = model.addFrame(pin.Frame("tip", parent, 0, placement, pin.FrameType.OP_FRAME))
    return model, fid


def pinocchio_dls(
    dh,
    targets,
    starts,
    *,
    tol_m: float = TOL_M,
    rot_tol_deg: float = ROT_TOL_DEG,
    max_iter: int = 50,
    max_restarts: int = 20,
    damping: float = 1e-6,
    adaptive: bool = False,
    seed: int = 0,
    joint_limits: bool = False,
    _model=None,
    _label: str = "D-H",
) -> PeerResult:
    """Damped least squares (Levenberg-Marquardt) on a Pinocchio model, restarts in [-pi, pi]^n.

    Step ``dq = J^T (J J^T + lam I)^-1 e`` on the 3xn (pose: 6xn, error
    ``[p* - p, log3(R* R^T)]``) ``LOCAL_WORLD_ALIGNED`` frame Jacobian.  With
    ``adaptive`` the damping is ``lam = damping + |e|^2`` (Chan-style: large far
    away, vanishing near the solution so the last steps are Gauss-Newton and
    converge quadratically); the step is accepted only if it lowers |e|,
    otherwise lam *= 10 and retry.  Stop when |e_p| <= MARGIN*tol_m (and
    |e_r| <= MARGIN*tol_rad).  After ``max_iter`` iterations without success,
    restart from a uniform random q (``np.random.default_rng(seed)``), at most
    ``max_restarts`` more starts.  ``joint_limits``: every step is projected
    into the model's limits (where finite), so answers respect them as ours do.
    """
    name = "pinocchio DLS"
    try:
        import pinocchio as pin
    except Exception as exc:  # noqa: BLE001
        return unavailable(name, exc)
    if _model is None:
        model, fid = pin_model_from_dh(dh)
    else:
        model, fid = _model
    if model.nq != model.nv:
        raise NotImplementedError("pinocchio_dls needs nq == nv (no continuous/free joints)")
    P, R = split_targets(targets)
    pose = R is not None
    tol_p = MARGIN * tol_m
    tol_r = MARGIN * math.radians(rot_tol_deg)
    lo, hi = restart_box(model)
    rng = np.random.default_rng(seed)
    starts = np.asarray(starts, dtype=float)
    N, n = len(P), model.nv
    err, jacobian = pin_task(pin, model, fid, P, R)
    box = None
    if joint_limits:
        box = (
            np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.inf),
            np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.inf),
        )
    qs = np.empty((N, n))
    ok = np.zeros(N, bool)
    times = np.empty(N)
    att = np.zeros(N, int)
    its = np.zeros(N, int)
    for i in range(N):
        t0 = time.perf_counter()
        qs[i], ok[i], att[i], its[i] = dls_target(
            lambda x, i=i: err(x, i),
            jacobian,
            starts[i],
            rng=rng,
            lo=lo,
            hi=hi,
            max_restarts=max_restarts,
            tol_p=tol_p,
            tol_r=tol_r,
            max_iter=max_iter,
            damping=damping,
            adaptive=adaptive,
            m=6 if pose else 3,
            box=box,
        )
        times[i] = time.perf_counter() - t0
    task = "position 3xn" if not pose else "pose 6xn (log3 orientation error)"
    config = (
        f"pinocchio {pin.__version__} model of {_label}, Python DLS/LM on {task} "
        f"LOCAL_WORLD_ALIGNED frame Jacobian, lam = {damping:g}"
        f"{' + |e|^2 (adaptive)' if adaptive else ''}, x10 until |e| decreases (<= 8 tries), "
        f"stop |e_p| <= {tol_p:.3g} m"
        + (f", |e_r| <= {tol_r:.3g} rad" if pose else "")
        + f", max_iter={max_iter} per start, up to {max_restarts} random restarts "
        f"(uniform in [-pi, pi], default_rng({seed})), joint limits "
        + ("on (each step projected into them)" if joint_limits else "off (the arm has none)")
    )
    return PeerResult(name, True, config=config, q=qs, reported_success=ok, times_s=times, attempts=att, iterations=its)


PEERS: dict[str, Callable[..., PeerResult]] = {
    "rtb": rtb_ik_lm,
    "pinocchio": pinocchio_dls,
    "tracik": tracik,
}


def run_peer(name: str, model, targets, starts, **options) -> PeerResult:
    """Run peer ``name`` ("rtb", "pinocchio", "tracik") on a D-H table or a :class:`UrdfModel`.

    ``model``: ``(a, alpha, d)`` arrays, or ``UrdfModel(path, tip, base=None)``
    (rtb: ``URDF_read`` + ``rtb.Robot`` (``Robot.URDF`` on older rtb) then ``robot.ets(start=base, end=tip)``;
    pinocchio: ``pin.buildModelFromUrdf`` and the tip frame; tracik: the file
    file, with the zero-offset wrist appended after the tip for position
    targets).  ``targets``: (N,3) positions or (N,4,4)
    poses; ``starts``: (N, n).  ``options`` go to the peer function.
    """
    if name not in PEERS:
        raise ValueError(f"unknown peer {name!r}; choose from {sorted(PEERS)}")
    if not isinstance(model, UrdfModel):
        return PEERS[name](model, targets, starts, **options)
    label = f"URDF {os.path.basename(model.path)} -> {model.tip}"
    converted = urdf_without_drake_joints(model.path)
    if converted is None:
        return _run_urdf_peer(name, model, label, targets, starts, **options)
    # Drake's universal joints, which the peers' parsers do not read, as revolute x-y pairs.
    tmp = write_temp_urdf(converted[0])
    try:
        return _run_urdf_peer(
            name,
            UrdfModel(tmp, model.tip, model.base),
            f"{label} ({converted[1]} drake:joint universal as revolute x-y pairs, +-pi)",
            targets,
            starts,
            **options,
        )
    finally:
        os.unlink(tmp)


def _run_urdf_peer(name: str, model: UrdfModel, label: str, targets, starts, **options) -> PeerResult:
    """``run_peer`` on a URDF every peer can parse."""
    if name == "rtb":
        try:
            import roboticstoolbox as rtb
        except Exception as exc:  # noqa: BLE001
            return unavailable("rtb ik_LM", exc)
        try:  # rtb >= 1.5: Robot.URDF is deprecated in favour of URDF_read + Robot
            from roboticstoolbox.models.URDF.URDFRobot import URDF_read

            links, rname, _ = URDF_read(os.path.abspath(model.path))
            robot = rtb.Robot(links, name=rname)
        except ImportError:
            robot = rtb.Robot.URDF(os.path.abspath(model.path))
        ets = robot.ets(start=model.base, end=model.tip) if model.base else robot.ets(end=model.tip)
        return rtb_ik_lm(None, targets, starts, _ets=ets, _label=label, **options)
    if name == "pinocchio":
        try:
            import pinocchio as pin
        except Exception as exc:  # noqa: BLE001
            return unavailable("pinocchio DLS", exc)
        pm = pin.buildModelFromUrdf(model.path)
        if not pm.existFrame(model.tip):
            raise ValueError(f"{model.path}: no frame {model.tip!r}")
        return pinocchio_dls(None, targets, starts, _model=(pm, pm.getFrameId(model.tip)), _label=label, **options)
    return tracik(None, targets, starts, _urdf=model, _label=label, **options)
