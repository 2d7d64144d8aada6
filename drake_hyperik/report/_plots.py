"""PNG plots of IK results, in the paper's style (Figs. 4-8).

* ``plot_configurations`` -- the arm at each solution, one 3-D panel each
  (Figs. 4 and 6).
* ``plot_convergence`` -- f = D^2 against evaluations (Fig. 5).
* ``plot_basins`` -- start points and the solutions they reached, projected on
  the two principal directions of the wrapped joint vectors (Fig. 7).
* ``plot_starts_sweep`` -- converged f of every solution, before polishing,
  against the number of starts (Fig. 8).

Matplotlib with the Agg backend: no screen is needed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from drake_hyperik.arm._arm import Arm, wrap_angle
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.ik._multistart import converged_f_mm2


def draw_arm_3d(ax, arm: Arm, q: np.ndarray, colour="tab:orange", label=None):
    """Draw the arm at ``q`` on a 3-D axes (mm)."""
    arm = as_arm(arm)
    c = arm.joint_centres(q) * 1000
    ax.plot(c[:, 0], c[:, 1], c[:, 2], "-", color=colour, lw=2.5, label=label)
    ax.plot(c[1:-1, 0], c[1:-1, 1], c[1:-1, 2], "o", color="k", ms=3)
    ax.plot([c[-1, 0]], [c[-1, 1]], [c[-1, 2]], "s", color=colour, ms=4)


def subplots(fig: Figure, *args, **kwargs):
    """``(fig, axes)`` as ``pyplot.subplots`` gives, on a figure that needs no GUI backend."""
    return fig, fig.subplots(*args, **kwargs)


def save_figure(fig, out_file: str | Path, dpi: int = 90) -> Path:
    """Lay out and write ``fig``; returns the path."""
    fig.tight_layout()
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_file, dpi=dpi)
    return out_file


def equal_axes(ax, points_mm: np.ndarray):
    """Equal, labelled x/y/z limits (mm) around ``points_mm`` on a 3-D axes."""
    lo, hi = points_mm.min(axis=0), points_mm.max(axis=0)
    centre, half = (lo + hi) / 2, max(float((hi - lo).max()) / 2, 1.0)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    from matplotlib.ticker import MaxNLocator

    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):  # few, small tick labels: they never overlap
        axis.set_major_locator(MaxNLocator(5))
    ax.tick_params(labelsize=7)


def plot_configurations(
    arm: Arm,
    configurations: Sequence[tuple[str, np.ndarray, np.ndarray]],
    out_file: str | Path,
    *,
    boxes_mm: Sequence[np.ndarray] = (),
    max_panels: int = 12,
    total: int | None = None,
    draw_scene=None,
) -> Path:
    """One 3-D panel per ``(title, q, target_m)`` (Figs. 4 and 6), at most ``max_panels``.

    Args:
        boxes_mm: Axis-aligned boxes to draw, each ``[[xmin, ymin, zmin], [xmax, ymax, zmax]]``.
        max_panels: The most panels drawn; beyond, the figure says "first K of N".
        total: How many configurations there are in all (default: ``len(configurations)``),
            when the caller passes only the first few.
        draw_scene: Optional ``f(ax)`` that draws more (obstacle shapes) on every panel.
    """
    arm = as_arm(arm)
    configurations = list(configurations)
    total = max(len(configurations), total or 0)
    configurations = configurations[:max_panels]
    n = max(1, len(configurations))
    cols = min(3, n)
    rows = math.ceil(n / cols)
    fig = Figure(figsize=(max(4.2 * cols, 7.0), max(3.8 * rows, 6.0)))
    for i, (title, q, target) in enumerate(configurations):
        ax = fig.add_subplot(rows, cols, i + 1, projection="3d")
        draw_arm_3d(ax, arm, q)
        t = np.asarray(target) * 1000
        ax.plot([t[0]], [t[1]], [t[2]], "*", color="red", ms=10)
        pts = [arm.joint_centres(q) * 1000, t[None]]
        if len(boxes_mm):
            _draw_boxes(ax, boxes_mm)
            pts.append(np.asarray(boxes_mm, dtype=float).reshape(-1, 3))
        if draw_scene is not None:
            draw_scene(ax)
        equal_axes(ax, np.vstack(pts))
        clip_to_axes(ax)
        ax.set_title(title, fontsize=9)
    if total > len(configurations):
        fig.suptitle(f"first {len(configurations)} of {total:,} configurations", fontsize=11)
    return save_figure(fig, out_file)


_BOX_EDGES = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]


def _draw_boxes(ax, boxes_mm, colour="tab:blue"):
    """Every box's 12 edges as one line collection (thousands of boxes stay cheap)."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection

    segments = []
    for (x0, y0, z0), (x1, y1, z1) in np.asarray(boxes_mm, dtype=float):
        corners = np.array([[x, y, z] for x in (x0, x1) for y in (y0, y1) for z in (z0, z1)])
        segments += [(corners[i], corners[j]) for i, j in _BOX_EDGES]
    ax.add_collection3d(Line3DCollection(segments, colors=colour, linewidths=0.8, alpha=0.7))


