"""``bench_scale``: one-IK latency at 9, 17, 33 and 65 DOF, and batch throughput, beside the peers.

Workloads (issue 10):

* W1 -- one position IK of the paper's 9-DOF arm to 1e-6 mm; target: the
  fast solver at or below the fastest peer.
* W1b -- many 9-DOF targets at once; target: <= 5 us per target, Drake
  verification included (beside it, Drake FK alone per call: ``bench._batch``).
* W6 -- one IK of generated arms of 17, 33 and 65 DOF; target: <= 2 ms at 65 DOF.
* W7 -- one IK among 1, 10, 50, 100 and 200 small spheres (``bench._obstacles``);
  target: 200 spheres <= 2 x the time of 1.

Every method gets the same seeded random reachable targets (D-H forward
kinematics of uniform random configurations) and the same starts, in the same
run, so the ratios mean something on a shared, noisy machine; only ratios and
medians are printed, nothing is asserted about time.  Success is verified for
every method alike: the position error recomputed by Drake forward kinematics
from the returned joints is at most 1e-9 m (1e-6 mm).  Our times are wall
times around the whole call (restarts, Drake verification and result
included); the peers' are their own per-call times (``bench._peers``, each
stopping at 0.9 x our tolerance).
"""

from __future__ import annotations

import time

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec, dh_table, tip_position
from drake_hyperik.arm._plant import build_model
from drake_hyperik.bench._batch import BATCH_TARGET_S, best_of, measure_batch
from drake_hyperik.bench._obstacles import obstacle_sweep
from drake_hyperik.bench._peers import run_peer
from drake_hyperik.ik._batch import solve_ik_batch
from drake_hyperik.ik._batch_fast import solve_ik_batch_fast
from drake_hyperik.ik._fast import solve_ik_fast
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import random_configurations, solve_ik
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._tasks import line_path
from drake_hyperik.units import M_TO_MM

TOL_M = 1e-9
PEER_LABELS = {"rtb": "rtb ik_LM C++", "tracik": "trac-ik", "pinocchio": "pinocchio DLS"}


def _verified(model, Q, P) -> np.ndarray:
    """Drake-FK errors (m) of each returned configuration."""
    return np.array([model.position_error_m(q, p) for q, p in zip(Q, P)])


def _ours(model, P, S, seed, method, program=None):
    times, Q = np.empty(len(P)), np.empty_like(S)
    for i in range(len(P)):
        t0 = time.perf_counter()
        if method == "lm":
            r = solve_ik_fast(model, P[i], q_seed=S[i], seed=seed + i)
        elif method == "auto":
            r = solve_ik(model, P[i], q_seed=S[i], seed=seed + i)
        else:
            r = solve_ik(model, P[i], q_seed=S[i], seed=seed + i, program=program)
        times[i] = time.perf_counter() - t0
        Q[i] = r.q
    return Q, times


def _line(label, errs, times):
    ok = np.mean(errs <= TOL_M) * 100
    return (
        f"  {label:<24} {ok:7.1f}% {np.median(times) * 1e3:11.4f} {np.percentile(times, 95) * 1e3:9.4f}"
        f" {np.max(errs) * M_TO_MM:11.2e}"
    )


def _case(arm, n_targets, seed, peers, snopt_share):
    """Medians (s) per method on one arm; prints a row each."""
    model = build_model(arm)
    rng = np.random.default_rng(seed)
    P = tip_position(arm, random_configurations(arm, rng, n_targets))
    S = random_configurations(arm, rng, n_targets)
    solve_ik_fast(model, P[0], q_seed=S[0])  # first call: numba loads its cache / compiles
    print(f"\n{arm.num_positions} DOF ({arm.modules} universal joints), {n_targets} targets, seed {seed}")
    print(f"  {'method':<24} {'success':>8} {'median ms':>11} {'p95 ms':>9} {'max err mm':>11}")
    med = {}
    Q, t = _ours(model, P, S, seed, "lm")
    med["lm"] = float(np.median(t))
    print(_line(f"solve_ik_fast ({chain_kernel.BACKEND})", _verified(model, Q, P), t))
    Q, t = _ours(model, P, S, seed, "auto")
    med["auto"] = float(np.median(t))
    print(_line("solve_ik (default auto)", _verified(model, Q, P), t))
    k = max(10, int(n_targets * snopt_share))
    program = build_ik(model, IkOptions(solver="snopt"))
    Q, t = _ours(model, P[:k], S[:k], seed, "snopt", program)
    med["snopt"] = float(np.median(t))
    print(_line(f"solve_ik snopt ({k})", _verified(model, Q, P[:k]), t))
    for name in peers:
        options = {"joint_limits": bool(model.arm.has_limits), **({} if name == "tracik" else {"seed": seed})}
        print(f"  peer {PEER_LABELS[name]}: {run_peer(name, dh_table(arm), P[:0], S[:0], **options).config}")
    for name in peers:
        options = {"joint_limits": bool(model.arm.has_limits), **({} if name == "tracik" else {"seed": seed})}
        res = run_peer(name, dh_table(arm), P, S, **options)
        if not res.available:
            print(f"  {PEER_LABELS[name]:<24} not available: {res.reason}")
            continue
        med[name] = float(np.median(res.times_s))
        print(_line(PEER_LABELS[name], _verified(model, res.q, P), res.times_s))
    return med


