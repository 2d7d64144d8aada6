"""Pictures of a reachability map: heat-map slices (PNG) and a 3-D view (HTML).

* ``plot_slices`` -- planes of the grid (z = const by default), one row per
  plane and one column per quantity: ``reachable`` (ignoring the
  obstacles), ``collision_free`` (points inside a solid in dark grey) and
  ``n_solutions``; the dashed circle is the reach ball's section, red
  outlines the sections of the obstacles' bounding boxes.
* ``map_html`` -- the grid points in Meshcat, one point cloud per status
  (toggled in the viewer's controls; ``unreachable`` hidden at first), the
  obstacles' true shapes and the arm at the solution of largest clearance.
* ``plot_index_slices`` / ``capability_html`` -- the same of a capability
  map, coloured by the reachability index; on demand, the reached
  directions at one point as short needles.

Matplotlib through ``matplotlib.figure.Figure`` (no GUI backend).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import cast

import numpy as np
import pyarrow as pa
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle

from drake_hyperik.arm._plant import as_arm
from drake_hyperik.report._plots import save_figure, subplots
from drake_hyperik.units import M_TO_MM, mm_to_m

STATUS_RGBA = {
    "solved": (0.20, 0.65, 0.30, 1.0),
    "blocked": (0.95, 0.55, 0.10, 1.0),
    "infeasible": (0.25, 0.25, 0.25, 1.0),
    "not_solved": (0.85, 0.15, 0.15, 1.0),
    "error": (0.75, 0.20, 0.60, 1.0),
    "unreachable": (0.70, 0.70, 0.75, 0.35),
}
_AXES = "xyz"


def _coords(table: pa.Table) -> np.ndarray:
    return np.stack([table.column(f"{a}_mm").to_numpy() for a in _AXES], axis=1)


def slice_levels(table: pa.Table, *, axis: str = "z", count: int = 3) -> list[float]:
    """Up to ``count`` evenly spread levels (mm) of ``axis`` among those with at least half the most
    reachable points of any level (the full sections of the reach ball, not its caps)."""
    xyz = _coords(table)
    k = _AXES.index(axis)
    reach = table.column("reachable").to_numpy(zero_copy_only=False)
    levels, inverse = np.unique(xyz[:, k], return_inverse=True)
    per_level = np.bincount(inverse, weights=reach.astype(float), minlength=len(levels))
    if per_level.max() > 0:
        levels = levels[per_level >= 0.5 * per_level.max()]
    pick = np.unique(np.round(np.linspace(0, len(levels) - 1, min(count, len(levels)))).astype(int))
    return [float(levels[i]) for i in pick]


def slice_arrays(table: pa.Table, level_mm: float, *, axis: str = "z"):
    """The plane ``axis = level_mm`` as 2-D arrays (NaN where the map has no point).

    Returns:
        ``(u_mm, v_mm, {quantity: array[len(u), len(v)]})`` for the two other
        axes in order; ``collision_free`` is 0 (no), 1 (yes) or 0.5 (inside a
        solid); ``n_solutions`` is NaN where not counted.
    """
    xyz = _coords(table)
    k = _AXES.index(axis)
    others = [i for i in range(3) if i != k]
    sel = np.isclose(xyz[:, k], level_mm, atol=1e-9)
    if not sel.any():
        raise ValueError(f"no grid points at {axis} = {level_mm} mm")
    u, v = (np.unique(xyz[sel, i]) for i in others)
    iu = np.searchsorted(u, xyz[sel, others[0]])
    iv = np.searchsorted(v, xyz[sel, others[1]])
    status = np.array(table.column("status").to_pylist(), dtype=object)[sel]
    out = {}
    for name in ("reachable", "collision_free", "n_solutions"):
        col = table.column(name).to_pylist()
        vals = np.array([np.nan if c is None else float(c) for c in np.array(col, dtype=object)[sel]])
        if name == "collision_free":
            vals = np.where(status == "infeasible", 0.5, vals)
        if name == "n_solutions":
            vals = np.where(status == "unreachable", np.nan, vals)
        arr = np.full((len(u), len(v)), np.nan)
        arr[iu, iv] = vals
        out[name] = arr
    return u, v, out


def _extent(u: np.ndarray, v: np.ndarray) -> list[float]:
    """The image extent of a slice's grid (mm): half a step beyond the outer points."""
    step = float(np.min(np.diff(u))) if len(u) > 1 else (float(np.min(np.diff(v))) if len(v) > 1 else 1.0)
    return [u[0] - step / 2, u[-1] + step / 2, v[0] - step / 2, v[-1] + step / 2]


