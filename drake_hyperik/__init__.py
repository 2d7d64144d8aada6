"""drake_hyperik: IK and redundancy resolution of hyper-redundant arms with universal joints, on Drake.

Data flow: scenario (``scenario``) -> model (``arm``, ``urdf``, ``model``) ->
program (``ik``, ``multistart``) -> solve -> verify -> report (``report``,
``viewer``, ``run``).
"""

from drake_hyperik.arm.kinematics import PAPER_ARM, ArmSpec
from drake_hyperik.errors import HyperIkError, InputError, NoSolutionFound

__all__ = ["ArmSpec", "PAPER_ARM", "HyperIkError", "InputError", "NoSolutionFound", "__version__"]
__version__ = "0.1.0"
