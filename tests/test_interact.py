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
