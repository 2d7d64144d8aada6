"""Starts threaded through the free space: the chain's skeleton laid from the target back to the shoulder.

A target deep in a duct or behind a window is reached by few random starts:
LM pulls the tool onto the target through the walls.  Here the free space
decides a start's shape instead, for any scene and any arm:

1. Once per scene (``scene._free_grid.FreeGrid``, built with the problem): a
   voxel grid of the cube of the arm's reach around its shoulder
   (``GRID_CELLS`` per side), a cell blocked when its centre lies in a bounding
   box grown by the link radius plus the clearance (the screen's grown boxes),
   at ``EROSIONS`` levels (cells near the boxes blocked too), each with the
   breadth-first steps from the shoulder's cell through its free cells.
2. Per target (``lay``): the skeleton points from the tip back, the tip at the
   target, each earlier point at its link's length from the next such that the
   segment between them crosses free cells only, the links left can still join
   the shoulder, and, among those, with the fewest steps to the shoulder; the
   link next to the shoulder from the circle of points one link from it.  A
   target within the margin of a box first tries the way out of that box for
   the tool link (its end clear of the box).  The most eroded level that lays
   every point decides, else the one that laid most.  Nothing is laid when the
   target is in free sight of the shoulder: random starts do as well there.
3. Per threaded start (``fit_points``): a damped least-squares fit of the
   skeleton to the laid points from one of the solve's seeded random starts
   (the limits kept by clamping).

The fitted configurations are LM starts (``ik._clutter_lm``), which takes the
tool onto the target exactly; nothing here decides success, every answer is
verified exactly.  Deterministic: the grid and the laid points depend on the
scene and the target only, the fit on the seeded start.

One source, two backends, as ``ik._chain_kernel``.
"""

from __future__ import annotations

import math
import os

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
import drake_hyperik.scene._free_grid as free_grid
from drake_hyperik.ik._skeleton_fit import FIT_ITERATIONS, FIT_RAISES, FIT_TOLERANCE_M, bend_limits, fit_points
from drake_hyperik.scene._free_grid import FreeGrid

# Cells per side of the grid (the cube of the arm's reach around the shoulder).
GRID_CELLS = 80
# Directions tried for each laid link (a shuffled Fibonacci sphere).
DIRECTIONS = 256
# Points tried on the circle of the link next to the shoulder.
CIRCLE_POINTS = 48
# Grids, the boxes grown by this many more cells at each: the first that reaches the target gives its corridor.
EROSIONS = (2, 1, 0)

_free_segment = free_grid.free_segment
_cell = free_grid.cell


def _bend(points, lengths, s, yx, yy, yz):
    """Cosine of the bend at skeleton point ``s`` with point s - 1 at y (1 at the tip: no bend there)."""
    S = lengths.shape[0] - 1
    if s == S:
        return 1.0
    d, e = lengths[s], lengths[s + 1]
    ax, ay, az = (points[s, 0] - yx) / d, (points[s, 1] - yy) / d, (points[s, 2] - yz) / d
    bx, by, bz = (
        (points[s + 1, 0] - points[s, 0]) / e,
        (points[s + 1, 1] - points[s, 1]) / e,
        (points[s + 1, 2] - points[s, 2]) / e,
    )
    return ax * bx + ay * by + az * bz


