"""IK programs: every solver reaches the paper's precision, verified by forward kinematics."""

import math

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import PAPER_ARM, ArmSpec, tip_position
from drake_hyperik.arm._plant import build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._program import IkOptions, build_ik
from drake_hyperik.ik._solve import solve_ik


def _targets(n, seed):
    rng = np.random.default_rng(seed)
    return tip_position(PAPER_ARM, rng.uniform(-math.pi, math.pi, (n, 9)))


@pytest.mark.parametrize("solver,count", [("snopt", 60), ("ipopt", 10), ("nelder-mead", 10)])
def test_solvers_reach_random_targets_to_paper_precision(paper_model, solver, count):
    """Each solver reaches random reachable targets with a recomputed error <= 1e-6 mm (typically 1e-12)."""
    options = IkOptions(solver=solver)
    program = build_ik(paper_model, options)
    for i, p in enumerate(_targets(count, 11)):
        r = solve_ik(paper_model, p, options=options, program=program, seed=i)
        assert r.success, r.reason
        # Independent check with the D-H model, not the solver's own figure.
        assert np.linalg.norm(tip_position(PAPER_ARM, r.q) - p) <= 1e-9
        assert r.error_m <= 1e-9


def test_result_json_has_the_documented_fields(paper_model):
    """A result reports joints (rad and wrapped deg), tip (mm), error (mm), solver, time and seed."""
    r = solve_ik(paper_model, [0.018, 0.018, 0.02], options=IkOptions(solver="snopt", history=True), seed=5)
    j = r.to_json()
    for key in (
        "target_mm",
        "success",
        "q_rad",
        "q_deg",
        "tip_mm",
        "error_mm",
        "solve_time_s",
        "solver",
        "solver_requested",
        "seed",
    ):
        assert key in j
    assert j["seed"] == 5
    assert all(-180 < v <= 180 for v in j["q_deg"])
    assert np.allclose(j["tip_mm"], [18, 18, 20], atol=1e-9)
    assert j["iterations"] == len(j["history_mm2"]) > 0


def test_nelder_mead_history_decreases_to_zero(paper_model):
    """The Nelder-Mead convergence history (Fig. 5) ends far below where it starts."""
    r = solve_ik(paper_model, [0.038, 0.035, 0.025], options=IkOptions(solver="nelder-mead", history=True), seed=1)
    h = np.minimum.accumulate(r.history_mm2)
    assert h[-1] < 1e-6 * h[0]


def test_same_seed_same_answer(paper_model):
    """Solving twice with one seed gives the same joints."""
    a = solve_ik(paper_model, [0.028, 0.028, 0.02], seed=3)
    b = solve_ik(paper_model, [0.028, 0.028, 0.02], seed=3)
    assert np.array_equal(a.q, b.q)


def test_unreachable_target_is_reported_with_distance_and_reach(paper_model):
    """A target beyond the reach is 'unreachable', names distance and reach, and gives the closest configuration."""
    r = solve_ik(paper_model, [0.1, 0.0, 0.02], seed=0)
    assert not r.success and r.status == "unreachable"
    assert "100.000 mm" in r.reason and "80.000 mm" in r.reason
    # The closest configuration points at the target: the arm stretched towards it.
    assert r.error_m == pytest.approx(0.02, abs=1e-6)


def test_nearest_mode_returns_a_solution_near_the_seed(paper_model):
    """'nearest' returns a verified solution at least as close to the seed as 'first' does."""
    q_seed = np.full(9, 0.3)
    p = [0.018, 0.018, 0.02]
    first = solve_ik(paper_model, p, options=IkOptions(solve_type="first"), q_seed=q_seed, seed=2)
    nearest = solve_ik(
        paper_model, p, options=IkOptions(solve_type="nearest", time_budget_s=0.05), q_seed=q_seed, seed=2
    )
    assert first.success and nearest.success
    assert np.linalg.norm(nearest.q - q_seed) <= np.linalg.norm(first.q - q_seed) + 1e-9


def test_approach_constraint_holds(paper_model):
    """With an approach constraint the last link points within the angle of the axis."""
    o = IkOptions(approach_axis=(0.0, 0.0, -1.0), approach_angle_rad=math.radians(10))
    r = solve_ik(paper_model, [0.03, 0.02, 0.01], options=o, seed=0)
    assert r.success
    frames_x = paper_model.plant.GetFrameByName("tip")
    paper_model.plant.SetPositions(paper_model.plant_context, r.q)
    x_W = frames_x.CalcPoseInWorld(paper_model.plant_context).rotation().matrix()[:, 0]
    assert math.degrees(math.acos(-x_W[2])) <= 10 + 1e-6


def test_joint_limits_are_respected():
    """With joint limits every returned joint lies within them."""
    lim = math.radians(60)
    arm = ArmSpec(q_lower_rad=(-lim,) * 9, q_upper_rad=(lim,) * 9)
    model = build_model(arm)
    for solver in ("snopt", "nelder-mead"):
        r = solve_ik(model, [0.03, 0.03, 0.03], options=IkOptions(solver=solver), seed=1)
        assert r.success
        assert np.all(np.abs(r.q) <= lim + 1e-9)


