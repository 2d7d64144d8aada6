"""A scenario's figures: the PNG plots (Figs. 4-8, 16-17) and the Meshcat HTML view of its answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from drake_hyperik.app._setup import Setup
from drake_hyperik.scenario._schema import Scenario
from drake_hyperik.units import M_TO_MM

# Configurations drawn in the plots and the 3-D view ("first 12 of N" beyond).
SHOWN = 12
# Obstacle parts drawn as wireframes in the configuration plots (beyond: bounding boxes only).
SHAPES_DRAWN = 100


def _mm(p) -> list:
    return np.round(np.asarray(p) * M_TO_MM, 3).tolist()


def plot_scenario(s: Setup, solved: list, multi: list, sweep, out_dir: Path) -> None:
    """PNG plots: configurations (Figs. 4/6), convergence (Fig. 5), basins (Fig. 7), sweep (Fig. 8)."""
    import drake_hyperik.report._plots as report

    ok = [r for _, r in solved if r.success]
    # The true shapes as wireframes up to SHAPES_DRAWN parts; beyond, their bounding boxes only.
    shapes = s.scene is not None and len(s.scene.parts) <= SHAPES_DRAWN
    if ok:
        report.plot_configurations(
            s.arm,
            [(f"({', '.join(f'{v:g}' for v in _mm(r.target_m))}) mm", r.q, r.target_m) for r in ok[:SHOWN]],
            out_dir / "configurations.png",
            total=len(ok),
            max_panels=SHOWN,
            boxes_mm=[np.array([b.lower_m, b.upper_m]) * M_TO_MM for b in s.scene.boxes] if s.scene else (),
            draw_scene=(lambda ax: report.draw_scene_3d(ax, s.scene)) if shapes else None,
        )
    if ok and s.scene is not None:  # the paper's Figs. 16-17: a front and a side view
        from drake_hyperik.report._projections import plot_front_side

        plot_front_side(
            s.arm,
            [(f"({', '.join(f'{v:g}' for v in _mm(r.target_m))}) mm", r.q, r.target_m) for r in ok],
            out_dir / "front_side.png",
            scene=s.scene if shapes else None,
        )
    hist = [(f"{np.round(r.target_m * M_TO_MM, 2).tolist()}", r.history_mm2) for r in ok if r.history_mm2]
    if hist:
        report.plot_convergence(hist[:SHOWN], out_dir / "convergence.png", total=len(hist))
    for k, ms in enumerate(multi[:SHOWN]):
        if ms.solutions:
            report.plot_configurations(
                s.arm,
                [(f"solution {j + 1}", x.q, ms.target_m) for j, x in enumerate(ms.solutions[:SHOWN])],
                out_dir / f"{ms.kind}_{k}_solutions.png",
                total=len(ms.solutions),
                max_panels=SHOWN,
            )
            report.plot_basins(ms, out_dir / f"{ms.kind}_{k}_basins.png")
    if sweep:
        report.plot_starts_sweep(sweep, out_dir / "converged_vs_starts.png")
    if len(ok) > SHOWN or len(multi) > SHOWN:
        print(f"  plots (and the view) show the first {SHOWN} of {len(ok):,} solved targets", flush=True)


def view_scenario(sc: Scenario, s: Setup, solved: list, multi: list, out_dir: Path, paths=None) -> None:
    """The self-contained Meshcat HTML view: the first ``SHOWN`` targets and multi-start solutions,
    and for a path the arm at its first and last waypoint (the motion is in ``<path>_motion.html``)."""
    from drake_hyperik.report._views import solutions_html

    shown = [(f"target{i}", r.q) for i, r in solved[:SHOWN]]
    for k, ms in enumerate(multi[:SHOWN]):
        shown += [(f"{ms.kind}{k}_solution{j + 1}", x.q) for j, x in enumerate(ms.solutions[:SHOWN])]
    points = list(sc.targets_m()[:SHOWN])
    for entry, path, sols in (paths.solved if paths is not None else [])[:SHOWN]:
        rr = sols.get("redundancy")
        if rr is not None and rr.num_solved:
            shown += [(f"{path.name} first waypoint", rr.q[0]), (f"{path.name} last waypoint", rr.q[-1])]
            points += [path.waypoints_m[0], path.waypoints_m[rr.num_solved - 1]]
    if shown:
        solutions_html(
            s.arm, shown, out_dir / "view.html", targets=points, obstacles=s.scene.drawing_geometry() if s.scene else ()
        )