def lay(cells, n, origin, h, target, shoulder, lengths, s0, dirs, skip, normal, cells0, cosmin, base, points):
    """Skeleton points laid back from the tip at ``target`` through the free cells; the lowest index laid.

    ``lengths[s]`` is the distance between skeleton points s - 1 and s.  Point S is
    the target; each earlier point s - 1 is a point at ``lengths[s]`` from point s
    in a reached cell, the segment to it in free cells (from the target, the part
    within ``skip`` of it not tested), with the least distance to the shoulder's
    cell, such that the links left can still join the shoulder (point ``s0``):
    along one of ``dirs`` while two or more links are left, on the circle of points
    one link from the shoulder (its segment to the shoulder free too) for the last.
    A non-zero ``normal`` (a target near a box: the way out of it) is the tool
    link's direction when that point qualifies, its segment tested in ``cells0`` (the
    grid without erosion: the target sits in the eroded cells), and the next link's segment from it is tested beyond ``skip`` too.
    Each laid point keeps the bends the joints allow: the cosine of the angle
    between consecutive links at point s at least ``cosmin[s]`` (and at the
    shoulder, between the fixed ``base`` direction, when non-zero, and the first
    moving link).
    """
    S = lengths.shape[0] - 1
    points[S, 0], points[S, 1], points[S, 2] = target[0], target[1], target[2]
    low = S
    along = False  # the tool link laid along ``normal``
    for s in range(S, s0 + 1, -1):
        xx, xy, xz = points[s, 0], points[s, 1], points[s, 2]
        sk = skip if s == S or (s == S - 1 and along) else 0.0
        d = lengths[s]
        best, bx, by, bz = 2**31, 0.0, 0.0, 0.0
        if s - 1 > s0 + 1:
            total, most = 0.0, 0.0
            for r in range(s0 + 1, s):
                total += lengths[r]
                most = max(most, lengths[r])
            l1, l2 = lengths[s0 + 1], lengths[s0 + 2]
            near2 = l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * cosmin[s0 + 1]  # the nearest two links reach, squared
            for u in range(-1, dirs.shape[0]):
                grid = cells
                if u < 0:  # the way out of a box near the target first: taken if it qualifies
                    if s != S or normal[0] == 0.0 and normal[1] == 0.0 and normal[2] == 0.0:
                        continue
                    yx, yy, yz = xx + d * normal[0], xy + d * normal[1], xz + d * normal[2]
                    grid = cells0
                elif best < 2**31 and s == S and (normal[0] != 0.0 or normal[1] != 0.0 or normal[2] != 0.0):
                    break
                else:
                    yx, yy, yz = xx + d * dirs[u, 0], xy + d * dirs[u, 1], xz + d * dirs[u, 2]
                # The tests on the points alone first, then the grid (its reads are the lay's cache misses).
                px, py, pz = yx - shoulder[0], yy - shoulder[1], yz - shoulder[2]
                D = math.sqrt(px * px + py * py + pz * pz)
                if D > total or D < 2.0 * most - total:
                    continue  # the links left could not join the shoulder to it
                if s - 1 == s0 + 2 and D * D < near2:
                    continue  # nor the two links left, bent no more than their joint allows
                if _bend(points, lengths, s, yx, yy, yz) < cosmin[s]:
                    continue
                c = _cell(origin, h, n, yx, yy, yz)
                if c < 0 or grid[c] < 0 or grid[c] >= best:
                    continue
                if _free_segment(grid, n, origin, h, xx, xy, xz, yx, yy, yz, sk):
                    best, bx, by, bz = grid[c], yx, yy, yz
                    along = u < 0
        else:  # the circle at d from point s and lengths[s0 + 1] from the shoulder
            l1 = lengths[s0 + 1]
            wx, wy, wz = shoulder[0] - xx, shoulder[1] - xy, shoulder[2] - xz
            D = math.sqrt(wx * wx + wy * wy + wz * wz)
            if D == 0.0 or D > d + l1 or D < abs(d - l1):
                return low
            wx, wy, wz = wx / D, wy / D, wz / D
            a = (d * d - l1 * l1 + D * D) / (2.0 * D)  # along w from point s
            rad = math.sqrt(max(d * d - a * a, 0.0))
            hx, hy, hz = (0.0, 0.0, 1.0) if abs(wz) < 0.9 else (1.0, 0.0, 0.0)
            e1x, e1y, e1z = wy * hz - wz * hy, wz * hx - wx * hz, wx * hy - wy * hx
            n1 = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
            e1x, e1y, e1z = e1x / n1, e1y / n1, e1z / n1
            e2x, e2y, e2z = wy * e1z - wz * e1y, wz * e1x - wx * e1z, wx * e1y - wy * e1x
            for u in range(CIRCLE_POINTS):
                ang = 2.0 * math.pi * u / CIRCLE_POINTS
                cs, sn = rad * math.cos(ang), rad * math.sin(ang)
                yx = xx + a * wx + cs * e1x + sn * e2x
                yy = xy + a * wy + cs * e1y + sn * e2y
                yz = xz + a * wz + cs * e1z + sn * e2z
                if _bend(points, lengths, s, yx, yy, yz) < cosmin[s]:
                    continue
                fx, fy, fz = (yx - shoulder[0]) / l1, (yy - shoulder[1]) / l1, (yz - shoulder[2]) / l1
                if fx * (xx - yx) / d + fy * (xy - yy) / d + fz * (xz - yz) / d < cosmin[s - 1]:
                    continue  # the bend at the point laid
                if (base[0] != 0.0 or base[1] != 0.0 or base[2] != 0.0) and (
                    fx * base[0] + fy * base[1] + fz * base[2] < cosmin[s0]
                ):
                    continue  # the bend at the shoulder
                c = _cell(origin, h, n, yx, yy, yz)
                if c < 0 or cells[c] < 0 or cells[c] >= best:
                    continue
                if _free_segment(cells, n, origin, h, xx, xy, xz, yx, yy, yz, sk) and _free_segment(
                    cells, n, origin, h, yx, yy, yz, shoulder[0], shoulder[1], shoulder[2], 0.0
                ):
                    best, bx, by, bz = cells[c], yx, yy, yz
        if best == 2**31:
            return low
        points[s - 1, 0], points[s - 1, 1], points[s - 1, 2] = bx, by, bz
        low = s - 1
    return low


