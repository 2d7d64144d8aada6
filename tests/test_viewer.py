"""The Meshcat HTML views are self-contained and each shows only its own scene."""

import base64
import re

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.report._views import draw_arm, get_meshcat, solutions_html
from drake_hyperik.scene._shapes import ObstacleGeometry


def _scene_bytes(path) -> bytes:
    """The Meshcat commands embedded in a static HTML file (base64 msgpack blobs)."""
    blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", path.read_text())
    return b"".join(base64.b64decode(b) for b in blobs)


def _view(out_file):
    ob = ObstacleGeometry("ball", Sphere(0.005), RigidTransform([0.03, 0.0, 0.02]))
    return solutions_html(
        PAPER_ARM, [("only", np.zeros(9))], out_file, targets=[np.array([0.05, 0, 0.02])], obstacles=[ob]
    )


def _animated_view(out_file):
    """A view with a published recording and hidden objects, as the path views make."""
    meshcat = get_meshcat()
    draw_arm(meshcat, "motion/zzzanimated", PAPER_ARM, np.zeros(9))
    meshcat.StartRecording(frames_per_second=10.0, set_visualizations_while_recording=False)
    for k in range(50):
        meshcat.SetTransform("motion/zzzanimated/link1", RigidTransform([0.001 * k, 0, 0]), 0.1 * k)
    meshcat.StopRecording()
    meshcat.PublishRecording()
    meshcat.SetProperty("motion/zzzanimated", "visible", False)
    meshcat.SetProperty("/Background", "top_color", [0.1, 0.2, 0.3])
    out_file.write_text(meshcat.StaticHtml())
    return out_file


def test_second_view_does_not_carry_the_first_views_objects(tmp_path):
    """Writing a view clears what the previous view drew (objects of another scene never appear)."""
    ob = ObstacleGeometry("zzzunique_ball", Sphere(0.005), RigidTransform([0.03, 0.0, 0.02]))
    first = solutions_html(PAPER_ARM, [("only", np.zeros(9))], tmp_path / "a.html", obstacles=[ob])
    second = solutions_html(PAPER_ARM, [("other", np.full(9, 0.2))], tmp_path / "b.html")
    assert b"zzzunique_ball" in _scene_bytes(first)
    assert b"zzzunique_ball" not in _scene_bytes(second)
    assert b"solutions/other" in _scene_bytes(second) and b"solutions/only" not in _scene_bytes(second)
    assert "<html" in second.read_text().lower()


def test_a_view_written_after_an_animated_view_is_identical_to_it_written_alone(tmp_path):
    """A view's HTML is byte-identical whether written alone or after a view with a recording."""
    alone = _view(tmp_path / "alone.html").read_text()
    animated = _animated_view(tmp_path / "animated.html")
    assert b"zzzanimated" in _scene_bytes(animated)
    after_animation = _view(tmp_path / "after_animation.html").read_text()
    after_view = _view(tmp_path / "after_view.html").read_text()
    assert after_animation == alone
    assert after_view == alone


def test_views_do_not_print_the_meshcat_server_line(tmp_path, capsys, caplog):
    """Making a view prints and logs nothing about the Meshcat server it starts."""
    _view(tmp_path / "quiet.html")
    out = capsys.readouterr()
    assert "listening" not in out.out + out.err
    assert "listening" not in caplog.text


def test_views_carry_a_legend_naming_each_solution(tmp_path):
    """A solutions view has a legend box naming every solution, the target and the base."""
    from drake_hyperik.arm._kinematics import PAPER_ARM
    from drake_hyperik.report._views import solutions_html

    q = np.full(PAPER_ARM.num_positions, 0.2)
    page = solutions_html(
        PAPER_ARM, [("solution 1", q), ("solution 2", -q)], tmp_path / "v.html", targets=[np.array([0.02, 0.0, 0.05])]
    ).read_text()
    assert "hyperik-legend" in page
    assert all(name in page for name in ("solution 1", "solution 2", "target", "base"))


def test_front_and_side_views_clip_obstacles_to_the_axes(tmp_path):
    """The Figs. 16-17 style PNG draws nothing outside its axes' limits, even for a large wall."""
    import matplotlib

    import drake_hyperik.report._projections as projections
    from drake_hyperik.arm._kinematics import PAPER_ARM
    from drake_hyperik.scenario._schema import ObstacleConfig
    from drake_hyperik.scene._obstacles import build_scene

    scene = build_scene([ObstacleConfig(name="wall", kind="box", position_mm=[30, 0, 20], size_mm=[2, 400, 400])])
    q = np.full(PAPER_ARM.num_positions, 0.2)
    seen = []
    original = projections.clip_to_axes

    def spy(ax, lo, hi):
        original(ax, lo, hi)
        for line in ax.lines:
            pts = np.stack([np.asarray(v, dtype=float) for v in line.get_data_3d()], -1)
            pts = pts[~np.isnan(pts).any(axis=1)]
            seen.append(bool(np.all((pts >= lo - 1e-6) & (pts <= hi + 1e-6))))

    projections.clip_to_axes = spy
    try:
        out = projections.plot_front_side(
            PAPER_ARM, [("t", q, np.array([0.02, 0.0, 0.05]))], tmp_path / "fs.png", scene=scene
        )
    finally:
        projections.clip_to_axes = original
    assert out.exists() and seen and all(seen)
    assert matplotlib.image.imread(out).shape[1] >= 1000  # large enough to read the arm


