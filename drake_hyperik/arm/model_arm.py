"""A user's model file (URDF/SDF) as an ``ArmModel``: the same loading path as every arm.

Kept as a thin name for :func:`drake_hyperik.arm.plant.build_model` with a
``ModelFileSpec``; ``ModelFileArmModel`` is ``ArmModel``.
"""

from __future__ import annotations

from collections.abc import Sequence

from drake_hyperik.arm.arm import Arm
from drake_hyperik.arm.model_file import ModelFileSpec
from drake_hyperik.arm.plant import TIP_FRAME, ArmModel, build_model

__all__ = ["ModelArm", "ModelFileArmModel", "build_model_from_file", "TIP_FRAME"]

ModelArm = Arm
ModelFileArmModel = ArmModel


def build_model_from_file(spec: ModelFileSpec, obstacles: Sequence = ()) -> ArmModel:
    """Build the Drake model of the arm in a model file, with ``obstacles`` welded to the world.

    Raises:
        InputError: A mistake in the file or the spec (naming the file and element).
    """
    return build_model(spec, obstacles)
