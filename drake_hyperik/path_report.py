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
import statistics
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from drake_hyperik.arm import ArmSpec, joint_centres  # noqa: E402
from drake_hyperik.collision import link_point_model  # noqa: E402
from drake_hyperik.errors import HyperIkError  # noqa: E402
from drake_hyperik.model import ArmModel, build_model  # noqa: E402
from drake_hyperik.obstacles import Scene, build_scene  # noqa: E402
from drake_hyperik.paths import TaskPath, path_from_config  # noqa: E402
from drake_hyperik.redundancy import (  # noqa: E402
    ObstacleCheck,
    PathOptions,
    PathSolution,
    solve_path,
    solve_path_baseline,
    verify_path,
)
from drake_hyperik.whole_path import solve_whole_path  # noqa: E402
from drake_hyperik.verify import filter_self_collisions  # noqa: E402

__all__ = [
    "PathScene",
    "build_path_scene",
    "solve_path_config",
    "run_paths",
    "write_joints_csv",
    "plot_joint_angles",
    "plot_path_configurations",
    "motion_html",
    "bench_main",
    "PAPER_PATH_SCENARIOS",
]

_MM = 1e-3
_SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
PAPER_PATH_SCENARIOS = (
    "fig09_line",
    "fig09_circle",
    "fig18_circle_sphere",
    "fig19_semicircle_sphere",
    "fig20_chamber",
)
_COLOURS = {"redundancy": "tab:blue", "penalty": "tab:purple", "baseline": "tab:red", "whole_path": "tab:green"}
_LABELS = {
    "redundancy": "redundancy resolution (Eqs. 7-8)",
    "penalty": "redundancy resolution, penalty (Eq. 9)",
    "baseline": "no redundancy resolution (Eq. 5)",
    "whole_path": "whole-path optimisation",
}


class PathScene:
    """A scenario's arm and obstacles, ready for paths.

    Attributes:
        arm: The arm.
        scene: The obstacles, or None.
        model: The plant whose obstacles the distance constraint sees (the
            scenario's ``collision.geometry``: bounding boxes or exact shapes),
            link-link pairs filtered unless ``collision.self_collision``.
        check: Exact clearance and the paper's point test (None without obstacles).
        clearance_m: The constraint formulation's least clearance.
    """

    def __init__(self, sc):
        self.arm: ArmSpec = sc.arm_spec()
        self.scene: Scene | None = build_scene(sc.obstacles) if sc.obstacles else None
        geometry = []
        if self.scene is not None:
            geometry = self.scene.box_geometry() if sc.collision.geometry == "boxes" else self.scene.exact_geometry()
        self.model: ArmModel = build_model(self.arm, geometry)
        if self.scene is not None and not sc.collision.self_collision:
            filter_self_collisions(self.model)
        self.check = ObstacleCheck(self.arm, self.scene, link_point_model(sc.collision)) if self.scene else None
        self.clearance_m = sc.collision.clearance_mm * _MM
        self.tolerance_m = sc.solver.tolerance_mm * _MM


def build_path_scene(sc) -> PathScene:
    """The ``PathScene`` of a loaded ``Scenario``."""
    return PathScene(sc)


def _options(ps: PathScene, cfg, formulation: str = "constraint", *, quick: bool = False) -> PathOptions:
    return PathOptions(
        solver=cfg.solver,
        formulation=formulation,
        tolerance_m=ps.tolerance_m,
        min_clearance_m=ps.clearance_m,
        sample_resolution_rad=math.radians(cfg.sample_resolution_deg),
        whole_path_max_iterations=300 if quick else 3000,
    )