def thread_rows(
    cells,
    n,
    origin,
    h,
    skips,
    target,
    normal,
    shoulder,
    lengths,
    s0,
    dirs,
    cosmin,
    base,
    scratch,
    points,
    geom,
    skel,
    limits,
    Q,
    first,
    last,
    C,
    aw,
    ow,
    J,
    A,
    y,
    iterations,
    raises,
    tol2,
):
    """Lay the skeleton to ``target`` and fit rows ``first`` ... ``last - 1`` of ``Q`` to it; the lowest point laid.

    ``cells`` holds one grid per erosion level (``FreeGrid.cells``), most eroded first: the
    first level that lays every point (down to ``s0 + 1``) decides, else the one
    that laid most.  Nothing is laid or fitted (S returned) when the target is in
    free sight of the shoulder in the last grid (random starts do as well there).
    """
    S = lengths.shape[0] - 1
    L = cells.shape[0]
    if _free_segment(
        cells[L - 1], n, origin, h, target[0], target[1], target[2], shoulder[0], shoulder[1], shoulder[2], skips[L - 1]
    ):
        return S
    best = S
    span = 0.0  # the moving links' length
    for r in range(s0 + 1, S + 1):
        span += lengths[r]
    ti = int(math.floor((target[0] - origin[0]) / h))
    tj = int(math.floor((target[1] - origin[1]) / h))
    tk = int(math.floor((target[2] - origin[2]) / h))
    for v in range(L):
        # The fewest steps from the shoulder to a cell near the target: a level whose way there
        # is longer than the chain (face steps over-count a length by at most sqrt(3)) is skipped.
        w = int(skips[v] / h) + 1
        fewest = 2**31
        for i in range(max(ti - w, 0), min(ti + w, n - 1) + 1):
            for j in range(max(tj - w, 0), min(tj + w, n - 1) + 1):
                for k in range(max(tk - w, 0), min(tk + w, n - 1) + 1):
                    steps = cells[v, (i * n + j) * n + k]
                    if 0 <= steps < fewest:
                        fewest = steps
        if fewest == 2**31 or fewest * h > math.sqrt(3.0) * span + 2.0 * w * h:
            continue
        low = lay(
            cells[v],
            n,
            origin,
            h,
            target,
            shoulder,
            lengths,
            s0,
            dirs,
            skips[v],
            normal,
            cells[L - 1],
            cosmin,
            base,
            scratch,
        )
        if low < best:
            best = low
            for s in range(S + 1):
                for d in range(3):
                    points[s, d] = scratch[s, d]
        if low == s0 + 1:
            break
    if best < S:
        for r in range(first, last):
            fit_points(geom, skel, limits, Q[r], C, aw, ow, points, best, J, A, y, iterations, raises, tol2)
    return best


if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA") and chain_kernel.BACKEND == "numba":
    import numba

    _jit = numba.njit(cache=True, nogil=True)
    _bend = _jit(_bend)
    lay = _jit(lay)
    thread_rows = _jit(thread_rows)


