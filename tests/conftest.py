"""Shared fixtures: the paper's arm model, built once per session."""

import pytest

from drake_hyperik.arm.kinematics import PAPER_ARM
from drake_hyperik.arm.plant import build_model


@pytest.fixture(scope="session")
def paper_model():
    return build_model(PAPER_ARM)
