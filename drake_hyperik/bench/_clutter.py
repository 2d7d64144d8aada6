"""``hyperik bench clutter``: verified success and time per paper scene and method.

The paper's scenes (Figs. 12-17) and a user's arm among obstacles (the
bundled ``arm7_cell`` and ``snake_cell`` scenarios: a 7-DOF arm and a 13-DOF
snake read from their URDF files, exact shapes, self-collision on).  The exit
code is 1 only when a target of the constraint formulation is not solved and
verified; the time targets are printed as ``[met]``/``[missed]`` and never fail
the command (times on a shared machine).
"""

from __future__ import annotations

import math
import statistics
import time
from collections.abc import Sequence
from pathlib import Path

from drake_hyperik.bench._targets import Check, Target, print_checks, print_targets
from drake_hyperik.errors import InputError
from drake_hyperik.ik._clutter import FORMULATIONS, build_clutter
from drake_hyperik.ik._clutter_pose import solve_pose
from drake_hyperik.ik._result import IkResult
from drake_hyperik.resources import bundled_scenario
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._model import pose_targets
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scene._obstacles import build_scene

PAPER_SCENES = (
    "fig12_three_spheres",
    "fig12_four_spheres",
    "fig13_mixed",
    "fig14_cylinders_cones",
    "fig15_cylinder_links",
    "fig16_duct",
    "fig17_frame",
)
# A user's arm among obstacles: arms read from their own URDF files, in cells of their own.
USER_SCENES = ("arm7_cell", "snake_cell")
# Every scene of the benchmark, in the order it runs them (``--scene`` picks among these).
SCENES = PAPER_SCENES + USER_SCENES
# Median time per IK that every scene's constraint formulation aims at (s).
TARGET_S = 1e-3


def solve_scene(
    sc, *, formulation: str = "constraint", solver: str | None = None, seed: int | None = None
) -> list[IkResult]:
    """Solve every target of a loaded ``Scenario`` among its obstacles, verified.

    Args:
        sc: The scenario (its arm, targets, obstacles and ``collision`` section).
        formulation: ``constraint`` (default) or ``penalty``.
        solver: Overrides the formulation's solver (``snopt``/``ipopt``).
        seed: Seed of the restarts (default: the scenario's); target i uses ``seed + i``.

    Returns:
        One ``IkResult`` per target; ``checks`` carries ``min_distance_mm``,
        ``collision_free`` and ``colliding_pairs`` of the exact verification.
    """
    arm = sc.load_arm()
    problem = build_clutter(arm, build_scene(sc.obstacles), clutter_options(sc, formulation=formulation, solver=solver))
    base = sc.seed if seed is None else seed
    return [problem.solve(p, seed=base + i) for i, p in enumerate(sc.targets_m())]


def paper_scene_files() -> list[Path]:
    """The scenario files of the paper's cluttered scenes (Figs. 12-17)."""
    return [bundled_scenario(name) for name in PAPER_SCENES]


def user_scene_files() -> list[Path]:
    """The scenario files of a user's arm among obstacles (``USER_SCENES``)."""
    return [bundled_scenario(name) for name in USER_SCENES]


def select_scenes(scenes: Sequence[str] | None) -> list[str]:
    """The scenes a run solves: ``SCENES``, or those named in ``scenes`` (in ``SCENES``' order, once each).

    Raises:
        InputError: A name that is not one of ``SCENES``.
    """
    if not scenes:
        return list(SCENES)
    unknown = [name for name in scenes if name not in SCENES]
    if unknown:
        raise InputError("scene", unknown[0], f"must be one of {', '.join(SCENES)}")
    return [name for name in SCENES if name in scenes]


def _median_ms(times: Sequence[float]) -> float:
    return statistics.median(times) * 1000 if times else math.nan


