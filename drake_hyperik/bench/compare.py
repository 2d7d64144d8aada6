"""``hyperik compare``: the penalty and constraint formulations side by side, per scene.

For each scenario file and each method -- the paper's penalty (Eq. 6) with
Nelder-Mead, and the constraint formulation with SNOPT or IPOPT -- every
target is solved with K seeds.  Reported per scene and method: the verified
success rate (position error within tolerance and exact SceneGraph distances
to the true shapes >= 0), the median and 95th-percentile wall time per IK,
the least clearance among verified solutions, and the median joint
displacement from home (the scenario's ``solver.q_seed_deg``, or the zero
configuration), ||wrap(theta - theta_home)|| in degrees.  Printed as a table
and written as ``compare.md`` (and ``compare.json``) in the output directory.
"""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from drake_hyperik.arm.kinematics import wrap_angle
from drake_hyperik.errors import HyperIkError
from drake_hyperik.ik.clutter import build_clutter
from drake_hyperik.scenario.options import clutter_options
from drake_hyperik.scene.obstacles import build_scene

__all__ = ["COMPARE_METHODS", "MethodStats", "compare_scene", "format_table", "to_markdown", "compare_main"]

COMPARE_METHODS = (("penalty", "nelder-mead"), ("constraint", "snopt"), ("constraint", "ipopt"))


@dataclasses.dataclass
class MethodStats:
    """One scene x method row of the comparison (mm, ms, degrees).

    Attributes:
        scene: Scenario name.
        method: ``penalty`` or ``constraint``.
        solver: ``nelder-mead``, ``snopt`` or ``ipopt``.
        runs: Targets x seeds solved.
        verified: Runs with a verified collision-free solution.
        infeasible: Runs reported infeasible (target or base inside an obstacle).
        median_ms: Median wall time per IK (ms).
        p95_ms: 95th-percentile wall time per IK (ms).
        min_clearance_mm: Least exact distance to the true shapes among the
            verified solutions (None without any).
        median_displacement_deg: Median ||wrap(theta - theta_home)|| of the
            verified solutions (deg; None without any).
        seeds: The seeds used.
    """

    scene: str
    method: str
    solver: str
    runs: int
    verified: int
    infeasible: int
    median_ms: float
    p95_ms: float
    min_clearance_mm: float | None
    median_displacement_deg: float | None
    seeds: list[int]

    @property
    def success_rate(self) -> float:
        return self.verified / self.runs if self.runs else math.nan

    def to_json(self) -> dict:
        d = dataclasses.asdict(self)
        d["success_rate"] = self.success_rate
        return d


def compare_scene(sc, name: str, *, seeds: int, seed: int | None = None,
                  methods: Sequence[tuple[str, str]] = COMPARE_METHODS) -> list[MethodStats]:
    """Solve every target of scenario ``sc`` with every method and ``seeds`` seeds.

    Seeds are ``base + k`` for k < ``seeds`` (base: ``seed`` or the scenario's);
    target i of seed s uses the random seed ``s * 1000 + i``.
    """
    arm = sc.arm_spec()
    scene = build_scene(sc.obstacles)
    home = np.radians(sc.solver.q_seed_deg) if sc.solver.q_seed_deg else np.zeros(arm.num_joints)
    base = sc.seed if seed is None else seed
    seed_list = list(range(base, base + seeds))
    rows = []
    for method, solver in methods:
        problem = build_clutter(arm, scene, clutter_options(sc, method=method, solver=solver))
        times, clearances, moves = [], [], []
        verified = infeasible = runs = 0
        for s in seed_list:
            for i, p in enumerate(sc.targets_m()):
                r = problem.solve(p, seed=s * 1000 + i)
                runs += 1
                if r.status == "infeasible":
                    infeasible += 1
                    continue
                times.append(r.solve_time_s * 1000)
                if r.success:
                    verified += 1
                    clearances.append(r.checks["min_distance_mm"])
                    moves.append(float(np.degrees(np.linalg.norm(wrap_angle(r.q - home)))))
        rows.append(MethodStats(
            scene=name, method=method, solver=solver, runs=runs, verified=verified, infeasible=infeasible,
            median_ms=statistics.median(times) if times else math.nan,
            p95_ms=float(np.percentile(times, 95)) if times else math.nan,
            min_clearance_mm=min(clearances) if clearances else None,
            median_displacement_deg=statistics.median(moves) if moves else None,
            seeds=seed_list,
        ))
    return rows


