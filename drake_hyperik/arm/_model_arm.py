"""A user's model file (URDF/SDF) as an ``ArmModel``: the same loading path as every arm.

Kept as a thin name for :func:`drake_hyperik.arm._plant.build_model` with a
``ModelFileSpec``; ``ModelFileArmModel`` is ``ArmModel``.
"""

from __future__ import annotations

from collections.abc import Sequence

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.arm._plant import ArmModel, build_model

ModelArm = Arm
ModelFileArmModel = ArmModel


def build_model_from_file(spec: ModelFileSpec, obstacles: Sequence = ()) -> ArmModel:
    """Build the Drake model of the arm in a model file, with ``obstacles`` welded to the world.

    Raises:
        InputError: A mistake in the file or the spec (naming the file and element).
    """
    return build_model(spec, obstacles)
