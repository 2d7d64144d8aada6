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

from drake_hyperik.scene.points import points_in_boxes

__all__ = ["DIRECT_BOXES", "count_points_in_boxes"]

# Up to this many boxes every (point, box) pair is tested directly (scene.points).
DIRECT_BOXES = 16


def count_points_in_boxes(points: np.ndarray, lower_m: np.ndarray, upper_m: np.ndarray) -> np.ndarray:
    """(point, box) pairs with the point inside the box, per configuration.

    Args:
        points: Shape ``(..., P, 3)``.
        lower_m: Box lower corners, shape ``(B, 3)``.
        upper_m: Box upper corners, shape ``(B, 3)``.

    Returns:
        Integer counts of shape ``points.shape[:-2]``, equal to
        ``points_in_boxes(points, lower_m, upper_m).sum(axis=(-1, -2))``.
    """
    pts = np.asarray(points, dtype=float)
    lead, P = pts.shape[:-2], pts.shape[-2]
    lower_m, upper_m = np.asarray(lower_m, dtype=float), np.asarray(upper_m, dtype=float)
    flat = pts.reshape(-1, 3)
    if len(lower_m) == 0 or flat.shape[0] == 0:
        return np.zeros(lead, dtype=int)
    if len(lower_m) <= DIRECT_BOXES:  # a few (often large) boxes: the direct test is cheaper
        return points_in_boxes(pts, lower_m, upper_m).sum(axis=(-1, -2))
    groups = flat.shape[0] // P
    ok = np.all(np.isfinite(flat), axis=1)  # a NaN point is in no box
    idx = np.flatnonzero(ok)
    cell = max(float(np.max(upper_m - lower_m)), 1e-9)
    origin = np.minimum(flat[idx].min(axis=0), lower_m.min(axis=0))
    span = np.floor((np.maximum(flat[idx].max(axis=0), upper_m.max(axis=0)) - origin) / cell).astype(np.int64) + 2
    ijk = np.floor((flat[idx] - origin) / cell).astype(np.int64)
    keys = (ijk[:, 0] * span[1] + ijk[:, 1]) * span[2] + ijk[:, 2]
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    # The (at most 8) cells each box overlaps: its lower corner's cell and the next one per axis.
    lo_c = np.floor((lower_m - origin) / cell).astype(np.int64)
    hi_c = np.floor((upper_m - origin) / cell).astype(np.int64)
    box_ids, box_keys = [], []
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                c = lo_c + (dx, dy, dz)
                use = np.all(c <= hi_c, axis=1)
                box_ids.append(np.flatnonzero(use))
                box_keys.append(((c[use, 0] * span[1] + c[use, 1]) * span[2] + c[use, 2]))
    box = np.concatenate(box_ids)
    bkeys = np.concatenate(box_keys)
    start = np.searchsorted(sorted_keys, bkeys, side="left")
    n = np.searchsorted(sorted_keys, bkeys, side="right") - start
    total = int(n.sum())
    if total == 0:
        return np.zeros(lead, dtype=int)
    pair_box = np.repeat(box, n)
    cand = idx[order[np.arange(total) - np.repeat(np.cumsum(n) - n, n) + np.repeat(start, n)]]
    c = flat[cand]
    inside = np.all((c >= lower_m[pair_box]) & (c <= upper_m[pair_box]), axis=1)
    return np.bincount(cand[inside] // P, minlength=groups).reshape(lead)
