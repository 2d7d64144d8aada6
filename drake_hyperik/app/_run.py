"""The scenario runner behind ``hyperik run``.

For each scenario file: load and check it, build the model, solve every
target (verified), find multiple solutions and solve the paths if asked, then
write ``results.json`` (first, atomically: the plots cannot lose it), the PNG
plots and a Meshcat HTML view into ``<out>/<scenario>``.  One bad target (out
of reach, infeasible, not solved, even an unexpected error) is recorded and the
run goes on; one bad scenario file is reported in one line and the other files
still run.  The exit code is the worst over the files: 0 every target and path
solved, 1 some not solved, 2 bad input, 3 an internal error (a bug; its
traceback is written beside the results).
"""

from __future__ import annotations

import json
import os
import reprlib
import sys
import time
import traceback
from pathlib import Path

import numpy as np

from drake_hyperik.app._figures import plot_scenario, view_scenario
from drake_hyperik.app._outcomes import (
    SUMMARY_HEADER,
    FileRun,
    declared_outcomes,
    summary_row,
    surprise_lines,
    surprises,
)
from drake_hyperik.app._setup import Setup, build_setup
from drake_hyperik.errors import HyperIkError, InputError
from drake_hyperik.ik._multistart import global_search, multistart, starts_sweep
from drake_hyperik.ik._pose import solve_pose_ik
from drake_hyperik.ik._solve import solve_ik
from drake_hyperik.report._page import write_index
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._model import pose_targets
from drake_hyperik.scenario._options import multistart_options
from drake_hyperik.scenario._schema import Scenario
from drake_hyperik.units import M_TO_MM, rad_to_deg

EXIT_OK, EXIT_UNSOLVED, EXIT_BAD_INPUT, EXIT_INTERNAL = 0, 1, 2, 3
# Up to this many targets every target gets a line; beyond, a progress line every N targets.
VERBOSE_TARGETS = 50

_short = reprlib.Repr()
_short.maxlist = _short.maxtuple = 6
_short.maxstring = _short.maxother = 80


def error_line(e: BaseException) -> str:
    """The one line ``hyperik`` prints for an error: file, field (or argument) and value, short."""
    if isinstance(e, InputError):
        where = f"{e.file}: " if e.file else ""
        if e.field is None:
            return f"hyperik: error: {where}{e.problem}"
        field = f"argument {e.field}" if e.field.startswith("-") else f"field '{e.field}'"
        value = "" if e.value is None else f"{_short.repr(e.value)} "
        return f"hyperik: error: {where}{field}: {value}{e.problem}"
    return "hyperik: error: " + " ".join(str(e).split())


def _log(msg: str):
    print(msg, flush=True)


def _mm(p) -> list:
    return np.round(np.asarray(p) * M_TO_MM, 3).tolist()


def _arm_summary(arm, model) -> dict:
    """The results header's ``arm``: the same fields for every arm (``modules`` for the paper's family)."""
    loaded = model.loaded
    held = [n for n, h in zip(arm.joint_names, arm.held) if h]
    out = {
        "name": arm.name,
        "dof": arm.dof,
        "num_positions": arm.num_positions,
        "joint_names": list(arm.joint_names),
        "held_positions": held,
        "link_lengths_mm": [x * M_TO_MM for x in arm.link_lengths_m],
        "reach_mm": arm.reach_m * M_TO_MM,
        "shoulder_mm": (arm.shoulder_m * M_TO_MM).tolist(),
        "base_frame": loaded.base_frame,
        "tip_frame": loaded.tip_frame,
        "tip_offset_mm": [x * M_TO_MM for x in loaded.tip_offset_m],
        "collision": loaded.collision_mode,
        "notes": list(loaded.notes),
    }
    if arm.spec is not None:
        out["modules"] = arm.spec.modules
    else:
        out["model"] = arm.file
        out["held_joints"] = list(loaded.held_joint_names)
    return out


