"""IK among obstacles: both formulations verified, the constraint one solving whatever the penalty one does."""

import dataclasses
import json

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.arm._plant import build_model
from drake_hyperik.bench._clutter import paper_scene_files, solve_scene
from drake_hyperik.bench._compare import compare_main
from drake_hyperik.errors import InputError
from drake_hyperik.ik._clutter import ClutterOptions, build_clutter
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import solve_ik
from drake_hyperik.scenario._load import load_scenario
from drake_hyperik.scenario._options import clutter_options
from drake_hyperik.scenario._schema import ObstacleConfig
from drake_hyperik.scene._obstacles import build_scene
from drake_hyperik.scene._points import penalty_objective_mm2
from drake_hyperik.scene._verify import CollisionVerifier

SCENES = {p.stem: p for p in paper_scene_files()}


@pytest.fixture(scope="module")
def paper_results():
    """Per paper scene and method: the results of one seed (the penalty method: its default 8 solves at most)."""
    out = {}
    for name, path in SCENES.items():
        sc = load_scenario(path)
        out[name] = {m: solve_scene(sc, formulation=m) for m in ("constraint", "penalty")}
    return out


def test_paper_scene_files_exist_and_have_obstacles():
    """Each of the seven paper scenes (Figs. 12-17) is a scenario with obstacles and targets."""
    assert len(SCENES) == 7
    for path in SCENES.values():
        sc = load_scenario(path)
        assert sc.obstacles and sc.targets_mm


def test_constraint_solutions_are_verified_collision_free(paper_results):
    """Every constraint-formulation answer reaches its target and is collision free by exact distances."""
    for name, by_method in paper_results.items():
        sc = load_scenario(SCENES[name])
        verifier = CollisionVerifier(sc.arm_spec(), build_scene(sc.obstacles))
        for r in by_method["constraint"]:
            assert r.success, (name, r.reason)
            assert r.error_m <= 1e-9
            report = verifier.check(r.q)  # recomputed here, not trusted from the result
            assert report.collision_free and report.min_distance_m >= 0.5e-3 - 1e-6, (name, report)
            assert r.checks["collision_free"] and r.checks["clearance_constraint_holds"]


def test_constraint_solves_every_scene_the_penalty_method_solves(paper_results):
    """The scenes the penalty method solves (all targets verified) are a subset of the constraint's."""
    solved = {
        m: {n for n, res in paper_results.items() if all(r.success for r in res[m])} for m in ("constraint", "penalty")
    }
    assert solved["penalty"] <= solved["constraint"]
    assert solved["constraint"] == set(SCENES)


def test_penalty_successes_are_verified_too(paper_results):
    """A penalty-method success is collision free by exact distances and has no link point in a box."""
    for name, by_method in paper_results.items():
        for r in by_method["penalty"]:
            if r.success:
                assert r.checks["collision_free"] and r.checks["min_distance_mm"] >= 0
                assert r.checks["points_in_boxes"] == 0
            else:
                assert r.status in ("not_solved", "not_converged") and r.reason


@pytest.mark.parametrize("name", sorted(SCENES))
def test_each_paper_scene_is_a_real_test(name):
    """Some obstacle-free IK solutions of each scene's targets collide with its obstacles."""
    sc = load_scenario(SCENES[name])
    arm = sc.arm_spec()
    model = build_model(arm)
    program = build_ik(model, IkOptions())
    verifier = CollisionVerifier(arm, build_scene(sc.obstacles))
    colliding = 0
    for p in sc.targets_m():
        for seed in range(6):
            r = solve_ik(model, p, program=program, seed=seed)
            assert r.success
            colliding += not verifier.check(r.q).collision_free
    assert colliding >= 2


def test_penalty_program_cost_is_eq6():
    """The Nelder-Mead program's cost is Eq. (6) with the scene's boxes and the paper's point model."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[30, 0, 22], radius_mm=4)])
    problem = build_clutter(PAPER_ARM, scene, ClutterOptions(formulation="penalty", solver="nelder-mead"))
    prog = problem.penalty_program
    prog.target_m = np.array([0.05, 0.01, 0.03])
    q = np.zeros(PAPER_ARM.num_positions)
    lo, hi = scene.box_bounds_m()
    want = penalty_objective_mm2(PAPER_ARM, q, prog.target_m, lo, hi)
    assert want > 100  # link 3 passes through the ball's box
    assert prog.value(q) == pytest.approx(float(want))
    (binding,) = prog.prog.GetAllCosts()
    assert float(prog.prog.EvalBinding(binding, q)[0]) == pytest.approx(float(want))


def test_constraint_program_has_the_distance_constraint():
    """The constraint formulation adds one minimum-distance constraint with the clearance as its bound."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[30, 0, 40], radius_mm=4)])
    problem = build_clutter(PAPER_ARM, scene, ClutterOptions(clearance_m=1e-3))
    ev = problem.distance_binding.evaluator()
    assert ev.distance_bound() == pytest.approx(1e-3)
    assert [ob.name for ob in problem.model.obstacles] == ["ball#box"]


