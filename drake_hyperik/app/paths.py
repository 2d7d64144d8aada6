"""A scenario's paths end to end: every method a path asks for, verified, then its files.

``build_path_scene`` makes the plant the distance constraint sees and the exact
check; ``solve_path_config`` runs redundancy resolution (Eqs. 7-8), the paper's
penalty method (Eq. 9), the baseline and the whole-path program on one path,
each verified by ``verify_path``; ``run_paths`` writes the results and files.
"""

from __future__ import annotations

from pathlib import Path

from drake_hyperik.errors import HyperIkError
from drake_hyperik.paths.solution import PathSolution
from drake_hyperik.paths.tasks import TaskPath
from drake_hyperik.report.paths import (
    motion_html,
    plot_joint_angles,
    plot_path_configurations,
    safe_name,
    summary_line,
    write_joints_csv,
)
from drake_hyperik.scenario.paths import build_path_scene, solve_path_config
from drake_hyperik.units import MM

__all__ = ["run_paths"]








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


def run_paths(scenario, out_dir: str | Path, *, html: bool = True, quick: bool = False, log=print) -> dict:
    """Solve, verify and report every path of a loaded scenario.

    Args:
        scenario: A loaded ``Scenario`` with a ``paths`` list.
        out_dir: Where the CSV, PNG and HTML files go.
        html: Write the Meshcat motion view.
        quick: Cap the whole-path optimisation (see ``solve_path_config``).
        log: Progress printer.

    Returns:
        ``{"paths": [...]}``: one JSON-ready dict per path (``results.json``).
        A path whose waypoint cannot be solved keeps its solved part, and its
        entry names the waypoint and the reason; a path that cannot even be
        built (bad config) gets an ``error`` entry.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    ps = build_path_scene(scenario)
    entries = []
    for i, cfg in enumerate(scenario.paths):
        seed = scenario.seed + 1000 * i
        try:
            path, sols = solve_path_config(ps, cfg, index=i, seed=seed, quick=quick)
        except HyperIkError as e:
            entries.append({"name": cfg.name, "kind": cfg.kind, "error": str(e)})
            log(f"  path {cfg.name or i}: error: {e}")
            continue
        entry = _path_json(path, cfg, seed, sols)
        stem = safe_name(path.name)
        files = {}
        for method, s in sols.items():
            files[f"{method}_csv"] = write_joints_csv(s, out_dir / f"{stem}_{method}_joints.csv").name
        files["joints_png"] = plot_joint_angles(sols, out_dir / f"{stem}_joints.png",
                                                title=f"{path.name}: joint angles along the path").name
        files["configurations_png"] = plot_path_configurations(
            ps.arm, sols["redundancy"], out_dir / f"{stem}_configurations.png", scene=ps.scene).name
        if html:
            obstacles = ps.scene.drawing_geometry() if ps.scene is not None else ()
            files["motion_html"] = motion_html(ps.arm, sols, out_dir / f"{stem}_motion.html",
                                               obstacles=obstacles).name
        entry["files"] = files
        entries.append(entry)
        for method, s in sols.items():
            log("  " + summary_line(path.name, method, s))
    return {"paths": entries}
