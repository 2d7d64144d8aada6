"""A voxel grid of a scene's free space around an arm's shoulder, compiled: blocked cells, clearance, reach.

The cube of the arm's reach around its shoulder, ``cells`` per side (and a
blocked outer layer, so that no search tests bounds), a cell blocked when its
centre lies in one of the given boxes (``mark_blocked``: the bounding boxes
grown by the link radius plus the clearance).  From it, once per scene:

* ``clearance``: face steps from each cell to the nearest blocked one;
* per erosion level e, the cells within e steps of a blocked one blocked too
  (the middle of a passage rather than its walls), and ``bfs``: breadth-first
  steps (6 face neighbours) from the shoulder's cell through the free cells,
  -1 where unreached.

The levels are kept as one compact array (``cells``, int16: ``BLOCKED``, -1
free but unreached, else the steps), the levels of a cell side by side, so
that a lay reads one small array, not a blocked mask beside a step count, and
a lay at the next level finds the cells the last one read in the cache (the
per-target lay is bound by its cache misses).  ``free_segment`` tells whether a segment stays in
cells that are not blocked (sampled every half cell).  Used by ``ik._clutter_thread`` to lay a chain through the free
space; nothing here decides a collision.

One source, two backends, as ``scene._point_kernel``.
"""

from __future__ import annotations

import math
import os

import numpy as np

# A blocked cell in ``FreeGrid.cells`` (a free cell holds its steps from the shoulder, -1 if unreached).
BLOCKED = -2


def mark_blocked(occ, n, origin, h, lo, hi):
    """Mark (1) every cell of the n^3 grid whose centre lies in a box [lo, hi] (grown already)."""
    for b in range(lo.shape[0]):
        i0 = max(0, int(math.ceil((lo[b, 0] - origin[0]) / h - 0.5)))
        i1 = min(n - 1, int(math.floor((hi[b, 0] - origin[0]) / h - 0.5)))
        j0 = max(0, int(math.ceil((lo[b, 1] - origin[1]) / h - 0.5)))
        j1 = min(n - 1, int(math.floor((hi[b, 1] - origin[1]) / h - 0.5)))
        k0 = max(0, int(math.ceil((lo[b, 2] - origin[2]) / h - 0.5)))
        k1 = min(n - 1, int(math.floor((hi[b, 2] - origin[2]) / h - 0.5)))
        for i in range(i0, i1 + 1):
            for j in range(j0, j1 + 1):
                for k in range(k0, k1 + 1):
                    occ[(i * n + j) * n + k] = 1


def mark_border(occ, n):
    """Block the grid's outer layer of cells (so that the search needs no bounds test)."""
    for i in range(n):
        for j in range(n):
            for k in range(n):
                if i == 0 or j == 0 or k == 0 or i == n - 1 or j == n - 1 or k == n - 1:
                    occ[(i * n + j) * n + k] = 1


def clearance(occ, n, clear, queue):
    """Face steps from every cell to the nearest blocked one into ``clear`` (0 blocked, at most 255)."""
    tail = 0
    for c in range(occ.shape[0]):
        if occ[c] != 0:
            clear[c] = 0
            queue[tail] = c
            tail += 1
        else:
            clear[c] = 255
    head = 0
    nn = n * n
    while head < tail:
        c = queue[head]
        head += 1
        v = clear[c] + 1
        if v >= 255:
            continue
        i, j, k = c // nn, (c // n) % n, c % n
        for axis in range(6):
            if axis == 0:
                d, ok = c - nn, i > 0
            elif axis == 1:
                d, ok = c + nn, i < n - 1
            elif axis == 2:
                d, ok = c - n, j > 0
            elif axis == 3:
                d, ok = c + n, j < n - 1
            elif axis == 4:
                d, ok = c - 1, k > 0
            else:
                d, ok = c + 1, k < n - 1
            if ok and clear[d] > v:
                clear[d] = v
                queue[tail] = d
                tail += 1


def bfs(occ, n, start, dist, queue):
    """Breadth-first steps (6 face neighbours) from cell ``start`` through free cells into ``dist`` (-1: unreached).

    The outer layer must be blocked (``mark_border``).
    """
    for c in range(dist.shape[0]):
        dist[c] = -1
    if occ[start] != 0:
        return
    dist[start] = 0
    head, tail = 0, 1
    queue[0] = start
    nn = n * n
    while head < tail:
        c = queue[head]
        head += 1
        dc = dist[c] + 1
        for d in (c - nn, c + nn, c - n, c + n, c - 1, c + 1):
            if dist[d] < 0 and occ[d] == 0:
                dist[d] = dc
                queue[tail] = d
                tail += 1


def free_segment(cells, n, origin, h, ax, ay, az, bx, by, bz, skip):
    """Whether the segment a-b stays in cells of ``cells`` that are not ``BLOCKED`` (samples every h/2; those within ``skip`` of a not tested)."""
    dx, dy, dz = bx - ax, by - ay, bz - az
    length = math.sqrt(dx * dx + dy * dy + dz * dz)
    steps = int(length / (0.5 * h)) + 1
    for s in range(steps + 1):
        t = s / steps
        if t * length < skip:
            continue
        i = int(math.floor((ax + dx * t - origin[0]) / h))
        j = int(math.floor((ay + dy * t - origin[1]) / h))
        k = int(math.floor((az + dz * t - origin[2]) / h))
        if i < 0 or j < 0 or k < 0 or i >= n or j >= n or k >= n or cells[(i * n + j) * n + k] == BLOCKED:
            return False
    return True


