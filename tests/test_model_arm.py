"""Bring your own arm: IK on an ArmModel built from a model file, positions and 6-D poses."""

import re
from pathlib import Path

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.arm._plant import build_model
from drake_hyperik.ik._program import IkOptions
from drake_hyperik.ik._solve import solve_ik

URDF = Path(__file__).resolve().parent.parent / "urdf"
INERTIA = '<inertial><mass value="0.1"/><inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/></inertial>'


@pytest.fixture(scope="module")
def hyper9():
    return build_model_from_file(ModelFileSpec(URDF / "hyper9.urdf", tip_frame="tip"))


@pytest.fixture(scope="module")
def arm7():
    return build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0"))


def _branch_urdf(tmp_path):
    """Three chain joints and a side joint off the chain (held)."""
    links = "".join(f'<link name="{n}">{INERTIA}</link>' for n in ("l1", "l2", "l3", "side"))
    joints = (
        '<joint name="j1" type="continuous"><parent link="base"/><child link="l1"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint>'
        '<joint name="side_joint" type="revolute"><parent link="l1"/><child link="side"/>'
        '<origin xyz="0 0 0.05"/><axis xyz="1 0 0"/><limit lower="-1" upper="1"/></joint>'
        '<joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/></joint>'
        '<joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 1 0"/></joint>'
    )
    path = tmp_path / "branch.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="b"><link name="base"/>{links}{joints}</robot>')
    return path


def test_hyper9_file_matches_the_built_in_arm(hyper9):
    """hyper9.urdf with tip frame tip has the built-in arm's positions, names and FK."""
    built_in = build_model(PAPER_ARM)
    assert hyper9.joint_names == built_in.joint_names
    assert hyper9.arm.num_positions == 9 and not hyper9.arm.has_limits
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, 9)
    np.testing.assert_allclose(hyper9.tip_position(q), built_in.tip_position(q), atol=1e-15)
    assert hyper9.arm.reach_m >= built_in.arm.reach_m


@pytest.mark.parametrize("solver", ["snopt", "ipopt", "nelder-mead"])
def test_hyper9_file_gives_the_built_in_answer(hyper9, solver):
    """From the same start, every solver reaches the same verified q on the file arm as on the built-in one."""
    built_in = build_model(PAPER_ARM)
    p = np.array([0.018, 0.018, 0.020])
    q0 = np.full(9, 0.3)
    options = IkOptions(solver=solver)
    from_file = solve_ik(hyper9, p, options=options, q_seed=q0)
    reference = solve_ik(built_in, p, options=options, q_seed=q0)
    assert from_file.success and reference.success
    assert hyper9.position_error_m(from_file.q, p) <= 1e-9
    np.testing.assert_allclose(hyper9.tip_position(from_file.q), built_in.tip_position(reference.q), atol=1e-12)
    if solver == "snopt":
        np.testing.assert_allclose(from_file.q, reference.q, atol=1e-9)


def test_arm7_position_ik_respects_the_file_limits(arm7):
    """Position IK on the 7-DOF file arm is verified by Drake FK and stays within the URDF's limits."""
    p = np.array([0.4, 0.3, 0.6])
    r = solve_ik(arm7, p, options=IkOptions(solver="snopt"), seed=1)
    assert r.success and r.error_m <= 1e-9
    assert arm7.position_error_m(r.q, p) <= 1e-9
    assert np.all(r.q >= arm7.arm.q_lower) and np.all(r.q <= arm7.arm.q_upper)
    assert arm7.arm.distance_to_workspace_m(np.array([0.0, 0.0, 10.0])) > 0


@pytest.mark.parametrize("solver", ["snopt", "nelder-mead"])
def test_joints_off_the_chain_are_held_at_their_defaults(tmp_path, solver):
    """A joint off the chain gets equal bounds at its default and never moves during IK."""
    model = build_model_from_file(ModelFileSpec(_branch_urdf(tmp_path), tip_frame="l3", tip_offset_m=(0.0, 0.0, 0.1)))
    assert model.joint_names == ("j1", "side_joint", "j2", "j3")
    assert model.arm.chain_indices == (0, 2, 3)
    assert model.arm.q_lower[1] == model.arm.q_upper[1] == 0.0
    p = np.array([0.1, 0.05, 0.2])
    r = solve_ik(model, p, options=IkOptions(solver=solver))
    assert r.success and r.q[1] == 0.0
    assert model.position_error_m(r.q, p) <= 1e-9


