"""Self-contained HTML 3-D views made with Drake's Meshcat (``Meshcat.StaticHtml()``).

The arm is drawn from the returned joints (links as cylinders between the
D-H joint centres), one coloured copy per solution under
``solutions/<label>`` (relative paths live under Meshcat's ``/drake``) so each can be toggled in the viewer's controls; the
targets are small spheres and the obstacles are drawn from the model's
geometry.  No browser is needed to write the file.

Every view starts from a clean Meshcat: ``get_meshcat`` makes a new instance
(about 40 ms) after releasing the previous one, because ``Meshcat.Delete()``
leaves a published animation (and properties set on absolute paths) behind,
so a reused instance would write the previous view's recording into the next
file.  The constructor's "listening on localhost:7000" log line is silenced.
"""

from __future__ import annotations

import logging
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


def camera_for(points_m: np.ndarray, obstacles: Sequence = ()) -> tuple[np.ndarray, np.ndarray, list]:
    """Eye and target framing ``points_m`` (the arm and its targets) from a side where little is in the way.

    Each direction of ``_VIEW_DIRECTIONS`` is scored by how many of ``obstacles``
    cross the sight lines from the eye to the framed points' centre and corners; the
    first with the fewest wins.  Returns ``(eye, target, obstacles still in the way)``:
    the caller draws those in a group that starts hidden.
    """
    pts = np.asarray(points_m, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    size = max(float(np.linalg.norm(hi - lo)), 0.02)
    boxes = [(ob, *geometry_aabb(ob)) for ob in obstacles]
    aims = [centre, *pts[:: max(1, len(pts) // 8)]]
    best = None
    for k, d in enumerate(_VIEW_DIRECTIONS):
        eye = centre + size * d / np.linalg.norm(d) * 1.05
        blocking = [ob for ob, b_lo, b_hi in boxes if any(clip_segment(eye, a, b_lo, b_hi) is not None for a in aims)]
        if best is None or len(blocking) < len(best[2]):
            best = (eye, centre, blocking)
        if not blocking:
            break
    assert best is not None  # _VIEW_DIRECTIONS is not empty
    return best


def draw_obstacles_and_camera(
    meshcat: Meshcat, framed_m: np.ndarray, obstacles: Sequence, *, before_camera=None
) -> list:
    """Draw ``obstacles`` and point the camera at ``framed_m`` from a side where little is in the way.

    What still stands between the camera and the arm is drawn under
    ``obstacles/between_camera_and_arm``, a group that starts hidden (toggle it in
    the controls).  ``before_camera`` runs after the obstacles are drawn and before
    the camera is set (a motion view records its animation there).  Returns the
    hidden obstacles.
    """
    eye, centre, in_way = camera_for(framed_m, obstacles)
    draw_obstacles(meshcat, [ob for ob in obstacles if ob not in in_way])
    if in_way:
        draw_obstacles(meshcat, in_way, path="obstacles/between_camera_and_arm")
    if before_camera is not None:
        before_camera()
    frame_camera(meshcat, framed_m)  # grid and axes off
    meshcat.SetCameraPose(eye, centre)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
    if in_way:
        meshcat.SetProperty("obstacles/between_camera_and_arm", "visible", False)
    return in_way


def draw_obstacles(meshcat: Meshcat, obstacles: Sequence, path: str = "obstacles"):
    """Draw ``ObstacleGeometry`` items (their shapes, poses and colours)."""
    for ob in obstacles:
        meshcat.SetObject(f"{path}/{ob.name}", ob.shape, Rgba(*ob.rgba))
        meshcat.SetTransform(f"{path}/{ob.name}", ob.X_WG)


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
        legend.append(
            (
                "obstacles (bounding boxes red, true shapes blue)"
                + ("; those in front of the arm hidden: Open Controls" if in_way else ""),
                (0.25, 0.45, 0.85),
            )
        )
    legend.append(("base", (0.3, 0.3, 0.3)))
    out_file.write_text(with_legend(meshcat.StaticHtml(), legend, title="drake_hyperik"))
    return out_file
