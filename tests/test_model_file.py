"""Loading a user's arm from a URDF/SDF file: chain description, meshes, errors."""

from pathlib import Path

import numpy as np
import pytest
from pydrake.planning import RobotDiagramBuilder

from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec, load_model_file
from drake_hyperik.errors import InputError

URDF = Path(__file__).resolve().parent.parent / "urdf"
INERTIA = '<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>'


def _link(name, collision=""):
    return f'<link name="{name}">{INERTIA}{collision}</link>'


def _joint(name, kind, parent, child, xyz="0 0 0.1", extra='<axis xyz="0 1 0"/>'):
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/>{extra}</joint>'
    )


def _write(tmp_path, body, name="arm.urdf"):
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0"?>\n<robot name="arm">{body}</robot>\n')
    return path


def _load(path, **kwargs):
    return load_model_file(ModelFileSpec(path, **kwargs), RobotDiagramBuilder())


def _mesh_link(name, uri):
    return _link(
        name,
        f'<collision><geometry><mesh filename="{uri}"/></geometry></collision>'
        f'<visual><geometry><mesh filename="{uri}"/></geometry></visual>',
    )


def _cube_stl(folder):
    import trimesh

    folder.mkdir(parents=True, exist_ok=True)
    trimesh.creation.box(extents=(0.02, 0.02, 0.02)).export(str(folder / "cube.stl"))


def _two_links_with_mesh(tmp_path, uri):
    body = (
        _link("base")
        + _mesh_link("l1", uri)
        + _link("l2")
        + _joint("j1", "revolute", "base", "l1", extra='<axis xyz="0 0 1"/><limit lower="-1" upper="1"/>')
        + _joint("j2", "continuous", "l1", "l2")
    )
    return _write(tmp_path, body)


def test_snake_chain_description():
    """The plain-URDF snake loads as 13 revolute joints in q order, welded at base_link."""
    loaded = _load(URDF / "snake_revolute_pairs.urdf", tip_frame="tool0")
    assert loaded.joint_names[:3] == ("yaw0", "pitch1", "yaw1")
    assert loaded.position_indices == tuple(range(13))
    assert set(loaded.joint_types) == {"revolute"}
    assert loaded.welded_to_world == "base_link" and loaded.held_joint_names == ()
    assert loaded.collision_mode == "model"
    np.testing.assert_allclose(loaded.upper_limits, np.full(13, np.pi / 2))


def test_arm7_limits_from_datasheet():
    """The 7-DOF arm's limits are the datasheet's +-170/120/.../175 degrees."""
    loaded = _load(URDF / "arm7_tool.urdf", tip_frame="tool0")
    degrees = np.degrees(loaded.upper_limits)
    np.testing.assert_allclose(degrees, [170, 120, 170, 120, 170, 120, 175])
    np.testing.assert_allclose(loaded.lower_limits, -loaded.upper_limits)


def test_continuous_joint_has_infinite_limits(tmp_path):
    """A continuous joint is a revolute chain joint with -inf/+inf limits."""
    body = (
        _link("base")
        + _link("l1")
        + _link("l2")
        + _joint("j1", "revolute", "base", "l1", extra='<axis xyz="0 0 1"/><limit lower="-1" upper="1"/>')
        + _joint("j2", "continuous", "l1", "l2")
    )
    loaded = _load(_write(tmp_path, body), tip_frame="l2")
    assert loaded.joint_names == ("j1", "j2")
    assert loaded.lower_limits.tolist() == [-1.0, -np.inf]
    assert loaded.upper_limits.tolist() == [1.0, np.inf]


def test_side_branch_is_held_and_capsules_fill_in(tmp_path):
    """Joints off the chain are held, and links without collision get capsules."""
    body = (
        _link("base")
        + _link("a")
        + _link("b")
        + _joint("ja", "revolute", "base", "a", extra='<axis xyz="0 0 1"/>')
        + _joint("jb", "revolute", "base", "b", xyz="0.1 0 0")
    )
    loaded = _load(_write(tmp_path, body), tip_frame="a", link_radius_m=0.01)
    assert loaded.joint_names == ("ja",) and loaded.held_joint_names == ("jb",)
    assert loaded.link_collision["base"] == "capsules" and loaded.collision_mode == "capsules"


