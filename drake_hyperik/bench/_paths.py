"""``hyperik bench paths``: the paper's path scenarios, every method, against the targets.

The exit code is 1 only when one of our methods (redundancy resolution, the
whole-path refinement) returns a path that fails verification (a waypoint off
the target beyond tolerance, or a collision at or between waypoints).  Time
and quality targets are printed as ``[met]``/``[missed]`` and never fail the
command; the baseline and the penalty method colliding is a finding.
"""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import numpy as np

from drake_hyperik import resources
from drake_hyperik.bench._targets import Check, Target, print_checks, print_targets
from drake_hyperik.paths._redundancy import (
    solve_path,
)
from drake_hyperik.report._paths import SUMMARY_HEADER, summary_line
from drake_hyperik.scenario._options import path_options
from drake_hyperik.scenario._paths import build_path_scene, solve_path_config
from drake_hyperik.units import MM

OURS = ("redundancy", "whole_path")
"""Our path methods: a path of theirs that fails verification fails the command."""


PAPER_PATH_SCENARIOS = (
    "fig09_line",
    "fig09_circle",
    "fig18_circle_sphere",
    "fig19_semicircle_sphere",
    "fig20_chamber",
)


def _timed_path(ps, cfg, *, index: int, seed: int) -> tuple:
    """Solve one path by every method; redundancy resolution's time is the median of three runs."""
    path, sols = solve_path_config(ps, cfg, index=index, seed=seed)
    times = [sols["redundancy"].solve_time_s]
    for _ in range(2):
        again = solve_path(
            ps.model,
            path,
            q_home=np.radians(cfg.home_deg) if cfg.home_deg else None,
            options=path_options(ps.scenario, cfg),
            check=ps.check,
            seed=seed,
        )
        times.append(again.solve_time_s)
    sols["redundancy"].solve_time_s = statistics.median(times)
    return path, sols


def _print_ratios(sols: dict) -> float | None:
    """Print the motion ratios against the baseline and the whole path's savings; the ratio or None."""
    rr = sols["redundancy"]
    base = sols.get("baseline")
    ratio = None
    if base is not None and base.motion()["total_deg"] > 0:
        ratio = rr.motion()["total_deg"] / base.motion()["total_deg"]
        print(
            f"{'':<22} ratio redundancy/baseline: motion {ratio:.3f}, "
            f"time {rr.solve_time_s / max(base.solve_time_s, 1e-12):.2f}"
        )
    if "penalty" in sols and base is not None and base.motion()["total_deg"] > 0:
        pen = sols["penalty"].motion()["total_deg"] / base.motion()["total_deg"]
        print(f"{'':<22} ratio penalty/baseline: motion {pen:.3f}")
    if "whole_path" in sols:
        w = sols["whole_path"]
        print(
            f"{'':<22} whole path ({w.extra.get('whole_path_solver')}, "
            f"{w.extra.get('whole_path_iterations', '-')} iterations, "
            f"{w.extra.get('whole_path_solver_result')}): joint motion saved "
            f"{w.extra.get('motion_saved_deg', 0.0):.2f} deg, "
            f"sum of squared steps {w.extra.get('sum_squared_steps_saved_pct', 0.0):.2f} % lower"
            + (
                f" (kept sequential: {w.extra['whole_path_kept_sequential']})"
                if "whole_path_kept_sequential" in w.extra
                else ""
            )
        )
    return ratio


def _path_targets(stem: str, sc, path, rr, ratio: float | None) -> list[Target]:
    """The targets of one path: motion <= half the baseline's; the 100-waypoint line; Fig. 20."""
    targets = []
    if ratio is not None:
        targets.append(Target(f"{stem}: motion <= 0.5 x baseline", ratio <= 0.5, f"{ratio:.3f}"))
    if path.num_waypoints >= 100 and not sc.obstacles:
        targets.append(
            Target(
                f"{stem}: {path.num_waypoints} waypoints under 100 ms",
                rr.solve_time_s < 0.1 and rr.success,
                f"{rr.solve_time_s * 1000:.1f} ms",
            )
        )
    if stem == "fig20_chamber":
        ok = rr.success and rr.solve_time_s < 1.0
        clear = (
            min(float(rr.clearance_m.min()), rr.between.get("min_clearance_m", math.inf))
            if rr.clearance_m is not None and len(rr.clearance_m)
            else math.nan
        )
        targets.append(
            Target(
                "fig20_chamber: under 1 s, collision-free at and between waypoints",
                ok,
                f"{rr.solve_time_s * 1000:.1f} ms, least clearance {clear / MM:.3f} mm",
            )
        )
    return targets


def bench_main(*, seed: int = 0, scenario_dir: str | Path | None = None) -> int:
    """``hyperik bench paths``: the paper's path scenarios, every method, against the targets.

    Redundancy-resolution times are the median of three runs of ``solve_path``
    (program build, every waypoint's solve, polish and acceptance check; the
    segment verification afterwards is not included); other methods run once.
    Targets: the 100-waypoint line under 100 ms; the Fig. 20 path under 1 s and
    collision-free at and between waypoints; redundancy resolution's total joint
    motion at most half the baseline's on every path.

    Returns:
        0, or 1 when a path of redundancy resolution or of the whole-path
        refinement fails verification.  A missed target never fails it.
    """
    from drake_hyperik.scenario._load import load_scenario

    folder = Path(scenario_dir) if scenario_dir else resources.scenario_dir()
    print(f"hyperik bench paths (seed {seed}); times in ms; clearances and deviation in mm")
    print("clr@wp: least exact clearance at waypoints; clr-betw: between waypoints (home to waypoint 0 included);")
    print("dev: end-effector's largest distance from the task path between waypoints")
    print(SUMMARY_HEADER)
    targets: list[Target] = []
    checks: list[Check] = []
    for stem in PAPER_PATH_SCENARIOS:
        sc = load_scenario(folder / f"{stem}.yaml")
        ps = build_path_scene(sc)
        for i, cfg in enumerate(sc.paths):
            path, sols = _timed_path(ps, cfg, index=i, seed=seed + 1000 * i)
            for method, s in sols.items():
                print(summary_line(f"{stem}", method, s))
                if method in OURS:
                    checks.append(
                        Check(
                            f"{stem}: {method}, every waypoint within tolerance and collision-free",
                            s.success,
                            f"{s.num_solved}/{path.num_waypoints} waypoints" + (f" ({s.reason})" if s.reason else ""),
                        )
                    )
            ratio = _print_ratios(sols)
            targets += _path_targets(stem, sc, path, sols["redundancy"], ratio)
    print()
    print_targets(targets)
    return print_checks(checks)