def _decorate_slice(ax, arm, scene, axis: str, level: float, title: str) -> None:
    """A slice's reach circle (about the shoulder), the obstacles' boxes it cuts, its title and labels."""
    k = _AXES.index(axis)
    names = [a for a in _AXES if a != axis]
    if arm is not None:
        s = arm.shoulder_m * M_TO_MM
        r2 = (arm.reach_m * M_TO_MM) ** 2 - (level - s[k]) ** 2
        if r2 > 0:
            centre = cast("tuple[float, float]", tuple(s[i] for i in range(3) if i != k))
            ax.add_patch(Circle(centre, np.sqrt(r2), fill=False, ls="--", lw=0.8, color="k"))
    for box in scene.boxes if scene is not None else ():
        lo, hi = box.lower_m * M_TO_MM, box.upper_m * M_TO_MM
        if lo[k] <= level <= hi[k]:
            a, b = (i for i in range(3) if i != k)
            ax.add_patch(Rectangle((lo[a], lo[b]), hi[a] - lo[a], hi[b] - lo[b], fill=False, lw=0.8, color="tab:red"))
    ax.set_title(title, fontsize=9)
    ax.set_xlabel(f"{names[0]} (mm)")
    ax.set_ylabel(f"{names[1]} (mm)")
    ax.set_aspect("equal")


def plot_slices(
    table: pa.Table,
    out_file: str | Path,
    *,
    arm=None,
    scene=None,
    axis: str = "z",
    levels_mm: Sequence[float] | None = None,
    title: str = "",
) -> Path:
    """Heat maps of ``reachable``, ``collision_free`` and ``n_solutions`` (when counted) on planes of the grid.

    Args:
        table: The map (``reach._map.read_map``).
        out_file: The PNG to write.
        arm: The ``ArmSpec``, to draw the reach ball's section (optional).
        scene: The ``Scene``, to outline its bounding boxes' sections (optional).
        axis: The axis normal to the planes (``x``, ``y`` or ``z``).
        levels_mm: The planes (default: ``slice_levels``).
        title: The figure's title.
    """
    arm = as_arm(arm)
    levels = list(levels_mm) if levels_mm is not None else slice_levels(table, axis=axis)
    panels: list[tuple[str, str | ListedColormap, tuple[float, float] | None, str]] = [
        ("reachable", ListedColormap(["0.88", "tab:blue"]), (0, 1), "reachable (no obstacles)"),
        ("collision_free", ListedColormap(["0.88", "0.25", "tab:green"]), (0, 1), "collision-free reachable"),
        ("n_solutions", "viridis", None, "distinct solutions"),
    ]
    if table.column("n_solutions").null_count == table.num_rows:  # not counted (starts = 0)
        panels.pop()
    fig, axes = subplots(
        Figure(figsize=(3.7 * len(panels), 3.3 * len(levels) + 0.4)), len(levels), len(panels), squeeze=False
    )
    for row, level in zip(axes, levels):
        u, v, arrays = slice_arrays(table, level, axis=axis)
        extent = _extent(u, v)
        for ax, (name, cmap, lim, label) in zip(row, panels):
            data = np.ma.masked_invalid(arrays[name].T)
            if lim is None:
                top = np.nanmax(arrays[name]) if np.isfinite(arrays[name]).any() else 1.0
                lim = (0, max(float(top), 1.0))
            ax.set_facecolor("0.88")
            im = ax.imshow(
                data, origin="lower", extent=extent, cmap=cmap, vmin=lim[0], vmax=lim[1], interpolation="nearest"
            )
            if name == "n_solutions":
                fig.colorbar(im, ax=ax, shrink=0.8)
            _decorate_slice(ax, arm, scene, axis, level, f"{label}, {axis} = {level:g} mm")
    if title:
        fig.suptitle(title)
    return save_figure(fig, out_file)


