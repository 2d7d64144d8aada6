"""The hashed Table 2 count equals the all-pairs one of scene.points."""

import numpy as np
import pytest

import drake_hyperik.scene._box_count as box_count
from drake_hyperik.scene._box_count import count_points_in_boxes
from drake_hyperik.scene._points import points_in_boxes


@pytest.mark.parametrize("boxes", [1, 7, 200])
def test_count_equals_the_all_pairs_test(boxes, monkeypatch):
    """For random points (some on box faces, some NaN) and boxes of mixed sizes, the counts equal points_in_boxes'."""
    rng = np.random.default_rng(boxes)
    lo = rng.uniform(-0.05, 0.05, (boxes, 3))
    hi = lo + rng.uniform(0.001, 0.03, (boxes, 3)) * rng.choice([1, 1, 1, 5], (boxes, 1))
    pts = rng.uniform(-0.06, 0.08, (6, 300, 3))
    pts[0, :boxes] = lo[:300]  # points exactly on a corner count (bounds included)
    pts[1, :boxes] = hi[:300]
    pts[2, 5] = np.nan
    monkeypatch.setattr(box_count, "DIRECT_BOXES", 0)  # the hashed count, even for a few boxes
    want = points_in_boxes(pts, lo, hi).sum(axis=(-1, -2))
    assert np.array_equal(count_points_in_boxes(pts, lo, hi), want)
    assert np.array_equal(count_points_in_boxes(pts[3], lo, hi), want[3])


def test_no_boxes_counts_zero():
    """Without boxes every configuration counts zero."""
    assert count_points_in_boxes(np.zeros((4, 10, 3)), np.zeros((0, 3)), np.zeros((0, 3))).tolist() == [0] * 4