def test_results_carry_joint_names_in_position_order(arm7):
    """An IK result of a file arm names each entry of q_rad after the model's joints."""
    r = solve_ik(arm7, np.array([0.4, 0.3, 0.6]), options=IkOptions(solver="ipopt"), seed=2)
    out = r.to_json()
    assert out["joint_names"] == [f"joint{k}" for k in range(1, 8)]
    assert len(out["q_rad"]) == len(out["joint_names"])


def _reachable_pose(model, rng, shrink=0.8):
    """A pose the arm reaches: FK at a random configuration inside its limits."""
    from drake_hyperik.ik._pose import PoseTarget

    lo = np.where(np.isfinite(model.arm.q_lower), model.arm.q_lower, -np.pi) * shrink
    hi = np.where(np.isfinite(model.arm.q_upper), model.arm.q_upper, np.pi) * shrink
    model.plant.SetPositions(model.plant_context, rng.uniform(lo, hi))
    X = model.tip.CalcPoseInWorld(model.plant_context)
    return PoseTarget(X.translation(), X.rotation())


@pytest.mark.parametrize("solver", ["snopt", "ipopt", "nelder-mead"])
def test_arm7_pose_ik_is_verified_in_position_and_orientation(arm7, solver):
    """7-DOF pose IK meets both the position and the orientation tolerance by Drake FK, within the limits."""
    from drake_hyperik.ik._pose import orientation_error_rad, solve_pose_ik

    target = _reachable_pose(arm7, np.random.default_rng(5))
    r = solve_pose_ik(arm7, target, options=IkOptions(solver=solver), seed=0)
    assert r.success
    arm7.plant.SetPositions(arm7.plant_context, r.q)
    X = arm7.tip.CalcPoseInWorld(arm7.plant_context)
    assert np.linalg.norm(X.translation() - target.p_W_m) <= 1e-9
    assert orientation_error_rad(X.rotation(), target.R_WT) <= target.orientation_tolerance_rad
    assert np.all(r.q >= arm7.arm.q_lower) and np.all(r.q <= arm7.arm.q_upper)
    out = r.to_json()
    assert out["orientation_error_deg"] <= out["orientation_tolerance_deg"] and out["error_mm"] <= 1e-6
    assert (out.get("orientation_weight_mm2_per_rad2") is not None) == (solver == "nelder-mead")


def test_an_unreachable_orientation_is_not_success(hyper9):
    """A reachable position with the tip turned against it is reported as not solved, never success."""
    from pydrake.math import RotationMatrix

    from drake_hyperik.ik._pose import PoseTarget, solve_pose_ik

    # Almost stretched straight up, yet turned 90 deg sideways: only a bent arm could turn so.
    hyper9.plant.SetPositions(hyper9.plant_context, np.zeros(9))
    R_straight = hyper9.tip.CalcPoseInWorld(hyper9.plant_context).rotation()
    target = PoseTarget(np.array([0.0, 0.0, 0.0999]), R_straight @ RotationMatrix.MakeXRotation(np.pi / 2))
    # Each failing IPOPT attempt runs to its iteration cap (seconds): a short net, the verdict is the property.
    r = solve_pose_ik(hyper9, target, options=IkOptions(max_attempts=5, time_budget_s=4.0), seed=0)
    assert not r.success and r.status in ("not_solved", "unreachable") and r.reason


def test_orientation_error_is_the_rotation_angle():
    """orientation_error_rad returns the angle of the relative rotation, also for tiny angles."""
    from pydrake.math import RotationMatrix

    from drake_hyperik.ik._pose import orientation_error_rad

    R = RotationMatrix.MakeZRotation(0.3)
    for angle in (1e-9, 0.25, 3.0):
        turned = R @ RotationMatrix.MakeXRotation(angle)
        assert orientation_error_rad(turned, R) == pytest.approx(angle, rel=1e-6)


def test_nelder_mead_weight_is_refused_for_constraint_solvers(arm7):
    """The pose-error weight w is a Nelder-Mead setting; snopt refuses it with an InputError."""
    from drake_hyperik.errors import InputError
    from drake_hyperik.ik._pose import solve_pose_ik

    target = _reachable_pose(arm7, np.random.default_rng(1))
    with pytest.raises(InputError, match="orientation_weight_mm2"):
        solve_pose_ik(arm7, target, options=IkOptions(solver="snopt"), orientation_weight_mm2=10.0)


SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"


def _scenario(tmp_path, text):
    from drake_hyperik.scenario._load import load_scenario

    path = tmp_path / "s.yaml"
    path.write_text(text)
    return load_scenario(path)