def draw_scene_3d(ax, scene, *, colour="tab:green"):
    """Draw an ``obstacles.Scene``'s true solids as wireframes (mm); boxes go through ``boxes_mm``."""
    u = np.linspace(0, 2 * np.pi, 17)
    for part in scene.parts:
        if part.kind == "box":
            half = np.asarray(part.size_m) / 2
            corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
            world = (corners @ part.R_WG.T + part.centre_m) * 1000
            for i in range(8):
                for j in range(i + 1, 8):
                    if np.sum(corners[i] != corners[j]) == 1:
                        ax.plot(*zip(world[i], world[j]), color=colour, lw=1.2)
            continue
        if part.kind == "sphere":
            v = np.linspace(0, np.pi, 9)
            U, V = np.meshgrid(u, v)
            local = part.radius_m * np.stack([np.cos(U) * np.sin(V), np.sin(U) * np.sin(V), np.cos(V)], -1)
        else:
            h = part.height_m
            zs = np.linspace(-h / 2, h / 2, 5) if part.kind == "cylinder" else np.linspace(0, h, 5)
            U, Z = np.meshgrid(u, zs)
            r = part.radius_m if part.kind == "cylinder" else part.radius_m * (1 - Z / h)
            local = np.stack([r * np.cos(U), r * np.sin(U), Z], -1)
        world = (local @ part.R_WG.T + part.centre_m) * 1000
        ax.plot_wireframe(world[..., 0], world[..., 1], world[..., 2], color=colour, lw=0.6, alpha=0.8)


def plot_convergence(
    histories: Sequence[tuple[str, Sequence[float]]],
    out_file: str | Path,
    *,
    max_lines: int = 12,
    total: int | None = None,
) -> Path:
    """f = D^2 (mm^2) against function evaluations, log scale (Fig. 5).

    Args:
        histories: ``(label, f values)`` per solve.
        max_lines: The most curves (and legend entries) drawn; beyond, the title says "first K of N".
        total: How many histories there are in all (default: ``len(histories)``).
    """
    histories = list(histories)
    total = max(len(histories), total or 0)
    histories = histories[:max_lines]
    fig, ax = subplots(Figure(figsize=(6.5, 4)))
    for label, h in histories:
        h = np.maximum(np.asarray(h, dtype=float), 1e-30)
        ax.semilogy(np.arange(1, len(h) + 1), np.minimum.accumulate(h), label=label)
    ax.set_xlabel("function evaluation")
    ax.set_ylabel("best f = D$^2$ (mm$^2$)")
    shown = f": first {len(histories)} of {total:,} targets" if total > len(histories) else ""
    ax.set_title(f"Convergence (Eq. 5){shown}")
    ax.grid(True, which="both", alpha=0.3)
    if histories:
        ax.legend(fontsize=8)
    return save_figure(fig, out_file)


