"""``hyperik bench ik``: verified success and solve time of our solvers and of every installed peer.

On N seeded random reachable targets (forward kinematics of uniform random
configurations) and N seeded random starts, in one run: ours -- ``solve_ik``
with the chain-kernel LM and SNOPT (every target), IPOPT and Nelder-Mead (a
share of them), each from the shared start then seeded restarts,
``solve_ik_fast`` alone (the LM without ``solve_ik``'s constraint checks), and
the batch (``solve_batch``, arrays, and ``solve_ik_batch``, one result each;
wall time / targets: a throughput beside the others' latency); every installed
peer of :mod:`drake_hyperik.bench._peers` (Robotics Toolbox ``ik_LM``,
Pinocchio DLS, TRAC-IK) from the same starts, each stopped at 0.9 x our
accuracy (its configuration line is printed).

Success is recomputed for every row from the returned joints by Drake forward
kinematics: error <= 1e-6 mm.  Our claimed successes are checked again by the
D-H forward kinematics (numpy, independent of Drake); that is the only check
that can fail the command.  Then the paper's multi-start case: 10 distinct
solutions of (18, 18, 20) mm; then the batch on the paper's arm and on the
bundled 7-DOF arm (``arm7_tool.urdf``) beside what its LM and its Drake FK
cost alone (``bench._batch``).  Speed targets W1 (judged by the ratio timed in
pairs with the fastest peer, ``bench._paired``), W1b (<= 5 us per verified
target) and W2 (<= 2 ms) are printed as ``[met]``/``[missed]`` and never fail
the command (times on a shared machine; CPU times are printed beside).
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM, dh_table, tip_position
from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.arm._plant import ArmModel, build_model
from drake_hyperik.bench._batch import BATCH_TARGET_S, BatchFigures, batch_check, best_of, measure_batch
from drake_hyperik.bench._paired import PairedRatio, paired_w1, peer_options
from drake_hyperik.bench._peers import PEERS, run_peer
from drake_hyperik.bench._targets import Check, Target, print_checks, print_targets
from drake_hyperik.errors import InputError
from drake_hyperik.ik._batch import solve_ik_batch
from drake_hyperik.ik._batch_fast import verify_positions
from drake_hyperik.ik._fast import solve_ik_fast
from drake_hyperik.ik._multistart import MultiStartOptions, multistart
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import random_configurations, solve_ik
from drake_hyperik.resources import urdf_dir

TOL_M = IkOptions().tolerance_m
"""Our success bar, 1e-9 m = 1e-6 mm: every row is judged by it."""

SHARES = (("auto", 1.0), ("lm", 1.0), ("snopt", 1.0), ("ipopt", 0.2), ("nelder-mead", 0.2))
"""Our single-target solvers and the share of the targets each solves."""

MULTISTART_TARGET_M = np.array([0.018, 0.018, 0.020])
"""The paper's multi-start target (Table 6)."""

MULTISTART_TARGET_S = 2e-3
"""Issue 16's target: 10 distinct solutions of it in <= 2 ms (median)."""

MULTISTART_RUNS = 3  # runs of each seed: the median of a few more runs is steadier on a shared machine


@dataclasses.dataclass
class Row:
    """One solver's figures on the shared targets.

    Attributes:
        name: Solver, as printed.
        errors_m: Error per target recomputed by Drake FK from the returned joints (m).
        times_s: Wall time per target (s); the batch's is its wall time / N.
        attempts: Starts used per target (1 = the shared start only), or None if unknown.
        note: Printed after the figures.
    """

    name: str
    errors_m: np.ndarray
    times_s: np.ndarray
    attempts: np.ndarray | None = None
    note: str = ""

    @property
    def solved(self) -> int:
        return int(np.sum(self.errors_m <= TOL_M))

    @property
    def median_s(self) -> float:
        return float(np.median(self.times_s))

    def line(self) -> str:
        n = len(self.errors_m)
        t = self.times_s * 1e3
        e = self.errors_m * 1e3
        att = "-" if self.attempts is None else f"{np.mean(self.attempts):.2f}/{int(np.max(self.attempts))}"
        return (
            f"{self.name:<26} {self.solved:>5}/{n:<5} {100 * self.solved / n:7.2f}% {np.median(t):10.4f} "
            f"{np.percentile(t, 95):9.4f} {att:>12} {np.median(e):13.2e} {np.max(e):10.2e}"
            + (f"  {self.note}" if self.note else "")
        )


