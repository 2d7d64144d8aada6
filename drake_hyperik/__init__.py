"""drake_hyperik: IK and redundancy resolution of hyper-redundant arms with universal joints, on Drake.

The package is laid out by stage of the data flow, each folder one stage:
``scenario`` (files, in mm and degrees) -> ``arm`` and ``scene`` (the model:
plant, obstacles, bounding boxes) -> ``ik`` and ``paths`` (programs and their
solves) -> verification (``scene.verify``, ``paths.verify``) -> ``report``;
``bench`` and ``app`` sit on top.  The names below are the public API::

    from drake_hyperik import PAPER_ARM, build_model, build_ik, solve_ik
    model = build_model(PAPER_ARM)
    result = solve_ik(model, [0.018, 0.018, 0.020], program=build_ik(model))
    assert result.success  # verified by Drake forward kinematics
"""

from drake_hyperik.arm.kinematics import PAPER_ARM, ArmSpec
from drake_hyperik.arm.model_arm import build_model_from_file
from drake_hyperik.arm.model_file import ModelFileSpec
from drake_hyperik.arm.plant import ArmModel, build_model
from drake_hyperik.errors import HyperIkError, InputError, Unsupported
from drake_hyperik.ik.batch import solve_ik_batch
from drake_hyperik.ik.clutter import ClutterOptions, build_clutter
from drake_hyperik.ik.multistart import MultiStartOptions, global_search, multistart
from drake_hyperik.ik.pose import PoseTarget, solve_pose_ik
from drake_hyperik.ik.program import IkOptions, build_ik
from drake_hyperik.ik.result import IkResult
from drake_hyperik.ik.solve import solve_ik
from drake_hyperik.paths.options import PathOptions
from drake_hyperik.paths.redundancy import solve_path
from drake_hyperik.paths.tasks import circle_path, line_path, semicircle_path
from drake_hyperik.scenario.load import load_scenario
from drake_hyperik.scene.obstacles import build_scene

__all__ = [
    "ArmSpec",
    "PAPER_ARM",
    "ArmModel",
    "build_model",
    "ModelFileSpec",
    "build_model_from_file",
    "IkOptions",
    "IkResult",
    "build_ik",
    "solve_ik",
    "solve_ik_batch",
    "PoseTarget",
    "solve_pose_ik",
    "MultiStartOptions",
    "multistart",
    "global_search",
    "build_scene",
    "ClutterOptions",
    "build_clutter",
    "PathOptions",
    "line_path",
    "circle_path",
    "semicircle_path",
    "solve_path",
    "load_scenario",
    "HyperIkError",
    "InputError",
    "Unsupported",
    "__version__",
]
__version__ = "0.1.0"
