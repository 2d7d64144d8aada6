"""``hyperik bench ik --model FILE --tip-frame NAME``: IK of a user's arm beside the peers, same accuracy.

On N seeded random reachable targets of the model (forward kinematics of
uniform random configurations within its limits), our solvers (Levenberg-
Marquardt on the chain kernel, ``solve_ik_fast`` and ``solve_pose_ik_fast``;
SNOPT on the position constraint; SNOPT on position + orientation constraints
for poses) and every installed peer on the same URDF, targets and starts; success is
recomputed by Drake FK for everyone: position error <= 1e-6 mm and, for poses,
orientation error <= 0.01 degree.  Times are per target, restarts included.
A missed speed target is printed, never fails the command; a claimed success
of ours that does not verify does.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from pydrake.math import RotationMatrix

from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.bench._batch import BATCH_TARGET_S, best_of, measure_batch
from drake_hyperik.bench._peer_models import ROT_TOL_DEG, TOL_M, UrdfModel
from drake_hyperik.bench._peers import PEERS, run_peer
from drake_hyperik.errors import InputError
from drake_hyperik.ik._fast import solve_ik_fast
from drake_hyperik.ik._fast_pose import solve_pose_ik_fast
from drake_hyperik.ik._pose import PoseTarget, orientation_error_rad, solve_pose_ik
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import solve_ik


def _random_q(model, rng, count: int) -> np.ndarray:
    lo = np.where(np.isfinite(model.arm.q_lower), model.arm.q_lower, -math.pi)
    hi = np.where(np.isfinite(model.arm.q_upper), model.arm.q_upper, math.pi)
    return rng.uniform(lo, hi, size=(count, len(lo)))


def _pose(model, q) -> tuple[np.ndarray, RotationMatrix]:
    model.plant.SetPositions(model.plant_context, np.asarray(q, dtype=float))
    X = model.tip.CalcPoseInWorld(model.plant_context)
    return X.translation().copy(), X.rotation()


def _errors(model, Q, P, R=None) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and orientation (rad) errors by Drake FK of each row of Q."""
    pos, rot = [], []
    for k, q in enumerate(Q):
        p, Rq = _pose(model, q)
        pos.append(float(np.linalg.norm(p - P[k])))
        rot.append(orientation_error_rad(Rq, R[k]) if R is not None else 0.0)
    return np.array(pos), np.array(rot)


def _row(name, pos_err, rot_err, times, note="", inside=None) -> str:
    ok = (pos_err <= TOL_M) & (rot_err <= math.radians(ROT_TOL_DEG) + 1e-12)
    if inside is not None:
        ok &= inside
    t = np.asarray(times) * 1e3
    return (
        f"{name:<32} {int(ok.sum()):>5}/{len(ok):<5} {100 * ok.mean():7.2f}% {np.median(t):10.4f} "
        f"{np.percentile(t, 95):9.4f} {np.max(pos_err) * 1e3:11.2e} {math.degrees(np.max(rot_err)):10.2e}  {note}"
    )


def _ours_lm(model, P, R, starts, seed: int):
    """The chain-kernel LM on positions and poses, from the shared starts."""
    pos = [solve_ik_fast(model, P[i], seed=seed + i, q_seed=starts[i], tolerance_m=TOL_M) for i in range(len(P))]
    poses = [
        solve_pose_ik_fast(
            model, PoseTarget(P[i], R[i], math.radians(ROT_TOL_DEG)), seed=seed + i, q_seed=starts[i], tolerance_m=TOL_M
        )
        for i in range(len(P))
    ]
    return pos, poses


def _warm_up(model, P, R, starts) -> None:
    """Load the compiled kernel (numba) once, so no row's times carry it."""
    solve_ik_fast(model, P[0], q_seed=starts[0])
    solve_pose_ik_fast(model, PoseTarget(P[0], R[0], math.radians(ROT_TOL_DEG)), q_seed=starts[0])
    solve_ik(model, P[0], q_seed=starts[0])


def _ours(model, P, R, starts, seed: int, solver: str = "snopt"):
    """``solve_ik`` and ``solve_pose_ik`` with ``solver`` (``auto``: the default), from the shared starts."""
    options = IkOptions(solver=solver)
    program = build_ik(model, options)
    pos = [
        solve_ik(model, P[i], options=options, program=program, seed=seed + i, q_seed=starts[i]) for i in range(len(P))
    ]
    poses = [
        solve_pose_ik(
            model, PoseTarget(P[i], R[i], math.radians(ROT_TOL_DEG)), options=options, seed=seed + i, q_seed=starts[i]
        )
        for i in range(len(P))
    ]
    return pos, poses


def _ours_auto(model, P, R, starts, seed: int):
    return _ours(model, P, R, starts, seed, "auto")