def map_html(table: pa.Table, out_file: str | Path, *, arm, scene=None, step_mm: float | None = None) -> Path:
    """A self-contained Meshcat view of the map: points coloured by status, obstacles, one arm.

    Args:
        table: The map.
        out_file: The HTML file to write.
        arm: The ``ArmSpec`` (its base is drawn, and the arm at the solution
            of largest clearance).
        scene: The ``Scene`` whose true shapes are drawn (optional).
        step_mm: The grid's spacing, for the point size (default: guessed).
    """
    arm = as_arm(arm)
    from pydrake.geometry import Cylinder, Rgba
    from pydrake.perception import PointCloud

    from drake_hyperik.report._views import (
        draw_arm,
        draw_obstacles,
        frame_camera,
        get_meshcat,
    )

    xyz = mm_to_m(_coords(table))
    status = np.array(table.column("status").to_pylist(), dtype=object)
    if step_mm is None:
        gaps = np.diff(np.unique(xyz[:, 0])) * M_TO_MM
        step_mm = float(gaps.min()) if len(gaps) else 5.0
    meshcat = get_meshcat()
    meshcat.Delete()
    meshcat.SetProperty("/Background", "top_color", [0.95, 0.95, 0.97])
    meshcat.SetProperty("/Background", "bottom_color", [0.75, 0.78, 0.82])
    meshcat.SetObject("base", Cylinder(arm.link_radius_m * 3, arm.link_radius_m), Rgba(0.3, 0.3, 0.3, 1))
    for name, rgba in STATUS_RGBA.items():
        pts = xyz[status == name]
        if not len(pts):
            continue
        cloud = PointCloud(len(pts))
        cloud.mutable_xyzs()[:] = pts.T
        meshcat.SetObject(f"map/{name}", cloud, point_size=mm_to_m(step_mm) * 0.35, rgba=Rgba(*rgba))
        if name == "unreachable":
            meshcat.SetProperty(f"map/{name}", "visible", False)
    if scene is not None:
        draw_obstacles(meshcat, scene.drawing_geometry())
    clearance = np.array([np.nan if c is None else c for c in table.column("clearance_mm").to_pylist()])
    q_col = table.column("q_rad").to_pylist()
    solved = [i for i, q in enumerate(q_col) if q is not None]
    if solved:
        best = max(solved, key=lambda i: (np.nan_to_num(clearance[i], nan=np.inf), -i))
        draw_arm(meshcat, "best_clearance_arm", arm, np.asarray(q_col[best]))
    shown = xyz[status != "unreachable"]
    frame_camera(meshcat, shown if len(shown) else xyz)
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    out_file.write_text(meshcat.StaticHtml())
    return out_file


# Capability maps (``reach._capmap``): the reachability index as colour.


def index_slice(table: pa.Table, level_mm: float, *, axis: str = "z"):
    """The plane ``axis = level_mm`` of a capability map: ``(u_mm, v_mm, index, infeasible)`` 2-D arrays.

    ``index`` is the reachability index (NaN outside the reach ball, in a
    solid or off the grid); ``infeasible`` marks the points in a solid.
    """
    xyz = _coords(table)
    k = _AXES.index(axis)
    others = [i for i in range(3) if i != k]
    sel = np.isclose(xyz[:, k], level_mm, atol=1e-9)
    if not sel.any():
        raise ValueError(f"no grid points at {axis} = {level_mm} mm")
    u, v = (np.unique(xyz[sel, i]) for i in others)
    iu, iv = np.searchsorted(u, xyz[sel, others[0]]), np.searchsorted(v, xyz[sel, others[1]])
    status = np.array(table.column("status").to_pylist(), dtype=object)[sel]
    vals = np.where(
        np.isin(status, ["solved", "not_reached"]), table.column("reachability_index").to_numpy()[sel], np.nan
    )
    index, infeasible = np.full((len(u), len(v)), np.nan), np.zeros((len(u), len(v)), bool)
    index[iu, iv] = vals
    infeasible[iu, iv] = status == "infeasible"
    return u, v, index, infeasible


def _index_levels(table: pa.Table, axis: str, count: int = 3) -> list[float]:
    xyz = _coords(table)
    k = _AXES.index(axis)
    ok = np.isin(np.array(table.column("status").to_pylist(), dtype=object), ["solved", "not_reached"])
    levels = np.unique(xyz[ok, k]) if ok.any() else np.unique(xyz[:, k])
    pick = np.unique(np.round(np.linspace(0, len(levels) - 1, min(count, len(levels)))).astype(int))
    return [float(levels[i]) for i in pick]


def plot_index_slices(
    table: pa.Table,
    out_file: str | Path,
    *,
    arm=None,
    scene=None,
    axis: str = "z",
    levels_mm: Sequence[float] | None = None,
    title: str = "",
) -> Path:
    """Heat maps of the reachability index (reached directions / N) on planes of a capability map.

    Points in a solid are dark grey, outside the reach ball light grey; the
    dashed circle is the reach ball's section, red the bounding boxes'.
    """
    arm = as_arm(arm) if arm is not None else None
    levels = list(levels_mm) if levels_mm is not None else _index_levels(table, axis)
    fig, axes = subplots(Figure(figsize=(3.9 * len(levels), 3.6)), 1, len(levels), squeeze=False)
    for ax, level in zip(axes[0], levels):
        u, v, index, infeasible = index_slice(table, level, axis=axis)
        extent = _extent(u, v)
        ax.set_facecolor("0.88")
        ax.imshow(
            np.ma.masked_where(~infeasible.T, infeasible.T.astype(float)),
            origin="lower",
            extent=extent,
            cmap=ListedColormap(["0.25"]),
            vmin=0,
            vmax=1,
            interpolation="nearest",
        )
        im = ax.imshow(
            np.ma.masked_invalid(index.T),
            origin="lower",
            extent=extent,
            cmap="viridis",
            vmin=0,
            vmax=1,
            interpolation="nearest",
        )
        fig.colorbar(im, ax=ax, shrink=0.8, label="reachability index")
        _decorate_slice(ax, arm, scene, axis, level, f"{axis} = {level:g} mm")
    if title:
        fig.suptitle(title)
    return save_figure(fig, out_file)


