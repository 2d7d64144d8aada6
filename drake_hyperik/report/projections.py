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

from drake_hyperik.arm.kinematics import ArmSpec, joint_centres
from drake_hyperik.report.plots import draw_arm_3d, draw_scene_3d, save_figure
from drake_hyperik.units import M_TO_MM

__all__ = ["VIEWS", "plot_front_side"]

# (title, elevation, azimuth) of matplotlib's view_init.
VIEWS = (("front view (along +y)", 0.0, -90.0), ("side view (along -x)", 0.0, 0.0))


def _frame(ax, points_mm: np.ndarray, depth_axis: int, margin_mm: float = 8.0):
    """Equal limits around ``points_mm``; the axis along the line of sight gets no ticks."""
    lo, hi = points_mm.min(axis=0) - margin_mm, points_mm.max(axis=0) + margin_mm
    centre, half = (lo + hi) / 2, float((hi - lo).max()) / 2
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    for k, (label, ticks) in enumerate(((ax.set_xlabel, ax.set_xticks), (ax.set_ylabel, ax.set_yticks),
                                        (ax.set_zlabel, ax.set_zticks))):
        if k == depth_axis:
            ticks([])
        else:
            label("xyz"[k] + " (mm)", fontsize=8)
    ax.tick_params(labelsize=7)
    return centre - half, centre + half


def _clip_segment(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray):
    """The part of segment a-b inside the box [lo, hi] (Liang-Barsky), or None."""
    t0, t1, d = 0.0, 1.0, b - a
    for k in range(3):
        if abs(d[k]) < 1e-15:
            if a[k] < lo[k] or a[k] > hi[k]:
                return None
            continue
        ta, tb = (lo[k] - a[k]) / d[k], (hi[k] - a[k]) / d[k]
        t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
        if t0 > t1:
            return None
    return a + t0 * d, a + t1 * d


def _clipped_polyline(pts: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A polyline cut at the box: its inside pieces separated by NaN rows."""
    out = []
    for a, b in zip(pts[:-1], pts[1:]):
        if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
            continue
        piece = _clip_segment(a, b, lo, hi)
        if piece is not None:
            out.extend([piece[0], piece[1], np.full(3, np.nan)])
    return np.array(out) if out else np.full((1, 3), np.nan)


def _clip(ax, lo: np.ndarray, hi: np.ndarray):
    """Cut every drawn line at the axes' box (3-D axes do not clip their artists)."""
    for line in ax.lines:
        pts = np.stack([np.asarray(v, dtype=float) for v in line.get_data_3d()], -1)
        if len(pts) == 1:
            if not np.all((pts[0] >= lo) & (pts[0] <= hi)):
                line.set_data_3d([np.nan], [np.nan], [np.nan])
            continue
        c = _clipped_polyline(pts, lo, hi)
        line.set_data_3d(c[:, 0], c[:, 1], c[:, 2])
    for coll in ax.collections:
        segments = getattr(coll, "_segments3d", None)
        if segments is None:
            continue
        pieces = []
        for s in segments:
            c = _clipped_polyline(np.asarray(s, dtype=float), lo, hi)
            pieces += [seg for seg in np.split(c, np.where(np.isnan(c[:, 0]))[0]) if len(seg[~np.isnan(seg[:, 0])]) >= 2]
        coll.set_segments([seg[~np.isnan(seg[:, 0])] for seg in pieces])


def plot_front_side(
    arm: ArmSpec,
    configurations: Sequence[tuple[str, np.ndarray, np.ndarray]],
    out_file: str | Path,
    *,
    scene=None,
    max_rows: int = 6,
) -> Path:
    """Front and side view of each ``(label, q, target_m)`` (at most ``max_rows``, said in the title)."""
    configurations = list(configurations)
    shown = configurations[:max_rows]
    rows = max(1, len(shown))
    fig = Figure(figsize=(11, 5.2 * rows))
    for r, (label, q, target) in enumerate(shown):
        arm_mm = joint_centres(arm, np.asarray(q)) * M_TO_MM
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
            _clip(ax, lo, hi)
            ax.view_init(elev=elev, azim=azim)
            ax.set_title(f"{label}: {title}", fontsize=10)
    if len(configurations) > len(shown):
        fig.suptitle(f"first {len(shown)} of {len(configurations)} configurations", fontsize=11)
    return save_figure(fig, out_file, dpi=110)
