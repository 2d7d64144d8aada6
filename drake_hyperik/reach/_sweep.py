"""``hyperik sweep SPEC.yaml``: scenarios x methods x seeds on the reach engine, resumable.

``hyperik compare`` at scale: every target of every scenario, solved by
every method with every seed, one Parquet row per solve, one chunk (file,
Dask task) per (scenario, method, seed) cell.  The spec file (``SweepSpec``)::

    # Scenario files: bundled names or paths relative to this file.
    scenarios: [fig12_three_spheres, fig13_mixed]
    # Seeds: target i of seed s is solved with the random seed s * 1000 + i.
    seeds: [0, 1, 2]
    # method/solver pairs (default [constraint/snopt]).
    methods: [penalty/nelder-mead, constraint/snopt, constraint/ipopt]
    # Optional: override every scenario's solver.max_attempts / time_budget_s.
    max_attempts: 20
    time_budget_s: 5.0

Every ``success`` is re-verified here from the returned joints (Drake FK and
exact distances), independently of the solver's own verification.  A
scenario's wall-time budget can end a solve early on a slow or loaded
machine; set ``time_budget_s`` high and bound the work by ``max_attempts``
for results that do not depend on the machine.
"""

from __future__ import annotations

import dataclasses
import math
import re
import statistics
from pathlib import Path

import numpy as np
import pyarrow as pa
import yaml

from drake_hyperik.arm._plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._acceptance import Task, accept
from drake_hyperik.ik._clutter import build_clutter
from drake_hyperik.reach._engine import Chunk, RunSummary, run_chunks
from drake_hyperik.reach._files import read_chunks
from drake_hyperik.reach._grid import ScenarioSource, scenario_source
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.units import M_TO_MM

SWEEP_METHODS = ("penalty/nelder-mead", "constraint/snopt", "constraint/ipopt")
MAX_RUNS = 1_000_000  # scenario x method x seed cells of one sweep

SWEEP_SCHEMA = pa.schema(
    [
        ("scenario", pa.string()),
        ("method", pa.string()),  # penalty or constraint
        ("solver", pa.string()),  # nelder-mead, snopt or ipopt
        ("seed", pa.int64()),  # the sweep's seed s
        ("target", pa.int32()),  # index i in the scenario's targets_mm
        ("x_mm", pa.float64()),
        ("y_mm", pa.float64()),
        ("z_mm", pa.float64()),
        ("status", pa.string()),  # solved, infeasible, not_solved, unreachable, or not_verified
        ("success", pa.bool_()),  # verified here: Drake FK error <= tolerance and exact distances >= 0
        ("error_mm", pa.float64()),  # position error by Drake FK
        ("min_distance_mm", pa.float64()),  # least exact link-solid distance (null: no obstacles)
        ("attempts", pa.int32()),  # local solves made
        ("q_rad", pa.list_(pa.float64())),  # the returned joints
        ("random_seed", pa.int64()),  # s * 1000 + i
        ("reason", pa.string()),
        ("time_s", pa.float64()),  # wall time of the solve (varies run to run)
    ]
)


@dataclasses.dataclass(frozen=True)
class SweepSpec:
    """A sweep's spec file, checked.

    Attributes:
        scenarios: Scenario files: bundled names or paths relative to the spec file.
        seeds: Seeds s >= 0; target i of seed s uses the random seed s * 1000 + i.
        methods: ``method/solver`` pairs from ``SWEEP_METHODS``.
        max_attempts: Every scenario's ``solver.max_attempts`` (0: the scenario's own).
        time_budget_s: Every scenario's ``solver.time_budget_s`` (0: the scenario's own).
    """

    scenarios: tuple[str, ...]
    seeds: tuple[int, ...]
    methods: tuple[str, ...] = ("constraint/snopt",)
    max_attempts: int = 0
    time_budget_s: float = 0.0


def _is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _read_mapping(path: Path, file: str) -> dict:
    """The spec file's YAML mapping, its keys checked against ``SweepSpec``'s fields."""
    if not path.is_file():
        raise InputError(None, None, "does not exist" if not path.exists() else "is not a file", file=file)
    try:
        raw = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as e:
        raise InputError(None, None, f"cannot be read ({e})", file=file) from None
    except yaml.YAMLError as e:
        raise InputError(None, None, f"is not valid YAML: {str(e).splitlines()[0]}", file=file) from None
    if not isinstance(raw, dict):
        raise InputError(None, None, "must be a mapping with scenarios, seeds and methods", file=file)
    known = [f.name for f in dataclasses.fields(SweepSpec)]
    for key in raw:
        if key not in known:
            raise InputError(str(key), raw[key], f"is an unknown key (known: {', '.join(known)})", file=file)
    return raw


