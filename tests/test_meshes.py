"""Mesh conversion for a user's model: STL and DAE to cached OBJ, and why a mesh cannot be converted."""

import xml.etree.ElementTree as ET

import pytest
import trimesh

from drake_hyperik.arm._meshes import MeshConversionError, convert_mesh, rewrite_model


def _box(**kwargs):
    return trimesh.creation.box(extents=(0.02, 0.04, 0.06), **kwargs)


def _obj_counts(path):
    lines = path.read_text().splitlines()
    return sum(line.startswith("v ") for line in lines), sum(line.startswith("f ") for line in lines)


def test_stl_converts_to_an_obj_of_the_same_triangles(tmp_path):
    """An STL box becomes an OBJ with its 8 vertices and 12 triangles, and nothing else."""
    _box().export(str(tmp_path / "box.stl"))
    out = convert_mesh(tmp_path / "box.stl", tmp_path / "cache")
    assert out.parent == tmp_path / "cache" and out.name.startswith("box-")
    assert _obj_counts(out) == (8, 12)
    assert "vn " not in out.read_text() and "mtllib" not in out.read_text()


def test_dae_converts_with_the_regular_dependencies(tmp_path):
    """A COLLADA file of two boxes (read through pycollada) becomes one OBJ of 24 triangles."""
    import collada  # noqa: F401 - a regular dependency: missing, this test fails, never skips

    meshes = [_box(), _box().apply_translation((0.1, 0, 0))]
    (tmp_path / "two.dae").write_bytes(trimesh.exchange.dae.export_collada(meshes))
    out = convert_mesh(tmp_path / "two.dae", tmp_path / "cache")
    mesh = trimesh.load(str(out), force="mesh")
    assert len(mesh.faces) == 24
    assert mesh.bounds[1][0] == pytest.approx(0.11)


def test_converted_mesh_is_reused_from_the_cache(tmp_path):
    """Converting the same file twice returns the cached OBJ without writing it again."""
    _box().export(str(tmp_path / "box.stl"))
    first = convert_mesh(tmp_path / "box.stl", tmp_path / "cache")
    first.write_text(first.read_text() + "# marker\n")
    assert convert_mesh(tmp_path / "box.stl", tmp_path / "cache") == first
    assert first.read_text().endswith("# marker\n")


@pytest.mark.parametrize(
    "data, reason",
    [
        (b"this is not an STL file", "finds no triangles"),
        (b"<COLLADA><broken", "cannot read it"),
    ],
    ids=["garbage stl", "broken dae"],
)
def test_unconvertible_mesh_says_why(tmp_path, data, reason):
    """A mesh trimesh cannot use raises MeshConversionError with a one-line reason."""
    name = "m.stl" if b"STL" in data else "m.dae"
    (tmp_path / name).write_bytes(data)
    with pytest.raises(MeshConversionError) as info:
        convert_mesh(tmp_path / name, tmp_path / "cache")
    assert reason in str(info.value) and "\n" not in str(info.value)
    assert not list(tmp_path.glob("cache/*"))


def test_rewrite_model_keeps_the_reason_of_a_dropped_collision(tmp_path):
    """rewrite_model drops an unconvertible collision mesh and keeps, per link, the URI and why."""
    (tmp_path / "bad.stl").write_text("nope")
    _box().export(str(tmp_path / "good.stl"))
    root = ET.fromstring(
        '<robot name="a"><link name="l1"><collision><geometry><mesh filename="bad.stl"/>'
        '</geometry></collision></link><link name="l2"><collision><geometry>'
        '<mesh filename="good.stl"/></geometry></collision></link></robot>'
    )
    model = rewrite_model(root, {}, path=tmp_path / "arm.urdf", package_paths={}, cache_dir=tmp_path / "cache")
    assert model.link_collision == {"l1": "dropped", "l2": "converted meshes"}
    assert list(model.dropped_collision) == ["l1"]
    assert model.dropped_collision["l1"].startswith("bad.stl: trimesh ")
    assert "bad.stl" not in model.text and (tmp_path / "cache").as_uri() in model.text