HEADER = (
    f"{'method':<26} {'solved':>11} {'success':>8} {'median ms':>10} {'p95 ms':>9} {'att mean/max':>12} "
    f"{'median err mm':>13} {'max err mm':>10}"
)


def _drake_errors(model: ArmModel, q: np.ndarray, P: np.ndarray) -> np.ndarray:
    return np.array([model.position_error_m(q[i], P[i]) for i in range(len(P))])


def _recheck(name: str, results, P: np.ndarray) -> Check:
    """Our claimed successes, recomputed by the numpy D-H forward kinematics (independent of Drake)."""
    claimed = [i for i, r in enumerate(results) if r.success]
    return _recheck_joints(
        name, np.array([results[i].q for i in claimed]).reshape(-1, PAPER_ARM.num_positions), P[claimed]
    )


def _recheck_joints(name: str, q: np.ndarray, P: np.ndarray) -> Check:
    """Claimed successes ``q`` (k, 9) of targets ``P`` (k, 3), recomputed by the numpy D-H forward kinematics."""
    if not len(q):
        return Check(f"{name}: claimed successes, by D-H FK", True, "none claimed")
    e = np.linalg.norm(tip_position(PAPER_ARM, q) - P, axis=1)
    bad = int(np.sum(e > TOL_M))
    return Check(
        f"{name}: claimed successes, by D-H FK",
        bad == 0,
        f"{len(q) - bad}/{len(q)} within 1e-6 mm, worst {np.max(e) * 1e3:.2e} mm",
    )


def run_ours(
    model: ArmModel, P: np.ndarray, starts: np.ndarray, *, seed: int
) -> tuple[list[Row], list[Check], list[BatchFigures]]:
    """Our solvers on targets ``P`` (N, 3) from ``starts`` (N, n); target i restarts with seed ``seed + i``.

    Returns the rows, the checks and the batch's figures per configuration (``bench._batch``).
    """
    rows, checks = [], []
    N = len(P)
    # Warm-up: numba loads (or compiles) the LM kernel once per process, not per target.
    solve_ik(model, P[0], seed=seed)
    solve_ik_batch(model, P[:4], seed=seed, q_starts=starts[:4])
    for solver, share in SHARES:
        n = max(1, int(N * share))
        options = IkOptions(solver=solver)
        program = build_ik(model, options)
        results = [
            solve_ik(model, P[i], options=options, program=program, seed=seed + i, q_seed=starts[i]) for i in range(n)
        ]
        used: dict[str, int] = {}
        for r in results:
            used[r.solver] = used.get(r.solver, 0) + 1
        rows.append(
            Row(
                f"drake {solver}" + ("" if n == N else f" ({n})"),
                np.array([r.error_m for r in results]),
                np.array([r.solve_time_s for r in results]),
                np.array([r.attempts for r in results]),
                note=("(default; " + ", ".join(f"{k} {v}" for k, v in used.items()) + ")") if solver == "auto" else "",
            )
        )
        checks.append(_recheck(f"drake {solver}", results, P[:n]))
    fast = [solve_ik_fast(model, P[i], seed=seed + i, q_seed=starts[i], tolerance_m=TOL_M) for i in range(N)]
    rows.append(
        Row(
            "drake_hyperik solve_ik_fast",
            np.array([r.error_m for r in fast]),
            np.array([r.solve_time_s for r in fast]),
            np.array([r.attempts for r in fast]),
        )
    )
    checks.append(_recheck("solve_ik_fast", fast, P))
    batches = measure_batch("9-DOF paper arm", model, P, starts, seed=seed)
    batch = best_of(batches)
    rows.append(
        Row(
            "drake_hyperik batch LM",
            batch.recomputed_m,
            np.full(N, batch.per_target_s),
            batch.solution.attempts,
            note=f"(solve_batch, arrays: wall / targets, median of 5 passes; {batch.label})",
        )
    )
    for b in batches:
        claimed = b.solution.success
        checks.append(_recheck_joints(f"batch LM ({b.label})", b.solution.q[claimed], P[claimed]))
    t0 = time.perf_counter()
    listed = solve_ik_batch(model, P, seed=seed, q_starts=starts)
    wall = time.perf_counter() - t0
    fell_back = sum(r.solver != "batch-lm" for r in listed)
    rows.append(
        Row(
            "drake_hyperik batch (list)",
            np.array([r.error_m for r in listed]),
            np.full(N, wall / N),
            np.array([r.attempts for r in listed]),
            note=f"(solve_ik_batch, one IkResult each: wall / targets; {fell_back} fell back to snopt)",
        )
    )
    checks.append(_recheck("batch LM (list)", listed, P))
    return rows, checks, batches


