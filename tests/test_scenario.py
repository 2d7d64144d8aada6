"""Scenario files load into typed dataclasses; every mistake names the file, field and value."""

from pathlib import Path

import pytest

from drake_hyperik.errors import InputError
from drake_hyperik.scenario.load import load_scenario, load_scenario_text

SCENARIOS = sorted((Path(__file__).resolve().parent.parent / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_checked_in_scenario_loads(path):
    """Each scenario in scenarios/ loads and describes itself."""
    sc = load_scenario(path)
    assert sc.description
    sc.arm_spec()


@pytest.mark.parametrize(
    "text,field,value",
    [
        ("arm: {modulez: 3}", "arm.modulez", "3"),
        ("arm: {modules: 0}", "arm.modules", "0"),
        ("arm: {link_lengths_mm: [20, -1, 20, 20, 20]}", "arm.link_lengths_mm[1]", "-1"),
        ("targets_mm: [[1, .nan, 2]]", "targets_mm[0][1]", "nan"),
        ("targets_mm: [[1, 2]]", "targets_mm[0]", "[1.0, 2.0]"),
        ("solver: {method: gauss}", "solver.method", "'gauss'"),
        ("solver: {time_budget_s: fast}", "solver.time_budget_s", "'fast'"),
        ("seed: 1.5", "seed", "1.5"),
        ("multistart: {kind: many}", "multistart.kind", "'many'"),
    ],
)
def test_bad_input_names_file_field_and_value(text, field, value):
    """The error message carries the file name, the field path and the bad value."""
    with pytest.raises(InputError) as e:
        load_scenario_text(text, file="bad.yaml")
    msg = str(e.value)
    assert msg.startswith("bad.yaml: ")
    assert f"'{field}'" in msg
    assert value in msg


def test_missing_file_is_an_input_error(tmp_path):
    """A scenario path that does not exist is an InputError naming it."""
    with pytest.raises(InputError) as e:
        load_scenario(tmp_path / "nope.yaml")
    assert "nope.yaml" in str(e.value)


def test_si_conversions():
    """Millimetres and degrees at the edge become metres and radians inside."""
    sc = load_scenario_text(
        "arm: {modules: 2, link_lengths_mm: [10, 20, 30]}\ntargets_mm: [[1, 2, 3]]\nsolver: {tolerance_mm: 0.001}"
    )
    arm = sc.arm_spec()
    assert arm.link_lengths_m == (0.01, 0.02, 0.03)
    assert sc.targets_m().tolist() == [[0.001, 0.002, 0.003]]
    assert sc.ik_options().tolerance_m == pytest.approx(1e-6)
