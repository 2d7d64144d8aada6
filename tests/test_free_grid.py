"""The free-space grid (scene._free_grid): blocked cells, erosion levels, steps from the shoulder, free segments."""

import numpy as np
import pytest

from drake_hyperik.scene._free_grid import BLOCKED, FreeGrid, box_terms, free_segment

SHOULDER = np.array([0.0, 0.0, 0.0])


def _ijk(grid, c):
    n = grid.n
    return np.array([c // (n * n), (c // n) % n, c % n])


def _centre(grid, ijk):
    return grid.origin + (np.asarray(ijk) + 0.5) * grid.h


def test_empty_space_steps_are_face_steps_from_the_shoulder_and_the_border_is_blocked():
    """Without boxes every inner cell is reached in as many steps as its face-step distance to the shoulder's cell."""
    grid = FreeGrid(SHOULDER, 0.1, np.zeros((0, 3)), np.zeros((0, 3)), cells=12, erosions=(0,))
    n, dist = grid.n, grid.dists[0]
    start = _ijk(grid, int(np.flatnonzero(dist == 0)[0]))
    assert np.all(np.abs(_centre(grid, start) - SHOULDER) <= grid.h / 2 + 1e-15)
    for c in range(n**3):
        ijk = _ijk(grid, c)
        if np.any(ijk == 0) or np.any(ijk == n - 1):
            assert grid.occs[0, c] == 1 and dist[c] == -1
        else:
            assert dist[c] == np.sum(np.abs(ijk - start))


def test_a_box_blocks_its_cells_and_erosion_blocks_the_cells_next_to_them():
    """Cells whose centres lie in a box are blocked at every level; level 1 also blocks their face neighbours only."""
    lo, hi = np.array([[0.02, -0.03, -0.03]]), np.array([[0.04, 0.03, 0.03]])
    grid = FreeGrid(SHOULDER, 0.1, lo, hi, cells=20, erosions=(1, 0))
    n = grid.n
    inside = np.zeros(n**3, dtype=bool)
    for c in range(n**3):
        x = _centre(grid, _ijk(grid, c))
        inside[c] = bool(np.all((x >= lo[0]) & (x <= hi[0])))
    assert inside.any()
    assert np.all(grid.occs[1][inside] == 1) and np.all(grid.occs[0][inside] == 1)
    border = np.array([np.any(_ijk(grid, c) == 0) or np.any(_ijk(grid, c) == n - 1) for c in range(n**3)])
    eroded, plain = grid.occs  # erosions (1, 0), in that order
    assert np.array_equal(eroded == 1, border | inside | _face_neighbours(grid, inside | border))
    assert np.array_equal(plain == 1, border | inside)


def _face_neighbours(grid, mask):
    n = grid.n
    m = mask.reshape(n, n, n)
    out = np.zeros_like(m)
    for axis in range(3):
        out |= np.roll(m, 1, axis) | np.roll(m, -1, axis)
    return out.reshape(-1)


def test_a_wall_cuts_the_space_and_segments_across_it_are_not_free():
    """Behind a wall across the whole grid no cell is reached, and a segment through it is not free."""
    lo, hi = np.array([[0.03, -1.0, -1.0]]), np.array([[0.04, 1.0, 1.0]])
    grid = FreeGrid(SHOULDER, 0.1, lo, hi, cells=20, erosions=(0,))
    n, dist = grid.n, grid.dists[0]
    behind = np.array([_centre(grid, _ijk(grid, c))[0] > 0.045 for c in range(n**3)])
    assert np.all(dist[behind] == -1)
    assert np.any(dist[~behind] > 0)
    o, h = grid.origin, grid.h
    assert not free_segment(grid.cells[0], n, o, h, 0.0, 0.0, 0.0, 0.06, 0.0, 0.0, 0.0)
    assert free_segment(grid.cells[0], n, o, h, 0.0, 0.0, 0.0, 0.0, 0.05, 0.02, 0.0)
    # The part within ``skip`` of the start is not tested: a start inside the wall.
    assert free_segment(grid.cells[0], n, o, h, 0.035, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01)


def test_compact_cells_hold_blocked_or_the_steps_with_a_cells_levels_side_by_side():
    """``cells`` is BLOCKED where a level blocks a cell and its steps elsewhere, the levels of one cell adjacent in memory."""
    lo, hi = np.array([[0.02, -0.03, -0.03]]), np.array([[0.04, 0.03, 0.03]])
    grid = FreeGrid(SHOULDER, 0.1, lo, hi, cells=20, erosions=(2, 1, 0))
    assert grid.cells.shape == grid.occs.shape and grid.cells.dtype == np.int16
    expected = np.where(grid.occs != 0, BLOCKED, grid.dists)
    assert np.array_equal(grid.cells, expected)
    assert grid.cells.strides == (2, 2 * 3)  # level v of cell c at 2 (3 c + v) bytes


def test_box_terms_are_the_margin_less_the_nearest_distance_and_the_way_out():
    """box_terms gives max(margin - d) over the boxes and the unit way out of the nearest box within the margin."""
    lo, hi = np.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0]]), np.array([[0.01, 0.01, 0.01], [0.06, 0.02, 0.01]])
    margin = 0.004
    rng = np.random.default_rng(0)
    for p in np.concatenate([rng.uniform(-0.01, 0.07, (300, 3)), [[0.005, 0.005, 0.009], [0.03, 0.5, 0.0]]]):
        normal = np.zeros(3)
        most = box_terms(lo, hi, p, margin, normal)
        gap = np.maximum(np.maximum(lo - p, p - hi), 0.0)
        d = np.linalg.norm(gap, axis=1)
        assert most == pytest.approx(np.max(margin - d), abs=1e-15)
        b = int(np.argmin(d))
        if d[b] >= margin:
            assert np.all(normal == 0.0)
        elif d[b] > 0:
            assert np.allclose(normal, (p - np.clip(p, lo[b], hi[b])) / d[b], atol=1e-12)
        else:  # inside: the outward normal of the nearest face
            depth = np.concatenate([p - lo[b], hi[b] - p])
            f = int(np.argmin(depth))
            assert normal[f % 3] == (-1.0 if f < 3 else 1.0) and np.count_nonzero(normal) == 1