def run_batch_model_arm(*, targets: int, seed: int) -> tuple[list[BatchFigures], list[Check]]:
    """The batch on the bundled 7-DOF model arm (``arm7_tool.urdf``, tip ``tool0``, joint limits on)."""
    model = build_model_from_file(ModelFileSpec(urdf_dir() / "arm7_tool.urdf", "tool0"))
    rng = np.random.default_rng(seed)
    P = verify_positions(model, random_configurations(model.arm, rng, targets), np.zeros((targets, 3)))[0]
    figures = measure_batch("7-DOF arm7_tool.urdf", model, P, random_configurations(model.arm, rng, targets), seed=seed)
    return figures, [batch_check(f) for f in figures]


def run_peers(model: ArmModel, P: np.ndarray, starts: np.ndarray, *, seed: int) -> list[tuple[str, Row | None, str]]:
    """Every peer of ``PEERS`` on the same targets and starts: ``(name, row or None, config or reason)``."""
    out: list[tuple[str, Row | None, str]] = []
    for key in PEERS:
        options = peer_options(model, key, seed)
        r = run_peer(key, dh_table(PAPER_ARM), P, starts, **options)
        if len(P) == 0 or not r.available:  # the header's configuration line only, or why it did not run
            out.append((r.name, None, (r.config if r.available else r.reason) if len(P) == 0 else r.reason))
            continue
        assert r.q is not None and r.reported_success is not None  # an available peer's answers
        claimed = int(np.sum(r.reported_success))
        config = r.config if "seed" in options else r.config + "; its random restarts take no seed (not repeatable)"
        out.append(
            (
                r.name,
                Row(
                    f"{r.name} (peer)",
                    _drake_errors(model, r.q, P),
                    np.asarray(r.times_s),
                    r.attempts,
                    note=f"(claims {claimed})",
                ),
                config,
            )
        )
    return out


def run_multistart(model: ArmModel, *, seed: int, seeds: int) -> tuple[list[str], list[Check], dict]:
    """10 starts at (18, 18, 20) mm with each local solver, seeds ``seed ... seed + seeds - 1``.

    Returns:
        Printed lines, the checks (every solution verified by D-H FK), and per
        local solver ``(median elapsed s, fewest distinct solutions)``.
    """
    p = MULTISTART_TARGET_M
    lines = [f"{'local solver':<14} {'distinct':>8} {'all verified':>12} {'time ms':>9} {'cpu ms':>8} {'vs paper':>10}"]
    checks, figures = [], {}
    for local in ("lm", "snopt", "nelder-mead"):
        options = MultiStartOptions(starts=10, local_solver=local)
        for _ in range(2):  # warm-up: numba loads its kernels, Python specialises the loops
            multistart(model, p, options=options, seed=seed)
        times, cpu, counts, worst = [], [], [], 0.0
        for k in range(seeds * MULTISTART_RUNS):  # each seed MULTISTART_RUNS times in turn (the same answers)
            c0 = time.process_time()
            ms = multistart(model, p, options=options, seed=seed + k % seeds)
            cpu.append(time.process_time() - c0)
            times.append(ms.elapsed_s)
            if k < seeds:
                counts.append(len(ms.solutions))
            if ms.solutions and k < seeds:
                e = np.linalg.norm(tip_position(PAPER_ARM, np.array([s.q for s in ms.solutions])) - p, axis=1)
                worst = max(worst, float(np.max(e)))
        t = float(np.median(times))
        verified = worst <= TOL_M
        figures[local] = (t, min(counts))
        checks.append(
            Check(
                f"multi-start {local}: every solution, by D-H FK",
                verified,
                f"worst {worst * 1e3:.2e} mm over {sum(counts)} solutions",
            )
        )
        lines.append(
            f"{local:<14} {min(counts):>8} {str(verified):>12} {t * 1e3:9.2f} {np.median(cpu) * 1e3:8.2f} "
            f"{45.0 / t:9,.0f}x"
            f"   (median of {seeds} seed(s) from {seed} x {MULTISTART_RUNS} runs; fewest distinct {min(counts)})"
        )
    return lines, checks, figures


