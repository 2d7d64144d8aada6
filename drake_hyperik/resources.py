"""The data folders shipped with the package: bundled scenarios and URDF models.

In the repository they live at the top level (``scenarios/``, ``urdf/``);
``pyproject.toml`` maps them into the package as ``drake_hyperik.data.*`` so a
wheel carries them, and they are read here with ``importlib.resources``.  A
plain source checkout on ``PYTHONPATH`` (no install) falls back to the
repository folders.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

__all__ = ["scenario_dir", "urdf_dir", "bundled_scenario", "bundled_scenarios"]

_REPO = Path(__file__).resolve().parent.parent


def _data_dir(name: str) -> Path:
    # Installed (wheel): drake_hyperik/data/<name>; editable install or source
    # checkout: the repository's top-level folder.
    packaged = Path(str(importlib.resources.files("drake_hyperik"))) / "data" / name
    return packaged if packaged.is_dir() else _REPO / name


def scenario_dir() -> Path:
    """The folder of the bundled scenario files (``*.yaml``)."""
    return _data_dir("scenarios")


def urdf_dir() -> Path:
    """The folder of the bundled URDF models."""
    return _data_dir("urdf")


def bundled_scenarios() -> list[Path]:
    """Every bundled scenario file, sorted by name."""
    return sorted(scenario_dir().glob("*.yaml"))


def bundled_scenario(name: str) -> Path:
    """The bundled scenario file called ``name`` (without ``.yaml``)."""
    return scenario_dir() / f"{name}.yaml"