def cell(origin, h, n, x, y, z):
    """The grid cell holding point (x, y, z), or -1 outside the grid."""
    i = int(math.floor((x - origin[0]) / h))
    j = int(math.floor((y - origin[1]) / h))
    k = int(math.floor((z - origin[2]) / h))
    if i < 0 or j < 0 or k < 0 or i >= n or j >= n or k >= n:
        return -1
    return (i * n + j) * n + k


def box_terms(lo, hi, p, margin, normal):
    """Of a target ``p`` and the bounding boxes [lo, hi]: the largest ``margin - d`` over the boxes (d: p's distance to one).

    Fills ``normal`` with the way out of the nearest box when ``p`` lies within
    ``margin`` of it (the unit vector from the box's nearest point to ``p``, or
    the outward normal of the nearest face when ``p`` is inside), else zero.
    """
    normal[0], normal[1], normal[2] = 0.0, 0.0, 0.0
    most, best, b = -math.inf, math.inf, -1
    for r in range(lo.shape[0]):
        gx = max(max(lo[r, 0] - p[0], p[0] - hi[r, 0]), 0.0)
        gy = max(max(lo[r, 1] - p[1], p[1] - hi[r, 1]), 0.0)
        gz = max(max(lo[r, 2] - p[2], p[2] - hi[r, 2]), 0.0)
        d = math.sqrt(gx * gx + gy * gy + gz * gz)
        most = max(most, margin - d)
        if d < best:
            best, b = d, r
    if b < 0 or best >= margin:
        return most
    if best > 0.0:
        for a in range(3):
            normal[a] = (p[a] - min(max(p[a], lo[b, a]), hi[b, a])) / best
        return most
    f, depth = 0, math.inf  # inside: the nearest face, the lower faces first
    for a in range(6):
        v = p[a] - lo[b, a] if a < 3 else hi[b, a - 3] - p[a - 3]
        if v < depth:
            f, depth = a, v
    normal[f % 3] = -1.0 if f < 3 else 1.0
    return most


if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA"):
    try:
        import numba
    except ImportError:  # the plain-Python fallback stays in place
        numba = None  # type: ignore[assignment]  # the optional module's absence
    if numba is not None:
        _jit = numba.njit(cache=True, nogil=True)
        mark_blocked = _jit(mark_blocked)
        mark_border = _jit(mark_border)
        clearance = _jit(clearance)
        bfs = _jit(bfs)
        free_segment = _jit(free_segment)
        cell = _jit(cell)
        box_terms = _jit(box_terms)


class FreeGrid:
    """The free-space grid of one scene around a shoulder, built once.

    Args:
        shoulder_m: The grid's centre (the arm's shoulder).
        reach_m: Half the cube's side (the arm's reach).
        lower_m, upper_m: The boxes whose cells are blocked (B, 3).
        cells: Cells per side inside the blocked outer layer.
        erosions: Extra face steps blocked around the boxes, one level each.

    Attributes:
        n, h, origin: Cells per side (with the outer layer), cell size (m), the corner of cell 0.
        occs: Blocked cells (1), one row per level (L, n^3), uint8.
        dists: Breadth-first steps from the shoulder's cell, one row per level (L, n^3), int32.
        cells: Both in one, what the lay reads (L, n^3), int16: ``BLOCKED``, else the steps (-1 unreached);
            stored cell by cell (the levels of a cell side by side: ``cells[v]`` is a strided view).
    """

    def __init__(self, shoulder_m, reach_m: float, lower_m, upper_m, *, cells: int, erosions: tuple[int, ...]):
        self.shoulder = np.asarray(shoulder_m, dtype=float).copy()
        self.n = n = int(cells) + 2
        self.h = 2.0 * float(reach_m) * (1.0 + 1e-6) / int(cells)
        self.origin = self.shoulder - 0.5 * n * self.h
        lower, upper = (
            np.ascontiguousarray(lower_m, float).reshape(-1, 3),
            np.ascontiguousarray(upper_m, float).reshape(-1, 3),
        )
        start = np.floor((self.shoulder - self.origin) / self.h).astype(np.int64)
        c = int((start[0] * n + start[1]) * n + start[2])
        queue = np.zeros(n**3, dtype=np.int32)
        occ = np.zeros(n**3, dtype=np.uint8)
        mark_blocked(occ, n, self.origin, self.h, lower, upper)
        mark_border(occ, n)
        clear = np.zeros(n**3, dtype=np.uint8)
        clearance(occ, n, clear, queue)
        self.occs = np.zeros((len(erosions), n**3), dtype=np.uint8)
        self.dists = np.zeros((len(erosions), n**3), dtype=np.int32)
        for v, steps in enumerate(erosions):
            self.occs[v] = clear <= steps
            self.occs[v, c] = 0  # the shoulder's own cell (a base within a margin of a box still starts)
            bfs(self.occs[v], n, c, self.dists[v], queue)
        if self.dists.size and int(self.dists.max()) >= np.iinfo(np.int16).max:
            raise ValueError("the grid's steps do not fit its compact cells")
        # Level-major in use, cell-major in memory: the levels of one cell share a cache line, so a
        # lay at the next level reads what the last one brought in.
        self.cells = np.ascontiguousarray(np.where(self.occs != 0, BLOCKED, self.dists).astype(np.int16).T).T