def _print_peers(model, P, starts, *, seed: int, ours: dict) -> list[Row]:
    """Run the installed peers, print their rows, configurations and time ratios; return their rows."""
    peer_rows: list[Row] = []
    configs = []
    for name, row, text in run_peers(model, P, starts, seed=seed):
        if row is None:
            print(f"{name + ' (peer)':<26} not installed: pip install -e '.[bench]'   ({text})")
            continue
        print(row.line())
        peer_rows.append(row)
        configs.append((name, text))
    if configs:  # the configurations are in the header
        print("\nratio ours / peer of the median time per target (< 1: ours faster):")
        names = list(ours)
        w = max(len(n) for n in names) + 2
        print(f"  {'peer':<22}" + "".join(f"{n:>{w}}" for n in names))
        for row in peer_rows:
            print(f"  {row.name:<22}" + "".join(f"{ours[n].median_s / row.median_s:>{w}.2f}" for n in names))
    return peer_rows


def _speed_goals(
    ours: dict, peer_rows: list[Row], ms: dict, batches: list[BatchFigures], paired: PairedRatio | None = None
) -> list[Target]:
    """The speed targets W1 (one IK vs the fastest peer; met by the ``paired`` ratio when measured),
    W1b (batch, 9 and 7 DOF) and W2 (multi-start)."""
    lm = ours["drake lm"]
    auto = ours["drake auto"]
    goals = []
    if peer_rows:
        fastest = min(peer_rows, key=lambda r: r.median_s)
        ratio = paired.median if paired is not None else auto.median_s / fastest.median_s
        goals.append(
            Target(
                "W1: our one IK (solve_ik, default solver auto, median) <= 0.5 x the fastest peer's",
                ratio <= 0.5,
                f"{auto.median_s * 1e3:.4f} ms vs {fastest.name} {fastest.median_s * 1e3:.4f} ms "
                f"(ratio {auto.median_s / fastest.median_s:.2f}" + (f"; {paired.text()})" if paired else ")"),
            )
        )
    else:
        goals.append(
            Target(
                "W1: our one IK (solve_ik, default solver auto, median) <= 0.5 x the fastest peer's",
                False,
                "no peer ran",
            )
        )
    rtb = [r for r in peer_rows if r.name.startswith("rtb ik_LM")]
    fast = ours["drake_hyperik solve_ik_fast"]
    if rtb:
        goals.append(
            Target(
                "W1c: solve_ik_fast (median) <= 0.5 x rtb ik_LM's median",
                fast.median_s <= 0.5 * rtb[0].median_s,
                f"{fast.median_s * 1e3:.4f} ms vs {rtb[0].median_s * 1e3:.4f} ms "
                f"(ratio {fast.median_s / rtb[0].median_s:.2f}; drake lm via solve_ik "
                f"{lm.median_s / rtb[0].median_s:.2f}, drake auto {auto.median_s / rtb[0].median_s:.2f})",
            )
        )
    goals.append(
        Target(
            f"W1b: batch <= {BATCH_TARGET_S * 1e6:.0f} us per target, verified (9 DOF and a 7-DOF model arm)",
            all(b.per_target_s <= BATCH_TARGET_S for b in batches),
            "; ".join(
                f"{b.label} {b.per_target_s * 1e6:.2f} us (alone: LM {b.kernel_s * 1e6:.2f}, "
                f"Drake FK {b.floor_s * 1e6:.2f} us per call)"
                for b in batches
            ),
        )
    )
    t_ms, fewest = ms["lm"]
    goals.append(
        Target(
            f"W2: 10 distinct solutions of (18, 18, 20) mm in <= {MULTISTART_TARGET_S * 1e3:.0f} ms "
            "(multi-start lm, median)",
            fewest >= 10 and t_ms <= MULTISTART_TARGET_S,
            f"{t_ms * 1e3:.2f} ms, fewest distinct {fewest}",
        )
    )
    return goals


