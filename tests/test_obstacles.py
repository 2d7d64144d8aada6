"""Obstacles: exact bounding boxes from boundary points, composites, validation, infeasible targets."""

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.errors import InputError
from drake_hyperik.scenario._load import load_scenario_text
from drake_hyperik.scenario._schema import ObstacleConfig
from drake_hyperik.scene._obstacles import build_obstacle, build_scene
from drake_hyperik.scene._shapes import bounding_box, cone_obj_text


def _ob(**kw) -> ObstacleConfig:
    kw.setdefault("name", "ob")
    return ObstacleConfig(**kw)


PRIMITIVES = [
    _ob(kind="sphere", position_mm=[10, -5, 30], radius_mm=6),
    _ob(kind="cylinder", position_mm=[-20, 10, 30], rpy_deg=[30, 10, -40], radius_mm=5, height_mm=20),
    _ob(kind="cone", position_mm=[0, -25, 3], rpy_deg=[0, 50, 20], radius_mm=6, height_mm=20),
    _ob(kind="box", position_mm=[30, 5, 10], rpy_deg=[10, 20, 30], size_mm=[4, 8, 12]),
]


@pytest.mark.parametrize("cfg", PRIMITIVES, ids=lambda c: c.kind)
def test_box_is_the_extremal_coordinates_and_contains_the_solid(cfg):
    """A solid's box bounds every boundary point, and each box face touches the solid's support point."""
    ob = build_obstacle(cfg, spacing_m=0.5e-3)
    (part,), (box,) = ob.parts, ob.boxes
    pts = part.boundary_points(0.5e-3)
    assert np.all(box.contains(pts))
    for axis in range(3):
        e = np.eye(3)[axis]
        assert box.upper_m[axis] == pytest.approx(part.support_point(e)[axis], abs=1e-12)
        assert box.lower_m[axis] == pytest.approx(part.support_point(-e)[axis], abs=1e-12)
    # Dense random interior points of the solid are in the box too.
    rng = np.random.default_rng(0)
    cand = rng.uniform(box.lower_m - 2e-3, box.upper_m + 2e-3, size=(4000, 3))
    inside = cand[part.contains(cand)]
    assert len(inside) > 50 and np.all(box.contains(inside))


def test_rotated_cylinder_box_matches_the_analytic_bounds():
    """A tilted cylinder's box is centre +- (h/2 |a_i| + r sqrt(1 - a_i^2)) along each axis."""
    ob = build_obstacle(PRIMITIVES[1])
    part, box = ob.parts[0], ob.boxes[0]
    a = part.R_WG[:, 2]
    half = part.height_m / 2 * np.abs(a) + part.radius_m * np.sqrt(1 - a**2)
    np.testing.assert_allclose(box.lower_m, part.centre_m - half, atol=1e-12)
    np.testing.assert_allclose(box.upper_m, part.centre_m + half, atol=1e-12)


def test_box_vertices_and_facets_describe_the_box():
    """Eight vertices at the bounds and six facets, each one face of constant coordinate."""
    box = bounding_box("b", np.array([[0, 0, 0], [1e-3, 2e-3, 3e-3], [0.5e-3, 0, 1e-3]]))
    v = box.vertices_m
    assert v.shape == (8, 3) and len({tuple(x) for x in v}) == 8
    for facet in box.facets:
        fv = v[facet]
        const = [ax for ax in range(3) if np.ptp(fv[:, ax]) == 0]
        assert len(const) == 1
    counts = np.bincount(box.facets.ravel(), minlength=8)
    assert np.all(counts == 3)


def test_duct_gets_one_box_per_wall_and_its_passage_stays_open():
    """A duct is four walls with four boxes, and no box covers its centre line."""
    ob = build_obstacle(_ob(kind="duct", position_mm=[45, 0, 30], size_mm=[30, 16, 16], wall_mm=2))
    assert len(ob.parts) == len(ob.boxes) == 4
    line = np.array([[x, 0.0, 0.030] for x in np.linspace(0.025, 0.065, 41)])
    assert not any(np.any(b.contains(line)) for b in ob.boxes)
    # The walls close the tube: points just inside the outer surface, mid-length, are in some wall.
    for p in ([0.045, 0.0, 0.0375], [0.045, 0.0, 0.0225], [0.045, 0.0075, 0.030], [0.045, -0.0075, 0.030]):
        assert any(b.contains(np.array(p)) for b in ob.boxes)


def test_frame_window_and_chamber_parts():
    """A frame's window is free of boxes; a chamber has walls, a roof, a sphere and its column."""
    frame = build_obstacle(_ob(kind="frame", position_mm=[10, 15, 13], size_mm=[2, 60, 60], opening_mm=[12, 12]))
    assert len(frame.boxes) == 4
    window = np.array([[0.010, 0.015 + dy, 0.013 + dz] for dy in (-5.9e-3, 0, 5.9e-3) for dz in (-5.9e-3, 0, 5.9e-3)])
    assert not any(np.any(b.contains(window)) for b in frame.boxes)
    assert any(b.contains(np.array([0.010, 0.015, 0.013 + 7e-3])) for b in frame.boxes)
    chamber = build_obstacle(
        _ob(
            kind="chamber",
            size_mm=[100, 100, 80],
            wall_mm=3,
            radius_mm=8,
            sphere_offset_mm=[30, 20, 40],
            column_radius_mm=2,
        )
    )
    kinds = sorted(p.kind for p in chamber.parts)
    assert kinds == ["box"] * 5 + ["cylinder", "sphere"]
    column = next(p for p in chamber.parts if p.kind == "cylinder")
    assert column.height_m == pytest.approx(0.040)