def plot_basins(result, out_file: str | Path) -> Path:
    """Start points (dots) and the solutions they reached (stars), Fig. 7.

    Joint vectors are wrapped, embedded as (cos, sin) pairs so that the
    projection respects the circle, and projected on their two principal
    directions.
    """
    starts = np.array([r.q_start for r in result.starts])
    ends = np.array([r.q_end for r in result.starts])
    fig, ax = subplots(Figure(figsize=(6, 5)))
    if len(starts):
        emb = lambda q: np.concatenate([np.cos(wrap_angle(q)), np.sin(wrap_angle(q))], axis=-1)  # noqa: E731
        data = np.vstack([emb(starts), emb(ends)])
        mean = data.mean(axis=0)
        _, _, vt = np.linalg.svd(data - mean, full_matrices=False)
        proj = lambda q: (emb(q) - mean) @ vt[:2].T  # noqa: E731
        s2, e2 = proj(starts), proj(ends)
        for k, r in enumerate(result.starts):
            colour = f"C{r.solution % 10}" if r.solution >= 0 else "0.6"
            ax.plot([s2[k, 0], e2[k, 0]], [s2[k, 1], e2[k, 1]], "-", color=colour, lw=0.7, alpha=0.6)
            ax.plot(s2[k, 0], s2[k, 1], "o", color=colour, ms=4)
        if result.solutions:
            sol = proj(np.array([s.q for s in result.solutions]))
            for i, (x, y) in enumerate(sol):
                ax.plot(x, y, "*", color=f"C{i % 10}", ms=14, mec="k")
    ax.set_xlabel("principal direction 1")
    ax.set_ylabel("principal direction 2")
    t = result.target_m * 1000
    ax.set_title(
        f"Basins of attraction, target ({t[0]:g}, {t[1]:g}, {t[2]:g}) mm: "
        f"{len(result.starts)} starts, {len(result.solutions)} solutions",
        fontsize=9,
    )
    return save_figure(fig, out_file)


def plot_starts_sweep(sweep: dict, out_file: str | Path) -> Path:
    """Converged f of each distinct solution against the number of starts (Fig. 8).

    f = D^2 (Eq. 5, mm^2) where each local solve converged, before the
    Gauss-Newton polish (``converged_f_mm2``), as the paper plots: after the
    polish every value is rounding noise (~1e-25 mm^2).
    """
    counts = sorted(sweep)
    fig, axes = subplots(Figure(figsize=(3.2 * len(counts), 3.6)), 1, len(counts), squeeze=False)
    for ax, k in zip(axes[0], counts):
        res = sweep[k]
        f = [max(converged_f_mm2(s), 1e-32) for s in res.solutions]
        ax.semilogy(np.arange(1, len(f) + 1), f, "o-")
        ax.set_title(f"{k} start points: {len(f)} solutions", fontsize=9)
        ax.set_xlabel("solution")
        ax.set_ylabel("converged f = D$^2$ (mm$^2$)")
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle("Converged objective (Eq. 5) of each solution, before polishing (Fig. 8)", fontsize=10)
    return save_figure(fig, out_file)


def clip_segment(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray):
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
        piece = clip_segment(a, b, lo, hi)
        if piece is not None:
            out.extend([piece[0], piece[1], np.full(3, np.nan)])
    return np.array(out) if out else np.full((1, 3), np.nan)


def clip_to_axes(ax, lo: np.ndarray | None = None, hi: np.ndarray | None = None):
    """Cut every drawn line at the axes' box (3-D axes do not clip their artists); default: its limits."""
    if lo is None or hi is None:
        lo = np.array([ax.get_xlim()[0], ax.get_ylim()[0], ax.get_zlim()[0]])
        hi = np.array([ax.get_xlim()[1], ax.get_ylim()[1], ax.get_zlim()[1]])
    for line in ax.lines:
        pts = np.stack([np.asarray(v, dtype=float) for v in line.get_data_3d()], -1)
        if len(pts) == 1:
            if not np.all((pts[0] >= lo) & (pts[0] <= hi)):
                line.set_data_3d(np.array([np.nan]), np.array([np.nan]), np.array([np.nan]))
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
            pieces += [
                seg for seg in np.split(c, np.where(np.isnan(c[:, 0]))[0]) if len(seg[~np.isnan(seg[:, 0])]) >= 2
            ]
        coll.set_segments([seg[~np.isnan(seg[:, 0])] for seg in pieces])