def _header(sc: Scenario, name: str, s: Setup) -> dict:
    results: dict = {
        "scenario": name,
        "description": sc.description,
        "seed": sc.seed,
        "arm": _arm_summary(s.arm, s.built_model()),
        "solver": sc.solver.name,
        "targets": [],
    }
    if s.scene is not None:
        results["obstacles"] = [
            {
                "name": ob.name,
                "kind": ob.kind,
                "boxes_mm": [
                    {
                        "part": b.name,
                        "lower_mm": (b.lower_m * M_TO_MM).tolist(),
                        "upper_mm": (b.upper_m * M_TO_MM).tolist(),
                    }
                    for b in ob.boxes
                ],
            }
            for ob in s.scene.obstacles
        ]
        assert s.clutter is not None  # build_setup sets the scene and the clutter problem together
        o = s.clutter.options
        results["clutter"] = {
            "formulation": o.formulation,
            "solver": o.solver,
            "geometry": o.geometry,
            "clearance_mm": o.clearance_m * M_TO_MM,
            "link_model": o.point_model.link_model,
            "arm_geometry": s.built_model().loaded.collision_mode,
            "self_collision": o.self_collision,
            "self_collision_filtered_pairs": [list(p) for p in s.clutter.verifier.filtered_pairs],
        }
    return results


def _solve_one(sc: Scenario, s: Setup, i: int, p: np.ndarray, q_seed):
    """``(IkResult or None, JSON entry)`` of target ``i``; an error becomes an entry, never a raise."""
    try:
        if s.clutter is not None:
            r = s.clutter.solve(p, seed=sc.seed + i, q_seed=q_seed)
        else:
            r = solve_ik(s.model, p, options=s.options, program=s.program, seed=sc.seed + i, q_seed=q_seed)
    except HyperIkError as e:
        return None, {"target_mm": _mm(p), "success": False, "status": "error", "reason": str(e), "seed": sc.seed + i}
    except Exception as e:  # noqa: BLE001 -- a bug in one target must not lose the others
        return None, {
            "target_mm": _mm(p),
            "success": False,
            "status": "error",
            "seed": sc.seed + i,
            "reason": f"internal error: {type(e).__name__}: {e}",
        }
    r.joint_names = r.joint_names or tuple(s.arm.joint_names)
    return r, r.to_json()


