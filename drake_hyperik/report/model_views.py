"""Pictures of any arm model: the built-in arm or one read from a model file.

The arm is drawn through its joint origins and tool point, base to tip: for a
model-file arm from its ``KinematicChain`` (``chain.link_points``), for the
built-in arm from the D-H joint centres.  ``plot_arm_configurations`` writes
a PNG with one 3-D panel per solution (the tip frame's z axis drawn beside
the target's, for poses); ``arm_solutions_html`` a self-contained Meshcat
HTML view.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from pydrake.geometry import Cylinder, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from drake_hyperik.report.plots import draw_scene_3d, equal_axes, save_figure
from drake_hyperik.report.views import (
    PALETTE,
    draw_obstacles,
    draw_point,
    frame_camera,
    get_meshcat,
)
from drake_hyperik.units import M_TO_MM

__all__ = ["arm_points", "plot_arm_configurations", "arm_solutions_html"]


def arm_points(model, q: np.ndarray) -> np.ndarray:
    """World points (m) of the arm at ``q``, base to tool point, shape (m, 3)."""
    chain = getattr(model, "chain", None)
    if chain is not None:
        return chain.link_points(chain.chain_q(np.asarray(q, dtype=float)))[0]
    return model.arm.joint_centres(np.asarray(q, dtype=float))


def _tip_axis(model, q) -> tuple[np.ndarray, np.ndarray]:
    model.plant.SetPositions(model.plant_context, np.asarray(q, dtype=float))
    X = model.ee.CalcPoseInWorld(model.plant_context)
    return X.translation(), X.rotation().matrix()[:, 2]


def plot_arm_configurations(model, entries: Sequence[tuple], out_file: str | Path, *, scene=None) -> Path:
    """One 3-D panel (mm) per ``(label, q, target_m, R_WT or None)`` entry (and the obstacles of ``scene``)."""
    n = max(len(entries), 1)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(4.2 * cols, 4.0 * rows))
    scale = max(model.arm.reach_m if math.isfinite(model.arm.reach_m) else 0.1, 1e-3) * 0.15
    for k, (label, q, target, R_WT) in enumerate(entries):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        c = arm_points(model, q) * M_TO_MM
        ax.plot(c[:, 0], c[:, 1], c[:, 2], "-o", color="tab:orange", lw=2, ms=2.5)
        t = np.asarray(target) * M_TO_MM
        ax.plot([t[0]], [t[1]], [t[2]], "x", color="tab:red", ms=8)
        shown = [c, t[None, :]]
        if R_WT is not None:
            p, z = _tip_axis(model, q)
            z_t = R_WT.matrix()[:, 2]
            for axis, colour in ((z, "tab:blue"), (z_t, "tab:red")):
                end = (p + scale * axis) * M_TO_MM
                ax.plot([p[0] * M_TO_MM, end[0]], [p[1] * M_TO_MM, end[1]], [p[2] * M_TO_MM, end[2]],
                        "-", color=colour, lw=1.5)
                shown.append(end[None, :])
        if scene is not None:
            draw_scene_3d(ax, scene)
        equal_axes(ax, np.vstack(shown))
        ax.set_title(label, fontsize=8)
    return save_figure(fig, out_file)


def arm_solutions_html(model, solutions: Sequence[tuple[str, np.ndarray]], out_file: str | Path, *,
                       targets: Sequence[np.ndarray] = (), obstacles: Sequence = ()) -> Path:
    """Write a self-contained HTML view of labelled configurations of ``model`` (and ``obstacles``)."""
    meshcat = get_meshcat()
    meshcat.Delete()
    meshcat.SetProperty("/Background", "top_color", [0.95, 0.95, 0.97])
    meshcat.SetProperty("/Background", "bottom_color", [0.75, 0.78, 0.82])
    reach = model.arm.reach_m if math.isfinite(model.arm.reach_m) else 0.1
    radius = max(model.arm.link_radius_m, 0.01 * reach)
    framed = [np.zeros((1, 3))]
    for i, (label, q) in enumerate(solutions):
        safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in label)
        colour = Rgba(*PALETTE[i % len(PALETTE)], 1.0)
        c = arm_points(model, q)
        for k in range(len(c) - 1):
            v = c[k + 1] - c[k]
            length = float(np.linalg.norm(v))
            if length <= 1e-9:
                continue
            R = RotationMatrix.MakeFromOneVector(v / length, 2)
            meshcat.SetObject(f"solutions/{safe}/link{k}", Cylinder(radius, length), colour)
            meshcat.SetTransform(f"solutions/{safe}/link{k}", RigidTransform(R, (c[k] + c[k + 1]) / 2))
            meshcat.SetObject(f"solutions/{safe}/joint{k}", Sphere(1.2 * radius), Rgba(0.2, 0.2, 0.2, 1))
            meshcat.SetTransform(f"solutions/{safe}/joint{k}", RigidTransform(c[k]))
        framed.append(c)
    for i, p in enumerate(targets):
        draw_point(meshcat, f"targets/target{i}", p, radius=1.5 * radius)
    draw_obstacles(meshcat, obstacles)
    framed += [np.asarray(p).reshape(1, 3) for p in targets]
    frame_camera(meshcat, np.vstack(framed))
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    out_file.write_text(meshcat.StaticHtml())
    return out_file