_COLUMNS = ("scene", "method", "solver", "verified", "rate", "median ms", "p95 ms", "min clearance mm",
            "displacement deg")


def _cells(r: MethodStats) -> list[str]:
    def opt(x, fmt):
        return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)

    return [r.scene, r.method, r.solver, f"{r.verified}/{r.runs}", f"{100 * r.success_rate:.0f}%",
            opt(r.median_ms, ".2f"), opt(r.p95_ms, ".2f"), opt(r.min_clearance_mm, ".3f"),
            opt(r.median_displacement_deg, ".1f")]


def format_table(rows: Sequence[MethodStats]) -> str:
    """The comparison as an aligned plain-text table."""
    cells = [list(_COLUMNS)] + [_cells(r) for r in rows]
    widths = [max(len(c[j]) for c in cells) for j in range(len(_COLUMNS))]
    lines = ["  ".join(c[j].ljust(widths[j]) if j < 3 else c[j].rjust(widths[j]) for j in range(len(c)))
             for c in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def to_markdown(rows: Sequence[MethodStats], *, seeds: int) -> str:
    """The comparison as a markdown document."""
    out = [
        "# Penalty vs constraint formulations in clutter",
        "",
        f"Every target of every scene solved with {seeds} seed(s) per method. *Verified*: position error "
        "within tolerance by Drake forward kinematics and exact SceneGraph signed distances between the "
        "links and the true shapes >= 0. Times are wall time per IK, restarts included. Displacement: "
        "||wrap(theta - theta_home)|| of the verified solutions.",
        "",
        "| " + " | ".join(_COLUMNS) + " |",
        "|" + "|".join("---" if j < 3 else "---:" for j in range(len(_COLUMNS))) + "|",
    ]
    out += ["| " + " | ".join(_cells(r)) + " |" for r in rows]
    infeasible = [r for r in rows if r.infeasible]
    if infeasible:
        out += ["", "Runs reported infeasible (target or base inside an obstacle): "
                + ", ".join(f"{r.scene}/{r.solver}: {r.infeasible}" for r in infeasible)]
    return "\n".join(out) + "\n"


def compare_main(paths: list[Path], seeds: int, out_dir: Path) -> int:
    """``hyperik compare``: compare the methods on each scenario file; write ``out_dir/compare.md``.

    A file that cannot be loaded is reported and skipped (exit code 2 at the end).

    Returns:
        0, or 2 when any file had an error.
    """
    from drake_hyperik.scenario.load import load_scenario

    if seeds < 1:
        print(f"hyperik compare: error: --seeds must be >= 1, got {seeds}")
        return 2
    rows: list[MethodStats] = []
    status = 0
    for path in paths:
        try:
            sc = load_scenario(path)
            if not sc.targets_mm:
                print(f"hyperik compare: {Path(path).name}: no targets_mm, skipped")
                continue
            rows += compare_scene(sc, Path(path).stem, seeds=seeds)
        except HyperIkError as e:
            print(f"hyperik compare: error: {e}")
            status = 2
    print(format_table(rows))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "compare.md").write_text(to_markdown(rows, seeds=seeds))
    (out_dir / "compare.json").write_text(json.dumps({"seeds": seeds, "rows": [r.to_json() for r in rows]},
                                                     indent=2))
    print(f"wrote {out_dir / 'compare.md'}")
    return status