def bench_ik(*, targets: int = 1000, seed: int = 0, peer: bool = True, multistart_seeds: int = 5) -> int:
    """``hyperik bench ik``: print every solver's verified success and time, ours beside the peers.

    Args:
        targets: Random reachable targets (>= 1).
        seed: Seed of the targets, the starts and every restart (printed).
        peer: Run the installed peers.
        multistart_seeds: Seeds of the multi-start case (>= 1).

    Returns:
        0, or 1 when one of our claimed successes fails the independent D-H
        recheck.  A missed speed target (W1, W1b, W2) never fails the command.

    Raises:
        InputError: ``targets`` or ``multistart_seeds`` < 1.
    """
    if targets < 1:
        raise InputError("--targets", targets, "must be >= 1")
    if multistart_seeds < 1:
        raise InputError("multistart_seeds", multistart_seeds, "must be >= 1")
    # 1. The targets and starts, seeded.
    rng = np.random.default_rng(seed)
    model = build_model(PAPER_ARM)
    P = tip_position(PAPER_ARM, random_configurations(PAPER_ARM, rng, targets))
    starts = random_configurations(PAPER_ARM, rng, targets)
    print(
        f"hyperik bench ik: {targets} random reachable targets and starts, 9-DOF paper arm, seed {seed} "
        f"(our restarts on target i: seed {seed} + i)"
    )
    print(
        "success = error <= 1e-6 mm recomputed by Drake FK from the returned joints, for every row; "
        "times per target, restarts included; att = starts used\n"
    )
    print(
        "ours: drake auto = solve_ik with the default solver (the chain kernel's LM, then SNOPT, then IPOPT); "
        "the paper's arm has no joint limits"
    )
    if peer:
        print("peers (each stopping rule at 0.9 x our 1e-6 mm; joint limits as ours):")
        for name, _, text in run_peers(model, P[:0], starts[:0], seed=seed):
            print(f"  {name}: {text}")
        print()
    print(HEADER)
    # 2. Our solvers, then the peers beside them.
    rows, checks, batches = run_ours(model, P, starts, seed=seed)
    for row in rows:
        print(row.line())
    ours = {row.name.split(" (")[0]: row for row in rows}
    peer_rows = _print_peers(model, P, starts, seed=seed, ours=ours) if peer else []
    snopt, nm, lm = ours["drake snopt"], ours["drake nelder-mead"], ours["drake lm"]
    print(f"\nmedian time ratio nelder-mead / snopt: {nm.median_s / snopt.median_s:.1f}")
    print(
        f"paper (MATLAB, Nelder-Mead): ~10 s per IK -> speed-up of drake snopt: "
        f"{10.0 / snopt.median_s:,.0f}x, of drake nelder-mead: {10.0 / nm.median_s:,.0f}x, "
        f"of drake lm: {10.0 / lm.median_s:,.0f}x"
    )

    # 3. Multi-start (Table 3's case).
    print(
        "\nmulti-start, (18, 18, 20) mm, 10 starts (paper: 10 distinct solutions in ~45 s; "
        "cpu: this process's CPU time, beside the wall time on a shared machine)"
    )
    lines, ms_checks, ms = run_multistart(model, seed=seed, seeds=multistart_seeds)
    print("\n".join(lines))
    checks += ms_checks

    # 4. The batch on the paper's arm and on a 7-DOF model arm, beside the cost of Drake FK alone.
    print(
        f"\nbatch, {targets} targets (solve_batch: LM on every target, seeded restarts, Drake FK of every answer, "
        "arrays out; median of 5 passes; with 1 worker the LM runs in a thread while this one verifies):"
    )
    batches7, checks7 = run_batch_model_arm(targets=targets, seed=seed)
    for b in batches + batches7:
        print(b.line())
    checks += checks7

    # 5. The speed targets (reported) and the verification lines (the exit code).
    print()
    paired = paired_w1(model, P, starts, [(r.name, r.median_s) for r in peer_rows], seed=seed) if peer_rows else None
    print_targets(_speed_goals(ours, peer_rows, ms, [best_of(batches), best_of(batches7)], paired))
    return print_checks(checks)