def _check_lists(raw: dict, file: str) -> dict:
    """``scenarios``, ``seeds`` and ``methods``: non-empty lists; seeds distinct integers, known methods."""
    for key in ("scenarios", "seeds"):
        if key not in raw:
            raise InputError(key, None, "is required", file=file)
    lists = {}
    for key in ("scenarios", "seeds", "methods"):
        v = raw.get(key, list(SweepSpec.methods) if key == "methods" else None)
        if not isinstance(v, list) or not v:
            raise InputError(key, v, "must be a non-empty list", file=file)
        lists[key] = v
    for i, s in enumerate(lists["seeds"]):
        if not _is_int(s) or not 0 <= s < 2**53:
            raise InputError(f"seeds[{i}]", s, "must be an integer >= 0", file=file)
    if len(set(lists["seeds"])) != len(lists["seeds"]):
        raise InputError("seeds", lists["seeds"], "repeats a seed", file=file)
    for i, m in enumerate(lists["methods"]):
        if m not in SWEEP_METHODS:
            raise InputError(f"methods[{i}]", m, f"is not one of {list(SWEEP_METHODS)}", file=file)
    return lists


def _check_limits(raw: dict, file: str) -> tuple[int, float]:
    """``max_attempts`` (count) and ``time_budget_s`` (s), each 0 for the scenario's own."""
    attempts = raw.get("max_attempts", 0)
    if not _is_int(attempts) or not 0 <= attempts <= 100_000:
        raise InputError(
            "max_attempts", attempts, "must be an integer in [0, 100000] (0: the scenario's own)", file=file
        )
    budget = raw.get("time_budget_s", 0.0)
    if (
        isinstance(budget, bool)
        or not isinstance(budget, (int, float))
        or not (math.isfinite(budget) and 0 <= budget <= 1e6)
    ):
        raise InputError("time_budget_s", budget, "must be a number in [0, 1e6] s (0: the scenario's own)", file=file)
    return attempts, budget


def _load_sources(names: list, path: Path, file: str) -> list[ScenarioSource]:
    """Each scenario resolved next to the spec file, loaded and checked to have targets; distinct names."""
    sources = []
    for i, name in enumerate(names):
        if not isinstance(name, str) or not name:
            raise InputError(f"scenarios[{i}]", name, "must be a scenario file or bundled name", file=file)
        src = scenario_source(name, base_dir=path.resolve().parent, field=f"scenarios[{i}]", file=file)
        if not src.load().targets_mm:
            raise InputError(f"scenarios[{i}]", name, "has no targets_mm to solve", file=file)
        sources.append(src)
    if len({s.name for s in sources}) != len(sources):
        raise InputError("scenarios", names, "names two files of the same name", file=file)
    return sources


def load_sweep_spec(path: str | Path) -> tuple[SweepSpec, list[ScenarioSource]]:
    """Read and check a spec file; errors name the file, the field and the value.

    Returns:
        The spec and its scenarios' sources (each scenario loaded and checked).
    """
    path = Path(path)
    file = str(path)
    raw = _read_mapping(path, file)
    lists = _check_lists(raw, file)
    attempts, budget = _check_limits(raw, file)
    sources = _load_sources(lists["scenarios"], path, file)
    runs = len(sources) * len(lists["seeds"]) * len(lists["methods"])
    if runs > MAX_RUNS:
        raise InputError(
            "seeds",
            f"<{len(lists['seeds'])} seeds>",
            f"make {runs:,} cells, above the limit of {MAX_RUNS:,}",
            file=file,
        )
    spec = SweepSpec(tuple(lists["scenarios"]), tuple(lists["seeds"]), tuple(lists["methods"]), attempts, float(budget))
    return spec, sources


@dataclasses.dataclass(frozen=True)
class SweepTask:
    """One cell: every target of ``source`` by ``method/solver`` with seed ``seed``."""

    source: ScenarioSource
    method: str
    solver: str
    seed: int
    max_attempts: int
    time_budget_s: float


def plan_sweep(spec: SweepSpec, sources: list[ScenarioSource]) -> tuple[list[Chunk], dict]:
    """The chunks (scenario-major, then method, then seed) and the manifest of a sweep."""
    chunks: list[Chunk] = []
    for src in sources:
        targets = len(src.load().targets_mm)
        for m in spec.methods:
            method, solver = m.split("/")
            for seed in spec.seeds:
                task = SweepTask(src, method, solver, seed, spec.max_attempts, spec.time_budget_s)
                chunks.append(Chunk(len(chunks), targets, task))
    manifest = {
        "format": "hyperik sweep 1",
        "scenarios": [{"name": s.name, "sha256": s.sha256} for s in sources],
        "seeds": list(spec.seeds),
        "methods": list(spec.methods),
        "max_attempts": spec.max_attempts,
        "time_budget_s": spec.time_budget_s,
    }
    return chunks, manifest


_CACHE: dict[tuple, tuple] = {}
_TIMES = re.compile(r" \([0-9.]+ s\)")  # times leave the reasons: they are in time_s