def test_model_welded_to_world_is_not_welded_again(tmp_path):
    """A model that fixes its root to link 'world' is used as written."""
    body = (
        _link("base")
        + _link("l1")
        + _joint("fix", "fixed", "world", "base", extra="")
        + _joint("j1", "revolute", "base", "l1")
    )
    loaded = _load(_write(tmp_path, body), tip_frame="l1")
    assert loaded.welded_to_world is None and loaded.base_frame == "base"


def test_stl_collision_mesh_is_converted(tmp_path):
    """An STL mesh named by package:// is converted to a cached OBJ and reported."""
    _cube_stl(tmp_path / "pkg" / "meshes")
    path = _two_links_with_mesh(tmp_path, "package://my_arm/meshes/cube.stl")
    builder = RobotDiagramBuilder()
    spec = ModelFileSpec(
        path, tip_frame="l2", package_paths={"my_arm": str(tmp_path / "pkg")}, mesh_cache_dir=tmp_path / "cache"
    )
    loaded = load_model_file(spec, builder)
    assert loaded.link_collision["l1"] == "converted meshes"
    assert loaded.collision_mode == "capsules"  # 'base' has no collision geometry
    assert len(list((tmp_path / "cache").glob("cube-*.obj"))) == 1
    plant = builder.plant()
    assert len(plant.GetCollisionGeometriesForBody(plant.GetBodyByName("l1"))) == 1


def test_unconvertible_mesh_falls_back_to_capsules(tmp_path):
    """A mesh trimesh cannot read is dropped, its link gets a capsule, and one warning says why."""
    (tmp_path / "broken.stl").write_text("this is not an STL file")
    path = _two_links_with_mesh(tmp_path, "broken.stl")
    with pytest.warns(UserWarning) as said:
        loaded = _load(path, tip_frame="l2", mesh_cache_dir=tmp_path / "cache")
    assert loaded.link_collision["l1"] == "capsules"
    assert any("broken.stl" in note for note in loaded.notes)
    (line,) = [str(w.message) for w in said]
    assert line.startswith(f"{path}: link 'l1': collision mesh broken.stl: trimesh ")
    assert "capsules of radius 2 mm" in line and "\n" not in line


def test_drake_warnings_name_the_file_once_per_kind(tmp_path, caplog):
    """Drake's parser warnings become one warning per kind naming the file, and none reach logging."""
    transmission = '<transmission name="t{}"><type>other</type></transmission>'
    body = (
        _link("base")
        + _link("l1")
        + _joint("j1", "revolute", "base", "l1")
        + "".join(transmission.format(k) for k in range(3))
    )
    path = _write(tmp_path, body)
    with pytest.warns(UserWarning) as said:
        _load(path, tip_frame="l1")
    (line,) = [str(w.message) for w in said]
    assert line.startswith(f"{path}: 3 Drake parser warnings of this kind: A <transmission> ")
    assert "literal-string" not in line
    assert not [r for r in caplog.records if r.name == "drake"]


def _raises(path, field, *words, **spec):
    with pytest.raises(InputError) as info:
        _load(path, **spec)
    error = info.value
    assert error.file == str(path) and error.field == field
    for word in words:
        assert word in str(error)
    return error


def test_error_missing_file(tmp_path):
    """A missing model file is an InputError on field 'path'."""
    _raises(tmp_path / "nope.urdf", "path", "does not exist", tip_frame="tool0")


def test_error_missing_mesh(tmp_path):
    """A mesh URI to a missing file names the link and the URI."""
    path = _two_links_with_mesh(tmp_path, "meshes/gone.obj")
    error = _raises(path, "link 'l1' <collision> mesh", "missing file", tip_frame="l2")
    assert error.value == "meshes/gone.obj"


def test_error_unknown_package(tmp_path):
    """A package:// URI of a package not in package_paths is refused."""
    path = _two_links_with_mesh(tmp_path, "package://other/cube.obj")
    _raises(path, "link 'l1' <collision> mesh", "package_paths", tip_frame="l2")


def test_error_unknown_tip_frame():
    """An unknown tip frame lists the model's frames."""
    path = URDF / "arm7_tool.urdf"
    error = _raises(path, "tip_frame", "is not a frame of the model", "flange", tip_frame="tool9")
    assert error.value == "tool9"


def test_error_unknown_base_frame():
    """An unknown base frame is refused on field 'base_frame'."""
    _raises(URDF / "arm7_tool.urdf", "base_frame", "not a frame", tip_frame="tool0", base_frame="pedestal")


