"""Paths of a scenario, end to end: solve, verify, and write joints CSV, plots and the motion view.

``run_paths(scenario, out_dir)`` is what the runner calls for a scenario's
``paths`` list.  For each path it runs, in order:

1. redundancy resolution (Eqs. 7-8; with obstacles the constraint formulation),
2. with obstacles, the paper's penalty formulation (Eq. 9),
3. the baseline without redundancy resolution (Eq. 5 from fresh starts),
4. the whole-path optimisation, warm-started from step 1,

verifies every answer (``redundancy.verify_path``), and writes into ``out_dir``:
``<path>_<method>_joints.csv`` (mm, deg), ``<path>_joints.png`` (each joint
against the waypoint, with and without redundancy resolution: Figs. 10-11),
``<path>_configurations.png`` (the arm along the path: Fig. 9, 18-20) and
``<path>_motion.html`` (a Meshcat recording playing the motion, the path drawn).
The returned dict is ``results.json``'s ``paths`` entry.

``bench_main`` is ``hyperik bench paths``.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Sequence
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.paths._solution import PathSolution
from drake_hyperik.report._plots import subplots
from drake_hyperik.report._views import segment_pose
from drake_hyperik.scene._obstacles import Scene
from drake_hyperik.units import MM

_COLOURS = {"redundancy": "tab:blue", "penalty": "tab:purple", "baseline": "tab:red", "whole_path": "tab:green"}
_LABELS = {
    "redundancy": "redundancy resolution (Eqs. 7-8)",
    "penalty": "redundancy resolution, penalty (Eq. 9)",
    "baseline": "no redundancy resolution (Eq. 5)",
    "whole_path": "whole-path optimisation",
}


def safe_name(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name) or "path"


def write_joints_csv(solution: PathSolution, out_file: str | Path) -> Path:
    """One row per solved waypoint: waypoint (mm), joints (deg), error (mm), clearance (mm)."""
    out_file = Path(out_file)
    n = solution.q.shape[1]
    with out_file.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(
            ["waypoint", "x_mm", "y_mm", "z_mm"] + [f"q{j + 1}_deg" for j in range(n)] + ["error_mm", "clearance_mm"]
        )
        for k in range(solution.num_solved):
            p = solution.path.waypoints_m[k] / MM
            err = solution.errors_m[k] / MM if solution.errors_m is not None else ""
            clr = solution.clearance_m[k] / MM if solution.clearance_m is not None else ""
            values = np.concatenate([p, np.degrees(solution.q[k])])
            w.writerow(
                [
                    k,
                    *(f"{round(v, 6) + 0.0:.6f}" for v in values),  # + 0.0: no "-0.000000"
                    f"{err:.3e}" if err != "" else "",
                    f"{clr:.6f}" if clr != "" else "",
                ]
            )
    return out_file


def plot_joint_angles(solutions: dict[str, PathSolution], out_file: str | Path, *, title: str = "") -> Path:
    """Each joint's angle against the waypoint, one panel per joint, one line per method (Figs. 10-11)."""
    first = next(iter(solutions.values()))
    n = first.q.shape[1]
    cols = 3
    rows = int(math.ceil(n / cols))
    fig, axes = subplots(Figure(figsize=(4.2 * cols, 2.6 * rows)), rows, cols, squeeze=False, sharex=True)
    for j in range(n):
        ax = axes[j // cols][j % cols]
        for method, s in solutions.items():
            if s.num_solved == 0:
                continue
            base = method == "baseline"  # underneath, so the smooth lines stay visible
            ax.plot(
                np.arange(s.num_solved),
                np.degrees(s.q[:, j]),
                ".-",
                ms=3,
                lw=0.8 if base else 1.4,
                alpha=0.55 if base else 1.0,
                zorder=1 if base else 3,
                color=_COLOURS.get(method),
                label=_LABELS.get(method, method),
            )
        ax.set_title(f"theta_{j + 1}", fontsize=9)
        ax.set_ylabel("deg", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3)
    for j in range(n, rows * cols):
        axes[j // cols][j % cols].axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("waypoint", fontsize=8)
    handles, labels = axes[0][0].get_legend_handles_labels()
    if labels:
        fig.legend(handles, labels, loc="lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(title or "joint angles along the path")
    fig.tight_layout(rect=(0, 0.05, 1, 0.96))
    out_file = Path(out_file)
    fig.savefig(out_file, dpi=110)
    return out_file


def plot_path_configurations(
    arm: Arm, solution: PathSolution, out_file: str | Path, *, scene: Scene | None = None, shown: int = 8
) -> Path:
    """The arm at ``shown`` waypoints along the path, the path drawn (Figs. 9, 18-20)."""
    arm = as_arm(arm)
    from drake_hyperik.report._plots import (
        clip_to_axes,
        draw_arm_3d,
        draw_scene_3d,
        equal_axes,
    )

    fig = Figure(figsize=(6.5, 6))
    ax = fig.add_subplot(projection="3d")
    dense = solution.path.point(np.linspace(0, 1, 200)) / MM
    ax.plot(dense[:, 0], dense[:, 1], dense[:, 2], "k--", lw=1, label="task path")
    pts = [dense, np.zeros((1, 3))]
    if solution.num_solved:
        idx = np.unique(np.linspace(0, solution.num_solved - 1, min(shown, solution.num_solved)).astype(int))
        cmap = matplotlib.colormaps["viridis"]
        for i, k in enumerate(idx):
            draw_arm_3d(ax, arm, solution.q[k], colour=cmap(i / max(1, len(idx) - 1)))
            pts.append(arm.joint_centres(solution.q[k]) / MM)
    if scene is not None:
        draw_scene_3d(ax, scene)
    equal_axes(ax, np.vstack(pts))
    clip_to_axes(ax)
    if solution.num_solved:
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize

        bar = ScalarMappable(norm=Normalize(0, solution.num_solved - 1), cmap=matplotlib.colormaps["viridis"])
        fig.colorbar(bar, ax=ax, shrink=0.6, pad=0.1, label="waypoint")
    ax.set_title(f"{solution.path.name}: {_LABELS.get(solution.method, solution.method)}", fontsize=9)
    out_file = Path(out_file)
    fig.savefig(out_file, dpi=110)
    return out_file


_METHOD_NAMES = {
    "redundancy": "redundancy resolution (Eqs. 7-8)",
    "penalty": "penalty method (Eq. 9)",
    "baseline": "no redundancy resolution (Eq. 5 per waypoint)",
    "whole_path": "whole-path program",
}


def _draw_task_path(meshcat, path) -> np.ndarray:
    """The task path as a line and (at most ~40) waypoints as small spheres; the line's points (m)."""
    from pydrake.geometry import Rgba

    from drake_hyperik.report._views import draw_point

    dense = path.point(np.linspace(0, 1, 400))
    meshcat.SetLine("path/line", dense.T.copy(), 2.0, Rgba(0.1, 0.1, 0.1, 1.0))
    step = max(1, path.num_waypoints // 40)
    for k in range(0, path.num_waypoints, step):
        draw_point(meshcat, f"path/waypoint{k}", path.waypoints_m[k], radius=0.0006, rgba=(0.9, 0.1, 0.1, 1.0))
    return dense


def _record_motions(
    meshcat, arm: Arm, solutions: dict[str, PathSolution], colours: dict, seconds_per_waypoint: float
) -> None:
    """Record each solved method's arm under ``motion/<method>``, one frame per waypoint, and publish it."""
    arm = as_arm(arm)
    from pydrake.math import RigidTransform

    from drake_hyperik.report._views import PALETTE, draw_arm

    meshcat.StartRecording(frames_per_second=1.0 / seconds_per_waypoint, set_visualizations_while_recording=False)
    for method, s in solutions.items():
        if s.num_solved == 0:
            continue
        root = f"motion/{method}"
        seq = s.q if s.q_home is None else np.vstack([s.q_home[None], s.q])
        draw_arm(meshcat, root, arm, seq[0], colours.get(method, PALETTE[4]))
        for k, q in enumerate(seq):
            c = arm.joint_centres(q)
            t = k * seconds_per_waypoint
            for i in range(arm.num_links):
                X, _ = segment_pose(c[i], c[i + 1])
                meshcat.SetTransform(f"{root}/link{i + 1}", X, t)
            for i in range(1, arm.num_links):
                meshcat.SetTransform(f"{root}/joint{i}", RigidTransform(c[i]), t)
    meshcat.StopRecording()
    meshcat.PublishRecording()


def _motion_legend(solutions: dict[str, PathSolution], colours: dict, obstacles: Sequence, occluding: list) -> list:
    """The legend of the motion page: each solved method (hidden ones said so), path, base, obstacles."""
    from drake_hyperik.report._views import PALETTE, obstacle_legend

    legend = [
        (
            _METHOD_NAMES.get(m, m)
            + ("" if m == "redundancy" or "redundancy" not in solutions else " (hidden: controls)"),
            colours.get(m, PALETTE[4]),
        )
        for m, s in solutions.items()
        if s.num_solved
    ]
    legend += [("task path and waypoints", (0.9, 0.1, 0.1)), ("base", (0.3, 0.3, 0.3))]
    return legend + obstacle_legend(obstacles, occluding)


def motion_html(
    arm: Arm,
    solutions: dict[str, PathSolution],
    out_file: str | Path,
    *,
    obstacles: Sequence = (),
    seconds_per_waypoint: float = 0.1,
) -> Path:
    """A self-contained HTML file that plays each method's motion along the path.

    Drake's Meshcat records each link's pose per waypoint (``StartRecording``,
    ``SetTransform(..., time_in_recording)``), the recording is published into the
    page (``PublishRecording``; play it from the Animation controls), and
    ``StaticHtml`` writes the page.  The path is a line (``SetLine``), the
    waypoints small spheres; each method is its own arm under ``/motion/<method>``
    (only redundancy resolution's is visible at first; toggle the others in the
    controls).  Every obstacle is drawn (``draw_obstacles_and_camera``): solids
    opaque, bounding boxes as outlines, a wall between the camera and the arm (a
    chamber's near wall) see-through.
    """
    arm = as_arm(arm)
    from pydrake.geometry import Cylinder, Rgba

    from drake_hyperik.report._views import (
        PALETTE,
        draw_obstacles_and_camera,
        get_meshcat,
        with_legend,
    )

    # 1. A fresh Meshcat scene with the task path.
    meshcat = get_meshcat()
    meshcat.Delete()
    meshcat.DeleteRecording()
    path = next(iter(solutions.values())).path
    dense = _draw_task_path(meshcat, path)
    # 2. The camera frames the path and the first solved arm (the baseline's swings far).
    framed = [dense, np.zeros((1, 3))]
    lead = next((s for s in solutions.values() if s.num_solved), None)
    if lead is not None:
        seq = lead.q if lead.q_home is None else np.vstack([lead.q_home[None], lead.q])
        framed += [arm.joint_centres(q) for q in seq]
    # 3. Obstacles (walls between camera and arm see-through), the base, and
    # 4. each method's motion, recorded; one arm at a time by default (the others a click away).
    colours = {"redundancy": PALETTE[1], "penalty": PALETTE[3], "baseline": PALETTE[0], "whole_path": PALETTE[2]}

    def record():
        meshcat.SetObject("base", Cylinder(arm.link_radius_m * 3, arm.link_radius_m), Rgba(0.3, 0.3, 0.3, 1))
        _record_motions(meshcat, arm, solutions, colours, seconds_per_waypoint)
        for method in solutions:
            if method != "redundancy" and "redundancy" in solutions:
                meshcat.SetProperty(f"motion/{method}", "visible", False)

    occluding = draw_obstacles_and_camera(meshcat, np.vstack(framed), obstacles, before_camera=record)
    # 5. The page, with its legend.
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    legend = _motion_legend(solutions, colours, obstacles, occluding)
    page = with_legend(meshcat.StaticHtml(), legend, title=f"{path.name}: play it in Animation")
    out_file.write_text(page)
    meshcat.DeleteRecording()
    return out_file


def fmt_mm(v) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v / MM:.3f}"


def summary_line(name: str, method: str, s: PathSolution) -> str:
    m = s.motion()
    clear_at = float(s.clearance_m.min()) if s.clearance_m is not None and len(s.clearance_m) else None
    clear_between = s.between.get("min_clearance_m")
    status = "ok" if s.success else ("partial" if not s.complete else "FAIL")
    line = (
        f"{name:<22} {method:<11} {s.num_solved:>3}/{s.path.num_waypoints:<3} {status:<7} "
        f"{s.solve_time_s * 1000:>9.1f} {m['total_deg']:>10.1f} {m['largest_step_deg']:>8.2f} "
        f"{fmt_mm(clear_at):>9} {fmt_mm(clear_between):>9} "
        f"{fmt_mm(s.between.get('max_deviation_m')):>8}"
    )
    line += _held_tool_note(s)
    if s.reason:
        line += f"  ({s.reason})"
    return line


def _held_tool_note(s: PathSolution) -> str:
    """The held tool's worst angles at / between waypoints against the tolerance (empty: not held or not verified)."""
    held, out = s.held_tool, ""
    if held is None:
        return out
    for label, at, between, limit in (
        (
            "orientation",
            s.orientation_error_rad,
            s.between.get("max_orientation_error_rad"),
            held.orientation_tolerance_rad,
        ),
        ("approach", s.approach_angle_rad, s.between.get("max_approach_angle_rad"), held.approach_angle_rad),
    ):
        if at is not None and len(at) and between is not None:
            out += (
                f"  {label} {math.degrees(float(at.max())):.3g}/{math.degrees(between):.3g} deg "
                f"(at/between; <= {math.degrees(limit):g})"
            )
    return out


SUMMARY_HEADER = (
    f"{'path':<22} {'method':<11} {'solved':>7} {'status':<7} {'time (ms)':>9} "
    f"{'motion(deg)':>10} {'step(deg)':>8} {'clr@wp':>9} {'clr-betw':>9} {'dev(mm)':>8}"
)
