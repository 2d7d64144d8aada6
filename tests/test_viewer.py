"""The Meshcat HTML views are self-contained and each shows only its own scene."""

import numpy as np
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform

from drake_hyperik.arm import PAPER_ARM
from drake_hyperik.model import ObstacleGeometry
from drake_hyperik.viewer import solutions_html


def test_second_view_does_not_carry_the_first_views_objects(tmp_path):
    """Writing a view clears what the previous view drew (one Meshcat serves the whole process)."""
    ob = ObstacleGeometry("zzzunique_ball", Sphere(0.005), RigidTransform([0.03, 0.0, 0.02]))
    first = solutions_html(PAPER_ARM, [("only", np.zeros(9))], tmp_path / "a.html", obstacles=[ob])
    second = solutions_html(PAPER_ARM, [("other", np.full(9, 0.2))], tmp_path / "b.html")
    assert "zzzunique_ball" in first.read_text()
    assert "zzzunique_ball" not in second.read_text()
    assert "<html" in second.read_text().lower()