def _solve_targets(sc: Scenario, s: Setup, results: dict) -> list:
    """IK per target, each verified; returns ``(index, IkResult)`` of those that returned one."""
    targets = sc.targets_m()
    n, q_seed, t0 = len(targets), sc.q_seed(), time.perf_counter()
    every = max(VERBOSE_TARGETS, -(-n // 20))
    solved = []
    for i, p in enumerate(targets):
        r, entry = _solve_one(sc, s, i, p, q_seed)
        results["targets"].append(entry)
        if r is not None:
            solved.append((i, r))
        if n <= VERBOSE_TARGETS:
            tag = entry["status"] if not entry["success"] else "ok"
            err = f", error {r.error_m * M_TO_MM:.2e} mm, {r.solve_time_s * 1000:.2f} ms" if r is not None else ""
            reason = f" ({entry['reason']})" if entry.get("reason") else ""
            _log(f"  target {_mm(p)} mm: {tag}{err}{reason}")
        elif (i + 1) % every == 0 or i + 1 == n:
            ok = sum(t["success"] for t in results["targets"])
            _log(f"  targets {i + 1:,}/{n:,}: {ok:,} solved, {time.perf_counter() - t0:.1f} s")
    return solved


def _solve_poses(sc: Scenario, s: Setup, results: dict) -> list:
    """6-D poses, each verified in position and orientation (and clearance among obstacles)."""
    solved = []
    q_seed = sc.q_seed()
    for j, target in enumerate(pose_targets(sc)):
        label = f"{np.round(target.p_W_m * M_TO_MM, 3).tolist()} mm, rpy {np.round(target.rpy_deg, 2).tolist()} deg"
        seed = sc.seed + len(sc.targets_mm) + j
        try:
            if s.clutter is not None:
                r = s.clutter.solve_pose(target, seed=seed, q_seed=q_seed)
            else:
                r = solve_pose_ik(s.model, target, options=s.options, seed=seed, q_seed=q_seed)
        except HyperIkError as e:
            results["targets"].append(
                {"target_mm": _mm(target.p_W_m), "success": False, "status": "error", "reason": str(e), "seed": seed}
            )
            _log(f"  pose {label}: error: {e}")
            continue
        r.joint_names = r.joint_names or tuple(s.arm.joint_names)
        results["targets"].append(r.to_json())
        solved.append((len(results["targets"]) - 1, r))
        _log(
            f"  pose {label}: {'ok' if r.success else r.status}, error {r.error_m * M_TO_MM:.2e} mm "
            f"{rad_to_deg(r.orientation_error_rad):.2e} deg, {r.solve_time_s * 1000:.2f} ms"
            + (f" ({r.reason})" if r.reason else "")
        )
    return solved


def _solve_multistart(sc: Scenario, s: Setup, results: dict, *, quick: bool):
    """Multiple solutions per reachable target and the starts sweep (Fig. 8), if asked."""
    if sc.multistart.kind == "none":
        return [], None
    mopt, multi = multistart_options(sc, quick=quick), []
    fn = multistart if sc.multistart.kind == "multistart" else global_search
    results["multistart"] = []
    for i, p in enumerate(sc.targets_m()):
        if s.arm.distance_to_workspace_m(p) > 0:
            continue
        # Among obstacles: starts screened by Eq. (6), every kept solution through the one acceptance.
        hooks = dict(zip(("score", "accept", "local"), s.clutter.multistart_hooks(p))) if s.clutter is not None else {}
        try:
            ms = fn(s.model, p, options=mopt, seed=sc.seed + i, ik_options=s.options, **hooks)
        except Exception as e:  # noqa: BLE001 -- one target's search must not lose the others
            reason = str(e) if isinstance(e, HyperIkError) else f"internal error: {type(e).__name__}: {e}"
            results["multistart"].append(
                {
                    "kind": sc.multistart.kind,
                    "target_mm": _mm(p),
                    "seed": sc.seed + i,
                    "distinct_solutions": 0,
                    "error": reason,
                }
            )
            _log(f"  {sc.multistart.kind} {_mm(p)} mm: error: {reason}")
            continue
        multi.append(ms)
        results["multistart"].append(ms.to_json())
        _log(
            f"  {sc.multistart.kind} {_mm(p)} mm: {len(ms.solutions)} distinct "
            f"solutions from {len(ms.starts)} local solves in {ms.elapsed_s:.3f} s"
        )
    sweep = None
    if sc.multistart.starts_sweep and multi:
        counts = sc.multistart.starts_sweep[:2] if quick else sc.multistart.starts_sweep
        p0 = multi[0].target_m  # among obstacles, its starts screened and solutions accepted as above
        hooks = dict(zip(("score", "accept", "local"), s.clutter.multistart_hooks(p0))) if s.clutter is not None else {}
        sweep = starts_sweep(s.model, p0, counts, options=mopt, seed=sc.seed, ik_options=s.options, **hooks)
        results["starts_sweep"] = {
            str(k): {
                "distinct_solutions": len(v.solutions),
                "converged_f_mm2": v.converged_f_mm2(),
                "elapsed_s": v.elapsed_s,
            }
            for k, v in sweep.items()
        }
    return multi, sweep


def write_results(results: dict, out_file: Path) -> Path:
    """Write ``results`` as JSON atomically (a temporary file, then ``os.replace``)."""
    tmp = out_file.with_name(f".{out_file.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w") as f:
            json.dump(results, f, indent=2)
        os.replace(tmp, out_file)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out_file


def run_scenario(
    sc: Scenario, *, name: str, out_dir: Path, html: bool = True, quick: bool = False, plots: bool = True
) -> dict:
    """Run one loaded scenario; write its results into ``out_dir`` (``plots=False``: no PNG plots).

    Returns:
        The JSON-ready results (also written to ``out_dir/results.json``).
    """
    from drake_hyperik.app._paths import solve_paths, write_path_files

    t_start = time.perf_counter()
    out_dir.mkdir(parents=True, exist_ok=True)
    # 1. Model: the arm, the scene and the IK program.
    setup = build_setup(sc)
    results = _header(sc, name, setup)
    try:
        # 2. IK per target, each verified; one failure never stops the others.
        solved = _solve_targets(sc, setup, results)
        solved += _solve_poses(sc, setup, results)
        # 3. Multiple solutions (Tables 3, 6, 7; Fig. 8).
        multi, sweep = _solve_multistart(sc, setup, results, quick=quick)
        # 4. Paths: redundancy resolution, baseline and whole-path, each verified.
        paths = (
            solve_paths(sc, quick=quick, html=html, plots=plots, log=_log, scene=setup.path_scene())
            if sc.paths
            else None
        )
    except KeyboardInterrupt:  # Ctrl-C keeps what was solved
        results.update(interrupted=True, elapsed_s=time.perf_counter() - t_start)
        write_results(results, out_dir / "results.json")
        raise
    if paths is not None:
        results["paths"] = paths.entries
    results["elapsed_s"] = time.perf_counter() - t_start
    # 5. results.json first: the plots come after and cannot lose it.
    write_results(results, out_dir / "results.json")
    # 6. Plots, the paths' CSV/PNG/HTML files, and the 3-D view.
    if plots:
        plot_scenario(setup, solved, multi, sweep, out_dir)
    if paths is not None:
        write_path_files(paths, out_dir, html=html)
    if html:
        view_scenario(sc, setup, solved, multi, out_dir, paths)
    return results


def _run_file(path: Path, out_dir: Path, *, html: bool, quick: bool, plots: bool) -> FileRun:
    """One scenario file's ``FileRun``; every error is one line, never a raise."""
    try:
        sc = load_scenario(path)
        res = run_scenario(sc, name=path.stem, out_dir=out_dir / path.stem, html=html, quick=quick, plots=plots)
    except InputError as e:
        line = error_line(e if e.file else e.in_file(str(path)))
        print(line, file=sys.stderr, flush=True)
        return FileRun(EXIT_BAD_INPUT, line=line)
    except OSError as e:  # the output folder: a file in the way, no space, no permission
        where = e.filename or out_dir / path.stem
        line = f"hyperik: error: {path}: cannot write {where} ({e.strerror or e})"
        print(line, file=sys.stderr, flush=True)
        return FileRun(EXIT_BAD_INPUT, line=line)
    except Exception as e:  # noqa: BLE001 -- a bug in one file must not stop the others
        note = ""
        try:
            tb = out_dir / path.stem / "traceback.txt"
            tb.write_text(traceback.format_exc())
            note = f"; traceback in {tb}"
        except OSError:
            pass
        line = (
            f"hyperik: error: {path}: internal error {type(e).__name__}: {' '.join(str(e).split())[:200]} "
            f"(a bug, please report it{note})"
        )
        print(line, file=sys.stderr, flush=True)
        return FileRun(EXIT_INTERNAL, line=line)
    found, as_declared = surprises(res, declared_outcomes(sc))
    return FileRun(EXIT_UNSOLVED if found else EXIT_OK, res, "", found, as_declared)


def warm_up_kernels(log=None) -> None:
    """Load the compiled kernels once per process (numba's cache), so no scenario's time carries it.

    ``log`` prints the one line that says so (default: standard output).
    """
    import drake_hyperik.ik._chain_kernel as chain_kernel
    from drake_hyperik.arm._kinematics import PAPER_ARM
    from drake_hyperik.arm._plant import build_model
    from drake_hyperik.ik._fast import solve_ik_fast
    from drake_hyperik.paths._redundancy import solve_path
    from drake_hyperik.paths._tasks import line_path

    t0 = time.perf_counter()
    model = build_model(PAPER_ARM)
    q = np.full(PAPER_ARM.num_positions, 0.3)
    p = model.tip_position(q)
    solve_ik_fast(model, p, seed=0)
    solve_path(model, line_path(p, p + 1e-3, 2), q_home=q)
    (log or _log)(f"(kernels ready: {chain_kernel.BACKEND}, {time.perf_counter() - t0:.2f} s, once per process)")


def run_scenarios(
    paths: list[Path],
    *,
    out_dir: Path,
    html: bool = True,
    quick: bool = False,
    plots: bool = True,
    title: str = "hyperik run",
) -> int:
    """Run scenario files; print progress and a summary; write the run's page ``index.html``.

    Returns the worst exit code over the files.
    """
    rows, code, entries, found = [], EXIT_OK, [], []
    warm_up_kernels()
    for path in paths:
        _log(f"[{path.name}]")
        run = _run_file(path, out_dir, html=html, quick=quick, plots=plots)
        code = max(code, run.code)
        state = {EXIT_OK: "ok", EXIT_UNSOLVED: "not all solved", EXIT_BAD_INPUT: "refused"}.get(run.code, "failed")
        entries.append(
            {
                "name": path.stem,
                "status": state,
                "reason": run.line.removeprefix("hyperik: error: ") if run.line else "",
            }
        )
        rows.append(summary_row(path.stem, run))
        found += [dict(s, scenario=path.stem) for s in run.surprises]
        if run.results is not None:
            _log(f"  -> {out_dir / path.stem}")
        # The page after each scenario: a stopped run still has one for what it finished.
        write_index(out_dir, entries, title=title)
    # The summary; "as declared": targets and paths that ended as the scenario's `expect` says.
    _log("")
    for line in [SUMMARY_HEADER, *rows, f"\nthe run's page: {out_dir / 'index.html'}", *surprise_lines(found)]:
        _log(line)  # last, what makes the exit code 1: each target and path not as declared, and why
    return code
