"""``hyperik compare``: the penalty and constraint formulations side by side, per scene.

For each scenario file and each method -- the paper's penalty (Eq. 6) with
Nelder-Mead, and the constraint formulation with SNOPT or IPOPT -- every
target is solved with K seeds.  Reported per scene and method: the verified
success rate (position error within tolerance and exact SceneGraph distances
to the true shapes >= 0), the median and 95th-percentile wall time per IK,
the least clearance among verified solutions, and the median joint
displacement from home (the scenario's ``solver.q_seed_deg``, or the zero
configuration), ||wrap(theta - theta_home)|| in degrees.  A progress line is
printed as each scene x method finishes; the table is printed at the end and
written as ``compare.md`` (and ``compare.json``) in the output directory.

Every random choice is a recorded seed: target i of seed s is solved with the
random seed ``s * stride + i`` (``stride`` = max(1000, number of targets), so
no two runs share one); scenes, methods, seeds and targets run in a fixed
order, so a run repeats exactly up to the times and the solvers' own time
budgets.  Mistakes (``--seeds`` < 1, a file that does not load, no file with
targets) raise ``InputError`` before anything is solved; the CLI prints them.
"""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from drake_hyperik.arm._kinematics import wrap_angle
from drake_hyperik.errors import InputError
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scene._obstacles import build_scene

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


def _progress(line: str) -> None:
    print(line, flush=True)


def run_seed(s: int, i: int, num_targets: int) -> int:
    """The random seed of target ``i`` under seed ``s``: ``s * max(1000, num_targets) + i`` (all distinct)."""
    return s * max(1000, num_targets) + i


def compare_scene(
    sc,
    name: str,
    *,
    seeds: int,
    seed: int | None = None,
    methods: Sequence[tuple[str, str]] = COMPARE_METHODS,
    log: Callable[[str], None] | None = _progress,
) -> list[MethodStats]:
    """Solve every target of scenario ``sc`` with every method and ``seeds`` seeds.

    Seeds are ``base + k`` for k < ``seeds`` (base: ``seed`` or the scenario's);
    target i of seed s uses the random seed ``run_seed(s, i, number of targets)``.
    ``log`` gets one progress line per method (None: silent).
    """
    arm = sc.load_arm()
    scene = build_scene(sc.obstacles)
    home = np.radians(sc.solver.q_seed_deg) if sc.solver.q_seed_deg else np.zeros(arm.num_positions)
    base = sc.seed if seed is None else seed
    seed_list = list(range(base, base + seeds))
    rows = []
    for method, solver in methods:
        problem = build_clutter(arm, scene, clutter_options(sc, formulation=method, solver=solver))
        times, clearances, moves = [], [], []
        verified = infeasible = runs = 0
        targets = list(sc.targets_m())
        for s in seed_list:
            for i, p in enumerate(targets):
                r = problem.solve(p, seed=run_seed(s, i, len(targets)))
                runs += 1
                if r.status == "infeasible":
                    infeasible += 1
                    continue
                times.append(r.solve_time_s * 1000)
                if r.success:
                    verified += 1
                    clearances.append(r.checks["min_distance_mm"])
                    moves.append(float(np.degrees(np.linalg.norm(wrap_angle(r.q - home)))))
        rows.append(
            MethodStats(
                scene=name,
                method=method,
                solver=solver,
                runs=runs,
                verified=verified,
                infeasible=infeasible,
                median_ms=statistics.median(times) if times else math.nan,
                p95_ms=float(np.percentile(times, 95)) if times else math.nan,
                min_clearance_mm=min(clearances) if clearances else None,
                median_displacement_deg=statistics.median(moves) if moves else None,
                seeds=seed_list,
            )
        )
        if log is not None:
            row = rows[-1]
            log(
                f"hyperik compare: {name} {method}/{solver}: {row.verified}/{row.runs} verified, "
                f"{row.infeasible} infeasible, median {row.median_ms:.2f} ms"
            )
    return rows