def _verdict(ok: bool, text: str) -> str:
    return f"  [{'met' if ok else 'missed'}] {text}"


def _batch_walls(solve, model, P, S, seed, size, rounds):
    """Per-target wall times (s) of ``solve`` on consecutive sub-batches of ``size`` targets, ``rounds`` times."""
    walls, results = [], []
    for _ in range(rounds):
        results = []
        for k in range(0, len(P), size):
            t0 = time.perf_counter()
            results += solve(model, P[k : k + size], seed=seed + k, q_starts=S[k : k + size])
            walls.append((time.perf_counter() - t0) / len(P[k : k + size]))
    return np.array(walls), results


def _batch(n_targets, seed, size=250, rounds=5):
    """W1b: us per verified target of the arrays path (``bench._batch``), and of the two list forms.

    The list forms' figure is the median over sub-batches of ``size`` targets
    (``rounds`` passes over all targets): one long wall time is at the mercy of
    the shared machine's load.
    """
    arm = PAPER_ARM
    model = build_model(arm)
    rng = np.random.default_rng(seed)
    P = tip_position(arm, random_configurations(arm, rng, n_targets))
    S = random_configurations(arm, rng, n_targets)
    print(f"\nW1b batch, 9 DOF, {n_targets} targets, seed {seed}")
    print("  solve_batch (arrays: LM, restarts, Drake FK of every answer; median of passes):")
    arrays = measure_batch("solve_batch", model, P, S, seed=seed, passes=rounds)
    for b in arrays:
        print(b.line())
    solve_ik_batch_fast(model, P[:2], q_starts=S[:2])  # warm (numba cache)
    print(f"  list forms (one IkResult per target), in batches of {size}: median and min over {rounds} passes")
    out = []
    for label, solve, r in (
        ("solve_ik_batch_fast", solve_ik_batch_fast, rounds),
        ("solve_ik_batch", solve_ik_batch, max(1, rounds // 2)),
    ):
        walls, results = _batch_walls(solve, model, P, S, seed, size, r)
        ok = np.mean(_verified(model, [x.q for x in results], P) <= TOL_M) * 100
        out.append(float(np.median(walls)))
        print(f"  {label:<28} {ok:6.1f}%  {np.median(walls) * 1e6:8.2f} us/target  (min {walls.min() * 1e6:.2f})")
    return best_of(arrays), out[0]


def _path_scale(seed: int) -> str:
    """W6 paths: 100-waypoint redundancy resolution at 9 and 65 DOF (median of 3), verified by Drake FK."""
    print("\nW6 paths: a 100-waypoint line (20, 20, 10 mm) from a bent home, redundancy resolution (Eqs. 7-8)")
    print(f"  {'DOF':>4} {'solved':>8} {'max err mm':>11} {'median ms':>10}")
    med = {}
    for modules in (4, 32):
        arm = ArmSpec.uniform(modules, 0.02, 0.002)
        model = build_model(arm)
        q0 = np.full(arm.num_positions, 0.15)
        p0 = tip_position(arm, q0)
        path = line_path(p0, p0 + np.array([-0.02, 0.02, -0.01]), 100)
        solve_path(model, path, q_home=q0, seed=seed)  # warm-up: the compiled kernel, the program
        times, sol = [], None
        for s in range(3):
            t0 = time.perf_counter()
            sol = solve_path(model, path, q_home=q0, seed=seed + s)
            times.append(time.perf_counter() - t0)
        assert sol is not None
        errs = [model.position_error_m(q, w) for q, w in zip(sol.q, path.waypoints_m)]
        ok = sol.complete and max(errs) <= TOL_M
        med[arm.num_positions] = (float(np.median(times)), ok)
        print(
            f"  {arm.num_positions:>4} {sol.num_solved:>4}/100 {max(errs) * 1e3:11.2e} {med[arm.num_positions][0] * 1e3:10.1f}"
        )
    t65, ok65 = med[65]
    return _verdict(
        ok65 and t65 <= 0.1,
        f"W6 path 65 DOF: 100 waypoints in {t65 * 1e3:.1f} ms, all verified: {ok65} (target <= 100 ms)",
    )


def bench_scale(*, targets: int = 200, seed: int = 0, batch_targets: int = 2000) -> int:
    """Print W1, W1b, W6 and W7 medians, success rates and ratios with [met]/[missed]; returns 0."""
    print("bench_scale: one-IK latency vs DOF and batch throughput; success = Drake-FK error <= 1e-6 mm")
    print(f"kernel backend: {chain_kernel.BACKEND}; times: ours around the whole call, peers' per call")
    verdicts = []
    w1 = _case(PAPER_ARM, targets, seed, ("rtb", "tracik", "pinocchio"), 0.5)
    peers = {k: v for k, v in w1.items() if k in PEER_LABELS}
    if peers:
        fastest = min(peers, key=peers.__getitem__)
        verdicts.append(
            _verdict(
                w1["auto"] <= 0.5 * peers[fastest],
                f"W1 9 DOF: solve_ik (default auto) {w1['auto'] * 1e3:.4f} ms <= 0.5 x fastest peer "
                f"{PEER_LABELS[fastest]} {peers[fastest] * 1e3:.4f} ms "
                f"(ratio {w1['auto'] / peers[fastest]:.2f})",
            )
        )
        verdicts.append(
            _verdict(
                w1["lm"] <= peers[fastest],
                f"W1 9 DOF: solve_ik_fast {w1['lm'] * 1e3:.4f} ms vs fastest peer "
                f"{PEER_LABELS[fastest]} {peers[fastest] * 1e3:.4f} ms "
                f"(ratio {w1['lm'] / peers[fastest]:.2f}); vs snopt {w1['snopt'] / w1['lm']:.0f}x faster",
            )
        )
    else:
        verdicts.append("  [n/a] W1 9 DOF: no peer installed (pip install -e '.[bench]')")
    arrays, listed_s = _batch(batch_targets, seed)
    verdicts.append(
        _verdict(
            arrays.per_target_s <= BATCH_TARGET_S and arrays.claimed_bad == 0,
            f"W1b batch: {arrays.label} {arrays.per_target_s * 1e6:.2f} us/target <= "
            f"{BATCH_TARGET_S * 1e6:.0f} us, verified (alone: LM {arrays.kernel_s * 1e6:.2f}, Drake FK "
            f"{arrays.floor_s * 1e6:.2f} us per call; as IkResult list {listed_s * 1e6:.2f} us)",
        )
    )
    for modules in (8, 16, 32):
        arm = ArmSpec.uniform(modules)
        med = _case(arm, max(20, targets // 4), seed, ("rtb",), 0.5)
        text = (
            f"W6 {arm.num_positions} DOF: solve_ik_fast {med['lm'] * 1e3:.4f} ms, solve_ik (auto) "
            f"{med['auto'] * 1e3:.4f} ms; "
            f"snopt {med['snopt'] * 1e3:.3f} ms (ratio {med['snopt'] / med['lm']:.0f}x)"
        )
        if "rtb" in med:
            text += f"; rtb {med['rtb'] * 1e3:.4f} ms (ratio fast/rtb {med['lm'] / med['rtb']:.2f})"
        verdicts.append(_verdict(med["lm"] <= 2e-3, text + " (target <= 2 ms)"))
        if arm.num_positions == 65:
            verdicts.append(
                _verdict(
                    med["auto"] <= 0.2e-3,
                    f"W6 65 DOF one IK (solve_ik, default auto): {med['auto'] * 1e3:.4f} ms (target <= 0.2 ms)",
                )
            )
    verdicts.append(obstacle_sweep(targets=max(5, targets // 20), seed=seed)[1])
    verdicts.append(_path_scale(seed))
    print("\nverdicts")
    print("\n".join(verdicts))
    return 0
