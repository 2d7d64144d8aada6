"""Path verification (paths.verify): every waypoint by forward kinematics, and the moves between them sampled."""

import math

import numpy as np
import pytest
from path_cases import LINE

from drake_hyperik.arm._kinematics import PAPER_ARM, tip_position
from drake_hyperik.paths._solution import PathSolution
from drake_hyperik.paths._tasks import line_path
from drake_hyperik.paths._verify import verify_path


def test_every_waypoint_is_verified_by_forward_kinematics(line_solutions, paper_model):
    """Each waypoint's recorded error is Drake's FK error, within tolerance, and the D-H model agrees."""
    for s in line_solutions:
        assert s.success
        for k, q in enumerate(s.q):
            p = LINE.waypoints_m[k]
            assert s.errors_m[k] == pytest.approx(paper_model.position_error_m(q, p), abs=1e-15)
            assert np.linalg.norm(tip_position(PAPER_ARM, q) - p) <= 1e-9
        assert s.errors_m.max() <= 1e-9


def test_segment_check_finds_a_collision_between_collision_free_waypoints(sphere_scene):
    """Two waypoints clear of a sphere whose joint-space segment sweeps through it: only the segment check sees it."""
    model, check = sphere_scene
    qa = np.radians([-60, 19.44, 0, 0, 0, 0, 0, 0, 0])
    qb = np.radians([60, 19.44, 0, 0, 0, 0, 0, 0, 0])
    pa, pb = tip_position(PAPER_ARM, qa), tip_position(PAPER_ARM, qb)
    sol = PathSolution(
        method="redundancy",
        path=line_path(pa, pb, 2),
        q=np.array([qa, qb]),
        q_home=None,
        solver="snopt",
        formulation="constraint",
    )
    verify_path(model, sol, check=check, resolution_rad=math.radians(1))
    assert sol.clearance_m.min() > 0
    assert sol.between["min_clearance_m"] < 0
    assert sol.between["worst_clearance_segment"] == 0
    assert not sol.success
    # The tip swings on a circle about the z axis: at the middle it is r (1 - cos 60 deg) off the chord.
    r = np.linalg.norm(pa[:2])
    assert sol.between["max_deviation_m"] == pytest.approx(r * (1 - math.cos(math.radians(60))), rel=1e-9)
