"""Arm models: the paper's D-H arm and arms loaded from URDF/SDF files.

TRANSITIONAL SHIM (branch wt-model only): this package shadows the legacy
module ``drake_hyperik/arm.py``, so it loads that file and re-exports its
names, keeping ``from drake_hyperik.arm import ArmSpec`` working.  Replace
this file with the reorganised package's ``__init__`` when integrating.
"""

import importlib.util as _importlib_util
import sys as _sys
from pathlib import Path as _Path

_LEGACY = _Path(__file__).resolve().parent.parent / "arm.py"
if _LEGACY.is_file():
    _spec = _importlib_util.spec_from_file_location("drake_hyperik._arm_legacy", _LEGACY)
    _legacy = _importlib_util.module_from_spec(_spec)
    _sys.modules[_spec.name] = _legacy
    _spec.loader.exec_module(_legacy)
    globals().update({k: v for k, v in vars(_legacy).items() if not k.startswith("__")})
    __all__ = list(getattr(_legacy, "__all__", []))
