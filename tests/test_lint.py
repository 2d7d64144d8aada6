"""The code passes the linter, the formatter check and the type checker of pyproject.toml (ruff; mypy, basic mode)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _ruff() -> str:
    ruff = shutil.which("ruff") or str(Path(sys.executable).parent / "ruff")
    if not Path(ruff).exists():
        pytest.fail("ruff is not installed: it is in the test extra (pip install -e '.[test]')")
    return ruff


def test_ruff_finds_nothing():
    """`ruff check` on the package and the tests reports no finding."""
    result = subprocess.run([_ruff(), "check", "drake_hyperik", "tests"], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_ruff_format_changes_nothing():
    """`ruff format --check` finds every file of the package and the tests already formatted."""
    result = subprocess.run(
        [_ruff(), "format", "--check", "drake_hyperik", "tests"], cwd=ROOT, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_mypy_finds_nothing():
    """`mypy` on the package, with the settings of pyproject.toml, reports no error."""
    result = subprocess.run([sys.executable, "-m", "mypy", "drake_hyperik"], cwd=ROOT, capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