def _obstacle_scenarios():
    from drake_hyperik.resources import bundled_scenarios
    from drake_hyperik.scenario._load import load_scenario

    out = []
    for path in bundled_scenarios():
        sc = load_scenario(path)
        if sc.obstacles:
            out.append((path.stem, sc))
    return out


def _check_every_obstacle_drawn(scene, drawn, where):
    for part in scene.parts:
        path = f"/drake/obstacles/{part.name}"
        assert drawn.shown(path), f"{where}: obstacle {part.name} is not drawn visible"
    for box in scene.boxes:
        assert drawn.shown(f"/drake/obstacles/{box.name}#box"), f"{where}: bounding box of {box.name} not drawn"


def test_every_obstacle_of_every_scenario_is_drawn_visible(tmp_path):
    """In the view of each shipped scenario with obstacles, every obstacle and its box is drawn with opacity > 0 and never hidden."""
    from drake_hyperik.scene._obstacles import build_scene
    from tests.meshcat_scene import read_scene

    cases = _obstacle_scenarios()
    assert any(name == "fig20_chamber" for name, _ in cases)
    for name, sc in cases:
        scene = build_scene(sc.obstacles)
        arm = sc.load_arm()
        q = np.radians(sc.paths[0].home_deg) if sc.paths and sc.paths[0].home_deg else np.zeros(arm.num_positions)
        targets = list(sc.targets_m()[:3])
        out = solutions_html(
            arm, [("q", q)], tmp_path / f"{name}.html", targets=targets, obstacles=scene.drawing_geometry()
        )
        _check_every_obstacle_drawn(scene, read_scene(out.read_text()), name)


def test_the_chamber_sphere_is_opaque_in_view_and_in_front_of_no_wall(tmp_path, line_solutions):
    """In fig20_chamber's static and motion views the sphere and its column are opaque and in the camera's field of view, and no opaque solid stands between the sphere and the camera."""
    from drake_hyperik.report._paths import motion_html
    from drake_hyperik.report._plots import clip_segment
    from drake_hyperik.report._views import geometry_aabb
    from drake_hyperik.resources import bundled_scenario
    from drake_hyperik.scenario._load import load_scenario
    from drake_hyperik.scene._obstacles import build_scene
    from tests.meshcat_scene import read_scene

    sc = load_scenario(bundled_scenario("fig20_chamber"))
    scene = build_scene(sc.obstacles)
    geometry = scene.drawing_geometry()
    q = np.radians(sc.paths[0].home_deg)
    rr, _ = line_solutions
    pages = {
        "view": solutions_html(
            sc.load_arm(),
            [("home", q)],
            tmp_path / "v.html",
            obstacles=geometry,
            targets=[np.array([0.054, 0.0, 0.025]), np.array([0.026, 0.0, 0.025])],
        ),
        "motion": motion_html(PAPER_ARM, {"redundancy": rr}, tmp_path / "m.html", obstacles=geometry),
    }
    solids = [ob for ob in geometry if not ob.name.endswith("#box")]
    radius = next(p.radius_m for p in scene.parts if p.name == "chamber/sphere")
    for kind, page in pages.items():
        drawn = read_scene(page.read_text())
        _check_every_obstacle_drawn(scene, drawn, kind)
        view = (drawn.target_m - drawn.eye_m) / np.linalg.norm(drawn.target_m - drawn.eye_m)
        for name in ("chamber/sphere", "chamber/column"):
            path = f"/drake/obstacles/{name}"
            assert drawn.opacity[path] == 1.0, (kind, name)
            centre = drawn.position_m[path]
            to = (centre - drawn.eye_m) / np.linalg.norm(centre - drawn.eye_m)
            assert np.degrees(np.arccos(np.clip(to @ view, -1, 1))) < 37.5, (kind, name)  # Meshcat's fov is 75 deg
            if name != "chamber/sphere":
                continue
            near = centre - 0.9 * radius * to  # the sphere's side facing the camera
            for ob in solids:
                if ob.name != name and drawn.opacity[f"/drake/obstacles/{ob.name}"] == 1.0:
                    assert clip_segment(drawn.eye_m, near, *geometry_aabb(ob)) is None, (kind, ob.name)