@pytest.mark.parametrize("modules", [1, 8])
def test_other_module_counts_solve(modules):
    """Arms of other sizes solve reachable targets too."""
    arm = ArmSpec.uniform(modules)
    model = build_model(arm)
    rng = np.random.default_rng(modules)
    p = tip_position(arm, rng.uniform(-1, 1, arm.num_positions))
    r = solve_ik(model, p, seed=0)
    assert r.success and r.error_m <= 1e-9


def test_bad_options_are_refused():
    """Unknown solvers, bad budgets and an approach axis with Nelder-Mead raise InputError."""
    with pytest.raises(InputError):
        IkOptions(solver="newton-raphson")
    with pytest.raises(InputError):
        IkOptions(time_budget_s=-1)
    with pytest.raises(InputError):
        IkOptions(solver="nelder-mead", approach_axis=(0, 0, 1), approach_angle_rad=0.1)


def test_lm_solver_answers_are_verified_and_refuse_what_they_cannot_honour(paper_model):
    """solver 'lm' (ik.fast) gives FK-verified answers, the true closest configuration, and refuses approach/nearest."""
    import math

    rng = np.random.default_rng(7)
    options = IkOptions(solver="lm")
    for i in range(20):
        p = paper_model.tip_position(rng.uniform(-math.pi, math.pi, 9))
        r = solve_ik(paper_model, p, options=options, seed=i)
        assert r.success and r.solver == "lm"
        assert paper_model.position_error_m(r.q, p) <= 1e-9
    far = solve_ik(paper_model, [0.5, 0.0, 0.0], options=options)
    closest = np.linalg.norm(np.array([0.5, 0.0, 0.0]) - PAPER_ARM.shoulder_m) - PAPER_ARM.reach_m
    assert far.status == "unreachable" and abs(far.error_m - closest) < 1e-6
    with pytest.raises(InputError):
        IkOptions(solver="lm", solve_type="nearest")
    with pytest.raises(InputError):
        IkOptions(solver="lm", approach_axis=(0, 0, -1), approach_angle_rad=0.3)


def test_auto_is_the_default_and_names_the_method_that_solved(paper_model):
    """The default solver is auto: the chain kernel answers a plain position target and the result says so."""
    assert IkOptions().solver == "auto"
    r = solve_ik(paper_model, [0.018, 0.018, 0.02], seed=2)
    j = r.to_json()
    assert r.success and j["solver"] == "lm" and j["solver_requested"] == "auto"
    assert j["joint_limits_respected"] and j["stopped_by"] == "first_verified"


def test_auto_takes_what_the_kernel_cannot_to_the_program(paper_model):
    """auto with an approach axis or nearest mode is solved by the constraint formulation (SNOPT), verified."""
    p = [0.018, 0.018, 0.02]
    r = solve_ik(paper_model, p, options=IkOptions(approach_axis=(0, 0, -1), approach_angle_rad=0.5), seed=1)
    assert r.success and r.solver == "snopt" and r.solver_requested == "auto" and r.checks["approach_holds"]
    r = solve_ik(paper_model, p, options=IkOptions(solve_type="nearest", nearest_attempts=3), seed=1)
    assert r.success and r.solver == "snopt" and r.solver_requested == "auto"


def test_auto_falls_back_when_the_kernel_answer_is_refused(paper_model):
    """An answer the caller's accept refuses sends auto to SNOPT (and the refusal is honoured there too)."""
    calls = []

    def accept(q):
        calls.append(q)
        return len(calls) > 1, {"accepted": len(calls) > 1}

    r = solve_ik(paper_model, [0.018, 0.018, 0.02], seed=3, accept=accept)
    assert r.success and r.solver == "snopt" and r.checks["accepted"]


def test_auto_pose_runs_the_kernel_first(paper_model):
    """solve_pose_ik with the default solver answers by the kernel (solver lm), verified in both errors."""
    from drake_hyperik.ik._pose import PoseTarget, solve_pose_ik

    q = np.full(paper_model.num_positions, 0.2)
    paper_model.plant.SetPositions(paper_model.plant_context, q)
    X = paper_model.tip.CalcPoseInWorld(paper_model.plant_context)
    r = solve_pose_ik(paper_model, PoseTarget(X.translation(), X.rotation()), seed=0)
    assert r.success and r.solver == "lm" and r.solver_requested == "auto"
    r = solve_pose_ik(paper_model, PoseTarget(X.translation(), X.rotation()), options=IkOptions(solver="snopt"))
    assert r.success and r.solver == "snopt"


def test_random_configurations_are_uniform_draws_within_the_limits():
    """random_configurations draws exactly rng.uniform(lower, upper) per joint ([-pi, pi] where a joint has no limit)."""
    from drake_hyperik.ik._solve import random_configurations

    lim = math.radians(50)
    arm = ArmSpec(q_lower_rad=(-lim,) * 8 + (-math.inf,), q_upper_rad=(lim,) * 8 + (math.inf,))
    q = random_configurations(arm, np.random.default_rng(3), 500)
    lo = np.array([-lim] * 8 + [-math.pi])
    hi = np.array([lim] * 8 + [math.pi])
    assert np.array_equal(q, np.random.default_rng(3).uniform(lo, hi, size=(500, 9)))
    assert np.all(q >= lo) and np.all(q < hi)