def test_exact_shapes_reach_a_target_inside_a_box_but_outside_the_shape():
    """A target in a sphere's box corner is infeasible with boxes (with the reason) and solved with exact shapes."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[40, 0, 30], radius_mm=8)])
    target = np.array([0.0335, 0.0065, 0.0235])  # in the box's corner, 3.26 mm outside the sphere
    assert scene.boxes_containing(target) and not scene.parts_containing(target, margin_m=1e-3)
    boxed = build_clutter(PAPER_ARM, scene, ClutterOptions()).solve(target, seed=1)
    assert boxed.status == "infeasible" and "bounding box of ball" in boxed.reason
    exact = build_clutter(PAPER_ARM, scene, ClutterOptions(geometry="exact")).solve(target, seed=1)
    assert exact.success and exact.checks["collision_free"]
    assert exact.checks["min_distance_mm"] >= 0.5 - 1e-3


def test_target_inside_an_obstacle_is_infeasible_and_the_scene_goes_on():
    """A target inside an obstacle is reported infeasible with the reason; the next target is still solved."""
    sc = load_scenario(SCENES["fig12_three_spheres"])
    sc.targets_mm = [[14, 14, 27], [14, 14, 14]]  # the first is the centre of sphere 'above'
    for method in ("constraint", "penalty"):
        first, second = solve_scene(sc, formulation=method)
        assert first.status == "infeasible" and "inside obstacle above" in first.reason
        assert not first.success and first.to_json()["status"] == "infeasible"
        if method == "constraint":
            assert second.success


def test_self_collision_option_keeps_links_apart():
    """With self_collision on, non-adjacent links of the answer stay the clearance apart."""
    scene = build_scene([ObstacleConfig(name="ball", kind="sphere", position_mm=[20, 20, 40], radius_mm=5)])
    problem = build_clutter(PAPER_ARM, scene, ClutterOptions(self_collision=True, clearance_m=1e-3))
    r = problem.solve(np.array([0.005, 0.005, 0.025]), seed=3)  # close to the base: the arm must fold
    assert r.success
    query = problem.model.query_object(r.q)
    inspector = query.inspector()
    plant = problem.model.plant
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(0.01):
        bodies = [plant.GetBodyFromFrameId(inspector.GetFrameId(g)).name() for g in (pair.id_A, pair.id_B)]
        if all(b.startswith("link") for b in bodies):
            assert abs(int(bodies[0][4:]) - int(bodies[1][4:])) >= 2
            assert pair.distance >= 1e-3 - 1e-6


def test_bad_clutter_options_are_input_errors():
    """Unknown formulations, mismatched solvers, and a clearance <= 0 raise InputError naming the field."""
    with pytest.raises(InputError, match="formulation"):
        ClutterOptions(formulation="magic")
    with pytest.raises(InputError, match="solver"):
        ClutterOptions(formulation="penalty", solver="snopt")
    with pytest.raises(InputError, match="clearance_m"):
        ClutterOptions(clearance_m=0.0)
    sc = load_scenario(SCENES["fig15_cylinder_links"])
    assert clutter_options(sc, formulation="penalty").point_model.link_model == "cylinder"
    assert dataclasses.replace(clutter_options(sc), solver="ipopt").solver == "ipopt"


def test_compare_writes_a_markdown_table(tmp_path):
    """hyperik compare writes one row per method with the verified rate for each scene."""
    status = compare_main([SCENES["fig12_three_spheres"]], seeds=1, out_dir=tmp_path)
    assert status == 0
    md = (tmp_path / "compare.md").read_text()
    rows = [ln for ln in md.splitlines() if ln.startswith("| fig12_three_spheres")]
    assert [r.split("|")[3].strip() for r in rows] == ["nelder-mead", "snopt", "ipopt"]
    assert all(r.split("|")[4].strip().endswith("/1") for r in rows)
    assert "1/1" in rows[1].split("|")[4]


def test_run_records_collision_figures_and_reports_infeasible_targets(tmp_path, capsys):
    """`hyperik run` on a scene writes min_distance_mm, collision_free and pairs per target; an infeasible one goes on."""
    from drake_hyperik.app._cli import main

    text = (
        SCENES["fig12_three_spheres"]
        .read_text()
        .replace("targets_mm:\n  - [14, 14, 14]", "targets_mm:\n  - [27, 14, 14]\n  - [14, 14, 14]")
    )
    assert "[27, 14, 14]" in text
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-html"]) == 1  # one infeasible target
    res = json.loads((tmp_path / "out" / "scene" / "results.json").read_text())
    first, second = res["targets"]
    assert first["status"] == "infeasible" and "beyond_x" in first["reason"]
    assert second["success"] and second["collision_free"] and second["min_distance_mm"] >= 0.5 - 1e-6
    assert second["colliding_pairs"] == []
    assert [b["part"] for ob in res["obstacles"] for b in ob["boxes_mm"]] == ["above", "beyond_x", "beyond_y"]
    assert (tmp_path / "out" / "scene" / "configurations.png").exists()


def test_bad_obstacle_file_exits_2_naming_file_obstacle_and_field(tmp_path, capsys):
    """A scenario with an unknown obstacle type makes `hyperik run` exit 2 with file, obstacle and field."""
    from drake_hyperik.app._cli import main

    path = tmp_path / "bad.yaml"
    path.write_text(
        "obstacles:\n  - {name: a, kind: sphere, radius_mm: 2, position_mm: [30, 0, 30]}\n"
        "  - {name: b, kind: torus, radius_mm: 2}\ntargets_mm: [[40, 0, 20]]\n"
    )
    assert main(["run", str(path), "--out", str(tmp_path / "out"), "--no-html"]) == 2
    out = capsys.readouterr()
    msg = out.out + out.err
    assert "bad.yaml" in msg and "obstacles[1].kind" in msg and "torus" in msg and "Traceback" not in msg


def test_unverifiable_pose_stops_when_its_attempts_stop_making_progress():
    """A pose whose every solution cuts the ball ends stalled, well before max_attempts, its reason naming the clearance."""
    from drake_hyperik.ik._pose_target import PoseTarget
    from drake_hyperik.resources import bundled_scenario

    sc = load_scenario(bundled_scenario("snake_cell"))
    problem = build_clutter(sc.load_arm(), build_scene(sc.obstacles), clutter_options(sc))
    target = PoseTarget.from_mm_deg([60, 20, 16.0], [0, 0, 0])  # the tool 1 mm above the ball, its link inside it
    r = problem.solve_pose(target, seed=1)
    assert not r.success and r.status == "not_solved"
    assert r.checks["stopped_by"] == "stalled"
    assert r.attempts < problem.options.max_attempts
    assert "ball" in r.reason and "0.5 mm clearance asked" in r.reason
    again = problem.solve_pose(target, seed=1)
    assert again.attempts == r.attempts and again.reason.split("(")[0] == r.reason.split("(")[0]


@pytest.mark.parametrize("cap", [1, 300])
def test_attempts_at_cap_counts_the_solves_the_iteration_cap_stopped(cap, monkeypatch):
    """``checks["attempts_at_cap"]`` is the number of the restarts' SNOPT solves that ended at the iteration cap (all of them at a 1-iteration cap)."""
    from pydrake.solvers import SolutionResult

    import drake_hyperik.ik._program as program
    from drake_hyperik.resources import bundled_scenario

    sc = load_scenario(bundled_scenario("fig13_mixed"))
    options = dataclasses.replace(
        clutter_options(sc), max_attempts=10, stall_attempts=2, time_budget_s=3600.0, max_solver_iterations=cap
    )
    problem = build_clutter(sc.load_arm(), build_scene(sc.obstacles), options)
    ends = []
    solve_once = program.IkProgram.solve_once

    def recorded(self, q_start):
        q, result, history = solve_once(self, q_start)
        ends.append(result.get_solution_result())
        return q, result, history

    monkeypatch.setattr(program.IkProgram, "solve_once", recorded)
    r = problem.solve(np.array([0.080, 0.0, 0.020]), seed=0)  # full reach: the straight arm crosses the post
    assert not r.success and len(ends) == r.attempts >= 3
    assert r.checks["attempts_at_cap"] == sum(e == SolutionResult.kIterationLimit for e in ends)
    if cap == 1:
        assert r.checks["attempts_at_cap"] == r.attempts