def test_error_tip_not_downstream_of_base(tmp_path):
    """Base and tip on two branches are not one serial chain."""
    body = (
        _link("base")
        + _link("a")
        + _link("b")
        + _joint("ja", "revolute", "base", "a")
        + _joint("jb", "revolute", "base", "b")
    )
    _raises(_write(tmp_path, body), "tip_frame", "not downstream", "serial chain", tip_frame="b", base_frame="a")


def test_error_closed_loop(tmp_path):
    """A link that is the child of two joints is a closed loop."""
    body = (
        _link("base")
        + _link("a")
        + _link("b")
        + _joint("j1", "revolute", "base", "a")
        + _joint("j2", "revolute", "a", "b")
        + _joint("j3", "revolute", "base", "b")
    )
    error = _raises(_write(tmp_path, body), "joint", "kinematic loop", tip_frame="b")
    assert error.value == "j3"


def test_error_unsupported_joint_type(tmp_path):
    """A planar joint on the chain is refused, naming the joint and its type."""
    body = (
        _link("base")
        + _link("a")
        + _link("b")
        + _joint("j1", "revolute", "base", "a")
        + _joint("slide", "planar", "a", "b", extra='<axis xyz="0 0 1"/>')
    )
    error = _raises(_write(tmp_path, body), "joint", "planar", "not supported", tip_frame="b")
    assert error.value == "slide"


def test_error_unparsable_model(tmp_path):
    """A model Drake refuses becomes an InputError on field 'path'."""
    body = _link("base") + _joint("j1", "revolute", "base", "ghost")
    _raises(_write(tmp_path, body), "path", "Drake", tip_frame="base")


def test_sdf_with_relative_stl_and_frame(tmp_path):
    """An SDF model with a relative STL mesh and a <frame> tip loads and converts."""
    _cube_stl(tmp_path)
    inertia = "<inertial><mass>0.1</mass><inertia><ixx>1e-4</ixx><iyy>1e-4</iyy><izz>1e-4</izz></inertia></inertial>"
    path = tmp_path / "arm.sdf"
    path.write_text(
        '<?xml version="1.0"?><sdf version="1.7"><model name="s"><link name="base"/>'
        f'<link name="l1">{inertia}<collision name="c"><geometry><mesh><uri>cube.stl</uri>'
        '</mesh></geometry></collision></link><joint name="j1" type="revolute"><parent>base'
        "</parent><child>l1</child><axis><xyz>0 0 1</xyz><limit><lower>-1</lower><upper>1"
        '</upper></limit></axis></joint><frame name="tool0" attached_to="l1">'
        "<pose>0 0 0.1 0 0 0</pose></frame></model></sdf>"
    )
    loaded = _load(path, tip_frame="tool0", mesh_cache_dir=tmp_path / "cache")
    assert loaded.joint_names == ("j1",) and loaded.upper_limits.tolist() == [1.0]
    assert loaded.link_collision["l1"] == "converted meshes"


def test_undeclared_drake_prefix_is_accepted(tmp_path):
    """A URDF using drake:joint without declaring xmlns:drake loads, as Drake allows."""
    body = (
        _link("base") + _link("l1") + '<drake:joint name="u" type="universal"><parent '
        'link="base"/><child link="l1"/><origin xyz="0 0 0.1"/></drake:joint>'
    )
    loaded = _load(_write(tmp_path, body), tip_frame="l1")
    assert loaded.joint_types == ("universal",) and loaded.num_positions == 2


def test_dae_collision_mesh_is_converted(tmp_path):
    """A DAE collision mesh converts to OBJ with the regular dependencies (trimesh, pycollada)."""
    import trimesh

    data = trimesh.exchange.dae.export_collada(trimesh.creation.box(extents=(0.02, 0.02, 0.02)))
    (tmp_path / "cube.dae").write_bytes(data)
    path = _two_links_with_mesh(tmp_path, "cube.dae")
    loaded = _load(path, tip_frame="l2", mesh_cache_dir=tmp_path / "cache")
    assert loaded.link_collision["l1"] == "converted meshes"
    assert len(list((tmp_path / "cache").glob("cube-*.obj"))) == 1


def _write_bytes(tmp_path, data, name="arm.urdf"):
    path = tmp_path / name
    path.write_bytes(data)
    return path


