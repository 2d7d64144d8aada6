"""drake_hyperik: IK and redundancy resolution of hyper-redundant arms with universal joints, on Drake.

The names below are the public API (``docs/api.md`` lists them by task); every
module under the stage folders is implementation, private by name (``_x.py``),
and may change without notice.  Two more public facades: ``drake_hyperik.reach``
(reachability and capability maps, base placement) and ``drake_hyperik.report``
(plots and 3-D views)::

    from drake_hyperik import PAPER_ARM, build_model, build_ik, solve_ik
    model = build_model(PAPER_ARM)
    result = solve_ik(model, [0.018, 0.018, 0.020], program=build_ik(model))
    assert result.success  # verified by Drake forward kinematics

The package is laid out by stage of the data flow (docs/architecture.md):
``scenario`` -> ``arm`` and ``scene`` -> ``ik`` and ``paths`` -> verification
-> ``report``; ``bench``, ``reach`` and ``app`` sit on top.
"""

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec
from drake_hyperik.arm._kinematics import tip_position as dh_tip_position
from drake_hyperik.arm._model_arm import build_model_from_file
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.arm._own_plant import model_from_plant
from drake_hyperik.arm._plant import ArmModel, build_model, load_arm
from drake_hyperik.errors import HyperIkError, InputError, Unsupported
from drake_hyperik.ik._acceptance import Task, accept
from drake_hyperik.ik._batch import solve_ik_batch
from drake_hyperik.ik._checks import APPROACH_SLACK_RAD
from drake_hyperik.ik._clutter import ClutterOptions, build_clutter
from drake_hyperik.ik._multistart import MultiStartOptions, global_search, multistart
from drake_hyperik.ik._pose import PoseTarget, orientation_error_rad, solve_pose_ik
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solve import solve_ik
from drake_hyperik.paths._baseline import solve_path_baseline
from drake_hyperik.paths._options import PathOptions
from drake_hyperik.paths._redundancy import build_redundancy, solve_path
from drake_hyperik.paths._solution import PathSolution
from drake_hyperik.paths._tasks import TaskPath, circle_path, line_path, polyline_path, semicircle_path
from drake_hyperik.paths._verify import verify_path
from drake_hyperik.paths._whole_path import solve_whole_path
from drake_hyperik.resources import bundled_scenario, bundled_scenarios, urdf_dir
from drake_hyperik.scenario._load import load_scenario, load_scenario_text
from drake_hyperik.scenario._options import clutter_options, path_options
from drake_hyperik.scenario._paths import build_path_scene
from drake_hyperik.scenario._schema import ObstacleConfig, Scenario
from drake_hyperik.scene._obstacles import Scene, build_scene
from drake_hyperik.scene._points import LinkPointModel, colliding_points, link_points, penalty_objective_mm2
from drake_hyperik.scene._verify import CollisionVerifier

__all__ = [
    # arms
    "ArmSpec",
    "PAPER_ARM",
    "dh_tip_position",
    "Arm",
    "ArmModel",
    "build_model",
    "load_arm",
    "ModelFileSpec",
    "build_model_from_file",
    "model_from_plant",
    # one target: positions, poses, many solutions
    "IkOptions",
    "IkResult",
    "build_ik",
    "solve_ik",
    "solve_ik_batch",
    "PoseTarget",
    "solve_pose_ik",
    "orientation_error_rad",
    "MultiStartOptions",
    "multistart",
    "global_search",
    # the one acceptance
    "Task",
    "accept",
    "APPROACH_SLACK_RAD",
    # obstacles
    "ObstacleConfig",
    "Scene",
    "build_scene",
    "ClutterOptions",
    "build_clutter",
    "CollisionVerifier",
    "LinkPointModel",
    "link_points",
    "colliding_points",
    "penalty_objective_mm2",
    # paths
    "TaskPath",
    "line_path",
    "circle_path",
    "semicircle_path",
    "polyline_path",
    "PathOptions",
    "PathSolution",
    "build_redundancy",
    "solve_path",
    "solve_path_baseline",
    "solve_whole_path",
    "verify_path",
    # scenarios
    "Scenario",
    "load_scenario",
    "load_scenario_text",
    "clutter_options",
    "path_options",
    "build_path_scene",
    "run_scenario",
    "run_paths",
    "bundled_scenario",
    "bundled_scenarios",
    "urdf_dir",
    # errors
    "HyperIkError",
    "InputError",
    "Unsupported",
    "__version__",
]
__version__ = "0.1.0"


def __getattr__(name: str):
    """The runner's entry points, imported on first use (they bring matplotlib and the report)."""
    if name == "run_scenario":
        from drake_hyperik.app._run import run_scenario

        return run_scenario
    if name == "run_paths":
        from drake_hyperik.app._paths import run_paths

        return run_paths
    raise AttributeError(f"module 'drake_hyperik' has no attribute {name!r}")