def bench_clutter(*, seeds: int = 10, seed: int = 0, scenes: Sequence[str] | None = None) -> int:
    """``hyperik bench clutter``: verified success and median time per scene and method.

    Every target of every paper scene and user's-arm scene (or of ``scenes``
    alone, names from ``SCENES``, in their order there) is solved ``seeds``
    times (seeds ``seed * 1000 + i, ...``) by the constraint formulation (SNOPT
    after the compiled LM stage) and the paper's penalty method (Eq. 6,
    Nelder-Mead), each answer verified.  One untimed solve per scene first
    (numba's cache, the first SceneGraph queries).

    Returns:
        0 when the constraint formulation solved every target of every scene
        run with every seed, verified; 1 otherwise.  The time targets (median
        <= 1 ms per IK on every paper scene, and on a user's arm among
        obstacles) are reported as ``[met]``/``[missed]`` and never fail it;
        with ``scenes`` they judge the scenes run only, and say so (a group
        none of whose scenes ran has no line).

    Raises:
        InputError: A name in ``scenes`` that is not a scene of the benchmark.
    """
    run = select_scenes(scenes)
    checks: list[Check] = []
    constraint_times: list[float] = []
    medians: dict[str, float] = {}
    print(
        f"hyperik bench clutter: {seeds} seed(s) from {seed}, per target; verified = exact SceneGraph "
        "distances to the true shapes >= the clearance asked (0 for the penalty method) and error <= tolerance; "
        "time = the solve call's wall time (the feasibility test, the solves and the acceptance)"
        + ("" if len(run) == len(SCENES) else f"; scenes run: {', '.join(run)} (of {len(SCENES)})")
    )
    header = (
        f"{'scene':<24} {'targets':>7} | {'constraint ok':>13} {'median ms':>9} {'min clr mm':>10} | "
        f"{'penalty ok':>10} {'median ms':>9} {'min clr mm':>10} | {'time ratio':>10}"
    )
    print(header)
    print("-" * len(header))
    for path in (bundled_scenario(name) for name in run):
        sc = load_scenario(path)
        arm = sc.load_arm()
        scene = build_scene(sc.obstacles)
        figures = {}
        for method in FORMULATIONS:
            problem = build_clutter(arm, scene, clutter_options(sc, formulation=method))
            if method == "constraint":
                problem.solve(sc.targets_m()[0], seed=10**6)  # warm-up, untimed
            ok = n = 0
            times, clearances = [], []
            for s in range(seed, seed + seeds):
                for i, p in enumerate(sc.targets_m()):
                    t0 = time.perf_counter()  # the call's wall time: feasibility test, solves, acceptance
                    r = problem.solve(p, seed=s * 1000 + i)
                    times.append(time.perf_counter() - t0)
                    n += 1
                    if r.success:
                        ok += 1
                        clearances.append(r.checks["min_distance_mm"])
            figures[method] = (ok, n, _median_ms(times), min(clearances) if clearances else math.nan)
            if method == "constraint":
                constraint_times.extend(times)
                medians[path.stem] = figures[method][2]
                checks.append(
                    Check(
                        f"{path.stem}: constraint formulation, every target solved and verified", ok == n, f"{ok}/{n}"
                    )
                )
        c, pn = figures["constraint"], figures["penalty"]
        ratio = pn[2] / c[2] if c[2] > 0 else math.nan
        print(
            f"{path.stem:<24} {len(sc.targets_mm):>7} | {c[0]:>6}/{c[1]:<6} {c[2]:>9.2f} {c[3]:>10.3f} | "
            f"{pn[0]:>4}/{pn[1]:<5} {pn[2]:>9.1f} {pn[3]:>10.3f} | {ratio:>9.0f}x"
        )
    print("-" * len(header))
    checks += _bench_poses(run, seeds=seeds, seed=seed)
    med = _median_ms(constraint_times)
    print("the paper: < 120 s per IK")
    subset = "" if len(run) == len(SCENES) else " (the scenes run)"
    targets = [Target(f"constraint formulation{subset}: median < 10 ms per IK", med < 10, f"{med:.2f} ms")]
    groups = (
        ("every paper scene", "the paper scenes run", PAPER_SCENES),
        ("a user's arm among obstacles", "the user's-arm scenes run", USER_SCENES),
    )
    for label, part, group in groups:
        names = [name for name in group if name in medians]
        if not names:
            continue
        if len(names) < len(group):
            label = f"{part} ({', '.join(names)}; not {label})"
        worst = max(names, key=medians.__getitem__)
        targets.append(
            Target(
                f"{label}: median <= {TARGET_S * 1e3:g} ms per IK (constraint formulation)",
                medians[worst] <= TARGET_S * 1e3,
                f"worst {worst} {medians[worst]:.2f} ms",
            )
        )
    print_targets(targets)
    return print_checks(checks)


def _bench_poses(run: Sequence[str], *, seeds: int, seed: int) -> list[Check]:
    """The 6-D poses of the scenes run that have some: the pose LM stage first (the default) vs the program alone.

    Each pose ``seeds`` times (seeds ``seed * 1000 + i``), constraint
    formulation, every answer through the one acceptance; one untimed solve
    per scene and way first.  Returns one check per scene: every pose solved
    and verified with the stage.
    """
    checks: list[Check] = []
    # (scene, poses, then per way: (verified, solves, median ms, least clearance mm, answered by lm))
    rows: list[tuple[str, int, tuple[int, int, float, float, int], tuple[int, int, float, float, int]]] = []
    for path in (bundled_scenario(name) for name in run):
        sc = load_scenario(path)
        poses = pose_targets(sc)
        if not poses:
            continue
        problem = build_clutter(sc.load_arm(), build_scene(sc.obstacles), clutter_options(sc))
        figures: list[tuple[int, int, float, float, int]] = []
        for stage in (True, False):
            solve_pose(problem, poses[0], seed=10**6, lm_stage=stage)  # warm-up, untimed
            ok, times, clearances, by_lm = 0, [], [], 0
            for s in range(seed, seed + seeds):
                for i, target in enumerate(poses):
                    t0 = time.perf_counter()
                    r = solve_pose(problem, target, seed=s * 1000 + i, lm_stage=stage)
                    times.append(time.perf_counter() - t0)
                    if r.success:
                        ok += 1
                        by_lm += r.solver == "lm"
                        clearances.append(r.checks["min_distance_mm"])
            figures.append((ok, len(times), _median_ms(times), min(clearances, default=math.nan), by_lm))
        rows.append((path.stem, len(poses), figures[0], figures[1]))
        checks.append(
            Check(
                f"{path.stem}: 6-D poses among obstacles, every pose solved and verified",
                figures[0][0] == figures[0][1],
                f"{figures[0][0]}/{figures[0][1]}",
            )
        )
    if rows:
        print(
            "6-D poses among obstacles (constraint formulation), per pose: the pose LM stage first (default) vs the program alone"
        )
        head = (
            f"{'scene':<24} {'poses':>7} | {'stage ok':>13} {'by lm':>5} {'median ms':>9} {'min clr mm':>10} | "
            f"{'program ok':>10} {'median ms':>9} | {'time ratio':>10}"
        )
        print(head)
        print("-" * len(head))
        for name, n, (ok, tot, med, clr, lm), (pok, ptot, pmed, _, _) in rows:
            print(
                f"{name:<24} {n:>7} | {ok:>6}/{tot:<6} {lm:>5} {med:>9.2f} {clr:>10.3f} | "
                f"{pok:>4}/{ptot:<5} {pmed:>9.2f} | {pmed / med if med > 0 else math.nan:>9.1f}x"
            )
        print("-" * len(head))
    return checks
