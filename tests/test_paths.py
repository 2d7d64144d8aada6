"""Task-space paths: waypoints on the curve, spacing, and scenario-file validation."""

import math

import numpy as np
import pytest

from drake_hyperik.errors import InputError
from drake_hyperik.paths._tasks import (
    circle_path,
    line_path,
    path_from_config,
    polyline_path,
    semicircle_path,
)
from drake_hyperik.scenario._load import load_scenario_text
from drake_hyperik.scenario._schema import PathConfig

MM = 1e-3


def test_line_waypoints_are_evenly_spaced_with_both_ends():
    """A line's N waypoints run from start to end in N - 1 equal steps."""
    a, b = np.array([40, -20, 30]) * MM, np.array([40, 20, 50]) * MM
    path = line_path(a, b, 11)
    assert path.num_waypoints == 11
    np.testing.assert_allclose(path.waypoints_m[0], a, atol=1e-15)
    np.testing.assert_allclose(path.waypoints_m[-1], b, atol=1e-15)
    steps = np.linalg.norm(np.diff(path.waypoints_m, axis=0), axis=1)
    np.testing.assert_allclose(steps, np.linalg.norm(b - a) / 10, rtol=1e-12)
    assert path.length_m == pytest.approx(np.linalg.norm(b - a))


def test_circle_waypoints_lie_on_the_circle_counter_clockwise_and_close():
    """Circle waypoints are at the radius in the plane, turn counter-clockwise about the normal, and the last is the first."""
    c, r, nrm = np.array([40, 0, 40]) * MM, 15 * MM, np.array([1.0, 0, 0])
    path = circle_path(c, r, 13, normal=nrm, start_direction=(0, 0, 1))
    rel = path.waypoints_m - c
    np.testing.assert_allclose(np.linalg.norm(rel, axis=1), r, rtol=1e-12)
    np.testing.assert_allclose(rel @ nrm, 0.0, atol=1e-15)
    np.testing.assert_allclose(path.waypoints_m[0], c + r * np.array([0, 0, 1]), atol=1e-15)
    np.testing.assert_allclose(path.waypoints_m[-1], path.waypoints_m[0], atol=1e-15)
    turn = np.cross(rel[:-1], rel[1:]) @ nrm
    assert np.all(turn > 0)
    assert path.length_m == pytest.approx(2 * math.pi * r)


def test_semicircle_spans_half_a_turn():
    """A semicircle starts at centre + r * start direction and ends diametrically opposite."""
    c, r = np.array([45, 0, 30]) * MM, 12 * MM
    path = semicircle_path(c, r, 9, normal=(1, 0, 0), start_direction=(0, 1, 0))
    np.testing.assert_allclose(path.waypoints_m[0], c + [0, r, 0], atol=1e-15)
    np.testing.assert_allclose(path.waypoints_m[-1], c - [0, r, 0], atol=1e-15)
    np.testing.assert_allclose(path.waypoints_m[4], c + [0, 0, r], atol=1e-15)  # over the top


def test_start_direction_is_projected_into_the_plane():
    """A start direction off the plane gives the same circle as its projection into the plane."""
    c, r = np.zeros(3), 0.01
    a = circle_path(c, r, 7, normal=(0, 0, 1), start_direction=(1, 0, 5))
    b = circle_path(c, r, 7, normal=(0, 0, 1), start_direction=(1, 0, 0))
    np.testing.assert_allclose(a.waypoints_m, b.waypoints_m, atol=1e-15)


def test_polyline_keeps_every_vertex_and_shares_points_by_length():
    """Every polyline vertex is a waypoint; the longer segment gets proportionally more waypoints, evenly spaced."""
    verts = np.array([[30, 0, 40], [30, 10, 40], [30, 10, 60]]) * MM  # 10 mm then 20 mm
    path = polyline_path(verts, 12)
    for v in verts:
        assert np.min(np.linalg.norm(path.waypoints_m - v, axis=1)) < 1e-15
    on_first = np.sum(np.abs(path.waypoints_m[:, 2] - 40 * MM) < 1e-12)  # incl. both its vertices
    assert on_first == 5  # 9 interior points shared 3 : 6, plus two vertices
    steps = np.linalg.norm(np.diff(path.waypoints_m, axis=0), axis=1)
    np.testing.assert_allclose(steps[:4], 2.5 * MM, rtol=1e-12)
    np.testing.assert_allclose(steps[4:], 20 * MM / 7, rtol=1e-12)