def _within_limits(model, Q) -> np.ndarray:
    """Per row of Q: inside the arm's joint limits (slack 1e-12 rad)."""
    Q = np.asarray(Q, dtype=float)
    return np.all((Q >= model.arm.q_lower - 1e-12) & (Q <= model.arm.q_upper + 1e-12), axis=1)


def bench_model_ik(
    model_file: str | Path,
    tip_frame: str,
    *,
    base_frame: str | None = None,
    package_paths: dict | None = None,
    targets: int = 200,
    seed: int = 0,
    peer: bool = True,
) -> int:
    """Print success and time per target of ours and the peers on a user's model; returns 0 or 1 (verification)."""
    if targets < 1:
        raise InputError("--targets", targets, "must be >= 1")
    spec = ModelFileSpec(Path(model_file), tip_frame, package_paths=dict(package_paths or {}), base_frame=base_frame)
    model = build_model_from_file(spec)
    rng = np.random.default_rng(seed)
    Q_true = _random_q(model, rng, targets)
    starts = _random_q(model, rng, targets)
    P, R = zip(*(_pose(model, q) for q in Q_true))
    P, R = np.array(P), list(R)
    chain_only = model.arm.chain_indices == tuple(range(model.num_positions))
    print(
        f"hyperik bench ik --model {Path(model_file).name} --tip-frame {tip_frame}: {targets} random reachable "
        f"targets and poses, {model.num_positions} positions, seed {seed}"
    )
    print(
        "success = Drake FK from the returned joints: position <= 1e-6 mm (and orientation <= 0.01 deg for poses)"
        ", inside the joint limits"
    )
    print(
        f"ours: drake auto = solve_ik / solve_pose_ik with the default solver (kernel LM, then SNOPT, then IPOPT); "
        f"joint limits {'on' if model.arm.has_limits else 'none'}"
    )
    if peer and spec.path.suffix.lower() == ".urdf" and chain_only:
        _print_peer_configs(model, spec, seed)
    print(
        f"\n{'method':<32} {'solved':>11} {'success':>8} {'median ms':>10} {'p95 ms':>9} {'max err mm':>11} "
        f"{'max err deg':>10}"
    )
    bad, medians = 0, {}
    _warm_up(model, P, R, starts)
    for solver, run in (("auto", _ours_auto), ("lm", _ours_lm), ("snopt", _ours)):
        label = {"auto": "auto (default)", "lm": "lm (solve_ik_fast)"}.get(solver, solver)
        pos, poses = run(model, P, R, starts, seed)
        e_pos, _ = _errors(model, [r.q for r in pos], P)
        used = _used(pos)
        print(
            _row(
                f"drake {label}, positions",
                e_pos,
                np.zeros(targets),
                [r.solve_time_s for r in pos],
                used,
                inside=_within_limits(model, [r.q for r in pos]),
            )
        )
        e_p, e_r = _errors(model, [r.q for r in poses], P, R)
        print(
            _row(
                f"drake {label}, poses",
                e_p,
                e_r,
                [r.solve_time_s for r in poses],
                _used(poses),
                inside=_within_limits(model, [r.q for r in poses]),
            )
        )
        medians[solver] = (
            float(np.median([r.solve_time_s for r in pos])),
            float(np.median([r.solve_time_s for r in poses])),
        )
        bad += sum(r.success and e > TOL_M for r, e in zip(pos, e_pos))
        bad += sum(
            r.success and (p > TOL_M or o > math.radians(ROT_TOL_DEG) + 1e-12) for r, p, o in zip(poses, e_p, e_r)
        )
    bad += _print_batch(model, Path(model_file).name, P, starts, seed)
    if peer:
        peer_medians = _peers(model, spec, P, R, starts, seed, chain_only)
        _print_ratios(medians, peer_medians)
        _print_goals(medians, peer_medians)
    print(f"\nverification: {'every claimed success of ours verifies' if not bad else f'{bad} claimed successes FAIL'}")
    return 0 if not bad else 1


def _print_batch(model, name: str, P, starts, seed: int) -> int:
    """The batch of position targets (``bench._batch``) with its target line; returns the claimed successes that fail."""
    print(
        f"\nbatch of the {len(P)} position targets (solve_batch: LM, restarts, Drake FK of every answer, arrays; "
        "median of 5 passes):"
    )
    figures = measure_batch(name, model, P, starts, seed=seed)
    for b in figures:
        print(b.line())
    best = best_of(figures)
    print(
        f"[{'met' if best.per_target_s <= BATCH_TARGET_S else 'missed'}] W1b batch <= "
        f"{BATCH_TARGET_S * 1e6:.0f} us per target, verified: {best.label} {best.per_target_s * 1e6:.2f} us "
        f"(alone: LM {best.kernel_s * 1e6:.2f}, Drake FK {best.floor_s * 1e6:.2f} us per call)"
    )
    return sum(b.claimed_bad for b in figures)


