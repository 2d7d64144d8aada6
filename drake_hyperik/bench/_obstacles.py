"""W7: one IK among 1 to 200 small spheres (the constraint formulation), verified; time against the count.

The spheres (radius 2 mm) are scattered, seeded, through the paper's arm's
workspace, 25-75 mm from the shoulder and above the floor; the scene of N
spheres is the first N of one list of 200, so each scene holds the previous
one.  The targets are the same for every scene: D-H forward kinematics of
seeded random configurations, kept only when clear of all 200 spheres by
6 mm.  Every answer is verified as ``bench clutter`` verifies it (Drake FK
error <= tolerance; exact SceneGraph distances to the true spheres >= the
clearance asked).  The time target (200 spheres <= 2 x the time of 1) is
printed as ``[met]``/``[missed]`` and never fails anything.
"""

from __future__ import annotations

import math
import statistics

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM, tip_position
from drake_hyperik.ik._clutter import ClutterOptions, build_clutter
from drake_hyperik.ik._solve import random_configurations
from drake_hyperik.scenario._schema import ObstacleConfig
from drake_hyperik.scene._obstacles import Scene, build_scene
from drake_hyperik.units import M_TO_MM

SWEEP = (1, 10, 50, 100, 200)
RADIUS_M = 2e-3


def sphere_centres_m(count: int, seed: int = 0) -> np.ndarray:
    """``count`` seeded sphere centres (m), 25-75 mm from the shoulder, z >= 5 mm, off the base axis."""
    rng = np.random.default_rng(seed)
    shoulder = PAPER_ARM.shoulder_m
    out: list[np.ndarray] = []
    while len(out) < count:
        c = shoulder + rng.uniform(-0.075, 0.075, 3)
        r = float(np.linalg.norm(c - shoulder))
        if 0.025 <= r <= 0.075 and c[2] >= 0.005 and math.hypot(c[0], c[1]) >= 0.008:
            out.append(c)
    return np.array(out)


def sphere_scene(count: int, seed: int = 0) -> Scene:
    """The first ``count`` spheres of the sweep as a ``Scene``."""
    return build_scene(
        [
            ObstacleConfig(
                name=f"ball{k}", kind="sphere", position_mm=(c * M_TO_MM).tolist(), radius_mm=RADIUS_M * M_TO_MM
            )
            for k, c in enumerate(sphere_centres_m(SWEEP[-1], seed)[:count])
        ]
    )


def sweep_targets_m(count: int, seed: int = 0, clear_m: float = 6e-3) -> np.ndarray:
    """``count`` reachable targets (m) at least ``clear_m`` from every sphere centre's surface."""
    rng = np.random.default_rng(seed + 1)
    centres = sphere_centres_m(SWEEP[-1], seed)
    out: list[np.ndarray] = []
    while len(out) < count:
        p = tip_position(PAPER_ARM, random_configurations(PAPER_ARM, rng, 1))[0]
        if np.min(np.linalg.norm(centres - p, axis=1)) >= RADIUS_M + clear_m and p[2] > 0.005:
            out.append(p)
    return np.array(out)


def obstacle_sweep(*, targets: int = 10, seeds: int = 3, seed: int = 0) -> tuple[list[tuple], str]:
    """Solve every target ``seeds`` times per sphere count; print a row per count.

    Returns:
        ``(rows, verdict)``: rows ``(count, solved, total, median s, least clearance m)``
        and the W7 ``[met]``/``[missed]`` line.
    """
    P = sweep_targets_m(targets, seed)
    options = ClutterOptions()
    print(
        f"\nW7 obstacles: the paper's arm among N spheres (radius {RADIUS_M * M_TO_MM:g} mm), {targets} targets x "
        f"{seeds} seeds, constraint formulation; verified = Drake FK and exact distances >= "
        f"{options.clearance_m * M_TO_MM:g} mm"
    )
    print(f"  {'spheres':>7} {'verified':>9} {'median ms':>10} {'min clr mm':>11}")
    problems = {n: build_clutter(PAPER_ARM, sphere_scene(n, seed), options) for n in SWEEP}
    times: dict[int, list[float]] = {n: [] for n in SWEEP}
    clear: dict[int, list[float]] = {n: [] for n in SWEEP}
    for problem in problems.values():
        problem.solve(P[0], seed=10**6)  # warm-up (numba cache, first queries)
    # Interleaved (every count solves a target before the next target), so the shared
    # machine's load falls on every count alike.
    for s in range(seeds):
        for i, p in enumerate(P):
            for n, problem in problems.items():
                r = problem.solve(p, seed=seed + 1000 * s + i)
                times[n].append(r.solve_time_s)
                if r.success:
                    d = r.checks.get("min_distance_mm")
                    clear[n].append(math.inf if d is None else d / M_TO_MM)
    rows = []
    for n in SWEEP:
        med = statistics.median(times[n])
        least = min(clear[n]) if clear[n] else math.nan
        rows.append((n, len(clear[n]), len(times[n]), med, least))
        print(f"  {n:>7} {len(clear[n]):>4}/{len(times[n]):<4} {med * 1e3:>10.3f} {least * M_TO_MM:>11.3f}")
    ratio = rows[-1][3] / rows[0][3]
    met = ratio <= 2.0
    verdict = (
        f"  [{'met' if met else 'missed'}] W7 obstacles: {SWEEP[-1]} spheres {rows[-1][3] * 1e3:.3f} ms vs "
        f"1 sphere {rows[0][3] * 1e3:.3f} ms (ratio {ratio:.2f}; target <= 2)"
    )
    return rows, verdict
