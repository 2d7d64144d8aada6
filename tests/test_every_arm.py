"""Every capability on a user's arm: the bundled 7-DOF arm and snake cells, every claim verified independently."""

import math

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import BodyIndex

from drake_hyperik.app._run import run_scenario
from drake_hyperik.reach._commands import reach_main
from drake_hyperik.resources import bundled_scenario
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._verify import CollisionVerifier

CELLS = {"arm7_cell": ("arm7_tool.urdf", "tool0"), "snake_cell": ("snake_revolute_pairs.urdf", "tool0")}


class FreshPlant:
    """The model file parsed by pydrake alone (not by drake_hyperik's loader): FK and limits."""

    def __init__(self, urdf, tip):
        self.plant = MultibodyPlant(0.0)
        Parser(self.plant).AddModels(str(urdf))
        self._weld_root()
        self.plant.Finalize()
        self.context = self.plant.CreateDefaultContext()
        self.tip = self.plant.GetFrameByName(tip)

    def _weld_root(self):
        """Weld the model's root link to the world origin unless the file attaches it."""
        joints = [self.plant.get_joint(i) for i in self.plant.GetJointIndices()]
        if any(j.parent_body().index() == self.plant.world_body().index() for j in joints):
            return
        children = {j.child_body().index() for j in joints}
        roots = [
            self.plant.get_body(BodyIndex(i)) for i in range(1, self.plant.num_bodies()) if BodyIndex(i) not in children
        ]
        self.plant.WeldFrames(self.plant.world_frame(), roots[0].body_frame(), RigidTransform())

    def pose(self, q):
        self.plant.SetPositions(self.context, np.asarray(q, dtype=float))
        return self.tip.CalcPoseInWorld(self.context)

    def within_limits(self, q):
        lo, hi = self.plant.GetPositionLowerLimits(), self.plant.GetPositionUpperLimits()
        return bool(np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12))


def _angle_deg(R_a, R_b):
    c = (np.trace(R_a.T @ R_b) - 1) / 2
    return math.degrees(math.acos(max(-1.0, min(1.0, c))))


@pytest.fixture(scope="module", params=sorted(CELLS))
def cell(request, tmp_path_factory):
    name = request.param
    sc = load_scenario(bundled_scenario(name))
    out = tmp_path_factory.mktemp(name)
    res = run_scenario(sc, name=name, out_dir=out, html=False, quick=True, plots=False)
    urdf = bundled_scenario(name).parent.parent / "urdf" / CELLS[name][0]
    fresh = FreshPlant(urdf, CELLS[name][1])
    verifier = CollisionVerifier(sc.load_arm(), build_scene(sc.obstacles))
    return name, sc, res, fresh, verifier


def _check_answer(entry, sc, fresh, verifier, target_mm, rpy_deg=None, tolerance_deg=None):
    q = np.array(entry["q_rad"])
    X = fresh.pose(q)
    assert np.linalg.norm(X.translation() * 1000 - np.asarray(target_mm)) <= 1e-6
    assert fresh.within_limits(q)
    if rpy_deg is not None:
        R_target = RollPitchYaw(np.radians(rpy_deg)).ToRotationMatrix().matrix()
        assert _angle_deg(X.rotation().matrix(), R_target) <= tolerance_deg + 1e-9
    report = verifier.check(q)
    assert report.min_distance_m * 1000 >= sc.collision.clearance_mm - 1e-6


def test_targets_and_poses_among_obstacles_verify_independently(cell):
    """Every target and pose of the cell is solved, and FK, limits, orientation and clearance hold from its joints."""
    name, sc, res, fresh, verifier = cell
    entries = res["targets"]
    assert len(entries) == len(sc.targets_mm) + len(sc.poses)
    for entry, target in zip(entries, sc.targets_mm):
        assert entry["success"], entry.get("reason")
        _check_answer(entry, sc, fresh, verifier, target)
    for entry, pose in zip(entries[len(sc.targets_mm) :], sc.poses):
        assert entry["success"], entry.get("reason")
        _check_answer(entry, sc, fresh, verifier, pose.position_mm, pose.rpy_deg, pose.orientation_tolerance_deg)


def test_multistart_solutions_are_distinct_and_verify_independently(cell):
    """Each target's multi-start finds several distinct collision-free solutions, each verifying from its joints."""
    name, sc, res, fresh, verifier = cell
    counts = [m["distinct_solutions"] for m in res["multistart"]]
    assert max(counts) >= 5, counts
    for m in res["multistart"]:
        for s in m["solutions"]:
            _check_answer(s, sc, fresh, verifier, m["target_mm"])


def test_the_path_holds_its_constraints_at_and_between_waypoints(cell, tmp_path):
    """The path is solved, and at every waypoint and between them the tool stays on it with its orientation or axis."""
    name, sc, res, fresh, verifier = cell
    path = res["paths"][0]["methods"]["redundancy"]
    assert path["success"], path.get("reason")
    cfg = sc.paths[0]
    from drake_hyperik.scenario._paths import build_path_scene, solve_path_config

    ps = build_path_scene(sc)
    task, sols = solve_path_config(ps, cfg, seed=sc.seed, quick=True, methods=["redundancy"])
    sol = sols["redundancy"]
    assert sol.complete
    for k in range(len(sol.q) - 1):
        for t in np.linspace(0.0, 1.0, 6):
            q = sol.q[k] + t * (sol.q[k + 1] - sol.q[k])
            X = fresh.pose(q)
            if t in (0.0, 1.0):
                assert np.linalg.norm(X.translation() - task.waypoints_m[k + int(t)]) <= 1e-9
            if cfg.orientation.rpy_deg:
                R_target = RollPitchYaw(np.radians(cfg.orientation.rpy_deg)).ToRotationMatrix().matrix()
                assert _angle_deg(X.rotation().matrix(), R_target) <= cfg.orientation.tolerance_deg + 0.05
            if cfg.approach_axis:
                axis = X.rotation().matrix() @ ps.arm.tool_axis
                a = np.asarray(cfg.approach_axis) / np.linalg.norm(cfg.approach_axis)
                assert math.degrees(math.acos(np.clip(axis @ a, -1, 1))) <= cfg.approach_angle_deg + 0.05
            assert verifier.check(q).min_distance_m >= 0


def test_a_reach_map_of_the_cell_verifies_every_solved_point(cell, tmp_path):
    """A coarse reach map of the cell solves some points, and every solved row verifies from its joints."""
    from drake_hyperik.reach._map import read_map

    name, sc, res, fresh, verifier = cell
    step = 200 if name == "arm7_cell" else 40
    code = reach_main(
        str(bundled_scenario(name)), step_mm=step, starts=0, workers=0, out=str(tmp_path / "map"), html=False
    )
    assert code in (0, 1)
    table = read_map(tmp_path / "map").to_pylist()
    solved = [r for r in table if r["status"] == "solved"]
    assert solved
    for r in solved:
        _check_answer(r, sc, fresh, verifier, [r["x_mm"], r["y_mm"], r["z_mm"]])
