"""Self-contained HTML 3-D views made with Drake's Meshcat (``Meshcat.StaticHtml()``).

The arm is drawn from the returned joints (links as cylinders between the
D-H joint centres), one coloured copy per solution under
``solutions/<label>`` (relative paths live under Meshcat's ``/drake``) so each can be toggled in the viewer's controls; the
targets are small spheres and the obstacles are drawn from the model's
geometry: every solid opaque in its colour, every bounding box as an outline,
and an enclosing wall between the camera and the arm see-through (never
hidden).  No browser is needed to write the file.

Every view starts from a clean Meshcat: ``get_meshcat`` makes a new instance
(about 40 ms) after releasing the previous one, because ``Meshcat.Delete()``
leaves a published animation (and properties set on absolute paths) behind,
so a reused instance would write the previous view's recording into the next
file.  The constructor's "listening on localhost:7000" log line is silenced.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, Rgba, Sphere
from pydrake.math import RigidTransform, RotationMatrix

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.report._plots import clip_segment

PALETTE = [
    (0.90, 0.40, 0.10),
    (0.15, 0.45, 0.80),
    (0.20, 0.65, 0.30),
    (0.75, 0.20, 0.60),
    (0.85, 0.75, 0.10),
    (0.35, 0.75, 0.80),
    (0.55, 0.35, 0.20),
    (0.45, 0.45, 0.45),
    (0.95, 0.55, 0.65),
    (0.30, 0.30, 0.70),
]

_MESHCAT: Meshcat | None = None


def get_meshcat() -> Meshcat:
    """A Meshcat with nothing in it, for one view (no objects, properties or animation).

    The previous view's instance is released first, so its port is reused and
    the process never holds more than one server (it serves on localhost; no
    browser is needed).  Drake's "Meshcat listening for connections" INFO
    line is not printed.
    """
    global _MESHCAT
    _MESHCAT = None  # drop the last view's server before starting the next one
    logger = logging.getLogger("drake")
    level = logger.level
    logger.setLevel(max(logging.WARNING, level))
    try:
        _MESHCAT = Meshcat()
    finally:
        logger.setLevel(level)
    return _MESHCAT


def segment_pose(a: np.ndarray, b: np.ndarray) -> tuple[RigidTransform, float]:
    v = b - a
    length = float(np.linalg.norm(v))
    R = RotationMatrix.MakeFromOneVector(v / length, 2) if length > 0 else RotationMatrix()
    return RigidTransform(R, (a + b) / 2), length


def draw_arm(
    meshcat: Meshcat,
    path: str,
    arm: Arm,
    q: np.ndarray,
    rgb: tuple[float, float, float] = (0.9, 0.4, 0.1),
    alpha: float = 1.0,
):
    """Draw the arm at ``q`` under ``path`` (links as cylinders, joints as spheres)."""
    arm = as_arm(arm)
    c = arm.joint_centres(q)
    colour = Rgba(*rgb, alpha)
    for k in range(arm.num_links):
        X, length = segment_pose(c[k], c[k + 1])
        meshcat.SetObject(f"{path}/link{k + 1}", Cylinder(arm.link_radius_m, length), colour)
        meshcat.SetTransform(f"{path}/link{k + 1}", X)
    for k in range(1, arm.num_links):
        meshcat.SetObject(f"{path}/joint{k}", Sphere(arm.link_radius_m * 1.25), Rgba(0.2, 0.2, 0.2, alpha))
        meshcat.SetTransform(f"{path}/joint{k}", RigidTransform(c[k]))


def draw_point(meshcat: Meshcat, path: str, p: np.ndarray, radius=0.0012, rgba=(0.9, 0.1, 0.1, 1.0)):
    meshcat.SetObject(path, Sphere(radius), Rgba(*rgba))
    meshcat.SetTransform(path, RigidTransform(np.asarray(p, dtype=float)))  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray


def frame_camera(meshcat: Meshcat, points_m: np.ndarray):
    """Point the camera at the bounding box of ``points_m`` (the arm is a few cm, Meshcat's default view metres)."""
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    size = max(float(np.linalg.norm(hi - lo)), 0.02)
    meshcat.SetProperty("/Grid", "visible", False)
    meshcat.SetProperty("/Axes", "visible", False)
    meshcat.SetCameraPose(centre + size * np.array([0.55, -0.7, 0.45]), centre)


def geometry_aabb(ob) -> tuple[np.ndarray, np.ndarray]:
    """World axis-aligned box around an ``ObstacleGeometry`` (box, sphere, cylinder; other shapes: empty)."""
    from pydrake.geometry import Box

    shape = ob.shape
    if isinstance(shape, Box):
        half = 0.5 * np.array([shape.width(), shape.depth(), shape.height()])
    elif isinstance(shape, Sphere):
        half = np.full(3, shape.radius())
    elif isinstance(shape, Cylinder):
        half = np.array([shape.radius(), shape.radius(), 0.5 * shape.length()])
    else:
        return np.full(3, np.inf), np.full(3, -np.inf)  # unknown extent: never in the way
    R = np.abs(ob.X_WG.rotation().matrix())
    p = ob.X_WG.translation()
    return p - R @ half, p + R @ half


# Viewing directions tried, best first when nothing is in the way: front-left above (the default),
# then round the arm and from higher up.
_VIEW_DIRECTIONS = [
    np.array(d, dtype=float)
    for d in (
        (0.55, -0.7, 0.45),
        (-0.55, -0.7, 0.45),
        (0.7, 0.55, 0.45),
        (-0.7, 0.55, 0.45),
        (0.55, 0.7, 0.45),
        (-0.55, 0.7, 0.45),
        (0.7, -0.55, 0.45),
        (-0.7, -0.55, 0.45),
        (0.3, -0.4, 0.85),
        (-0.3, 0.4, 0.85),
        (0.0, 0.0, 1.0),
    )
]


def _is_outline(ob) -> bool:
    """Whether ``ob`` is a bounding box drawn as an outline (``Scene.box_geometry``'s ``<part>#box``)."""
    from pydrake.geometry import Box

    return isinstance(ob.shape, Box) and ob.name.endswith("#box")


# Meshcat's default camera: a three.js perspective camera of this vertical field of view.
FOV_DEG = 75.0


def fill_distance(lo_m: np.ndarray, hi_m: np.ndarray, *, margin: float = 1.1) -> float:
    """How far from the centre of the box ``[lo_m, hi_m]`` the camera sees all of it, filling the view.

    The box's bounding sphere (radius half its diagonal, at least 1 cm) spans the
    vertical field of view ``FOV_DEG`` at ``radius / sin(fov / 2)``; ``margin`` keeps an edge.
    """
    radius = max(0.5 * float(np.linalg.norm(np.asarray(hi_m) - np.asarray(lo_m))), 0.01)
    return margin * radius / math.sin(math.radians(FOV_DEG) / 2)


def camera_for(
    points_m: np.ndarray, obstacles: Sequence = (), *, seen_m: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray, list]:
    """Eye and target framing ``points_m`` (the arm and its targets) from a side where little is in the way.

    The eye is ``fill_distance`` from the framed box's centre.  Each direction of
    ``_VIEW_DIRECTIONS`` is scored by how many of ``obstacles`` (solids only:
    bounding boxes are outlines and hide nothing) cross the sight lines from the
    eye to the framed points' centre and corners (or to ``seen_m``, the points that
    must be seen, when the framed box is larger: a live view frames the workspace
    and must see the arm); the first with the fewest wins.  Returns ``(eye,
    target, obstacles still in the way)``.
    """
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    distance = fill_distance(lo, hi)
    boxes = [(ob, *geometry_aabb(ob)) for ob in obstacles if not _is_outline(ob)]
    seen = pts if seen_m is None else np.asarray(seen_m, dtype=float).reshape(-1, 3)
    aims = [centre if seen_m is None else seen.mean(axis=0), *seen[:: max(1, len(seen) // 8)]]
    best = None
    for k, d in enumerate(_VIEW_DIRECTIONS):
        eye = centre + distance * d / np.linalg.norm(d)
        blocking = [ob for ob, b_lo, b_hi in boxes if any(clip_segment(eye, a, b_lo, b_hi) is not None for a in aims)]
        if best is None or len(blocking) < len(best[2]):
            best = (eye, centre, blocking)
        if not blocking:
            break
    assert best is not None  # _VIEW_DIRECTIONS is not empty
    return best


# Opacity of an enclosing solid (a chamber's wall, a duct's side) that stands between the camera and
# the arm: still drawn, faint enough to see the arm through it.
SEE_THROUGH_ALPHA = 0.2


def _encloses(ob, framed_m: np.ndarray) -> bool:
    """Whether ``ob`` is a wall rather than a thing in the workspace: its box's longest edge is half the
    framed box's longest edge or more (a chamber's wall is; the sphere a path goes over is not)."""
    lo, hi = geometry_aabb(ob)
    pts = np.asarray(framed_m, dtype=float).reshape(-1, 3)
    framed = max(float(np.max(pts.max(axis=0) - pts.min(axis=0))), 0.01)
    return bool(np.all(np.isfinite(hi - lo))) and float(np.max(hi - lo)) >= 0.5 * framed


def draw_obstacles_and_camera(
    meshcat: Meshcat, framed_m: np.ndarray, obstacles: Sequence, *, before_camera=None, seen_m: np.ndarray | None = None
) -> list:
    """Draw ``obstacles`` and point the camera at ``framed_m`` from a side where little is in the way.

    Every obstacle is drawn and visible: the solids opaque, their bounding boxes
    as outlines.  An enclosing solid still between the camera and the arm (a
    chamber's near wall) is drawn see-through (``SEE_THROUGH_ALPHA``), never
    hidden; a small one (the sphere a path goes over) stays opaque, since it is
    what the task is about.  ``before_camera`` runs after the obstacles are drawn
    and before the camera is set (a motion view records its animation there).
    ``seen_m``: the points that must be seen, if not all of ``framed_m`` (``camera_for``).
    Returns the see-through obstacles.
    """
    eye, centre, in_way = camera_for(framed_m, obstacles, seen_m=seen_m)
    see_through = [ob for ob in in_way if _encloses(ob, framed_m)]
    draw_obstacles(meshcat, obstacles, see_through=see_through)
    if before_camera is not None:
        before_camera()
    frame_camera(meshcat, framed_m)  # grid and axes off
    meshcat.SetCameraPose(eye, centre)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
    return see_through


# The twelve edges of a box as pairs of corner indices (corner i: bit 0 -> +x, bit 1 -> +y, bit 2 -> +z).
_BOX_EDGES = [(a, a | bit) for bit in (1, 2, 4) for a in range(8) if not a & bit]


def _draw_outline(meshcat: Meshcat, path: str, ob) -> None:
    """A box's twelve edges as line segments (an outline hides nothing behind or inside it)."""
    half = 0.5 * np.array([ob.shape.width(), ob.shape.depth(), ob.shape.height()])
    corners = np.array(
        [
            [half[0] * (1 if i & 1 else -1), half[1] * (1 if i & 2 else -1), half[2] * (1 if i & 4 else -1)]
            for i in range(8)
        ]
    )
    start = np.asfortranarray(corners[[a for a, _ in _BOX_EDGES]].T)
    end = np.asfortranarray(corners[[b for _, b in _BOX_EDGES]].T)
    r, g, b = ob.rgba[:3]
    meshcat.SetLineSegments(path, start, end, 1.5, Rgba(r, g, b, 1.0))  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
    meshcat.SetTransform(path, ob.X_WG)


def draw_obstacles(meshcat: Meshcat, obstacles: Sequence, path: str = "obstacles", *, see_through: Sequence = ()):
    """Draw ``ObstacleGeometry`` items: solids opaque in their colour, bounding boxes as outlines.

    Solids in ``see_through`` are drawn faint (``SEE_THROUGH_ALPHA``).  Nothing is
    drawn transparent-but-solid around another object, so no box hides the shape
    inside it (three.js draws transparent faces into the depth buffer).
    """
    for ob in obstacles:
        where = f"{path}/{ob.name}"
        if _is_outline(ob):
            _draw_outline(meshcat, where, ob)
            continue
        alpha = SEE_THROUGH_ALPHA if any(ob is o for o in see_through) else 1.0
        r, g, b = ob.rgba[:3]
        meshcat.SetObject(where, ob.shape, Rgba(r, g, b, alpha))
        meshcat.SetTransform(where, ob.X_WG)


def obstacle_legend(obstacles: Sequence, see_through: Sequence = ()) -> list:
    """The legend rows of drawn obstacles: solids (blue), bounding boxes (red outlines), walls made see-through."""
    rows = []
    solids = [ob for ob in obstacles if not _is_outline(ob)]
    if solids:
        rows.append(
            (
                "obstacles" + (" (walls in front of the arm see-through)" if see_through else ""),
                tuple(solids[0].rgba[:3]),
            )
        )
    outlines = [ob for ob in obstacles if _is_outline(ob)]
    if outlines:
        rows.append(("bounding boxes (outlines)", tuple(outlines[0].rgba[:3])))
    return rows


def with_legend(page: str, entries: Sequence[tuple[str, tuple[float, float, float]]], *, title: str = "") -> str:
    """``page`` (a Meshcat ``StaticHtml``) with a fixed legend box: a colour swatch per entry."""
    import html

    def swatch(rgb):
        r, g, b = (int(round(255 * c)) for c in rgb)
        return (
            f"<span style='display:inline-block;width:12px;height:12px;background:rgb({r},{g},{b});"
            "margin-right:6px;vertical-align:middle'></span>"
        )

    rows = "".join(f"<div>{swatch(rgb)}{html.escape(label)}</div>" for label, rgb in entries)
    head = f"<div style='font-weight:600;margin-bottom:4px'>{html.escape(title)}</div>" if title else ""
    box = (
        "<div id='hyperik-legend' style='position:fixed;left:10px;bottom:10px;z-index:10;background:rgba(255,"
        "255,255,.85);padding:6px 10px;border-radius:4px;font:12px system-ui,sans-serif;max-height:40vh;"
        f"overflow:auto'>{head}{rows}</div>"
    )
    return page.replace("</body>", box + "</body>", 1) if "</body>" in page else page + box


def solutions_html(
    arm: Arm,
    solutions: Sequence[tuple[str, np.ndarray]],
    out_file: str | Path,
    *,
    targets: Sequence[np.ndarray] = (),
    obstacles: Sequence = (),
) -> Path:
    """Write a self-contained HTML view of labelled configurations.

    Args:
        arm: The arm.
        solutions: ``(label, q)`` pairs; each is drawn in its own colour.
        out_file: The HTML file to write.
        targets: Target points (m), drawn as red spheres.
        obstacles: ``ObstacleGeometry`` items to draw.
    """
    arm = as_arm(arm)
    meshcat = get_meshcat()  # a clean instance: nothing of the previous view is carried over
    meshcat.SetProperty("/Background", "top_color", [0.95, 0.95, 0.97])
    meshcat.SetProperty("/Background", "bottom_color", [0.75, 0.78, 0.82])
    meshcat.SetObject("base", Cylinder(arm.link_radius_m * 3, arm.link_radius_m), Rgba(0.3, 0.3, 0.3, 1))
    framed: list[np.ndarray] = [np.zeros(3)]
    legend = []
    for i, (label, q) in enumerate(solutions):
        safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in label)
        draw_arm(meshcat, f"solutions/{safe}", arm, np.asarray(q), PALETTE[i % len(PALETTE)])
        legend.append((label, PALETTE[i % len(PALETTE)]))
        framed.append(arm.joint_centres(np.asarray(q)))
    for i, p in enumerate(targets):
        draw_point(meshcat, f"targets/target{i}", p)
    framed += [np.asarray(p).reshape(1, 3) for p in targets]
    in_way = draw_obstacles_and_camera(meshcat, np.vstack(framed), obstacles)
    out_file = Path(out_file)
    out_file.parent.mkdir(parents=True, exist_ok=True)
    if len(targets):
        legend.append(("target" + ("s" if len(targets) > 1 else ""), (0.9, 0.1, 0.1)))
    if len(obstacles):
        legend += obstacle_legend(obstacles, in_way)
    legend.append(("base", (0.3, 0.3, 0.3)))
    out_file.write_text(with_legend(meshcat.StaticHtml(), legend, title="drake_hyperik"))
    return out_file