@pytest.mark.parametrize(
    "arm, field, words",
    [
        ("{model: m.urdf, tip_frame: l3, modules: 6}", "arm.model", "arm.modules"),
        ("{model: m.urdf, tip_frame: l3, link_lengths_mm: [30]}", "arm.model", "arm.link_lengths_mm"),
        ("{model: m.urdf}", "arm.tip_frame", "required"),
        ("{model: missing.urdf, tip_frame: l3}", "arm.model", "does not exist"),
        ("{model: m.urdf, tip_frame: nowhere}", "arm.model", "'tip_frame': 'nowhere' is not a frame"),
        ("{tip_frame: l3}", "arm.tip_frame", "needs arm.model"),
    ],
)
def test_scenario_model_mistakes_name_the_field(tmp_path, arm, field, words):
    """A wrong arm.model section is one InputError naming the scenario file, the field and the problem."""
    from drake_hyperik.errors import InputError

    (tmp_path / "m.urdf").write_text(_branch_urdf(tmp_path).read_text())
    with pytest.raises(InputError) as info:
        _scenario(tmp_path, f"arm: {arm}\ntargets_mm: [[0.1, 0, 0.2]]\n")
    message = str(info.value)
    assert message.startswith(str(tmp_path / "s.yaml")) and f"'{field}'" in message and words in message


@pytest.mark.parametrize(
    "extra, field",
    [
        ("solver: {approach_axis: [1, 0, 0]}", "solver.approach_axis"),
        ("poses: [{position_mm: [1, 2], rpy_deg: [0, 0, 0]}]", "poses[0].position_mm"),
        ("poses: [{position_mm: [1, 2, 3], orientation_tolerance_deg: 0}]", "poses[0].orientation_tolerance_deg"),
    ],
)
def test_pose_settings_not_honoured_are_refused(tmp_path, extra, field):
    """Settings the pose runner cannot honour, or malformed poses, are refused naming the field."""
    from drake_hyperik.errors import InputError

    poses = "" if extra.startswith("poses") else "poses: [{position_mm: [20, 20, 40]}]\n"
    with pytest.raises(InputError, match=re.escape(f"field '{field}'")):
        _scenario(tmp_path, poses + extra + "\n")


def test_model_path_is_relative_to_the_scenario_file(tmp_path, monkeypatch):
    """arm.model resolves against the scenario's folder, not the working directory."""
    from drake_hyperik.scenario._model import build_scenario_model

    (tmp_path / "arms").mkdir()
    (tmp_path / "arms" / "m.urdf").write_text(_branch_urdf(tmp_path).read_text())
    monkeypatch.chdir("/")
    sc = _scenario(
        tmp_path, "arm: {model: arms/m.urdf, tip_frame: l3, tip_offset_mm: [0, 0, 100]}\ntargets_mm: [[100, 50, 200]]\n"
    )
    model = build_scenario_model(sc)
    assert model.arm.num_positions == 4
    np.testing.assert_allclose(model.tip_position(np.zeros(4)), [0.0, 0.0, 0.4], atol=1e-15)


def _cli(argv, capsys):
    from drake_hyperik.app._cli import main

    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize(
    "body, element",
    [
        (
            '<link name="base"/><link name="l1"/><joint name="j1" type="planar"><parent link="base"/>'
            '<child link="l1"/><axis xyz="0 0 1"/></joint>',
            "'joint': 'j1'",
        ),
        (
            '<link name="base"/><link name="l1"/><joint name="j1" type="revolute"><parent link="base"/>'
            '<child link="l1"/><axis xyz="0 0 1"/></joint><oops',
            "is not well-formed XML",
        ),
        (
            '<link name="base"/><link name="l1"/><joint name="j1" type="revolute"><parent link="ghost"/>'
            '<child link="l1"/><axis xyz="0 0 1"/></joint>',
            "is not a model Drake can parse",
        ),
        (
            '<link name="base"/><link name="l1"/><joint name="j1" type="continuous"><parent link="base"/>'
            '<child link="l1"/><axis xyz="0 0 1"/></joint>',
            "'tip_frame': 'tool0'",
        ),
    ],
)
def test_model_file_errors_exit_2_with_one_line(tmp_path, capsys, body, element):
    """A broken model file makes `hyperik ik --model` exit 2 with one line naming the file and the element."""
    path = tmp_path / "bad.urdf"
    path.write_text(f'<?xml version="1.0"?><robot name="bad">{body}</robot>')
    code, out, err = _cli(
        [
            "ik",
            "--model",
            str(path),
            "--tip-frame",
            "tool0" if "tool0" in element else "l1",
            "--target-mm",
            "1",
            "2",
            "3",
        ],
        capsys,
    )
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and "Traceback" not in err
    assert str(path) in err and element in err


