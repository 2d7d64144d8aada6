"""The Meshcat HTML views are self-contained and each shows only its own scene."""

import base64
import re

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform

from drake_hyperik.arm.kinematics import PAPER_ARM
from drake_hyperik.report.views import solutions_html
from drake_hyperik.scene.shapes import ObstacleGeometry


def _scene_bytes(path) -> bytes:
    """The Meshcat commands embedded in a static HTML file (base64 msgpack blobs)."""
    blobs = re.findall(r"octet-binary;base64,([A-Za-z0-9+/=]+)", path.read_text())
    return b"".join(base64.b64decode(b) for b in blobs)


def test_second_view_does_not_carry_the_first_views_objects(tmp_path):
    """Writing a view clears what the previous view drew (one Meshcat serves the whole process)."""
    ob = ObstacleGeometry("zzzunique_ball", Sphere(0.005), RigidTransform([0.03, 0.0, 0.02]))
    first = solutions_html(PAPER_ARM, [("only", np.zeros(9))], tmp_path / "a.html", obstacles=[ob])
    second = solutions_html(PAPER_ARM, [("other", np.full(9, 0.2))], tmp_path / "b.html")
    assert b"zzzunique_ball" in _scene_bytes(first)
    assert b"zzzunique_ball" not in _scene_bytes(second)
    assert b"solutions/other" in _scene_bytes(second) and b"solutions/only" not in _scene_bytes(second)
    assert "<html" in second.read_text().lower()