def test_error_binary_file(tmp_path):
    """Random bytes named arm.urdf are 'not a text file', not a UnicodeDecodeError."""
    path = _write_bytes(tmp_path, bytes(range(128, 256)) * 4)
    _raises(path, "path", "is not a text file", "0x80", tip_frame="l1")


@pytest.mark.parametrize(
    "data, words",
    [
        (b"", ["is empty"]),
        (b"  \n\n", ["is empty"]),
        (b"robot: {name: arm}\n", ["is not XML", "robot: {name: arm}"]),
        (b"<robot name='a'><link name='l1'>", ["is not well-formed XML"]),
        (b"<?xml version='1.0'?><robot name='a'/>", ["has no <link> element"]),
        (b"<?xml version='1.0'?><sdf version='1.7'><model name='m'/></sdf>", ["has no <link>", "SDF"]),
        (b"<html><body/></html>", ["root element is <html>"]),
    ],
    ids=["empty", "blank", "yaml", "truncated", "no links", "sdf without links", "html"],
)
def test_error_file_is_not_a_model(tmp_path, data, words):
    """An empty, non-XML, truncated, link-less or non-model file is one InputError on 'path'."""
    _raises(_write_bytes(tmp_path, data), "path", *words, tip_frame="l1")


def test_error_xacro_file(tmp_path):
    """A .xacro file is refused with the xacro command line that makes a URDF of it."""
    path = _write_bytes(tmp_path, b"<robot/>", name="arm.urdf.xacro")
    _raises(path, "path", "is a xacro file", "xacro arm.urdf.xacro > arm.urdf", tip_frame="l1")


def test_error_urdf_holding_xacro_macros(tmp_path):
    """A .urdf that still holds xacro elements is refused: run xacro first."""
    body = (
        '<xacro:property name="l" value="0.1"/>'
        + _link("base")
        + _link("l1")
        + _joint("j1", "revolute", "base", "l1", xyz="0 0 ${l}")
    )
    path = tmp_path / "arm.urdf"
    path.write_text(f'<robot name="a" xmlns:xacro="http://www.ros.org/wiki/xacro">{body}</robot>')
    _raises(path, "path", "xacro macros", "run xacro first", tip_frame="l1")


def test_xacro_output_with_its_namespace_and_comment_loads(tmp_path):
    """A URDF that xacro wrote (xmlns:xacro declared, an 'autogenerated by xacro' comment) is a plain URDF and loads."""
    body = _link("base") + _link("l1") + _joint("j1", "revolute", "base", "l1", xyz="0 0 0.1")
    path = tmp_path / "arm.urdf"
    path.write_text(
        '<?xml version="1.0"?>\n<!-- autogenerated by xacro from arm.urdf.xacro ${not a macro} -->\n'
        f'<robot name="a" xmlns:xacro="http://www.ros.org/wiki/xacro">{body}</robot>'
    )
    model = build_model_from_file(ModelFileSpec(path, tip_frame="l1"))
    assert model.arm.dof == 1


@pytest.mark.parametrize(
    "xyz, rpy, axis, field, value",
    [
        ("0 nan 0.1", "0 0 0", "0 0 1", "joint 'j1' <origin> xyz", "0 nan 0.1"),
        ("0 0 0.1", "0 inf 0", "0 0 1", "joint 'j1' <origin> rpy", "0 inf 0"),
        ("0 0 0.1", "0 0 0", "nan 0 1", "joint 'j1' <axis> xyz", "nan 0 1"),
        ("0 0", "0 0 0", "0 0 1", "joint 'j1' <origin> xyz", "0 0"),
        ("0 x 0", "0 0 0", "0 0 1", "joint 'j1' <origin> xyz", "0 x 0"),
    ],
    ids=["nan xyz", "inf rpy", "nan axis", "two numbers", "a word"],
)
def test_error_joint_number_not_finite(tmp_path, xyz, rpy, axis, field, value):
    """A joint origin or axis that is not three finite numbers names the joint and attribute."""
    extra = f'<axis xyz="{axis}"/><limit lower="-1" upper="1"/>'
    body = (
        _link("base")
        + _link("l1")
        + _joint("j1", "revolute", "base", "l1", xyz=xyz, extra=extra).replace("<origin ", f'<origin rpy="{rpy}" ')
    )
    error = _raises(_write(tmp_path, body), field, "finite", tip_frame="l1")
    assert error.value == value


