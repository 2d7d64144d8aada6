"""Path reports (report.paths): the joints CSV and the Meshcat motion page, each showing only its own scene."""

import base64
import re

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.report._paths import motion_html, write_joints_csv


def _meshcat_messages(html: str) -> list[bytes]:
    blobs = re.findall(r'data:application/octet-binary;base64,([A-Za-z0-9+/=]+)"', html)
    return [base64.b64decode(b) for b in blobs]


def test_motion_html_holds_a_recorded_animation_and_the_path(tmp_path, line_solutions):
    """The motion page carries a Meshcat animation of each method's links and the path line."""
    rr, base = line_solutions
    out = motion_html(PAPER_ARM, {"redundancy": rr, "baseline": base}, tmp_path / "m.html")
    msgs = _meshcat_messages(out.read_text())
    anim = [m for m in msgs if b"set_animation" in m]
    assert len(anim) == 1
    assert b"/drake/motion/redundancy/link5" in anim[0] and b"/drake/motion/baseline/link2" in anim[0]
    assert any(b"/drake/path/line" in m for m in msgs)


def test_joints_csv_has_one_row_per_solved_waypoint(tmp_path, line_solutions):
    """The CSV lists every solved waypoint with its joints in degrees."""
    rr, _ = line_solutions
    rows = write_joints_csv(rr, tmp_path / "j.csv").read_text().strip().splitlines()
    assert len(rows) == 1 + rr.num_solved
    first = rows[1].split(",")
    np.testing.assert_allclose([float(v) for v in first[4:13]], np.degrees(rr.q[0]), atol=1e-6)


def test_motion_pages_do_not_inherit_obstacles(tmp_path, line_solutions, sphere_scene):
    """A motion page written after one with obstacles shows none of them (everything lives under /drake and is cleared)."""
    rr, _ = line_solutions
    _, check = sphere_scene
    first = motion_html(PAPER_ARM, {"redundancy": rr}, tmp_path / "a.html", obstacles=check.scene.drawing_geometry())
    assert any(b"obstacles/ball" in m for m in _meshcat_messages(first.read_text()))
    second = motion_html(PAPER_ARM, {"redundancy": rr}, tmp_path / "b.html")
    assert not any(b"obstacles" in m for m in _meshcat_messages(second.read_text()))
