"""``hyperik bench ik``: success rate and solve time per solver, beside a peer.

On N seeded random reachable targets (forward kinematics of uniform random
configurations), each solver is run from seeded random starts; success is
verified (error <= 1e-6 mm recomputed by Drake forward kinematics).  The
peer, when installed (``pip install -e '.[bench]'``), is Robotics Toolbox's
C++ ``ik_LM`` on the same D-H model, targets and starts, in the same run, so
the ratios mean something on a shared, noisy machine.  Then the paper's
multi-start case: 10 distinct solutions of (18, 18, 20) mm.  The batched
solver (``solve_ik_batch``) is timed as its wall time divided by the number of
targets: a throughput figure, beside the per-call latency of the others.
"""

from __future__ import annotations

import time

import numpy as np

from drake_hyperik.arm.kinematics import PAPER_ARM, dh_table, ee_position
from drake_hyperik.arm.plant import build_model
from drake_hyperik.ik.batch import solve_ik_batch
from drake_hyperik.ik.multistart import MultiStartOptions, multistart
from drake_hyperik.ik.program import IkOptions, build_ik
from drake_hyperik.ik.solve import random_configurations, solve_ik

__all__ = ["bench_ik", "peer_ik_lm"]

TOL_M = 1e-9


def _row(name, ok, n, times, errs):
    t = np.asarray(times) * 1e3
    e = np.asarray(errs) * 1e3
    return (f"{name:<26} {100 * ok / n:7.2f}% {np.median(t):11.3f} {np.percentile(t, 95):9.3f} "
            f"{np.median(e):12.2e} {np.max(e):10.2e}")


def peer_ik_lm(targets: np.ndarray, starts: np.ndarray):
    """Robotics Toolbox ``ik_LM`` (C++) on the paper's D-H model, or None if not installed.

    Returns:
        ``(q, times)``: the joints it returned and the wall time of each call.
    """
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    a, alpha, d = dh_table(PAPER_ARM)
    ets = rtb.DHRobot([rtb.RevoluteDH(a=a[i], alpha=alpha[i], d=d[i]) for i in range(len(a))]).ets()
    mask = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
    qs, times = [], []
    for p, q0 in zip(targets, starts):
        T = np.eye(4)
        T[:3, 3] = p
        t0 = time.perf_counter()
        sol = ets.ik_LM(T, q0=q0, ilimit=100, slimit=100, tol=1e-18, mask=mask, joint_limits=False)
        times.append(time.perf_counter() - t0)
        qs.append(np.asarray(sol.q, dtype=float))
    return np.array(qs), times


def bench_ik(*, targets: int = 1000, seed: int = 0, peer: bool = True) -> int:
    """Print success rate and median/p95 solve time per solver; returns 0."""
    rng = np.random.default_rng(seed)
    model = build_model(PAPER_ARM)
    P = ee_position(PAPER_ARM, random_configurations(PAPER_ARM, rng, targets))
    starts = random_configurations(PAPER_ARM, rng, targets)
    print(f"hyperik bench ik: {targets} random reachable targets, 9-DOF paper arm, seed {seed}")
    print("success = error <= 1e-6 mm recomputed by Drake FK; times per target (restarts included)\n")
    print(f"{'method':<26} {'success':>8} {'median ms':>11} {'p95 ms':>9} {'median err mm':>13} {'max err mm':>10}")
    medians = {}
    for solver, share in (("snopt", 1.0), ("ipopt", 0.2), ("nelder-mead", 0.2)):
        n = max(1, int(targets * share))
        options = IkOptions(solver=solver)
        program = build_ik(model, options)
        ok, times, errs = 0, [], []
        for i in range(n):
            r = solve_ik(model, P[i], options=options, program=program, seed=seed + i, q_seed=starts[i])
            ok += r.success
            times.append(r.solve_time_s)
            errs.append(r.error_m)
        medians[solver] = float(np.median(times))
        print(_row(f"drake {solver}" + ("" if n == targets else f" ({n})"), ok, n, times, errs))
    # Throughput: every target in one vectorised batch, verified by Drake FK.
    t0 = time.perf_counter()
    batch = solve_ik_batch(model, P, seed=seed, q_starts=starts)
    wall = time.perf_counter() - t0
    share = [wall / targets] * targets
    medians["batch"] = wall / targets
    fell_back = sum(r.solver != "batch-lm" for r in batch)
    print(_row("drake_hyperik batch LM", sum(r.success for r in batch), targets, share,
               [r.error_m for r in batch]) + f"  (wall / targets; {fell_back} fell back to snopt)")
    if peer:
        out = peer_ik_lm(P, starts)
        if out is None:
            print(f"{'rtb ik_LM (peer)':<26} not installed: pip install -e '.[bench]'")
        else:
            q, times = out
            errs = np.linalg.norm(ee_position(PAPER_ARM, q) - P, axis=1)
            ok = int(np.sum(errs <= TOL_M))
            medians["peer"] = float(np.median(times))
            print(_row("rtb ik_LM C++ (peer)", ok, targets, times, errs) + "  (one attempt, no restarts)")
            print(f"\nmedian time ratio drake snopt / rtb ik_LM: {medians['snopt'] / medians['peer']:.1f}")
            print(f"time per target ratio batch LM / rtb ik_LM: {medians['batch'] / medians['peer']:.2f}")
    print(f"median time ratio nelder-mead / snopt: {medians['nelder-mead'] / medians['snopt']:.1f}")
    print(f"paper (MATLAB, Nelder-Mead): ~10 s per IK -> speed-up of drake snopt: "
          f"{10.0 / medians['snopt']:,.0f}x, of drake nelder-mead: {10.0 / medians['nelder-mead']:,.0f}x")

    # The paper's multi-start case (Table 6): 10 starts at (18, 18, 20) mm.
    p = np.array([0.018, 0.018, 0.02])
    print("\nmulti-start, (18, 18, 20) mm, 10 starts (paper: 10 distinct solutions in ~45 s)")
    print(f"{'local solver':<14} {'distinct':>8} {'all verified':>12} {'time ms':>9} {'vs paper':>10}")
    for local in ("snopt", "nelder-mead"):
        times, counts, verified = [], [], True
        for k in range(5):
            ms = multistart(model, p, options=MultiStartOptions(starts=10, local_solver=local), seed=seed + k)
            times.append(ms.elapsed_s)
            counts.append(len(ms.solutions))
            verified &= all(np.linalg.norm(ee_position(PAPER_ARM, s.q) - p) <= TOL_M for s in ms.solutions)
        t = float(np.median(times))
        print(f"{local:<14} {min(counts):>8} {str(verified):>12} {t * 1e3:9.1f} {45.0 / t:9,.0f}x"
              f"   (median of 5 seeds; fewest distinct {min(counts)})")
    return 0
