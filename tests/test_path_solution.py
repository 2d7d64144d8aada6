"""Path solutions (paths.solution): joint motion in wrapped joint space, status and JSON of a partial path."""

import numpy as np
import pytest
from path_cases import LINE

from drake_hyperik.paths._solution import PathSolution, joint_motion


def test_joint_motion_counts_the_shorter_way_round():
    """A joint going from 0 to 350 deg counts as a 10 deg rotation."""
    m = joint_motion(np.radians([[350.0, 0.0]]), np.zeros(2))
    assert m["total_deg"] == pytest.approx(10.0)
    assert m["largest_step_deg"] == pytest.approx(10.0)


def _solution(q, **kw):
    return PathSolution(
        method="redundancy",
        path=LINE,
        q=np.asarray(q, dtype=float),
        q_home=None,
        solver="snopt",
        formulation="none",
        **kw,
    )


def test_an_unverified_complete_path_is_not_a_success():
    """Every waypoint solved but verify_path not run: no success, status not_verified, and the reason says so."""
    s = _solution(np.zeros((LINE.num_waypoints, 9)))
    assert s.complete and not s.success and s.status == "not_verified"
    assert s.failed_checks() == ["not verified (verify_path not run)"]


def test_each_failed_check_is_named_in_the_json():
    """An error above tolerance and a joint outside its limits each give one item of the JSON reason."""
    q = np.zeros((LINE.num_waypoints, 9))
    q[2, 0] = 2.0
    s = _solution(q, errors_m=np.full(LINE.num_waypoints, 2e-9), q_lower=np.full(9, -1.0), q_upper=np.full(9, 1.0))
    j = s.to_json()
    assert j["status"] == "not_verified" and j["joint_limits_respected"] is False
    assert "above the tolerance" in j["reason"] and "outside the joint limits" in j["reason"]
    assert j["max_error_mm"] == pytest.approx(2e-6)