def capability_html(
    table: pa.Table,
    out_file: str | Path,
    *,
    arm,
    directions: np.ndarray,
    scene=None,
    step_mm: float | None = None,
    needles_at_mm: Sequence[float] | None = None,
    needle_mm: float | None = None,
) -> Path:
    """A Meshcat view of a capability map: points coloured by the reachability index (viridis).

    Args:
        table: The capability map; ``directions``: its (N, 3) table.
        needles_at_mm: A grid point (mm): its reached directions drawn as short
            needles ending at it (the tool's approach), and the arm at the first.
        needle_mm: The needles' length (default: two grid steps).
    """
    from matplotlib import colormaps
    from pydrake.geometry import Cylinder, Rgba
    from pydrake.perception import BaseField, Fields, PointCloud

    from drake_hyperik.report._views import draw_arm, draw_obstacles, frame_camera, get_meshcat

    arm = as_arm(arm)
    xyz = mm_to_m(_coords(table))
    status = np.array(table.column("status").to_pylist(), dtype=object)
    index = table.column("reachability_index").to_numpy()
    if step_mm is None:
        gaps = np.diff(np.unique(xyz[:, 0])) * M_TO_MM
        step_mm = float(gaps.min()) if len(gaps) else 5.0
    meshcat = get_meshcat()
    meshcat.Delete()
    meshcat.SetProperty("/Background", "top_color", [0.95, 0.95, 0.97])
    meshcat.SetProperty("/Background", "bottom_color", [0.75, 0.78, 0.82])
    meshcat.SetObject("base", Cylinder(arm.link_radius_m * 3, arm.link_radius_m), Rgba(0.3, 0.3, 0.3, 1))
    solvable = np.isin(status, ["solved", "not_reached"])
    if solvable.any():
        pts = xyz[solvable]
        cloud = PointCloud(len(pts), Fields(BaseField.kXYZs | BaseField.kRGBs))  # type: ignore[arg-type]  # pydrake stub: BaseField.__or__ returns object
        cloud.mutable_xyzs()[:] = pts.T
        rgb = colormaps["viridis"](index[solvable])[:, :3]
        cloud.mutable_rgbs()[:] = np.round(rgb.T * 255).astype(np.uint8)
        meshcat.SetObject("map/reachability_index", cloud, point_size=mm_to_m(step_mm) * 0.35)
    for name in ("infeasible", "unreachable"):
        pts = xyz[status == name]
        if len(pts):
            cloud = PointCloud(len(pts))
            cloud.mutable_xyzs()[:] = pts.T
            meshcat.SetObject(f"map/{name}", cloud, point_size=mm_to_m(step_mm) * 0.35, rgba=Rgba(*STATUS_RGBA[name]))
            if name == "unreachable":
                meshcat.SetProperty(f"map/{name}", "visible", False)
    if scene is not None:
        draw_obstacles(meshcat, scene.drawing_geometry())
    if needles_at_mm is not None:
        at = np.asarray(needles_at_mm, float)
        i = int(np.argmin(np.linalg.norm(_coords(table) - at, axis=1)))
        reached = table.column("directions_reached")[i].as_py()
        p = xyz[i]
        length = mm_to_m(needle_mm if needle_mm is not None else 2 * step_mm)
        if reached:
            d = np.asarray(directions, float)[reached]
            starts = (p - length * d).T  # the tool comes in along d and ends at p
            meshcat.SetLineSegments(
                "needles",
                starts,
                np.repeat(p[:, None], len(reached), axis=1),  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                2.0,
                Rgba(0.85, 0.1, 0.1, 1),
            )
            draw_arm(meshcat, "arm_at_needles", arm, np.asarray(table.column("q_rad")[i].as_py()[0]))
    shown = xyz[solvable]
    frame_camera(meshcat, shown if len(shown) else xyz)
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    out_file.write_text(meshcat.StaticHtml())
    return out_file
