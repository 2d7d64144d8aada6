"""The TRAC-IK peer (``pytracik``) at our accuracy: see ``bench._peers`` for its configuration."""

from __future__ import annotations

import math
import os
import time

import numpy as np

from drake_hyperik.bench._peer_models import (
    MARGIN,
    ROT_TOL_DEG,
    TOL_M,
    PeerResult,
    UrdfModel,
    dh_to_urdf,
    quat_wxyz,
    split_targets,
    unavailable,
    urdf_root_link,
    urdf_with_wrist,
    write_temp_urdf,
)


def _tracik_solver(pytracik, dh, _urdf, *, pose, limit, timeout_s, eps, solve_type):
    """``tracik``'s ``(TRAC_IK solver, its joints, the arm's joints, wrist added)``, wrist if position."""
    tmp = None
    wrist = not pose
    if _urdf is None:
        tmp = write_temp_urdf(dh_to_urdf(dh, lower=-limit, upper=limit, wrist=wrist))
        path, base, tip = tmp, "link0", ("wrist_tip" if wrist else "tip")
        n_arm = len(np.asarray(dh[0]))
    else:
        base = _urdf.base or urdf_root_link(_urdf.path)
        if wrist:
            tmp = write_temp_urdf(urdf_with_wrist(_urdf.path, _urdf.tip))
            path, tip = tmp, "peer_wrist_tip"
        else:
            path, tip = _urdf.path, _urdf.tip
        n_arm = None
    st = {
        "Speed": pytracik.SolveType.Speed,
        "Distance": pytracik.SolveType.Distance,
        "Manip1": pytracik.SolveType.Manip1,
        "Manip2": pytracik.SolveType.Manip2,
    }[solve_type]
    try:
        with open(path) as f:
            text = f.read()
        solver = pytracik.TRAC_IK(base, tip, text, timeout_s, eps, st)
    finally:
        if tmp is not None:
            os.unlink(tmp)
    n = pytracik.get_num_joints(solver)
    n_arm = n - 3 if wrist else n if n_arm is None else n_arm
    return solver, n, n_arm, wrist


def tracik(
    dh,
    targets,
    starts,
    *,
    tol_m: float = TOL_M,
    rot_tol_deg: float = ROT_TOL_DEG,
    timeout_s: float = 0.005,
    solve_type: str = "Speed",
    limit: float = math.pi,
    joint_limits: bool = True,
    _urdf: UrdfModel | None = None,
    _label: str = "D-H",
) -> PeerResult:
    """TRAC-IK (``pytracik``): KDL Newton with random restarts || NLopt SQP, first success wins.

    ``pytracik.ik(solver, seed, x, y, z, qx, qy, qz, qw)`` exposes no
    ``bounds`` (per-axis tolerances of the C++ ``CartToJnt``), so every call
    is a full-pose task with zero tolerance bounds.  (``TRAC_IK.cart_to_jnt``
    is bound with a ``KDL::Twist`` bounds argument, but pytracik 0.0.3 binds
    no KDL types, so it cannot be called from Python: TypeError.)  Position targets: the
    D-H URDF gets a zero-offset z-y-x wrist after the tip (3 dummy joints that
    move orientation but not the tip point) and the target orientation is
    identity; the dummy joints are dropped from ``q``.  TRAC-IK's success
    test is KDL ``Equal(twist, 0, eps)``: each of the 6 components < eps, so
    ``eps = MARGIN*min(tol_m, tol_rad)/sqrt(3)`` makes |e_p| < MARGIN*tol_m.
    The wrist's orientation error is also held to eps rad (it costs the solver
    little: those joints decouple).  Joint limits [-``limit``, ``limit``]
    (TRAC-IK needs finite limits for its random restarts; the default pi is
    the box the other peers restart in, and every target of a [-pi, pi]^n
    sample has a solution inside; 2 pi measured no better).  Measured on the
    paper arm: ``solve_type="Distance"`` always spends the whole timeout, so
    ``Speed`` (first solution) is the fair setting.  ``timeout_s`` is TRAC-IK's own time budget per call; its
    restart count is not exposed.  ``joint_limits`` is accepted for the common
    interface: TRAC-IK always keeps the URDF's limits.
    """
    name = "TRAC-IK"
    try:
        import pytracik
    except Exception as exc:  # noqa: BLE001
        return unavailable(name, exc)
    P, R = split_targets(targets)
    pose = R is not None
    starts = np.asarray(starts, dtype=float)
    eps = MARGIN * min(tol_m, math.radians(rot_tol_deg)) / math.sqrt(3.0)
    solver, n, n_arm, wrist = _tracik_solver(
        pytracik, dh, _urdf, pose=pose, limit=limit, timeout_s=timeout_s, eps=eps, solve_type=solve_type
    )
    N = len(P)
    qs = np.empty((N, n_arm))
    ok = np.zeros(N, bool)
    times = np.empty(N)
    for i in range(N):
        seed_q = np.zeros(n)
        seed_q[:n_arm] = starts[i]
        if pose:
            assert R is not None
            qw, qx, qy, qz = quat_wxyz(R[i])
        else:
            qw, qx, qy, qz = 1.0, 0.0, 0.0, 0.0
        t0 = time.perf_counter()
        r = pytracik.ik(solver, seed_q, P[i][0], P[i][1], P[i][2], qx, qy, qz, qw)
        times[i] = time.perf_counter() - t0
        ok[i] = r[0] >= 0  # r[0] = (float)CartToJnt(...): >= 0 solved, < 0 failed
        qs[i] = np.asarray(r[1 : 1 + n_arm]) if ok[i] else starts[i]
    task = "position: zero-offset z-y-x wrist, identity orientation target" if wrist else "pose"
    config = (
        f"pytracik TRAC-IK on {_label} ({n} joints, {task}), solve_type={solve_type}, "
        f"eps={eps:.3g} per twist component ({MARGIN}*{min(tol_m, math.radians(rot_tol_deg)):.3g}"
        f"/sqrt 3), timeout={timeout_s * 1e3:g} ms per call, no bounds (not exposed), "
        + (f"joint limits +-{limit:.4g}" if _urdf is None else "joint limits from the URDF (always on)")
    )
    return PeerResult(name, True, config=config, q=qs, reported_success=ok, times_s=times)


# ----------------------------------------------------------------------------- generic entry