def test_cone_mesh_circumscribes_the_cone():
    """Every boundary point of the cone is inside (or on) the convex mesh that stands in for it."""
    r, h = 6e-3, 20e-3
    lines = cone_obj_text(r, h).splitlines()
    verts = np.array([[float(t) for t in ln.split()[1:]] for ln in lines if ln.startswith("v ")])
    faces = [[int(t) - 1 for t in ln.split()[1:]] for ln in lines if ln.startswith("f ")]
    ob = build_obstacle(_ob(kind="cone", radius_mm=6, height_mm=20))
    pts = ob.parts[0].boundary_points(0.5e-3)
    centroid = verts.mean(axis=0)
    for f in faces:
        a, b, c = verts[f]
        n = np.cross(b - a, c - a)
        n = n if n @ (centroid - a) < 0 else -n  # outward
        n /= np.linalg.norm(n)
        assert np.all((pts - a) @ n <= 1e-12)


@pytest.mark.parametrize(
    "kw,field,problem",
    [
        (dict(kind="pyramid"), "obstacles[0].kind", "is not one of"),
        (dict(kind="sphere", radius_mm=0), "obstacles[0].radius_mm", "must be > 0"),
        (dict(kind="cylinder", radius_mm=3, height_mm=-1), "obstacles[0].height_mm", "must be > 0"),
        (dict(kind="box", size_mm=[1, 0, 2]), "obstacles[0].size_mm[1]", "must be > 0"),
        (dict(kind="box", size_mm=[1, 2]), "obstacles[0].size_mm", "needs 3 values"),
        (dict(kind="sphere", radius_mm=3, position_mm=[1, 2]), "obstacles[0].position_mm", "degenerate pose"),
        (dict(kind="sphere", radius_mm=3, rpy_deg=[0, 0]), "obstacles[0].rpy_deg", "degenerate pose"),
        (dict(kind="sphere", radius_mm=3, height_mm=4), "obstacles[0].height_mm", "is not used by a sphere"),
        (dict(kind="duct", size_mm=[30, 8, 16], wall_mm=4), "obstacles[0].wall_mm", "leaves no opening"),
        (dict(kind="frame", size_mm=[2, 20, 20], opening_mm=[20, 5]), "obstacles[0].opening_mm[0]", "must be below"),
        (
            dict(
                kind="chamber",
                size_mm=[50, 50, 50],
                wall_mm=2,
                radius_mm=5,
                sphere_offset_mm=[0, 0, 3],
                column_radius_mm=1,
            ),
            "obstacles[0].sphere_offset_mm",
            "through its floor",
        ),
    ],
)
def test_bad_obstacles_name_the_obstacle_and_field(kw, field, problem):
    """A bad obstacle raises InputError naming obstacles[i].field and the problem."""
    with pytest.raises(InputError) as e:
        build_scene([_ob(**kw)])
    assert e.value.field == field
    assert problem in str(e.value)


def test_scenario_file_errors_name_file_obstacle_and_field():
    """A scenario with a bad second obstacle fails with the file and obstacles[1].radius_mm in the message."""
    text = """
obstacles:
  - {name: a, kind: sphere, position_mm: [20, 0, 20], radius_mm: 3}
  - {name: b, kind: sphere, position_mm: [0, 20, 20], radius_mm: -2}
"""
    with pytest.raises(InputError) as e:
        load_scenario_text(text, file="scenarios/bad.yaml")
    msg = str(e.value)
    assert "scenarios/bad.yaml" in msg and "obstacles[1].radius_mm" in msg and "-2" in msg
    with pytest.raises(InputError, match=r"obstacles\[1\].name"):
        build_scene([_ob(name="a", kind="sphere", radius_mm=1), _ob(name="a", kind="sphere", radius_mm=1)])
    with pytest.raises(InputError, match="collision.link_model"):
        load_scenario_text("collision: {link_model: spheres}")


def test_infeasibility_reports_targets_and_bases_inside_obstacles():
    """A target inside a solid, or a base link through one, is named; a free target gives no reason."""
    scene = build_scene([_ob(name="ball", kind="sphere", position_mm=[30, 0, 30], radius_mm=5)])
    assert "inside obstacle ball" in scene.infeasibility(PAPER_ARM, np.array([0.031, 0, 0.030]))
    assert scene.infeasibility(PAPER_ARM, np.array([0.040, 0, 0.030])) == ""
    assert "ball" in scene.infeasibility(PAPER_ARM, np.array([0.0355, 0, 0.030]), clearance_m=1e-3)
    base = build_scene([_ob(name="post", kind="cylinder", position_mm=[0, 1, 10], radius_mm=2, height_mm=5)])
    assert "base link" in base.infeasibility(PAPER_ARM, np.array([0.040, 0, 0.030]))
