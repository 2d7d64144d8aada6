"""Scenario files load into typed dataclasses; every mistake names the file, field and value."""

from pathlib import Path

import pytest

from drake_hyperik.errors import InputError
from drake_hyperik.scenario._load import load_scenario, load_scenario_text

SCENARIOS = sorted((Path(__file__).resolve().parent.parent / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_every_checked_in_scenario_loads(path):
    """Each scenario in scenarios/ loads and describes itself; its arm builds (a model file's or the generated one)."""
    from drake_hyperik.scenario._model import build_scenario_model

    sc = load_scenario(path)
    assert sc.description
    assert build_scenario_model(sc).num_positions >= 1


def test_the_generated_arm_spec_of_a_model_file_scenario_is_refused():
    """Asking a model-file scenario for the generated arm's spec is an error, so no command solves the wrong arm."""
    from drake_hyperik.resources import bundled_scenario

    sc = load_scenario(bundled_scenario("snake_pose"))
    with pytest.raises(InputError, match="arm.model"):
        sc.arm_spec()


@pytest.mark.parametrize(
    "text,field,value",
    [
        ("arm: {modulez: 3}", "arm.modulez", "3"),
        ("arm: {modules: 0}", "arm.modules", "0"),
        ("arm: {link_lengths_mm: [20, -1, 20, 20, 20]}", "arm.link_lengths_mm[1]", "-1"),
        ("targets_mm: [[1, .nan, 2]]", "targets_mm[0][1]", "nan"),
        ("targets_mm: [[1, 2]]", "targets_mm[0]", "[1.0, 2.0]"),
        ("solver: {name: gauss}", "solver.name", "'gauss'"),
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


@pytest.mark.parametrize(
    "text,field",
    [
        ("expect: [{target: 1, outcome: infeasible}]", "expect[0].target"),
        ("expect: [{target: 0, outcome: solved}]", "expect[0].outcome"),
        ("expect: [{outcome: infeasible}]", "expect[0]"),
        ("expect: [{target: 0, pose: 0, outcome: infeasible}]", "expect[0]"),
        ("expect: [{pose: 0, outcome: infeasible}]", "expect[0].pose"),
        ("expect: [{path: nowhere, outcome: not_solved}]", "expect[0].path"),
        ("expect: [{target: 0, outcome: infeasible}, {target: 0, outcome: unreachable}]", "expect[1]"),
        ("expect: [{target: 0, outcome: infeasible, note: x}]", "expect[0].note"),
    ],
)
def test_bad_expectations_name_the_field(text, field):
    """An expect entry naming nothing, a missing target, pose or path, an unknown outcome or a repeat is refused by field."""
    with pytest.raises(InputError) as e:
        load_scenario_text("targets_mm: [[18, 18, 20]]\n" + text, file="bad.yaml")
    assert f"'{field}'" in str(e.value)


def test_expectations_load_beside_existing_fields():
    """A scenario without expect loads as before; expect names a target, a pose or a path with its outcome."""
    assert load_scenario_text("targets_mm: [[18, 18, 20]]").expect == []
    sc = load_scenario_text(
        "targets_mm: [[18, 18, 20]]\n"
        "paths: [{name: up, kind: line, points_mm: [[40, 0, 40], [40, 0, 50]]}]\n"
        "expect: [{target: 0, outcome: unreachable, why: far}, {path: up, outcome: not_solved}]"
    )
    assert [(e.target, e.path, e.outcome, e.why) for e in sc.expect] == [
        (0, "", "unreachable", "far"),
        (None, "up", "not_solved", ""),
    ]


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


def test_scalars_follow_yaml_1_2():
    """Numbers and booleans are read as YAML 1.2 says (1e-6 a number, 010 ten, `on` a string, not True)."""
    sc = load_scenario_text(
        "description: on\n"
        "targets_mm: [[1e-6, .5, 1E1], [010, 0x10, -2.5e+1]]\n"
        "solver: {tolerance_mm: 1e-6, history: false}\n"
        "obstacles: [{name: no, kind: sphere, radius_mm: 3, position_mm: [100, 0, 0]}]\n"
    )
    assert sc.description == "on" and sc.obstacles[0].name == "no"
    assert sc.targets_mm == [[1e-6, 0.5, 10.0], [10.0, 16.0, -25.0]]
    assert sc.solver.tolerance_mm == 1e-6 and sc.solver.history is False
    with pytest.raises(InputError, match=r"field 'solver.history': 'yes' must be true or false"):
        load_scenario_text("solver: {history: yes}", file="bad.yaml")


def test_limits_are_refused_up_front_naming_the_limit():
    """Module counts, waypoints, starts, obstacle sizes and link points beyond the documented limits are refused."""
    import drake_hyperik.scenario._validate as limits

    cases = [
        (f"arm: {{modules: {limits.MAX_MODULES + 1}}}", "arm.modules", str(limits.MAX_MODULES)),
        (
            "paths: [{name: l, kind: line, points_mm: [[18, 18, 20], [20, 18, 20]], waypoints: 100001}]",
            "paths[0].waypoints",
            f"{limits.MAX_WAYPOINTS:,}",
        ),
        ("multistart: {starts: 10001}", "multistart.starts", f"{limits.MAX_STARTS:,}"),
        (
            "obstacles: [{name: b, kind: box, size_mm: [10, 2000, 10]}]",
            "obstacles[0].size_mm[1]",
            f"{limits.MAX_OBSTACLE_MM:g} mm",
        ),
        (
            "collision: {link_model: cylinder, circle_points: 100000}\n"
            "obstacles: [{name: s, kind: sphere, radius_mm: 3, position_mm: [100, 0, 0]}]",
            "collision.circle_points",
            f"{limits.MAX_LINK_POINTS:,}",
        ),
    ]
    for text, field, limit in cases:
        with pytest.raises(InputError) as e:
            load_scenario_text(text, file="big.yaml")
        assert f"'{field}'" in str(e.value) and limit in str(e.value), str(e.value)


@pytest.mark.parametrize(
    "text,field",
    [
        ("multistart: {starts_sweep: [10, 20]}", "multistart.starts_sweep"),
        ("multistart: {kind: multistart, starts_sweep: [" + ", ".join(["2"] * 21) + "]}", "multistart.starts_sweep"),
        (
            "obstacles: [{name: s, kind: sphere, radius_mm: 3, position_mm: [100, 0, 0]}]\nsolver: {name: lm}",
            "solver.name",
        ),
        (
            "obstacles: [{name: s, kind: sphere, radius_mm: 3, position_mm: [100, 0, 0]}]\n"
            "solver: {name: nelder-mead, approach_axis: [0, 0, 1], approach_angle_deg: 30}",
            "solver.name",
        ),
    ],
)
def test_options_the_solvers_would_not_honour_are_refused(text, field):
    """An option the chosen solver would ignore (a sweep without multi-start, a seed with obstacles) is an error."""
    with pytest.raises(InputError) as e:
        load_scenario_text(text, file="x.yaml")
    assert f"'{field}'" in str(e.value)


def test_multistart_among_obstacles_keeps_verified_collision_free_solutions(tmp_path):
    """A global search among obstacles keeps distinct solutions, each collision free by exact distance >= the clearance."""
    from drake_hyperik.app._run import run_scenario

    sc = load_scenario_text(
        "obstacles: [{name: s, kind: sphere, radius_mm: 8, position_mm: [30, 0, 40]}]\n"
        "targets_mm: [[18, 18, 20]]\nmultistart: {kind: global, starts: 10}\n",
        file="x.yaml",
    )
    res = run_scenario(sc, name="x", out_dir=tmp_path, html=False, quick=True, plots=False)
    sols = res["multistart"][0]["solutions"]
    assert len(sols) >= 2
    for s in sols:
        assert s["error_mm"] <= 1e-6 and s["collision_free"] and s["clearance_holds"]
        assert s["min_distance_mm"] >= res["clutter"]["clearance_mm"] - 1e-6


def test_path_option_errors_name_the_section_the_user_wrote():
    """A bad clearance or resolution used by paths is reported at its own field, in mm or degrees."""
    line = "paths: [{name: l, kind: line, points_mm: [[18, 18, 20], [20, 18, 20]]PLUS}]\n"
    cases = [
        (line.replace("PLUS", "") + "collision: {clearance_mm: -1}", "field 'collision.clearance_mm': -1.0"),
        (line.replace("PLUS", ", sample_resolution_deg: 1e-9"), "field 'paths[0].sample_resolution_deg': 1e-09"),
    ]
    for text, expected in cases:
        with pytest.raises(InputError) as e:
            load_scenario_text(text, file="x.yaml")
        assert expected in str(e.value), str(e.value)


@pytest.mark.parametrize(
    "solver",
    [
        "{solve_type: nearest, q_seed_deg: [0, 30, 0, 30, 0, 30, 0, 30, 0]}",
        "{approach_axis: [0, 0, -1], approach_angle_deg: 40}",
    ],
)
def test_clutter_scenarios_take_what_the_clutter_solvers_honour(solver):
    """With obstacles, nearest with a seed and an approach constraint load (the constraint formulation honours them)."""
    sc = load_scenario_text(
        "obstacles: [{name: s, kind: sphere, radius_mm: 3, position_mm: [100, 0, 0]}]\n"
        f"targets_mm: [[30, 0, 30]]\nsolver: {solver}\n",
        file="x.yaml",
    )
    assert sc.obstacles and sc.targets_mm