@pytest.mark.parametrize(
    "old, new, field",
    [
        ('<mass value="0.1"/>', '<mass value="nan"/>', "link 'l1' <inertial><mass> value"),
        ('ixx="1e-4"', 'ixx="inf"', "link 'l1' <inertial><inertia> ixx"),
        ('upper="1"', 'upper="nan"', "joint 'j1' <limit> upper"),
    ],
    ids=["mass", "inertia", "limit"],
)
def test_error_other_numbers_not_finite(tmp_path, old, new, field):
    """A non-finite mass, inertia or limit names the element and attribute."""
    body = (
        _link("base")
        + _link("l1").replace(old, new)
        + _joint("j1", "revolute", "base", "l1", extra='<axis xyz="0 0 1"/><limit lower="-1" upper="1"/>').replace(
            old, new
        )
    )
    _raises(_write(tmp_path, body), field, "finite number", tip_frame="l1")


@pytest.mark.parametrize("kind", ["revolute", "continuous", "prismatic"])
def test_error_lower_limit_above_upper(tmp_path, kind):
    """lower > upper on any joint is an InputError naming it, before Drake's assertion."""
    body = (
        _link("base")
        + _link("l1")
        + _link("l2")
        + _joint("j1", "revolute", "base", "l1")
        + _joint("bad", kind, "l1", "l2", extra='<axis xyz="0 0 1"/><limit lower="1" upper="-1"/>')
    )
    error = _raises(_write(tmp_path, body), "joint 'bad' <limit>", "lower limit above", tip_frame="l1")
    assert error.value == "lower=1 upper=-1"


def test_error_negative_velocity_limit(tmp_path):
    """A negative URDF velocity limit (Drake asserts on it) names the joint."""
    body = (
        _link("base")
        + _link("l1")
        + _joint(
            "j1", "revolute", "base", "l1", extra=('<axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="-2"/>')
        )
    )
    _raises(_write(tmp_path, body), "joint 'j1' <limit> velocity", "negative", tip_frame="l1")


def _sdf(tmp_path, pose="0 0 0.1 0 0 0", limit="<lower>-1</lower><upper>1</upper>"):
    path = tmp_path / "arm.sdf"
    path.write_text(
        '<?xml version="1.0"?><sdf version="1.7"><model name="s"><link name="base"/>'
        f'<link name="l1"><pose>{pose}</pose></link><joint name="j1" type="revolute">'
        "<parent>base</parent><child>l1</child><axis><xyz>0 0 1</xyz>"
        f"<limit>{limit}</limit></axis></joint></model></sdf>"
    )
    return path


def test_sdf_infinite_limits_load(tmp_path):
    """An SDF joint with -inf/inf limits (no limit) loads."""
    loaded = _load(_sdf(tmp_path, limit="<lower>-inf</lower><upper>inf</upper>"), tip_frame="l1")
    assert loaded.upper_limits.tolist() == [np.inf]


@pytest.mark.parametrize(
    "spec, field",
    [
        ({"pose": "0 nan 0.1 0 0 0"}, "link 'l1' <pose>"),
        ({"limit": "<lower>nan</lower><upper>1</upper>"}, "joint 'j1' <axis><limit><lower>"),
        ({"limit": "<lower>1</lower><upper>-1</upper>"}, "joint 'j1' <axis><limit>"),
    ],
    ids=["nan pose", "nan limit", "lower above upper"],
)
def test_error_sdf_numbers(tmp_path, spec, field):
    """A non-finite SDF pose or limit, or lower > upper, names the element."""
    _raises(_sdf(tmp_path, **spec), field, tip_frame="l1")


def test_error_chain_without_movable_joints(tmp_path):
    """A base frame equal to the tip leaves no movable joint: an InputError, not 'not solved'."""
    body = _link("base") + _link("l1") + _joint("j1", "revolute", "base", "l1")
    error = _raises(
        _write(tmp_path, body), "base_frame", "no movable joints", "from 'l1' to 'l1'", tip_frame="l1", base_frame="l1"
    )
    assert error.value == "l1"


def test_error_tip_on_the_root_has_no_movable_joints(tmp_path):
    """A tip frame on the root link (or behind fixed joints only) names the tip frame."""
    body = (
        _link("base")
        + _link("flange")
        + _link("l1")
        + _joint("fix", "fixed", "base", "flange", extra="")
        + _joint("j1", "revolute", "base", "l1")
    )
    _raises(_write(tmp_path, body), "tip_frame", "no movable joints", tip_frame="flange")
