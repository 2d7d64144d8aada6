"""The paper's collision count m (Table 2, Eq. 6) in time that grows with the near pairs, not with the boxes.

``scene.points.points_in_boxes`` tests every point against every box; with many
small obstacles almost every pair is far apart.  ``count_points_in_boxes`` gives
the same count (bounds included, a NaN point in no box) by spatial hashing: space
is cut into cubic cells as large as the largest box edge, so each box overlaps at
most 2 x 2 x 2 cells; the points are sorted once by cell, each box takes the
points of its cells (``searchsorted``), and only those (point, box) pairs are
tested coordinate by coordinate.  Up to ``DIRECT_BOXES`` boxes (the paper's
scenes) the direct test is used: it is cheaper there.
"""

from __future__ import annotations

import numpy as np

from drake_hyperik.scene._points import points_in_boxes

# Up to this many boxes every (point, box) pair is tested directly (scene.points).
DIRECT_BOXES = 16


class BoxIndex:
    """The hashed boxes of one scene, built once: ``count(points)`` is ``count_points_in_boxes``.

    Cells are cubes as large as the largest box edge, anchored at the boxes' lower
    corner; each box lists the (at most 2 x 2 x 2) cells it overlaps.  A point outside
    the boxes' common bounding box is in no box and is dropped first.
    """

    def __init__(self, lower_m: np.ndarray, upper_m: np.ndarray):
        self.lower = np.asarray(lower_m, dtype=float).reshape(-1, 3)
        self.upper = np.asarray(upper_m, dtype=float).reshape(-1, 3)
        self.direct = len(self.lower) <= DIRECT_BOXES
        if self.direct:
            return
        self.cell = max(float(np.max(self.upper - self.lower)), 1e-9)
        self.origin = self.lower.min(axis=0)
        self.top = self.upper.max(axis=0)
        self.span = np.floor((self.top - self.origin) / self.cell).astype(np.int64) + 2
        lo_c = np.floor((self.lower - self.origin) / self.cell).astype(np.int64)
        hi_c = np.floor((self.upper - self.origin) / self.cell).astype(np.int64)
        box_ids, box_keys = [], []
        for dx in (0, 1):
            for dy in (0, 1):
                for dz in (0, 1):
                    c = lo_c + (dx, dy, dz)
                    use = np.all(c <= hi_c, axis=1)
                    box_ids.append(np.flatnonzero(use))
                    box_keys.append(self._key(c[use]))
        self.box = np.concatenate(box_ids)
        self.box_keys = np.concatenate(box_keys)

    def _key(self, ijk: np.ndarray) -> np.ndarray:
        return (ijk[:, 0] * self.span[1] + ijk[:, 1]) * self.span[2] + ijk[:, 2]

    def count(self, points: np.ndarray) -> np.ndarray:
        """(point, box) pairs with the point inside the box, per configuration (shape ``points.shape[:-2]``)."""
        pts = np.asarray(points, dtype=float)
        lead, P = pts.shape[:-2], pts.shape[-2]
        if len(self.lower) == 0 or pts.size == 0:
            return np.zeros(lead, dtype=int)
        if self.direct:  # a few (often large) boxes: the direct test is cheaper
            return points_in_boxes(pts, self.lower, self.upper).sum(axis=(-1, -2))
        flat = pts.reshape(-1, 3)
        idx = np.flatnonzero(np.all((flat >= self.origin) & (flat <= self.top), axis=1))  # NaN: dropped
        if len(idx) == 0:
            return np.zeros(lead, dtype=int)
        keys = self._key(np.floor((flat[idx] - self.origin) / self.cell).astype(np.int64))
        order = np.argsort(keys, kind="stable")
        sorted_keys = keys[order]
        start = np.searchsorted(sorted_keys, self.box_keys, side="left")
        n = np.searchsorted(sorted_keys, self.box_keys, side="right") - start
        total = int(n.sum())
        if total == 0:
            return np.zeros(lead, dtype=int)
        pair_box = np.repeat(self.box, n)
        cand = idx[order[np.arange(total) - np.repeat(np.cumsum(n) - n, n) + np.repeat(start, n)]]
        c = flat[cand]
        inside = np.all((c >= self.lower[pair_box]) & (c <= self.upper[pair_box]), axis=1)
        return np.bincount(cand[inside] // P, minlength=flat.shape[0] // P).reshape(lead)


def count_points_in_boxes(points: np.ndarray, lower_m: np.ndarray, upper_m: np.ndarray) -> np.ndarray:
    """(point, box) pairs with the point inside the box, per configuration.

    Args:
        points: Shape ``(..., P, 3)``.
        lower_m: Box lower corners, shape ``(B, 3)``.
        upper_m: Box upper corners, shape ``(B, 3)``.

    Returns:
        Integer counts of shape ``points.shape[:-2]``, equal to
        ``points_in_boxes(points, lower_m, upper_m).sum(axis=(-1, -2))``.
        (Build a ``BoxIndex`` once to count against the same boxes many times.)
    """
    return BoxIndex(lower_m, upper_m).count(points)
