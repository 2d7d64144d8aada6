"""Front and side views of an arm among obstacles, as the paper's Figs. 16-17.

Two orthographic 3-D panels per configuration: the front view looks along +y
(x to the right, z up) and the side view along -x (y to the right, z up),
the obstacles' true solids as wireframes and their bounding boxes, the
target a red star, the base a black square.  The axes are framed on the arm,
the target and the obstacles near them (clipped, so a large wall does not
shrink the arm to a few pixels).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.report._plots import (
    clip_to_axes,
    draw_arm_3d,
    draw_scene_3d,
    save_figure,
)
from drake_hyperik.units import M_TO_MM

# (title, elevation, azimuth) of matplotlib's view_init.
VIEWS = (("front view (along +y)", 0.0, -90.0), ("side view (along -x)", 0.0, 0.0))


def _frame(ax, points_mm: np.ndarray, depth_axis: int, margin_mm: float = 8.0):
    """Equal limits around ``points_mm``; the axis along the line of sight gets no ticks."""
    lo, hi = points_mm.min(axis=0) - margin_mm, points_mm.max(axis=0) + margin_mm
    centre, half = (lo + hi) / 2, float((hi - lo).max()) / 2
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    for k, (label, ticks) in enumerate(
        ((ax.set_xlabel, ax.set_xticks), (ax.set_ylabel, ax.set_yticks), (ax.set_zlabel, ax.set_zticks))
    ):
        if k == depth_axis:
            ticks([])
        else:
            label("xyz"[k] + " (mm)", fontsize=8)
    ax.tick_params(labelsize=7)
    return centre - half, centre + half


def plot_front_side(
    arm: Arm,
    configurations: Sequence[tuple[str, np.ndarray, np.ndarray]],
    out_file: str | Path,
    *,
    scene=None,
    max_rows: int = 6,
) -> Path:
    """Front and side view of each ``(label, q, target_m)`` (at most ``max_rows``, said in the title)."""
    arm = as_arm(arm)
    configurations = list(configurations)
    shown = configurations[:max_rows]
    rows = max(1, len(shown))
    fig = Figure(figsize=(11, 5.2 * rows))
    for r, (label, q, target) in enumerate(shown):
        arm_mm = arm.joint_centres(np.asarray(q)) * M_TO_MM
        t = np.asarray(target, dtype=float) * M_TO_MM
        framed = np.vstack([arm_mm, t[None]])
        for c, (title, elev, azim) in enumerate(VIEWS):
            ax = fig.add_subplot(rows, 2, 2 * r + c + 1, projection="3d", proj_type="ortho")
            if scene is not None:
                draw_scene_3d(ax, scene)
            draw_arm_3d(ax, arm, q)
            ax.plot([t[0]], [t[1]], [t[2]], "*", color="red", ms=12)
            ax.plot([0], [0], [0], "s", color="k", ms=7)
            lo, hi = _frame(ax, framed, depth_axis=1 if c == 0 else 0)
            clip_to_axes(ax, lo, hi)
            ax.view_init(elev=elev, azim=azim)
            ax.set_title(f"{label}: {title}", fontsize=10)
    if len(configurations) > len(shown):
        fig.suptitle(f"first {len(shown)} of {len(configurations)} configurations", fontsize=11)
    return save_figure(fig, out_file, dpi=110)
