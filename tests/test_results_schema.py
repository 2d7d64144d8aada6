"""docs/results.schema.json: every bundled kind of results.json validates against it, and it is strict."""

import copy
import json
from pathlib import Path

import pytest

jsonschema = pytest.importorskip("jsonschema")

ROOT = Path(__file__).resolve().parent.parent
# Built-in and model-file arms; plain IK, multi-start, global search, clutter, paths, poses.
NAMES = [
    "table4_ik",
    "table6_multistart",
    "table7_global",
    "fig12_three_spheres",
    "fig09_line",
    "snake_clutter",
    "arm7_pose",
    "snake_cell",
]


@pytest.fixture(scope="module")
def validator():
    schema = json.loads((ROOT / "docs" / "results.schema.json").read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    from drake_hyperik.app._run import run_scenarios

    out = tmp_path_factory.mktemp("out")
    run_scenarios([ROOT / "scenarios" / f"{n}.yaml" for n in NAMES], out_dir=out, html=False, quick=True, plots=False)
    return {n: json.loads((out / n / "results.json").read_text()) for n in NAMES}


@pytest.mark.parametrize("name", NAMES)
def test_bundled_results_validate(validator, results, name):
    """The results.json of each representative bundled scenario (--quick) is valid under the schema."""
    errors = [f"{list(e.absolute_path)}: {e.message}" for e in validator.iter_errors(results[name])]
    assert not errors, errors[:5]


def test_the_schema_refuses_unknown_keys_and_wrong_types(validator, results):
    """An unknown key in a target entry, a string where a number belongs, or a missing header key is refused."""
    res = results["snake_clutter"]
    for change in (
        lambda r: r["targets"][0].update(checks={}),
        lambda r: r["targets"][0].update(error_mm="0"),
        lambda r: r["arm"].pop("joint_names"),
        lambda r: r["clutter"].update(extra=1),
    ):
        bad = copy.deepcopy(res)
        change(bad)
        assert not validator.is_valid(bad)