def _problem(task: SweepTask):
    """This process's (scenario, clutter problem, obstacle-free model) of a task, built once."""
    key = (task.source.path, task.source.sha256, task.method, task.solver, task.max_attempts, task.time_budget_s)
    if key not in _CACHE:
        sc = task.source.load()
        options = clutter_options(sc, formulation=task.method, solver=task.solver)
        if task.max_attempts:
            options = dataclasses.replace(options, max_attempts=task.max_attempts)
        if task.time_budget_s:
            options = dataclasses.replace(options, time_budget_s=task.time_budget_s)
        arm = sc.load_arm()
        if len(_CACHE) >= 16:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = (sc, build_clutter(arm, build_scene(sc.obstacles), options), build_model(arm))
    return _CACHE[key]


def solve_cell(task: SweepTask) -> list[dict]:
    """The rows of one cell (the function Dask runs); a failing target is a row with status ``error``."""
    sc, problem, free = _problem(task)
    rows = []
    for i, p in enumerate(sc.targets_m()):
        row = {
            "scenario": task.source.name,
            "method": task.method,
            "solver": task.solver,
            "seed": task.seed,
            "target": i,
            "x_mm": float(p[0] * M_TO_MM),
            "y_mm": float(p[1] * M_TO_MM),
            "z_mm": float(p[2] * M_TO_MM),
            "random_seed": task.seed * 1000 + i,
        }
        try:
            r = problem.solve(p, seed=task.seed * 1000 + i)
            task_ = Task(p, tolerance_m=problem.options.tolerance_m, clearance_m=problem.options.required_clearance_m)
            ok, figures = accept(free, r.q, task_, problem.verifier)
            err = figures["error_mm"] / M_TO_MM if figures.get("error_mm") is not None else np.inf
            dist = figures["min_distance_mm"] / M_TO_MM if figures.get("min_distance_mm") is not None else -np.inf
            status = r.status if not r.success or ok else "not_verified"
            row |= {
                "status": status,
                "success": bool(r.success and ok),
                "error_mm": err * M_TO_MM,
                "min_distance_mm": dist * M_TO_MM if np.isfinite(dist) else None,
                "attempts": r.attempts,
                "q_rad": [float(v) for v in r.q],
                "reason": _TIMES.sub("", r.reason),
                "time_s": r.solve_time_s,
            }
        except Exception as e:  # noqa: BLE001 -- a bad target is a row, not a failed sweep
            row |= {"status": "error", "success": False, "reason": f"{type(e).__name__}: {e}"}
        rows.append(row)
    return rows


def run_sweep(
    spec_file: str | Path,
    *,
    out_dir: str | Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    max_chunks: int | None = None,
    progress: bool = True,
) -> tuple[Path, RunSummary]:
    """Run (or resume) the sweep of ``spec_file`` into ``out_dir`` (default ``out/sweep/<spec name>``)."""
    spec, sources = load_sweep_spec(spec_file)
    chunks, manifest = plan_sweep(spec, sources)
    out_dir = Path(out_dir) if out_dir is not None else Path("out") / "sweep" / Path(spec_file).stem
    summary = run_chunks(
        chunks,
        solve_cell,
        out_dir=out_dir,
        manifest=manifest,
        schema=SWEEP_SCHEMA,
        workers=workers,
        scheduler=scheduler,
        max_chunks=max_chunks,
        progress=progress,
        label=f"sweep {Path(spec_file).stem}",
    )
    return out_dir, summary


def read_sweep(out_dir: str | Path) -> pa.Table:
    """The finished rows of a sweep folder, in chunk order."""
    return read_chunks(out_dir, SWEEP_SCHEMA)


def summary_table(table: pa.Table) -> str:
    """Per scenario and method/solver: verified runs, median and p95 ms, least clearance."""
    groups: dict[tuple, list[dict]] = {}
    for row in table.to_pylist():
        groups.setdefault((row["scenario"], row["method"], row["solver"]), []).append(row)
    head = (
        f"{'scenario':<24} {'method':<10} {'solver':<11} {'verified':>9} {'median ms':>9} {'p95 ms':>8} "
        f"{'min clr mm':>10}"
    )
    lines = [head, "-" * len(head)]
    for (name, method, solver), rows in groups.items():
        ok = [r for r in rows if r["success"]]
        ms = [r["time_s"] * 1000 for r in rows if r["time_s"] is not None and r["status"] != "infeasible"]
        clr = [r["min_distance_mm"] for r in ok if r["min_distance_mm"] is not None]
        lines.append(
            f"{name:<24} {method:<10} {solver:<11} {len(ok):>4}/{len(rows):<4} "
            f"{statistics.median(ms) if ms else math.nan:>9.2f} "
            f"{float(np.percentile(ms, 95)) if ms else math.nan:>8.2f} "
            f"{min(clr) if clr else math.nan:>10.3f}"
        )
    return "\n".join(lines)