class FreeSpace:
    """The free-space grid of one scene and arm, and its threaded starts (built at the first use).

    Args:
        counter: The screen's ``PointCounter`` (the chain's skeleton; its ``C``, ``aw``, ``ow`` scratch).
        limits: The chain's limits (2, n), as the LM kernel has them.
        shoulder_m: The shoulder (the last static skeleton point).
        s0: The shoulder's skeleton index.
        reach_m: The arm's reach from the shoulder.
        lower_m, upper_m: The grown boxes (B, 3).
        margin_m: Their growth (the link radius plus the clearance).
    """

    def __init__(self, counter, limits, n: int, shoulder_m, s0: int, reach_m: float, lower_m, upper_m, margin_m: float):
        self.counter = counter
        self.boxes = (np.asarray(counter.lower, float), np.asarray(counter.upper, float))  # the true bounding boxes
        self.margin_m = float(margin_m)
        self.limits = np.ascontiguousarray(limits, dtype=float)
        self.shoulder = np.asarray(shoulder_m, dtype=float).copy()
        self.s0 = int(s0)
        self.reach_m = float(reach_m)
        self.n = GRID_CELLS + 2  # as ``FreeGrid`` lays it out
        self.h = 2.0 * self.reach_m * (1.0 + 1e-6) / GRID_CELLS
        self.origin = self.shoulder - 0.5 * self.n * self.h
        self.lower, self.upper = np.ascontiguousarray(lower_m, float), np.ascontiguousarray(upper_m, float)
        arm = counter.arm
        C = arm.joint_centres(arm.q_default)  # consecutive skeleton points: fixed distances
        self.lengths = np.concatenate([[0.0], np.linalg.norm(np.diff(C, axis=0), axis=1)])
        self.cosmin, self.base = bend_limits(arm, self.s0)
        S = len(self.lengths) - 1
        self.points = np.zeros((S + 1, 3))
        self.J = np.zeros((3 * (S + 1), int(n)))
        self.A = np.zeros((3 * (S + 1), 3 * (S + 1)))
        self.y = np.zeros(3 * (S + 1))
        self._grid: FreeGrid | None = None
        # A target within the margin of a wall: the part of its first link within this of it is not tested.
        self._skips = (np.asarray(EROSIONS, dtype=float) + 1.5) * self.h
        self._scratch = np.zeros_like(self.points)
        self._dirs = sphere_directions(DIRECTIONS)

    def grids(self) -> np.ndarray:
        """The grid's cells, one row per ``EROSIONS`` level (``scene._free_grid.FreeGrid.cells``), built once."""
        if self._grid is None:
            self._grid = FreeGrid(
                self.shoulder, self.reach_m, self.lower, self.upper, cells=GRID_CELLS, erosions=EROSIONS
            )
        return self._grid.cells

    def normal(self, p: np.ndarray) -> np.ndarray:
        """The way out of the nearest true bounding box from a target within the margin of one (else zero).

        The unit vector from the box's nearest point to ``p``, or the outward normal of
        the nearest face when ``p`` is inside the box.
        """
        out = np.zeros(3)
        free_grid.box_terms(*self.boxes, np.asarray(p, dtype=float), self.margin_m, out)
        return out

    def thread(self, p: np.ndarray, Q: np.ndarray, first: int, last: int, normal: np.ndarray | None = None) -> int:
        """Fit rows ``first`` ... ``last - 1`` of chain starts ``Q`` (in place) to the skeleton laid to ``p``.

        ``normal``: :meth:`normal` of ``p`` (computed when None: ``ik._clutter_lm`` has it already).
        Returns the lowest skeleton point laid (S, the tip: nothing laid, the rows unchanged).
        """
        cells = self.grids()
        c = self.counter
        p = np.asarray(p, dtype=float)
        return int(
            thread_rows(
                cells,
                self.n,
                self.origin,
                self.h,
                self._skips,
                p,
                self.normal(p) if normal is None else normal,
                self.shoulder,
                self.lengths,
                self.s0,
                self._dirs,
                self.cosmin,
                self.base,
                self._scratch,
                self.points,
                c.geom,
                c.skel,
                self.limits,
                Q,
                first,
                last,
                c.C,
                c.aw,
                c.ow,
                self.J,
                self.A,
                self.y,
                FIT_ITERATIONS,
                FIT_RAISES,
                FIT_TOLERANCE_M**2,
            )
        )


def sphere_directions(count: int) -> np.ndarray:
    """``count`` unit vectors spread over the sphere (Fibonacci), in a fixed shuffled order (seed 0)."""
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    r = np.sqrt(1.0 - z * z)
    phi = math.pi * (3.0 - math.sqrt(5.0)) * k
    d = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
    return np.ascontiguousarray(d[np.random.default_rng(0).permutation(count)])