def solve_path_config(ps: PathScene, cfg, *, index: int = 0, seed: int = 0, quick: bool = False,
                      methods: Sequence[str] | None = None) -> tuple[TaskPath, dict[str, PathSolution]]:
    """Solve one ``PathConfig`` with every method it asks for, each verified.

    Args:
        ps: The scene.
        cfg: The path's config.
        index: Its index in the scenario (for error field paths).
        seed: Seed of every random start (recorded in each solution).
        quick: Cap the whole-path solve at 300 iterations.
        methods: Restrict to these methods (default: all the config enables).

    Returns:
        ``(path, {method: PathSolution})``.
    """
    path = path_from_config(cfg, prefix=f"paths[{index}]", num_joints=ps.arm.num_joints)
    q_home = np.radians(cfg.home_deg) if cfg.home_deg else None
    has_obs = ps.check is not None and ps.check.has_obstacles
    wanted = set(methods) if methods is not None else {"redundancy", "penalty", "baseline", "whole_path"}
    out: dict[str, PathSolution] = {}
    res = math.radians(cfg.sample_resolution_deg)
    rr = solve_path(ps.model, path, q_home=q_home, options=_options(ps, cfg), check=ps.check, seed=seed)
    out["redundancy"] = verify_path(ps.model, rr, check=ps.check, resolution_rad=res)
    if has_obs and cfg.penalty and "penalty" in wanted:
        pen = solve_path(ps.model, path, q_home=q_home, options=_options(ps, cfg, "penalty"), check=ps.check,
                         seed=seed)
        out["penalty"] = verify_path(ps.model, pen, check=ps.check, resolution_rad=res)
    if cfg.baseline and "baseline" in wanted:
        base = solve_path_baseline(ps.model, path, q_home=q_home, options=_options(ps, cfg), check=ps.check,
                                   seed=seed)
        out["baseline"] = verify_path(ps.model, base, check=ps.check, resolution_rad=res)
    if cfg.whole_path and "whole_path" in wanted and rr.num_solved >= 2:
        whole = solve_whole_path(ps.model, rr, options=_options(ps, cfg, quick=quick), check=ps.check)
        out["whole_path"] = verify_path(ps.model, whole, check=ps.check, resolution_rad=res)
    return path, out


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name) or "path"


def write_joints_csv(solution: PathSolution, out_file: str | Path) -> Path:
    """One row per solved waypoint: waypoint (mm), joints (deg), error (mm), clearance (mm)."""
    out_file = Path(out_file)
    n = solution.q.shape[1]
    with out_file.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["waypoint", "x_mm", "y_mm", "z_mm"] + [f"q{j + 1}_deg" for j in range(n)]
                   + ["error_mm", "clearance_mm"])
        for k in range(solution.num_solved):
            p = solution.path.waypoints_m[k] / _MM
            err = solution.errors_m[k] / _MM if solution.errors_m is not None else ""
            clr = solution.clearance_m[k] / _MM if solution.clearance_m is not None else ""
            values = np.concatenate([p, np.degrees(solution.q[k])])
            w.writerow([k, *(f"{round(v, 6) + 0.0:.6f}" for v in values),  # + 0.0: no "-0.000000"
                        f"{err:.3e}" if err != "" else "", f"{clr:.6f}" if clr != "" else ""])
    return out_file


