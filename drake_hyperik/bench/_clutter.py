"""``hyperik bench clutter``: verified success and time per paper scene and method.

The exit code is 1 only when a target of the constraint formulation is not
solved and verified; the time target is printed as ``[met]``/``[missed]`` and
never fails the command (times on a shared machine).
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from pathlib import Path

from drake_hyperik.bench._targets import Check, Target, print_checks, print_targets
from drake_hyperik.ik._clutter import FORMULATIONS, build_clutter
from drake_hyperik.ik._result import IkResult
from drake_hyperik.resources import bundled_scenario
from drake_hyperik.scenario._load import load_scenario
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


def _median_ms(times: Sequence[float]) -> float:
    return statistics.median(times) * 1000 if times else math.nan


def bench_clutter(*, seeds: int = 10, seed: int = 0) -> int:
    """``hyperik bench clutter``: verified success and median time per paper scene and method.

    Every target of every paper scene is solved ``seeds`` times (seeds
    ``seed, seed + 1, ...``) by the constraint formulation (SNOPT, boxes) and
    the paper's penalty method (Eq. 6, Nelder-Mead), each answer verified.

    Returns:
        0 when the constraint formulation solved every target of every scene
        with every seed, verified; 1 otherwise.  The time target (median < 10
        ms per IK) is reported as ``[met]``/``[missed]`` and never fails it.
    """
    checks: list[Check] = []
    constraint_times: list[float] = []
    print(
        f"hyperik bench clutter: {seeds} seed(s) from {seed}, per target; verified = exact SceneGraph "
        "distances to the true shapes >= the clearance asked (0 for the penalty method) and error <= tolerance"
    )
    header = (
        f"{'scene':<24} {'targets':>7} | {'constraint ok':>13} {'median ms':>9} {'min clr mm':>10} | "
        f"{'penalty ok':>10} {'median ms':>9} {'min clr mm':>10} | {'time ratio':>10}"
    )
    print(header)
    print("-" * len(header))
    for path in paper_scene_files():
        sc = load_scenario(path)
        arm = sc.load_arm()
        scene = build_scene(sc.obstacles)
        figures = {}
        for method in FORMULATIONS:
            problem = build_clutter(arm, scene, clutter_options(sc, formulation=method))
            ok = n = 0
            times, clearances = [], []
            for s in range(seed, seed + seeds):
                for i, p in enumerate(sc.targets_m()):
                    r = problem.solve(p, seed=s * 1000 + i)
                    n += 1
                    times.append(r.solve_time_s)
                    if r.success:
                        ok += 1
                        clearances.append(r.checks["min_distance_mm"])
            figures[method] = (ok, n, _median_ms(times), min(clearances) if clearances else math.nan)
            if method == "constraint":
                constraint_times.extend(times)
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
    med = _median_ms(constraint_times)
    print("-" * len(header))
    print("the paper: < 120 s per IK")
    print_targets([Target("constraint formulation: median < 10 ms per IK", med < 10, f"{med:.2f} ms")])
    return print_checks(checks)
