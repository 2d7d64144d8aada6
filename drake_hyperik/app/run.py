"""The scenario runner behind ``hyperik run``.

For each scenario file: load and check it, build the model, solve every
target (verified), find multiple solutions if asked, then write
``results.json``, PNG plots and a Meshcat HTML view into ``<out>/<scenario>``.
One bad target (out of reach, infeasible, not solved) is reported and the run
goes on; one bad scenario file is reported (exit code 2 at the end) and the
other files still run.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from drake_hyperik.app.model_run import run_model_scenario
from drake_hyperik.errors import HyperIkError, InputError
from drake_hyperik.ik.clutter import build_clutter
from drake_hyperik.ik.multistart import (
    global_search,
    multistart,
    starts_sweep,
)
from drake_hyperik.ik.program import build_ik
from drake_hyperik.ik.result import IkResult
from drake_hyperik.ik.solve import solve_ik
from drake_hyperik.scenario.load import load_scenario
from drake_hyperik.scenario.model import build_scenario_model, uses_model_runner
from drake_hyperik.scenario.options import clutter_options, multistart_options
from drake_hyperik.scenario.schema import Scenario
from drake_hyperik.scene.obstacles import build_scene

__all__ = ["run_scenario", "run_scenarios"]


def _log(msg: str):
    print(msg, flush=True)


def run_scenario(sc: Scenario, *, name: str, out_dir: Path, html: bool = True, quick: bool = False) -> dict:
    """Run one loaded scenario; write its results into ``out_dir``.

    Returns:
        The JSON-ready results (also written to ``out_dir/results.json``).
    """
    from drake_hyperik.report import plots as report

    if uses_model_runner(sc):  # a model-file arm or 6-D poses
        return run_model_scenario(sc, name=name, out_dir=out_dir, html=html, quick=quick)
    t_start = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    # 1. Model: the arm (and the scene).
    arm = sc.arm_spec()
    model = build_scenario_model(sc)
    options = sc.ik_options()
    # With obstacles, targets are solved by drake_hyperik.ik.clutter (the constraint
    # formulation, or the paper's penalty method when solver.method is nelder-mead)
    # and verified by exact distances to the true shapes.
    scene = build_scene(sc.obstacles) if sc.obstacles else None
    clutter = None
    if scene is not None:
        method = "penalty" if sc.solver.method == "nelder-mead" else "constraint"
        clutter = build_clutter(arm, scene, clutter_options(sc, method=method))
    results: dict = {
        "scenario": name,
        "description": sc.description,
        "seed": sc.seed,
        "arm": {
            "modules": arm.modules,
            "dof": arm.num_joints,
            "link_lengths_mm": [x * 1000 for x in arm.link_lengths_m],
            "reach_mm": arm.reach_m * 1000,
        },
        "solver": sc.solver.method,
        "targets": [],
    }
    if scene is not None:
        results["obstacles"] = [
            {"name": ob.name, "kind": ob.kind,
             "boxes_mm": [{"part": b.name, "lower_mm": (b.lower_m * 1000).tolist(),
                           "upper_mm": (b.upper_m * 1000).tolist()} for b in ob.boxes]}
            for ob in scene.obstacles
        ]
        results["clutter"] = {"method": clutter.options.method, "solver": clutter.options.solver,
                              "geometry": clutter.options.geometry,
                              "clearance_mm": clutter.options.clearance_m * 1000,
                              "link_model": clutter.options.point_model.link_model}
    # 2. IK per target, each verified; one failure never stops the others.
    program = build_ik(model, options)
    solved: list[IkResult] = []
    for i, p in enumerate(sc.targets_m()):
        try:
            if clutter is not None:
                r = clutter.solve(p, seed=sc.seed + i, q_seed=sc.q_seed())
            else:
                r = solve_ik(model, p, options=options, program=program, seed=sc.seed + i, q_seed=sc.q_seed())
        except HyperIkError as e:
            results["targets"].append({"target_mm": (p * 1000).tolist(), "success": False, "status": "error",
                                       "reason": str(e)})
            _log(f"  target {np.round(p * 1000, 3).tolist()} mm: error: {e}")
            continue
        results["targets"].append(r.to_json())
        solved.append(r)
        tag = "ok" if r.success else r.status
        _log(
            f"  target {np.round(p * 1000, 3).tolist()} mm: {tag}, error {r.error_m * 1000:.2e} mm, "
            f"{r.solve_time_s * 1000:.2f} ms" + (f" ({r.reason})" if r.reason else "")
        )
    # 3. Multiple solutions.
    multi = []
    if sc.multistart.kind != "none":
        mopt = multistart_options(sc, quick=quick)
        base = sc.ik_options()
        for i, p in enumerate(sc.targets_m()):
            if arm.distance_to_workspace_m(p) > 0:
                continue
            fn = multistart if sc.multistart.kind == "multistart" else global_search
            ms = fn(model, p, options=mopt, seed=sc.seed + i, ik_options=base)
            multi.append(ms)
            _log(
                f"  {sc.multistart.kind} {np.round(p * 1000, 3).tolist()} mm: {len(ms.solutions)} distinct "
                f"solutions from {len(ms.starts)} local solves in {ms.elapsed_s:.3f} s"
            )
        results["multistart"] = [ms.to_json() for ms in multi]
        if sc.multistart.starts_sweep and multi:
            counts = sc.multistart.starts_sweep[:2] if quick else sc.multistart.starts_sweep
            sweep = starts_sweep(model, multi[0].target_m, counts, options=mopt, seed=sc.seed, ik_options=base)
            results["starts_sweep"] = {
                str(k): {
                    "distinct_solutions": len(v.solutions),
                    "converged_f_mm2": [(s.error_m * 1000) ** 2 for s in v.solutions],
                    "elapsed_s": v.elapsed_s,
                }
                for k, v in sweep.items()
            }
            report.plot_starts_sweep(sweep, out_dir / "converged_vs_starts.png")
    # 3b. Paths: redundancy resolution, baseline and whole-path, verified; CSV/PNG/HTML per path.
    if sc.paths:
        from drake_hyperik.app.paths import run_paths

        results.update(run_paths(sc, out_dir, html=html, quick=quick, log=_log))
    # 4. Report: plots and the 3-D view.
    ok = [r for r in solved if r.success]
    if ok:
        report.plot_configurations(
            arm,
            [(f"({', '.join(f'{v:g}' for v in np.round(r.target_m * 1000, 3))}) mm", r.q, r.target_m) for r in ok],
            out_dir / "configurations.png",
            boxes_mm=[np.array([b.lower_m, b.upper_m]) * 1000 for b in scene.boxes] if scene else (),
            draw_scene=(lambda ax: report.draw_scene_3d(ax, scene)) if scene else None,
        )
    hist = [(f"{np.round(r.target_m * 1000, 2).tolist()}", r.history_mm2) for r in ok if r.history_mm2]
    if hist:
        report.plot_convergence(hist, out_dir / "convergence.png")
    for k, ms in enumerate(multi):
        if ms.solutions:
            report.plot_configurations(
                arm,
                [(f"solution {j + 1}", s.q, ms.target_m) for j, s in enumerate(ms.solutions)],
                out_dir / f"{ms.kind}_{k}_solutions.png",
            )
            report.plot_basins(ms, out_dir / f"{ms.kind}_{k}_basins.png")
    if html:
        from drake_hyperik.report.views import solutions_html

        shown = [(f"target{i}", r.q) for i, r in enumerate(solved)]
        for k, ms in enumerate(multi):
            shown += [(f"{ms.kind}{k}_solution{j + 1}", s.q) for j, s in enumerate(ms.solutions)]
        if shown:
            solutions_html(arm, shown, out_dir / "view.html", targets=list(sc.targets_m()),
                           obstacles=scene.drawing_geometry() if scene else ())
    results["elapsed_s"] = time.perf_counter() - t_start
    (out_dir / "results.json").write_text(json.dumps(results, indent=2))
    return results


def run_scenarios(paths: list[Path], *, out_dir: Path, html: bool = True, quick: bool = False) -> int:
    """Run scenario files; print progress and a summary.  Returns the exit code."""
    summary = []
    bad_files = 0
    for path in paths:
        _log(f"[{path.name}]")
        try:
            sc = load_scenario(path)
        except InputError as e:
            _log(f"hyperik: error: {e}")
            bad_files += 1
            continue
        res = run_scenario(sc, name=path.stem, out_dir=out_dir / path.stem, html=html, quick=quick)
        targets = res["targets"]
        n_ok = sum(t["success"] for t in targets)
        errs = [t["error_mm"] for t in targets if t.get("success")]
        times = [t["solve_time_s"] for t in targets if "solve_time_s" in t]
        extra = ""
        if "paths" in res:
            ok_paths = sum(p.get("methods", {}).get("redundancy", {}).get("success", False) for p in res["paths"])
            extra = f"{ok_paths}/{len(res['paths'])} paths "
        if "multistart" in res:
            extra = ", ".join(f"{m['distinct_solutions']} sol." for m in res["multistart"])
        summary.append((path.stem, len(targets), n_ok, max(errs) if errs else float("nan"),
                        float(np.median(times)) * 1000 if times else float("nan"), extra, res["elapsed_s"]))
        _log(f"  -> {out_dir / path.stem}")
    _log("")
    _log(f"{'scenario':<28} {'targets':>7} {'solved':>6} {'max err (mm)':>12} {'median (ms)':>11}  {'time (s)':>8}  multi")
    for name, n, k, e, t, extra, el in summary:
        err = f"{e:.2e}" if e == e else "-"
        med = f"{t:.2f}" if t == t else "-"
        _log(f"{name:<28} {n:>7} {k:>6} {err:>12} {med:>11}  {el:>8.2f}  {extra}")
    return 2 if bad_files else 0