def test_cli_solves_a_pose_on_a_model_file(capsys):
    """`hyperik ik --model --tip-frame --target-mm --rpy-deg --json` prints a verified pose with joint names."""
    import json

    code, out, _ = _cli(
        [
            "ik",
            "--model",
            str(URDF / "arm7_tool.urdf"),
            "--tip-frame",
            "tool0",
            "--target-mm",
            "274.3",
            "771.0",
            "938.0",
            "--rpy-deg",
            "-51.3",
            "9.1",
            "13.7",
            "--json",
        ],
        capsys,
    )
    (entry,) = json.loads(out)["results"]
    assert code == 0 and entry["success"] and entry["joint_names"][0] == "joint1"
    assert entry["error_mm"] <= 1e-6 and entry["orientation_error_deg"] <= 0.01


@pytest.mark.parametrize("solver", ["snopt", "ipopt", "nelder-mead"])
def test_pose_ik_from_a_mid_arm_base_holds_the_upstream_joints(solver):
    """With base_frame link3, joints 1-3 stay at their defaults and the 4-DOF chain still reaches a reachable pose."""
    from drake_hyperik.ik._pose import PoseTarget, solve_pose_ik

    model = build_model_from_file(ModelFileSpec(URDF / "arm7_tool.urdf", tip_frame="tool0", base_frame="link3"))
    assert model.arm.held.tolist() == [True] * 3 + [False] * 4
    q = np.array([0.0, 0.0, 0.0, 0.5, 0.4, -0.3, 0.8])
    model.plant.SetPositions(model.plant_context, q)
    X = model.tip.CalcPoseInWorld(model.plant_context)
    r = solve_pose_ik(model, PoseTarget(X.translation(), X.rotation()), options=IkOptions(solver=solver))
    assert r.success and np.all(r.q[:3] == 0.0)
    assert r.error_m <= 1e-9 and r.orientation_error_rad <= r.pose.orientation_tolerance_rad


@pytest.fixture(scope="module")
def snake_clutter():
    from drake_hyperik.ik._clutter import ClutterOptions, build_clutter
    from drake_hyperik.scenario._schema import ObstacleConfig
    from drake_hyperik.scene._obstacles import build_scene

    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[60, 20, 0], radius_mm=15)])
    spec = ModelFileSpec(URDF / "snake_revolute_pairs.urdf", tip_frame="tool0")
    return build_clutter(spec, scene, ClutterOptions(geometry="exact", clearance_m=0.5e-3))


def test_model_clutter_answers_keep_clear_of_the_sphere(snake_clutter):
    """Position and pose answers among obstacles are verified, and the link axes stay r_ball + r_link from the centre."""
    from drake_hyperik.ik._pose import PoseTarget

    model = snake_clutter.verifier.model
    results = [
        snake_clutter.solve(np.array([0.090, 0.020, 0.010]), seed=0),
        snake_clutter.solve_pose(PoseTarget.from_mm_deg([93.5, 37.7, -36.8], [6.0, 20.6, -10.3]), seed=0),
    ]
    for r in results:
        assert r.success and r.checks["collision_free"] and r.checks["min_distance_mm"] >= 0
        assert model.position_error_m(r.q, r.target_m) <= 1e-9
        # Independent of SceneGraph: sampled link axes against the sphere (link radius 4 mm).
        axis = model.chain.link_points(model.chain.chain_q(r.q), samples_per_link=200)[0]
        gap = np.linalg.norm(axis - np.array([0.060, 0.020, 0.0]), axis=1) - 0.015 - 0.004
        assert gap.min() >= -1e-5


def test_model_clutter_target_inside_an_obstacle_is_infeasible(snake_clutter):
    """A target inside the sphere is reported infeasible with the obstacle named, never success."""
    r = snake_clutter.solve(np.array([0.060, 0.020, 0.0]), seed=0)
    assert not r.success and r.status == "infeasible" and "ball" in r.reason