def plot_joint_angles(solutions: dict[str, PathSolution], out_file: str | Path, *, title: str = "") -> Path:
    """Each joint's angle against the waypoint, one panel per joint, one line per method (Figs. 10-11)."""
    first = next(iter(solutions.values()))
    n = first.q.shape[1]
    cols = 3
    rows = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 2.6 * rows), squeeze=False, sharex=True)
    for j in range(n):
        ax = axes[j // cols][j % cols]
        for method, s in solutions.items():
            if s.num_solved == 0:
                continue
            base = method == "baseline"  # underneath, so the smooth lines stay visible
            ax.plot(np.arange(s.num_solved), np.degrees(s.q[:, j]), ".-", ms=3, lw=0.8 if base else 1.4,
                    alpha=0.55 if base else 1.0, zorder=1 if base else 3,
                    color=_COLOURS.get(method), label=_LABELS.get(method, method))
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
    plt.close(fig)
    return out_file


def plot_path_configurations(arm: ArmSpec, solution: PathSolution, out_file: str | Path, *,
                             scene: Scene | None = None, shown: int = 8) -> Path:
    """The arm at ``shown`` waypoints along the path, the path drawn (Figs. 9, 18-20)."""
    from drake_hyperik.report import draw_arm_3d, draw_scene_3d, equal_axes

    fig = plt.figure(figsize=(6.5, 6))
    ax = fig.add_subplot(projection="3d")
    dense = solution.path.point(np.linspace(0, 1, 200)) / _MM
    ax.plot(dense[:, 0], dense[:, 1], dense[:, 2], "k--", lw=1, label="task path")
    pts = [dense, np.zeros((1, 3))]
    if solution.num_solved:
        idx = np.unique(np.linspace(0, solution.num_solved - 1, min(shown, solution.num_solved)).astype(int))
        cmap = plt.get_cmap("viridis")
        for i, k in enumerate(idx):
            draw_arm_3d(ax, arm, solution.q[k], colour=cmap(i / max(1, len(idx) - 1)))
            pts.append(joint_centres(arm, solution.q[k]) / _MM)
    if scene is not None:
        draw_scene_3d(ax, scene)
    equal_axes(ax, np.vstack(pts))
    ax.set_title(f"{solution.path.name}: {_LABELS.get(solution.method, solution.method)}", fontsize=9)
    out_file = Path(out_file)
    fig.savefig(out_file, dpi=110)
    plt.close(fig)
    return out_file


def motion_html(arm: ArmSpec, solutions: dict[str, PathSolution], out_file: str | Path, *,
                obstacles: Sequence = (), seconds_per_waypoint: float = 0.1) -> Path:
    """A self-contained HTML file that plays each method's motion along the path.

    Drake's Meshcat records each link's pose per waypoint (``StartRecording``,
    ``SetTransform(..., time_in_recording)``), the recording is published into the
    page (``PublishRecording``; play it from the Animation controls), and
    ``StaticHtml`` writes the page.  The path is a line (``SetLine``), the
    waypoints small spheres; each method is its own arm under ``/motion/<method>``
    (only redundancy resolution's is visible at first; toggle the others in the
    controls).  Obstacles between the camera and the arm (a chamber's near wall)
    are drawn under ``obstacles/between_camera_and_arm``, hidden at first.
    """
    from pydrake.geometry import Rgba
    from pydrake.math import RigidTransform

    from drake_hyperik.viewer import PALETTE, draw_arm, draw_obstacles, draw_point, frame_camera, get_meshcat

    meshcat = get_meshcat()
    meshcat.Delete()
    meshcat.DeleteRecording()
    first = next(iter(solutions.values()))
    path = first.path
    dense = path.point(np.linspace(0, 1, 400))
    meshcat.SetLine("path/line", dense.T.copy(), 2.0, Rgba(0.1, 0.1, 0.1, 1.0))
    step = max(1, path.num_waypoints // 40)
    for k in range(0, path.num_waypoints, step):
        draw_point(meshcat, f"path/waypoint{k}", path.waypoints_m[k], radius=0.0006, rgba=(0.9, 0.1, 0.1, 1.0))
    framed = [dense, np.zeros((1, 3))]
    lead = next((s for s in solutions.values() if s.num_solved), None)
    if lead is not None:
        seq = lead.q if lead.q_home is None else np.vstack([lead.q_home[None], lead.q])
        framed += [joint_centres(arm, q) for q in seq]  # frame the first arm (the baseline's swings far)
    eye, target = _camera(np.vstack(framed))
    # Walls and roofs between the camera and the arm (a closed chamber) go in a group
    # that starts hidden (a group: its visibility holds whatever order the page loads in).
    occluding = [ob for ob in obstacles if _segment_hits_box(eye, target, *_aabb(ob))]
    draw_obstacles(meshcat, [ob for ob in obstacles if ob not in occluding])
    if occluding:
        draw_obstacles(meshcat, occluding, path="obstacles/between_camera_and_arm")
    colours = {"redundancy": PALETTE[1], "penalty": PALETTE[3], "baseline": PALETTE[0], "whole_path": PALETTE[2]}
    meshcat.StartRecording(frames_per_second=1.0 / seconds_per_waypoint, set_visualizations_while_recording=False)
    for method, s in solutions.items():
        if s.num_solved == 0:
            continue
        root = f"motion/{method}"
        seq = s.q if s.q_home is None else np.vstack([s.q_home[None], s.q])
        draw_arm(meshcat, root, arm, seq[0], colours.get(method, PALETTE[4]))
        for k, q in enumerate(seq):
            c = joint_centres(arm, q)
            t = k * seconds_per_waypoint
            for i in range(arm.num_links):
                X, _ = _segment_pose(c[i], c[i + 1])
                meshcat.SetTransform(f"{root}/link{i + 1}", X, t)
            for i in range(1, arm.num_links):
                meshcat.SetTransform(f"{root}/joint{i}", RigidTransform(c[i]), t)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    for method in solutions:
        if method != "redundancy" and "redundancy" in solutions:
            # One arm at a time by default; the others are a click away in the controls.
            meshcat.SetProperty(f"motion/{method}", "visible", False)
    frame_camera(meshcat, np.vstack(framed))  # grid and axes off
    meshcat.SetCameraPose(eye, target)
    if occluding:
        meshcat.SetProperty("obstacles/between_camera_and_arm", "visible", False)
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    out_file.write_text(meshcat.StaticHtml())
    meshcat.DeleteRecording()
    return out_file


def _camera(points_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eye and target framing ``points_m`` from the front-left, above."""
    lo, hi = points_m.min(axis=0), points_m.max(axis=0)
    centre = (lo + hi) / 2
    size = max(float(np.linalg.norm(hi - lo)), 0.02)
    return centre + size * np.array([0.55, -0.7, 0.45]), centre


def _aabb(ob) -> tuple[np.ndarray, np.ndarray]:
    """World axis-aligned box around an ``ObstacleGeometry`` (box, sphere, cylinder; else a 1 m box)."""
    from pydrake.geometry import Box, Cylinder, Sphere

    shape = ob.shape
    if isinstance(shape, Box):
        half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
    elif isinstance(shape, Sphere):
        half = np.full(3, shape.radius())
    elif isinstance(shape, Cylinder):
        half = np.array([shape.radius(), shape.radius(), 0.5 * shape.length()])
    else:
        return np.full(3, np.inf), np.full(3, -np.inf)  # unknown extent: never hidden
    R = np.abs(ob.X_WG.rotation().matrix())
    p = ob.X_WG.translation()
    return p - R @ half, p + R @ half


def _segment_hits_box(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether the segment a-b passes through the box [lo, hi] (slab test)."""
    t0, t1 = 0.0, 1.0
    d = b - a
    for i in range(3):
        if abs(d[i]) < 1e-15:
            if a[i] < lo[i] or a[i] > hi[i]:
                return False
            continue
        u, v = (lo[i] - a[i]) / d[i], (hi[i] - a[i]) / d[i]
        t0, t1 = max(t0, min(u, v)), min(t1, max(u, v))
        if t0 > t1:
            return False
    return True


def _segment_pose(a: np.ndarray, b: np.ndarray):
    """Pose of a z-axis cylinder from ``a`` to ``b`` (as ``viewer.draw_arm`` draws a link)."""
    from pydrake.math import RigidTransform, RotationMatrix

    v = b - a
    length = float(np.linalg.norm(v))
    R = RotationMatrix.MakeFromOneVector(v / length, 2) if length > 0 else RotationMatrix()
    return RigidTransform(R, (a + b) / 2), length


def _path_json(path: TaskPath, cfg, seed: int, solutions: dict[str, PathSolution]) -> dict:
    out = {
        "name": path.name,
        "type": path.kind,
        "num_waypoints": path.num_waypoints,
        "length_mm": path.length_m / _MM,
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
            entries.append({"name": cfg.name, "type": cfg.type, "error": str(e)})
            log(f"  path {cfg.name or i}: error: {e}")
            continue
        entry = _path_json(path, cfg, seed, sols)
        stem = _safe(path.name)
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
            log("  " + _summary_line(path.name, method, s))
    return {"paths": entries}


def _fmt_mm(v) -> str:
    return "-" if v is None or not math.isfinite(v) else f"{v / _MM:.3f}"


def _summary_line(name: str, method: str, s: PathSolution) -> str:
    m = s.motion()
    clear_at = float(s.clearance_m.min()) if s.clearance_m is not None and len(s.clearance_m) else None
    clear_between = s.between.get("min_clearance_m")
    status = "ok" if s.success else ("partial" if not s.complete else "FAIL")
    line = (f"{name:<22} {method:<11} {s.num_solved:>3}/{s.path.num_waypoints:<3} {status:<7} "
            f"{s.solve_time_s * 1000:>9.1f} {m['total_deg']:>10.1f} {m['largest_step_deg']:>8.2f} "
            f"{_fmt_mm(clear_at):>9} {_fmt_mm(clear_between):>9} "
            f"{_fmt_mm(s.between.get('max_deviation_m')):>8}")
    if s.reason:
        line += f"  ({s.reason})"
    return line


_HEADER = (f"{'path':<22} {'method':<11} {'solved':>7} {'status':<7} {'time (ms)':>9} "
           f"{'motion(deg)':>10} {'step(deg)':>8} {'clr@wp':>9} {'clr-betw':>9} {'dev(mm)':>8}")


def bench_main(*, seed: int = 0, scenario_dir: str | Path | None = None) -> int:
    """``hyperik bench paths``: the paper's path scenarios, every method, against the targets.

    Redundancy-resolution times are the median of three runs of ``solve_path``
    (program build, every waypoint's solve, polish and acceptance check; the
    segment verification afterwards is not included); other methods run once.
    Targets: the 100-waypoint line under 100 ms; the Fig. 20 path under 1 s and
    collision-free at and between waypoints; redundancy resolution's total joint
    motion at most half the baseline's on every path.

    Returns:
        0 when every target is met, 1 otherwise.
    """
    from drake_hyperik.scenario import load_scenario

    folder = Path(scenario_dir) if scenario_dir else _SCENARIO_DIR
    print(f"hyperik bench paths (seed {seed}); times in ms; clearances and deviation in mm")
    print("clr@wp: least exact clearance at waypoints; clr-betw: between waypoints (home to waypoint 0 included);")
    print("dev: end-effector's largest distance from the task path between waypoints")
    print(_HEADER)
    targets = []
    for stem in PAPER_PATH_SCENARIOS:
        sc = load_scenario(folder / f"{stem}.yaml")
        ps = build_path_scene(sc)
        for i, cfg in enumerate(sc.paths):
            s_seed = seed + 1000 * i
            path, sols = solve_path_config(ps, cfg, index=i, seed=s_seed)
            times = [sols["redundancy"].solve_time_s]
            for _ in range(2):
                again = solve_path(ps.model, path, q_home=np.radians(cfg.home_deg) if cfg.home_deg else None,
                                   options=_options(ps, cfg), check=ps.check, seed=s_seed)
                times.append(again.solve_time_s)
            sols["redundancy"].solve_time_s = statistics.median(times)
            for method, s in sols.items():
                print(_summary_line(f"{stem}", method, s))
            rr = sols["redundancy"]
            base = sols.get("baseline")
            if base is not None and base.motion()["total_deg"] > 0:
                ratio = rr.motion()["total_deg"] / base.motion()["total_deg"]
                print(f"{'':<22} ratio redundancy/baseline: motion {ratio:.3f}, "
                      f"time {rr.solve_time_s / max(base.solve_time_s, 1e-12):.2f}")
                targets.append((f"{stem}: motion <= 0.5 x baseline", ratio <= 0.5, f"{ratio:.3f}"))
            if "penalty" in sols and base is not None and base.motion()["total_deg"] > 0:
                ratio = sols["penalty"].motion()["total_deg"] / base.motion()["total_deg"]
                print(f"{'':<22} ratio penalty/baseline: motion {ratio:.3f}")
            if "whole_path" in sols:
                w = sols["whole_path"]
                print(f"{'':<22} whole path ({w.extra.get('whole_path_solver')}, "
                      f"{w.extra.get('whole_path_iterations', '-')} iterations, "
                      f"{w.extra.get('whole_path_solver_result')}): joint motion saved "
                      f"{w.extra.get('motion_saved_deg', 0.0):.2f} deg, "
                      f"sum of squared steps {w.extra.get('sum_squared_steps_saved_pct', 0.0):.2f} % lower"
                      + (f" (kept sequential: {w.extra['whole_path_kept_sequential']})"
                         if "whole_path_kept_sequential" in w.extra else ""))
            if path.num_waypoints >= 100 and not sc.obstacles:
                targets.append((f"{stem}: {path.num_waypoints} waypoints under 100 ms",
                                rr.solve_time_s < 0.1 and rr.success, f"{rr.solve_time_s * 1000:.1f} ms"))
            if stem == "fig20_chamber":
                ok = rr.success and rr.solve_time_s < 1.0
                clear = min(float(rr.clearance_m.min()), rr.between.get("min_clearance_m", math.inf)) \
                    if rr.clearance_m is not None and len(rr.clearance_m) else math.nan
                targets.append(("fig20_chamber: under 1 s, collision-free at and between waypoints", ok,
                                f"{rr.solve_time_s * 1000:.1f} ms, least clearance {clear / _MM:.3f} mm"))
    print()
    print("targets:")
    for label, ok, figure in targets:
        print(f"  [{'met' if ok else 'MISSED'}] {label}: {figure}")
    return 0 if all(ok for _, ok, _ in targets) else 1
