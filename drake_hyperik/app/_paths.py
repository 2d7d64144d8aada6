"""A scenario's paths end to end: every method a path asks for, verified, then its files.

``build_path_scene`` makes the plant the distance constraint sees and the exact
check; ``solve_path_config`` runs redundancy resolution (Eqs. 7-8), the paper's
penalty method (Eq. 9), the baseline and the whole-path program on one path,
each verified by ``verify_path``.  ``solve_paths`` solves every path of a
scenario (the JSON entries, file names included, are ready before any file is
written); ``write_path_files`` then writes the CSV, PNG and HTML files;
``run_paths`` does both.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from drake_hyperik.errors import HyperIkError
from drake_hyperik.paths._solution import PathSolution
from drake_hyperik.paths._tasks import TaskPath
from drake_hyperik.report._paths import (
    SUMMARY_HEADER,
    motion_html,
    plot_joint_angles,
    plot_path_configurations,
    safe_name,
    summary_line,
    write_joints_csv,
)
from drake_hyperik.scenario._paths import PathScene, build_path_scene, solve_path_config
from drake_hyperik.units import MM


@dataclasses.dataclass
class SolvedPaths:
    """A scenario's paths, solved and verified, before any file is written.

    Attributes:
        scene: The ``PathScene`` they were solved in.
        entries: One JSON-ready dict per path (``results.json``'s ``paths``).
        solved: ``(entry, path, {method: PathSolution})`` of each path that was built.
    """

    scene: PathScene
    entries: list[dict]
    solved: list[tuple[dict, TaskPath, dict[str, PathSolution]]]


def _path_json(path: TaskPath, cfg, seed: int, solutions: dict[str, PathSolution]) -> dict:
    out = {
        "name": path.name,
        "kind": path.kind,
        "num_waypoints": path.num_waypoints,
        "length_mm": path.length_m / MM,
        "waypoints_mm": path.waypoints_mm().tolist(),
        "home_deg": list(cfg.home_deg) if cfg.home_deg else None,
        "seed": seed,
        "methods": {m: s.to_json() for m, s in solutions.items()},
    }
    rr, base = solutions.get("redundancy"), solutions.get("baseline")
    if rr is not None and base is not None and base.motion()["total_deg"] > 0:
        out["motion_ratio_vs_baseline"] = rr.motion()["total_deg"] / base.motion()["total_deg"]
    if "whole_path" in solutions:
        out["whole_path_motion_saved_deg"] = solutions["whole_path"].extra.get("motion_saved_deg")
    return out


def _file_names(stem: str, sols: dict[str, PathSolution], html: bool, plots: bool) -> dict[str, str]:
    files = {f"{method}_csv": f"{stem}_{method}_joints.csv" for method in sols}
    if plots:
        files["joints_png"] = f"{stem}_joints.png"
        files["configurations_png"] = f"{stem}_configurations.png"
    if html:
        files["motion_html"] = f"{stem}_motion.html"
    return files


def solve_paths(
    scenario,
    *,
    quick: bool = False,
    html: bool = True,
    plots: bool = True,
    log=print,
    scene: PathScene | None = None,
) -> SolvedPaths:
    """Solve and verify every path of a loaded scenario; no file is written.

    Args:
        scenario: A loaded ``Scenario`` with a ``paths`` list.
        quick: Cap the whole-path optimisation (see ``solve_path_config``).
        html: Name the Meshcat motion view among each entry's files.
        plots: Name the PNG plots among each entry's files.
        log: Progress printer.
        scene: The scenario's ``PathScene`` if the caller built it (its plants reused).

    Returns:
        The ``SolvedPaths``.  A path whose waypoint cannot be solved keeps its
        solved part, and its entry names the waypoint and the reason; a path
        that cannot even be built (bad config) gets an ``error`` entry.
    """
    ps = scene if scene is not None else build_path_scene(scenario)
    entries, solved = [], []
    log("  " + SUMMARY_HEADER)
    for i, cfg in enumerate(scenario.paths):
        seed = scenario.seed + 1000 * i
        try:
            path, sols = solve_path_config(ps, cfg, index=i, seed=seed, quick=quick)
        except Exception as e:  # noqa: BLE001 -- one bad path (or a bug in it) must not lose the others
            reason = str(e) if isinstance(e, HyperIkError) else f"internal error: {type(e).__name__}: {e}"
            entries.append({"name": cfg.name, "kind": cfg.kind, "seed": seed, "error": reason})
            log(f"  path {cfg.name or i}: error: {reason}")
            continue
        entry = _path_json(path, cfg, seed, sols)
        entry["files"] = _file_names(safe_name(path.name), sols, html, plots)
        entries.append(entry)
        solved.append((entry, path, sols))
        for method, s in sols.items():
            log("  " + summary_line(path.name, method, s))
    return SolvedPaths(ps, entries, solved)


def write_path_files(paths: SolvedPaths, out_dir: str | Path, *, html: bool = True) -> None:
    """Write each solved path's CSV of joints, PNG plots and motion view, those its entry names."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ps = paths.scene
    for entry, path, sols in paths.solved:
        files = entry["files"]
        for method, s in sols.items():
            write_joints_csv(s, out_dir / files[f"{method}_csv"])
        if "joints_png" in files:
            plot_joint_angles(sols, out_dir / files["joints_png"], title=f"{path.name}: joint angles along the path")
            plot_path_configurations(ps.arm, sols["redundancy"], out_dir / files["configurations_png"], scene=ps.scene)
        if html and "motion_html" in files:
            obstacles = ps.scene.drawing_geometry() if ps.scene is not None else ()
            motion_html(ps.arm, sols, out_dir / files["motion_html"], obstacles=obstacles)


def run_paths(
    scenario, out_dir: str | Path, *, html: bool = True, quick: bool = False, plots: bool = True, log=print
) -> dict:
    """Solve, verify and report every path of a loaded scenario (``solve_paths``, then ``write_path_files``).

    Returns:
        ``{"paths": [...]}``: one JSON-ready dict per path (``results.json``).
    """
    paths = solve_paths(scenario, quick=quick, html=html, plots=plots, log=log)
    write_path_files(paths, out_dir, html=html)
    return {"paths": paths.entries}