def test_model_clutter_penalty_method_answers_verify(tmp_path):
    """The paper's penalty method (Eq. 6, link points along the chain) solves a model arm among obstacles, verified."""
    from drake_hyperik.app._run import run_scenario

    (tmp_path / "m.urdf").write_text((URDF / "snake_revolute_pairs.urdf").read_text())
    sc = _scenario(
        tmp_path,
        "arm: {model: m.urdf, tip_frame: tool0}\ntargets_mm: [[90, 20, 10]]\n"
        "obstacles: [{name: b, kind: sphere, position_mm: [60, 20, 0], radius_mm: 15}]\n"
        "solver: {name: nelder-mead}\n",
    )
    res = run_scenario(sc, name="s", out_dir=tmp_path / "out", html=False, quick=True, plots=False)
    t = res["targets"][0]
    assert t["success"] and t["collision_free"] and t["clearance_holds"] and t["min_distance_mm"] >= 0
    assert t["solver"] == "nelder-mead" and t["error_mm"] <= 1e-6


def test_scenario_package_paths_resolve_against_the_scenario_file(tmp_path, monkeypatch):
    """arm.package_paths folders are relative to the scenario file, so package:// meshes load from anywhere."""
    from drake_hyperik.scenario._model import build_scenario_model

    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "tet.obj").write_text(
        "v 0 0 0\nv 0.01 0 0\nv 0 0.01 0\nv 0 0 0.01\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"
    )
    mesh = '<collision><geometry><mesh filename="package://tets/tet.obj"/></geometry></collision>'
    (tmp_path / "m.urdf").write_text(
        f'<?xml version="1.0"?><robot name="m"><link name="base"/><link name="l1">{INERTIA}{mesh}</link>'
        '<joint name="j1" type="continuous"><parent link="base"/><child link="l1"/>'
        '<origin xyz="0 0 0.1"/><axis xyz="0 0 1"/></joint></robot>'
    )
    monkeypatch.chdir("/")
    sc = _scenario(
        tmp_path, "arm: {model: m.urdf, tip_frame: l1, package_paths: {tets: pkg}}\ntargets_mm: [[0, 0, 100]]\n"
    )
    model = build_scenario_model(sc)
    assert model.loaded.link_collision["l1"] == "model"


@pytest.mark.parametrize(
    "argv, flag",
    [
        (["--tip-frame", "tip"], "--tip-frame"),
        (["--orientation-tolerance-deg", "0.1"], "--orientation-tolerance-deg"),
        (["--model", str(URDF / "hyper9.urdf"), "--tip-frame", "tip", "--modules", "6"], "--model"),
    ],
)
def test_model_flags_without_their_partner_are_refused(capsys, argv, flag):
    """A model or pose flag that cannot be honoured exits 2 naming the flag, never silently ignored."""
    code, _, err = _cli(["ik", "--target-mm", "20", "20", "40", *argv], capsys)
    assert code == 2 and flag in err and len(err.strip().splitlines()) == 1


def test_nelder_mead_runs_on_an_arm_with_held_joints_and_a_mimic_coupler(tmp_path):
    """Nelder-Mead solves an arm whose off-chain finger mimics another (a coupler) and keeps both held exactly."""
    from drake_hyperik.arm._model_arm import build_model_from_file
    from drake_hyperik.ik._program import IkOptions
    from drake_hyperik.ik._solve import solve_ik

    text = (URDF / "arm7_tool.urdf").read_text()
    fingers = (
        '<link name="finger_a"><inertial><mass value="0.01"/><inertia ixx="1e-6" iyy="1e-6" izz="1e-6" '
        'ixy="0" ixz="0" iyz="0"/></inertial></link><link name="finger_b"><inertial><mass value="0.01"/>'
        '<inertia ixx="1e-6" iyy="1e-6" izz="1e-6" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        '<joint name="fa" type="prismatic"><parent link="tool0"/><child link="finger_a"/>'
        '<axis xyz="0 1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/></joint>'
        '<joint name="fb" type="prismatic"><parent link="tool0"/><child link="finger_b"/>'
        '<axis xyz="0 -1 0"/><limit lower="0" upper="0.04" effort="1" velocity="1"/>'
        '<mimic joint="fa"/></joint></robot>'
    )
    (tmp_path / "arm.urdf").write_text(text.replace("</robot>", fingers))
    model = build_model_from_file(ModelFileSpec(tmp_path / "arm.urdf", tip_frame="tool0"))
    assert model.arm.dof == 7 and model.arm.num_positions == 9
    p = np.array([0.4, 0.3, 0.6])
    r = solve_ik(model, p, options=IkOptions(solver="nelder-mead"), seed=0)
    assert r.success and model.position_error_m(r.q, p) <= 1e-9
    assert np.all(r.q[model.arm.held] == model.arm.q_lower[model.arm.held])