def _used(results) -> str:
    """Which method answered, when more than one did (auto: its fallbacks), e.g. ``(lm 198, snopt 2)``."""
    counts: dict = {}
    for r in results:
        counts[r.solver] = counts.get(r.solver, 0) + 1
    return "(" + ", ".join(f"{k} {v}" for k, v in counts.items()) + ")" if len(counts) > 1 else ""


def _print_goals(ours: dict, peers: dict) -> None:
    """The speed target: our default (auto) at or below rtb ik_LM (limits as ours), positions and poses."""
    rtb = next((t for name, t in peers.items() if name.startswith("rtb")), None)
    if rtb is None:
        return
    for k, task in enumerate(("positions", "poses")):
        t, tr = ours["auto"][k], rtb[k]
        print(
            f"[{'met' if t <= tr else 'missed'}] default (auto) {task} median <= rtb ik_LM's: "
            f"{t * 1e3:.4f} ms vs {tr * 1e3:.4f} ms (ratio {t / tr:.2f})"
        )


def _print_ratios(ours: dict, peers: dict) -> None:
    """Median time ratios ours / peer, positions and poses (< 1: ours faster)."""
    if not peers:
        return
    print("\nratio ours / peer of the median time per target, positions | poses (< 1: ours faster):")
    print(f"  {'peer':<22}" + "".join(f"{'drake ' + s:>22}" for s in ours))
    for name, (tp, tr) in peers.items():
        print(f"  {name:<22}" + "".join(f"{ours[s][0] / tp:>10.2f} | {ours[s][1] / tr:<9.2f}" for s in ours))


def _peers(model, spec, P, R, starts, seed: int, chain_only: bool) -> dict:
    """Run the installed peers and print their rows; their median times ``{name: (positions, poses)}``."""
    medians: dict = {}
    if spec.path.suffix.lower() != ".urdf" or not chain_only:
        print(f"{'peers':<32} skipped: they take a URDF whose every joint lies on the chain")
        return medians
    urdf = UrdfModel(str(spec.path), spec.tip_frame, spec.base_frame)
    T = np.zeros((len(P), 4, 4))
    T[:, :3, :3] = [r.matrix() for r in R]
    T[:, :3, 3] = P
    T[:, 3, 3] = 1.0
    limits = bool(model.arm.has_limits)
    for key in PEERS:
        for label, goal, rot in (("positions", P, None), ("poses", T, R)):
            r = run_peer(key, urdf, goal, starts, **_peer_options(key, seed, limits))
            if not r.available:
                print(f"{r.name + ' (peer)':<32} not installed: pip install -e '.[bench]' ({r.reason})")
                break
            assert r.times_s is not None and r.reported_success is not None  # an available peer's answers
            e_p, e_r = _errors(model, r.q, P, rot)
            print(
                _row(
                    f"{r.name}, {label} (peer)",
                    e_p,
                    e_r if rot is not None else np.zeros(len(P)),
                    r.times_s,
                    f"(claims {int(np.sum(r.reported_success))})",
                    inside=_within_limits(model, r.q),
                )
            )
            medians.setdefault(r.name, []).append(float(np.median(r.times_s)))
    return {name: tuple(t) for name, t in medians.items() if len(t) == 2}


def _peer_options(key: str, seed: int, limits: bool) -> dict:
    """Each peer at our accuracy, with joint limits on when our arm has them."""
    # TRAC-IK stops on wall time: 50 ms per call so a 7-DOF pose is not cut short.
    extra = {"seed": seed} if key in ("rtb", "pinocchio") else {"timeout_s": 0.05}
    return {"tol_m": TOL_M, "rot_tol_deg": ROT_TOL_DEG, "joint_limits": limits, **extra}


def _print_peer_configs(model, spec, seed: int) -> None:
    """The header's peer lines: each peer's configuration (from a call on no targets), positions and poses."""
    urdf = UrdfModel(str(spec.path), spec.tip_frame, spec.base_frame)
    n = model.num_positions
    print(
        "peers (each stopping rule at 0.9 x our accuracy; joint limits on when ours are; "
        "success for every row also needs the answer inside our limits):"
    )
    for key in PEERS:
        for label, goal in (("positions", np.zeros((0, 3))), ("poses", np.zeros((0, 4, 4)))):
            r = run_peer(key, urdf, goal, np.zeros((0, n)), **_peer_options(key, seed, bool(model.arm.has_limits)))
            print(f"  {r.name}, {label}: {r.config if r.available else 'not installed (' + r.reason + ')'}")
            if not r.available:
                break