def test_piece_distance_measures_offsets_from_the_piece_between_waypoints():
    """Points on a piece are at distance 0; a point offset 1 mm off a line is at 1 mm; a far waypoint's piece does not count."""
    path = line_path(np.zeros(3), np.array([0.04, 0, 0]), 5)  # pieces of 10 mm
    on = np.array([[0.005, 0, 0], [0.01, 0, 0]])
    np.testing.assert_allclose(path.piece_distance_m(0, on), 0.0, atol=1e-15)
    assert path.piece_distance_m(0, np.array([[0.005, 0.001, 0]]))[0] == pytest.approx(1e-3)
    # 5 mm beyond piece 0's end, although on the path's line.
    assert path.piece_distance_m(0, np.array([[0.015, 0, 0]]))[0] == pytest.approx(5e-3)


def test_piece_distance_on_an_arc_is_the_radial_offset():
    """A point 1 mm outside a circle's arc, within the piece, is 1 mm from it (chord error < 1e-6 mm)."""
    path = circle_path(np.zeros(3), 0.015, 9)
    phi = 0.5 * (2 * math.pi / 8)  # middle of piece 0
    p = 0.016 * np.array([[math.cos(phi), math.sin(phi), 0]])
    assert path.piece_distance_m(0, p)[0] == pytest.approx(1e-3, abs=1e-9)


def test_path_from_config_converts_millimetres():
    """A scenario's circle in mm becomes the same circle in metres."""
    cfg = PathConfig(
        name="c",
        kind="circle",
        centre_mm=[40, 0, 40],
        radius_mm=15,
        waypoints=5,
        normal=[1, 0, 0],
        start_direction=[0, 1, 0],
    )
    path = path_from_config(cfg)
    np.testing.assert_allclose(path.waypoints_m[0], [0.04, 0.015, 0.04], atol=1e-15)
    assert path.name == "c" and path.kind == "circle"


@pytest.mark.parametrize(
    "path_yaml, field",
    [
        ("{kind: circle, centre_mm: [1, 2, 3], radius_mm: -1}", "paths[0].radius_mm"),
        ("{kind: spiral}", "paths[0].kind"),
        ("{kind: line, points_mm: [[1, 2, 3]]}", "paths[0].points_mm"),
        ("{kind: line, points_mm: [[1, 2, 3], [1, 2]]}", "paths[0].points_mm[1]"),
        ("{kind: circle, centre_mm: [0, 0, 40], radius_mm: 5, normal: [0, 0, 0]}", "paths[0].normal"),
        ("{kind: circle, centre_mm: [0, 0, 40], radius_mm: 5, start_direction: [0, 0, 2]}", "paths[0].start_direction"),
        ("{kind: polyline, points_mm: [[1, 2, 3], [1, 2, 3]], waypoints: 5}", "paths[0].points_mm[1]"),
        ("{kind: polyline, points_mm: [[1, 2, 3], [4, 5, 6], [7, 8, 9]], waypoints: 2}", "paths[0].waypoints"),
        ("{kind: line, points_mm: [[1, 2, 3], [4, 5, 6]], home_deg: [1, 2]}", "paths[0].home_deg"),
        ("{kind: line, points_mm: [[1, 2, 3], [4, 5, 6]], solver: nelder-mead}", "paths[0].solver"),
        ("{kind: line, points_mm: [[1, 2, 3], [4, 5, 6]], sample_resolution_deg: 0}", "paths[0].sample_resolution_deg"),
    ],
)
def test_bad_path_configs_name_file_field_and_value(path_yaml, field):
    """A bad path in a scenario file raises InputError naming the file and the path's field."""
    with pytest.raises(InputError) as info:
        load_scenario_text(f"paths:\n  - {path_yaml}\n", file="bad.yaml")
    assert info.value.field == field
    assert info.value.file == "bad.yaml"
    assert str(info.value).startswith(f"bad.yaml: field '{field}'")