_COLUMNS = (
    "scene",
    "method",
    "solver",
    "verified",
    "rate",
    "median ms",
    "p95 ms",
    "min clearance mm",
    "displacement deg",
)


def _cells(r: MethodStats) -> list[str]:
    def opt(x, fmt):
        return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)

    return [
        r.scene,
        r.method,
        r.solver,
        f"{r.verified}/{r.runs}",
        f"{100 * r.success_rate:.0f}%",
        opt(r.median_ms, ".2f"),
        opt(r.p95_ms, ".2f"),
        opt(r.min_clearance_mm, ".3f"),
        opt(r.median_displacement_deg, ".1f"),
    ]


def format_table(rows: Sequence[MethodStats]) -> str:
    """The comparison as an aligned plain-text table."""
    cells = [list(_COLUMNS)] + [_cells(r) for r in rows]
    widths = [max(len(c[j]) for c in cells) for j in range(len(_COLUMNS))]
    lines = ["  ".join(c[j].ljust(widths[j]) if j < 3 else c[j].rjust(widths[j]) for j in range(len(c))) for c in cells]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


def to_markdown(rows: Sequence[MethodStats], *, seeds: int) -> str:
    """The comparison as a markdown document."""
    out = [
        "# Penalty vs constraint formulations in clutter",
        "",
        (
            f"Every target of every scene solved with {seeds} seed(s) per method (target i of seed s: random "
            "seed s * max(1000, targets) + i). *Verified*: position error "
            "within tolerance by Drake forward kinematics and exact SceneGraph signed distances between the "
            "links and the true shapes >= 0. Times are wall time per IK, restarts included. Displacement: "
            "||wrap(theta - theta_home)|| of the verified solutions."
        ),
        "",
        "| " + " | ".join(_COLUMNS) + " |",
        "|" + "|".join("---" if j < 3 else "---:" for j in range(len(_COLUMNS))) + "|",
    ]
    out += ["| " + " | ".join(_cells(r)) + " |" for r in rows]
    infeasible = [r for r in rows if r.infeasible]
    if infeasible:
        out += [
            "",
            "Runs reported infeasible (target or base inside an obstacle): "
            + ", ".join(f"{r.scene}/{r.solver}: {r.infeasible}" for r in infeasible),
        ]
    return "\n".join(out) + "\n"


def compare_main(paths: list[Path], seeds: int, out_dir: Path) -> int:
    """``hyperik compare``: compare the methods on each scenario file; write ``out_dir/compare.md``.

    Every file is loaded before anything is solved; a file without
    ``targets_mm`` (a path scenario) is skipped with a note.

    Returns:
        0 (a method that fails where another succeeds is a finding, not an error).

    Raises:
        InputError: ``seeds`` < 1, a file that does not load (naming it), or no
            file with targets.
    """
    from drake_hyperik.scenario._load import load_scenario

    if seeds < 1:
        raise InputError("--seeds", seeds, "must be >= 1")
    scenarios = []
    for path in paths:
        sc = load_scenario(path)  # raises InputError naming the file and field
        if not sc.targets_mm:
            _progress(f"hyperik compare: {Path(path).name}: no targets_mm, skipped")
            continue
        scenarios.append((Path(path).stem, sc))
    if not scenarios:
        raise InputError("scenario", [str(p) for p in paths], "holds no scenario with targets_mm to compare")
    _progress(f"hyperik compare: {len(scenarios)} scene(s) x {len(COMPARE_METHODS)} methods x {seeds} seed(s)")
    rows: list[MethodStats] = []
    for name, sc in scenarios:
        rows += compare_scene(sc, name, seeds=seeds)
    print(format_table(rows))
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "compare.md").write_text(to_markdown(rows, seeds=seeds))
    (out_dir / "compare.json").write_text(
        json.dumps(
            {
                "seeds": seeds,
                "run_seed": "seed * max(1000, targets) + target index",
                "rows": [r.to_json() for r in rows],
            },
            indent=2,
        )
    )
    print(f"wrote {out_dir / 'compare.md'}")
    return 0
