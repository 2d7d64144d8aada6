"""hyperik interact: the arm follows the target sliders, every answer verified, without a person."""

import numpy as np
from pydrake.geometry import Meshcat

from drake_hyperik.app._interact import InteractiveSession
from drake_hyperik.resources import bundled_scenario
from drake_hyperik.scenario._load import load_scenario


def test_slider_change_moves_the_arm_to_a_verified_configuration():
    """Setting the target sliders through Meshcat's API moves the arm there, within 1e-6 mm and clear."""
    sc = load_scenario(bundled_scenario("fig19_semicircle_sphere"))
    session = InteractiveSession(sc, meshcat=Meshcat())
    start = np.array(session.q)
    p = session.ps.model.tip_position(session.q) * 1000 + np.array([3.0, -2.0, 1.5])
    for name, value in zip(("x (mm)", "y (mm)", "z (mm)"), p):
        session.meshcat.SetSliderValue(name, float(value))
    r = session.step()
    assert r is not None and r.moved, r
    assert r.error_mm <= 1e-6
    assert np.allclose(r.target_mm, p, atol=0.01)  # the sliders' resolution
    assert np.linalg.norm(session.ps.model.tip_position(np.array(r.q_rad)) * 1000 - r.target_mm) <= 1e-6
    assert r.clearance_mm is None or r.clearance_mm >= 0
    assert not np.allclose(start, r.q_rad)
    assert session.step() is None  # nothing changed: no solve


def test_unreachable_slider_target_leaves_the_arm_and_says_why():
    """A target beyond the arm's reach leaves the arm where it was, with a reason."""
    sc = load_scenario(bundled_scenario("fig09_line"))
    session = InteractiveSession(sc, meshcat=Meshcat())
    before = list(session.q)
    session.meshcat.SetSliderValue("x (mm)", 99.0)
    session.meshcat.SetSliderValue("z (mm)", 99.0)
    r = session.step()
    assert r is not None and not r.moved and r.reason
    assert r.q_rad == before


def test_interact_moves_a_model_file_arm_among_obstacles(tmp_path):
    """A model-file arm (the 13-DOF snake) follows the sliders too, verified by FK and exact clearance."""
    src = bundled_scenario("snake_clutter").read_text()
    text = src[: src.index("poses:")].replace(
        "../urdf/", str(bundled_scenario("snake_clutter").parent.parent / "urdf") + "/"
    )
    (tmp_path / "s.yaml").write_text(text + "seed: 3\n")
    sc = load_scenario(tmp_path / "s.yaml")
    session = InteractiveSession(sc, meshcat=Meshcat())
    tip = session.ps.model.tip_position(session.q) * 1000
    towards = session.ps.arm.shoulder_m * 1000 - tip
    p = tip + 3.0 * towards / np.linalg.norm(towards)  # 3 mm towards the shoulder: within reach
    for name, value in zip(("x (mm)", "y (mm)", "z (mm)"), p):
        session.meshcat.SetSliderValue(name, float(value))
    r = session.step()
    assert r is not None and r.moved, r
    assert np.linalg.norm(session.ps.model.tip_position(np.array(r.q_rad)) * 1000 - r.target_mm) <= 1e-6
    assert r.clearance_mm is not None and r.clearance_mm >= 0.5 - 1e-6


def test_the_view_opens_framed_on_the_workspace_with_every_obstacle_drawn():
    """The live view looks at the centre of the arm's workspace box from where the box fills the field of view, draws every obstacle visible, and no opaque solid hides the arm."""
    from drake_hyperik.report._views import FOV_DEG
    from tests.meshcat_scene import read_scene

    sc = load_scenario(bundled_scenario("fig20_chamber"))
    session = InteractiveSession(sc, meshcat=Meshcat())
    lo, hi = session.workspace_box_m()
    drawn = read_scene(session.meshcat.StaticHtml())
    np.testing.assert_allclose(drawn.target_m, (lo + hi) / 2, atol=1e-9)
    radius = np.linalg.norm(hi - lo) / 2
    distance = np.linalg.norm(drawn.eye_m - drawn.target_m)
    half_fov = np.radians(FOV_DEG) / 2
    assert radius <= distance * np.sin(half_fov) <= 1.2 * radius  # all of it in view, and filling it
    for part in session.ps.scene.parts:
        assert drawn.shown(f"/drake/obstacles/{part.name}"), part.name
    assert drawn.shown("/drake/arm/link1") and drawn.shown("/drake/target")
    # The arm inside the chamber is seen: no opaque solid between the camera and a joint centre.
    from drake_hyperik.report._plots import clip_segment
    from drake_hyperik.report._views import geometry_aabb

    for c in session.ps.arm.joint_centres(session.q)[1:]:
        for ob in session.ps.scene.exact_geometry():
            if drawn.opacity[f"/drake/obstacles/{ob.name}"] == 1.0:
                assert clip_segment(drawn.eye_m, c, *geometry_aabb(ob)) is None, ob.name


def test_the_page_opens_the_controls_connects_to_the_session_and_has_a_legend(tmp_path):
    """The written page unfolds the controls after making the viewer, loads the session's script and socket, and names each colour."""
    import urllib.request

    sc = load_scenario(bundled_scenario("fig19_semicircle_sphere"))
    session = InteractiveSession(sc, meshcat=Meshcat())
    page = session.write_page(tmp_path / "interact.html")
    assert page is not None
    text = page.read_text()
    made = text.index("new MeshCat.Viewer(")
    assert text.index("viewer.gui.open()") > made
    url = session.meshcat.web_url()
    src = text[text.index(f'src="{url}/cas-v1/') + 5 :].split('"')[0]
    with urllib.request.urlopen(src, timeout=10) as r:
        assert b"MeshCat" in r.read()
    assert f'url = "{session.meshcat.ws_url()}";' in text
    legend = text[text.index("hyperik-legend") :]
    assert all(word in legend for word in ("arm", "target", "obstacles", "bounding boxes"))


def test_run_stops_by_itself_when_guarded(tmp_path):
    """``run`` with ``max_polls`` returns without a person pressing Stop, having told where the page is."""
    sc = load_scenario(bundled_scenario("fig09_line"))
    session = InteractiveSession(sc, meshcat=Meshcat())
    lines: list[str] = []
    session.run(max_polls=3, period_s=0.0, page=tmp_path / "p.html", log=lines.append)
    assert str(tmp_path / "p.html") in lines[0] and (tmp_path / "p.html").exists()
    assert "arm" in lines[1]
