"""Redundancy resolution along task-space paths (paper Sect. 2.3, Eqs. 7-9; Sect. 3.2, 3.3).

At waypoint k the arm moves as little as it can from the previous waypoint:

    minimise  f = sum_j (theta_prev_j - theta_j)^2          (Eq. 7)
    subject to  g = ||E(theta) - P_k||^2 = 0                 (Eq. 8)

``theta_prev`` is the previous waypoint's answer (the home configuration for the
first).  The program is one ``InverseKinematics`` with a position constraint
E(theta) = P_k (Eq. 8 as three equalities, which SQP handles better than the
squared norm) and the quadratic cost of Eq. 7; it is built once per path and
re-targeted per waypoint, then solved by SQP (SNOPT, the paper's Sect. 2.4.3) or
IPOPT, warm-started from ``theta_prev``.

With obstacles two formulations run side by side:

* ``constraint``: a minimum-distance lower bound on exact SceneGraph distances
  (``MinimumDistanceLowerBoundConstraint``), the same as the obstacle work;
* ``penalty``: the paper's Eq. (9), a fixed penalty of 1000 added to f for each
  link point inside an obstacle's bounding box (Sect. 2.2, Table 2).

The baseline "no redundancy resolution" is the paper's: plain IK (Eq. 5, by
Nelder-Mead as in Sect. 2.4.1) at each waypoint from a fresh, seeded random
start.  Beyond the paper, ``whole_path.solve_whole_path`` optimises all
waypoints at once (sum_k ||q_{k+1} - q_k||^2 under every waypoint's
constraints), warm-started from the sequential answer, and ``verify_path``
samples the joint-space segments between waypoints for exact clearance and for
the end-effector's deviation from the task path.

SI units inside (m, rad); ``PathSolution.to_json`` reports mm and degrees.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from pydrake.autodiffutils import AutoDiffXd
from pydrake.multibody.inverse_kinematics import InverseKinematics

from drake_hyperik.arm import ArmSpec, ee_position, wrap_angle
from drake_hyperik.collision import LinkPointModel, colliding_points
from drake_hyperik.errors import InputError
from drake_hyperik.ik import SOLVERS, IkOptions, build_ik, make_gradient_solver, polish, random_configurations, solve_ik
from drake_hyperik.model import ArmModel
from drake_hyperik.obstacles import Scene
from drake_hyperik.paths import TaskPath
from drake_hyperik.verify import CollisionVerifier

__all__ = [
    "PATH_SOLVERS",
    "WHOLE_PATH_SOLVERS",
    "FORMULATIONS",
    "PathOptions",
    "PathSolution",
    "ObstacleCheck",
    "RedundancyProgram",
    "build_redundancy",
    "solve_path",
    "solve_path_baseline",
    "verify_path",
    "joint_motion",
    "bench_paths",
]

PATH_SOLVERS = ("snopt", "ipopt")
WHOLE_PATH_SOLVERS = ("newton", "ipopt", "snopt")
FORMULATIONS = ("constraint", "penalty")
_MM = 1e-3
PAPER_PENALTY = 1000.0  # Eq. (9), Sect. 2.3


@dataclasses.dataclass
class PathOptions:
    """Settings of redundancy resolution along a path (SI).

    Attributes:
        solver: ``snopt`` (SQP, the paper's) or ``ipopt``.
        formulation: With obstacles, ``constraint`` (minimum-distance lower
            bound) or ``penalty`` (Eq. 9).
        tolerance_m: Largest verified position error counted as reached.
        min_clearance_m: Lower bound on the exact distance to every obstacle
            (constraint formulation) at each waypoint.
        influence_m: Obstacle pairs farther than ``min_clearance_m + influence_m``
            are ignored by the distance constraint.
        penalty: Penalty per colliding link point (Eq. 9).
        retries: Seeded restarts of a waypoint whose warm start fails.
        penalty_retries: Restarts in the penalty formulation (its SQP sees no
            gradient of the penalty, so restarts are its only way out).
        sample_resolution_rad: Largest joint change between two samples of a
            joint-space segment in ``verify_path``.
        baseline_solver: Solver of the baseline's plain IK: ``nelder-mead``
            minimises the paper's Eq. 5 (the default); ``snopt`` / ``ipopt``
            solve the constraint form of the same IK (faster).
        baseline_time_budget_s: Time budget of each baseline waypoint.
        whole_path_solver: Solver of the whole-path program: ``newton`` (the
            default; a structured Newton method, see ``whole_path``), ``ipopt``
            or ``snopt`` (on 900 variables their quasi-Newton Hessians need
            thousands of iterations: seconds to minutes).
        whole_path_max_iterations: Iteration cap of the whole-path solve.
    """

    solver: str = "snopt"
    formulation: str = "constraint"
    tolerance_m: float = 1e-9
    min_clearance_m: float = 0.5e-3
    influence_m: float = 10e-3
    penalty: float = PAPER_PENALTY
    retries: int = 30
    penalty_retries: int = 5
    sample_resolution_rad: float = math.radians(1.0)
    baseline_solver: str = "nelder-mead"
    baseline_time_budget_s: float = 1.0
    whole_path_solver: str = "newton"
    whole_path_max_iterations: int = 3000

    def __post_init__(self):
        if self.solver not in PATH_SOLVERS:
            raise InputError("solver", self.solver, f"is not one of {list(PATH_SOLVERS)}")
        if self.formulation not in FORMULATIONS:
            raise InputError("formulation", self.formulation, f"is not one of {list(FORMULATIONS)}")
        for name in ("tolerance_m", "min_clearance_m", "influence_m", "sample_resolution_rad"):
            v = getattr(self, name)
            if not math.isfinite(v) or v <= 0:
                raise InputError(name, v, "must be finite and > 0")
        if self.whole_path_solver not in WHOLE_PATH_SOLVERS:
            raise InputError("whole_path_solver", self.whole_path_solver,
                             f"is not one of {list(WHOLE_PATH_SOLVERS)}")
        if self.baseline_solver not in SOLVERS:
            raise InputError("baseline_solver", self.baseline_solver, f"is not one of {list(SOLVERS)}")
        if self.retries < 0:
            raise InputError("retries", self.retries, "must be >= 0")


class ObstacleCheck:
    """The two collision tests of a scene: exact clearance and the paper's point test.

    ``clearance_m(q)`` is the least exact signed distance between a link and a
    true solid (``verify.CollisionVerifier``: SceneGraph, link-link pairs left
    out; negative is penetration); ``colliding_points(q)`` counts the (link
    point, bounding box) pairs of Table 2 (``collision.colliding_points``), the
    count Eq. (9) penalises.

    Args:
        arm: The arm.
        scene: The obstacles (``obstacles.build_scene``).
        point_model: The paper's link points (default: 20 on a 20 mm link).
    """

    def __init__(self, arm: ArmSpec, scene: Scene, point_model: LinkPointModel = LinkPointModel()):
        self.arm = arm
        self.scene = scene
        self.point_model = point_model
        self.verifier = CollisionVerifier(arm, scene, point_model=point_model)
        self.lower_m, self.upper_m = scene.box_bounds_m()

    @property
    def has_obstacles(self) -> bool:
        return bool(self.scene.parts)

    def clearance_m(self, q: np.ndarray) -> float:
        """Least exact distance (m) from a link to a true solid at ``q`` (inf: none)."""
        d = [t[2] for t in self.verifier.distances(np.asarray(q, dtype=float))]
        return min(d) if d else math.inf

    def colliding_points(self, q: np.ndarray) -> np.ndarray:
        """(link point, bounding box) pairs in collision (Table 2), per configuration."""
        return colliding_points(self.arm, q, self.lower_m, self.upper_m, self.point_model)


def _make_solver(name: str, max_iterations: int | None = None):
    """SNOPT or IPOPT for the path programs (IPOPT looser when capped)."""
    if name not in PATH_SOLVERS:
        raise InputError("solver", name, f"is not one of {list(PATH_SOLVERS)}")
    return make_gradient_solver(name, max_iterations=max_iterations,
                                ipopt_tol=1e-10 if max_iterations is None else 1e-7)


class RedundancyProgram:
    """Eqs. (7)-(8) (or (9)) for one arm model, built once and re-targeted per waypoint.

    Build it with ``build_redundancy``.  ``prog`` is the ``MathematicalProgram``,
    ``q`` its decision variables, ``position_binding`` the position equality
    E(q) = P (Eq. 8), ``cost_binding`` the cost sum_j (q_prev_j - q_j)^2 (Eq. 7),
    ``distance_binding`` the minimum-distance constraint (constraint formulation
    with obstacles) and ``penalty_binding`` the Eq. (9) penalty (penalty
    formulation with obstacles).
    """

    def __init__(self, model: ArmModel, options: PathOptions, check: ObstacleCheck | None = None):
        self.model = model
        self.options = options
        self.check = check
        plant = model.plant
        self.ik = InverseKinematics(plant, model.plant_context, with_joint_limits=model.arm.has_limits)
        self.prog = self.ik.get_mutable_prog()
        self.q = self.ik.q()
        n = plant.num_positions()
        zero = np.zeros(3)
        self.position_binding = self.ik.AddPositionConstraint(model.ee, zero, plant.world_frame(), zero, zero)
        self.cost_binding = self.prog.AddQuadraticErrorCost(np.eye(n), np.zeros(n), self.q)
        self.distance_binding = None
        self.penalty_binding = None
        if options.formulation == "constraint" and model.obstacle_geometry_ids:
            self.distance_binding = self.ik.AddMinimumDistanceLowerBoundConstraint(
                options.min_clearance_m, options.influence_m
            )
        if options.formulation == "penalty" and check is not None and check.has_obstacles:
            self.penalty_binding = self.prog.AddCost(self._penalty, self.q)
        self.solver, self.solver_options = _make_solver(options.solver)
        self.target_m = np.zeros(3)
        self.q_prev = np.zeros(n)

    def _penalty(self, q):
        """Eq. (9): ``penalty`` per link point in a bounding box (piecewise constant)."""
        if q.dtype == object:
            value = np.array([x.value() for x in q])
            count = int(self.check.colliding_points(value))
            # Zero derivative: the paper's penalty is flat between jumps.
            return AutoDiffXd(self.options.penalty * count, np.zeros(q[0].derivatives().size))
        return self.options.penalty * float(self.check.colliding_points(q))

    def set_waypoint(self, p_W: np.ndarray, q_prev: np.ndarray) -> None:
        """Re-target to waypoint P (Eq. 8) and the cost to ``q_prev`` (Eq. 7)."""
        self.target_m = np.asarray(p_W, dtype=float)
        self.q_prev = np.asarray(q_prev, dtype=float)
        self.position_binding.evaluator().set_bounds(self.target_m, self.target_m)
        n = len(self.q_prev)
        self.cost_binding.evaluator().UpdateCoefficients(
            2 * np.eye(n), -2 * self.q_prev, float(self.q_prev @ self.q_prev)
        )

    def solve_once(self, q_start: np.ndarray) -> tuple[np.ndarray, object]:
        """One local solve from ``q_start``: ``(q, MathematicalProgramResult)``."""
        result = self.solver.Solve(self.prog, np.asarray(q_start, dtype=float), self.solver_options)
        return result.GetSolution(self.q), result


def build_redundancy(model: ArmModel, options: PathOptions | None = None,
                     check: ObstacleCheck | None = None) -> RedundancyProgram:
    """Build the per-waypoint redundancy-resolution program (not yet targeted or solved)."""
    return RedundancyProgram(model, options or PathOptions(), check)


@dataclasses.dataclass
class PathSolution:
    """One method's answer along a path (SI), with its verification.

    Attributes:
        method: ``redundancy``, ``penalty``, ``baseline`` or ``whole_path``.
        path: The task path.
        q: Joint angles at the solved waypoints, shape ``(K, n)`` (rad); K < N
            when a waypoint failed (the solved part is kept).
        q_home: Home configuration the motion starts from, or None.
        solver: Solver name.
        formulation: ``none`` (no obstacles), ``constraint``, ``penalty``, or
            ``collision-check`` (the baseline, which rejects colliding answers).
        solve_time_s: Wall time of the solve.
        failed_waypoint: Index of the first waypoint not solved, or None.
        reason: Why it failed.
        seed: Seed of every random start.
        attempts: Local solves per waypoint.
        errors_m: Verified position error per solved waypoint (Drake FK).
        clearance_m: Exact clearance per solved waypoint (None: no obstacles).
        colliding_points: Point-test count per solved waypoint (None: no obstacles).
        between: Figures of the joint-space segments (``verify_path``).
        extra: Method-specific figures (whole-path saving ...).
    """

    method: str
    path: TaskPath
    q: np.ndarray
    q_home: np.ndarray | None
    solver: str
    formulation: str
    solve_time_s: float = 0.0
    failed_waypoint: int | None = None
    reason: str = ""
    seed: int | None = None
    attempts: list[int] = dataclasses.field(default_factory=list)
    errors_m: np.ndarray | None = None
    clearance_m: np.ndarray | None = None
    colliding_points: np.ndarray | None = None
    between: dict = dataclasses.field(default_factory=dict)
    extra: dict = dataclasses.field(default_factory=dict)
    verify_time_s: float = 0.0
    tolerance_m: float = 1e-9

    @property
    def num_solved(self) -> int:
        return int(self.q.shape[0])

    @property
    def complete(self) -> bool:
        return self.failed_waypoint is None and self.num_solved == self.path.num_waypoints

    @property
    def success(self) -> bool:
        """Every waypoint solved, verified within tolerance, and collision-free at and between waypoints."""
        if not self.complete or self.errors_m is None:
            return False
        ok = bool(np.all(self.errors_m <= self.tolerance_m))
        if self.clearance_m is not None:
            ok = ok and bool(np.all(self.clearance_m > 0))
            ok = ok and self.between.get("min_clearance_m", math.inf) > 0
        return ok

    def motion(self) -> dict:
        return joint_motion(self.q, self.q_home)

    def to_json(self) -> dict:
        """A JSON-ready dict in mm and degrees."""
        m = self.motion()
        out = {
            "method": self.method,
            "solver": self.solver,
            "formulation": self.formulation,
            "success": self.success,
            "status": "solved" if self.complete else "partial",
            "solved_waypoints": self.num_solved,
            "failed_waypoint": self.failed_waypoint,
            "reason": self.reason,
            "seed": self.seed,
            "solve_time_s": self.solve_time_s,
            "verify_time_s": self.verify_time_s,
            "q_deg": np.degrees(self.q).tolist(),
            "error_mm": None if self.errors_m is None else (self.errors_m / _MM).tolist(),
            "max_error_mm": None if self.errors_m is None or not len(self.errors_m)
            else float(self.errors_m.max() / _MM),
            "total_joint_motion_deg": m["total_deg"],
            "largest_step_deg": m["largest_step_deg"],
            "sum_squared_steps_deg2": m["sum_sq_deg2"],
            "attempts": list(self.attempts),
        }
        if self.clearance_m is not None:
            out["clearance_mm"] = (self.clearance_m / _MM).tolist()
            out["min_clearance_mm_at_waypoints"] = (
                float(self.clearance_m.min() / _MM) if len(self.clearance_m) else None
            )
            out["colliding_points"] = self.colliding_points.tolist()
        for key, value in self.between.items():
            if key.endswith("_m"):  # inf (nothing sampled) is not JSON: None
                ok = value is not None and math.isfinite(value)
                out[key[:-2] + "_mm_between"] = value / _MM if ok else None
            else:
                out[key] = value
        out.update(self.extra)
        return out


def joint_motion(q: np.ndarray, q_home: np.ndarray | None = None) -> dict:
    """Joint motion along a sequence of configurations (from ``q_home`` when given).

    Every step is the wrapped joint difference (the shorter way round; joints
    without limits turn freely).  ``total_deg`` is the sum of the individual
    joint rotations (the quantity Eq. (7) keeps small), ``largest_step_deg``
    the largest single-joint rotation between consecutive configurations, and
    ``sum_sq_deg2`` the whole-path objective sum_k ||q_{k+1} - q_k||^2 in deg^2.
    """
    q = np.asarray(q, dtype=float).reshape(-1, np.shape(q)[-1])
    seq = q if q_home is None else np.vstack([np.asarray(q_home, dtype=float)[None], q])
    if len(seq) < 2:
        return {"total_deg": 0.0, "largest_step_deg": 0.0, "sum_sq_deg2": 0.0}
    steps = np.degrees(np.abs(wrap_angle(np.diff(seq, axis=0))))
    return {
        "total_deg": float(steps.sum()),
        "largest_step_deg": float(steps.max()),
        "sum_sq_deg2": float(np.sum(steps**2)),
    }


def _unreachable_reason(model: ArmModel, p: np.ndarray) -> str | None:
    arm = model.arm
    if arm.distance_to_workspace_m(p) > 0:
        dist = float(np.linalg.norm(p - arm.shoulder_m))
        return (f"target is {dist / _MM:.3f} mm from the shoulder, beyond the arm's reach of "
                f"{arm.reach_m / _MM:.3f} mm")
    return None


def _accept(model, check, options, formulation, q, p):
    """Verify one waypoint answer: (ok, error_m, why-not)."""
    err = model.position_error_m(q, p)
    if not np.all(np.isfinite(q)) or err > options.tolerance_m:
        return False, err, f"position error {err / _MM:.3g} mm"
    if check is not None and check.has_obstacles:
        if formulation == "penalty":
            count = int(check.colliding_points(q))
            if count:
                return False, err, f"{count} link points inside bounding boxes"
        else:
            c = check.clearance_m(q)
            if c <= 0:
                return False, err, f"in collision (clearance {c / _MM:.3g} mm)"
    return True, err, ""


def solve_path(
    model: ArmModel,
    path: TaskPath,
    *,
    q_home: np.ndarray | None = None,
    options: PathOptions | None = None,
    check: ObstacleCheck | None = None,
    seed: int = 0,
    program: RedundancyProgram | None = None,
) -> PathSolution:
    """Redundancy resolution along ``path``, waypoint after waypoint (Eqs. 7-8, or 9).

    Each waypoint minimises the joint rotation from the previous answer (from
    ``q_home`` for the first) under the position equality, warm-started from the
    previous answer, then is polished and verified (Drake FK; exact clearance or
    the point test with obstacles).  A waypoint whose warm start fails is
    retried from ``options.retries`` seeded random starts, keeping the verified
    answer of least cost.  Without ``q_home`` the first waypoint is plain IK
    from a seeded random start.  The first waypoint that still fails ends the
    solve: the solved part is kept and ``failed_waypoint``/``reason`` say why.

    Args:
        model: The arm model (with its obstacles).
        path: The task path.
        q_home: Home configuration (rad), or None.
        options: Settings.
        check: Collision tests of the scene (None: no obstacles).
        seed: Seed of the random starts (recorded).
        program: A program from ``build_redundancy`` to reuse.

    Returns:
        The ``PathSolution`` (not yet through ``verify_path``'s segment checks).
    """
    options = options or PathOptions()
    t0 = time.perf_counter()
    has_obs = check is not None and check.has_obstacles
    formulation = options.formulation if has_obs else "none"
    prog = program or build_redundancy(model, options, check)
    rng = np.random.default_rng(seed)
    qs, attempts = [], []
    failed, reason = None, ""
    q_prev = None if q_home is None else np.asarray(q_home, dtype=float)
    for k, p in enumerate(path.waypoints_m):
        if q_prev is None:
            q, n_try, why = _free_start(model, p, options, check, formulation, seed)
        else:
            q, n_try, why = _solve_waypoint(model, prog, p, q_prev, options, check, formulation, rng)
        attempts.append(n_try)
        if q is None:
            failed = k
            reason = f"waypoint {k} at {np.round(p / _MM, 3).tolist()} mm: {why}"
            break
        qs.append(q)
        q_prev = q
    n = model.num_positions
    return PathSolution(
        method="redundancy" if formulation != "penalty" else "penalty",
        path=path,
        q=np.asarray(qs, dtype=float).reshape(-1, n),
        q_home=None if q_home is None else np.asarray(q_home, dtype=float),
        solver=options.solver,
        formulation=formulation,
        solve_time_s=time.perf_counter() - t0,
        failed_waypoint=failed,
        reason=reason,
        seed=seed,
        attempts=attempts,
        tolerance_m=options.tolerance_m,
    )


def _restart_points(model, q_prev, rng, count):
    """Restarts of a failed waypoint: perturbations of q_prev of growing size, then uniform."""
    scales = [0.05, 0.1, 0.2, 0.4, 0.8]
    out = [q_prev + rng.normal(0.0, s, q_prev.shape) for s in scales[:count]]
    if count > len(out):
        out.extend(random_configurations(model.arm, rng, count - len(out)))
    lo, hi = model.arm.q_lower, model.arm.q_upper
    return [np.clip(x, lo, hi) for x in out]


def _move_is_clear(check: ObstacleCheck, q_a: np.ndarray, q_b: np.ndarray, resolution_rad: float):
    """Whether the joint-space move q_a -> q_b is collision-free at ``verify_path``'s samples."""
    delta = wrap_angle(q_b - q_a)
    m = max(2, int(math.ceil(float(np.abs(delta).max()) / resolution_rad)))
    for t in np.arange(1, m) / m:
        c = check.clearance_m(q_a + t * delta)
        if c <= 0:
            return False, f"the move from the previous configuration collides (clearance {c / _MM:.3g} mm)"
    return True, ""


def _solve_waypoint(model, prog, p, q_prev, options, check, formulation, rng):
    """One waypoint of ``solve_path``: ``(q or None, attempts, why-not)``.

    The warm start from ``q_prev`` is tried first; if its answer does not
    verify, restarts (``_restart_points``) run until three verified answers are
    found, and the one of least Eq. (7) cost is kept.  In the constraint
    formulation an answer verifies only if the joint-space move to it from
    ``q_prev`` is collision-free too (sampled as ``verify_path`` does), so a
    restart cannot jump through an obstacle.  In the penalty formulation
    an answer verifies when it reaches P; the kept one has the least Eq. (9)
    value, so a collision-free answer wins when one is found (collisions that
    remain are reported, as the formulation allows them).
    """
    prog.set_waypoint(p, q_prev)
    penalty = formulation == "penalty"
    retries = min(options.retries, options.penalty_retries) if penalty else options.retries
    if _unreachable_reason(model, p):
        retries = 0  # out of reach: no restart can help
    found = []
    first_why = ""
    starts = [q_prev]  # restarts are drawn only if the warm start fails
    i = 0
    while i < len(starts):
        start = starts[i]
        i += 1
        q, _ = prog.solve_once(start)
        q = polish(model, q, p)
        if penalty:
            err = model.position_error_m(q, p)
            ok = bool(np.all(np.isfinite(q))) and err <= options.tolerance_m
            why = f"position error {err / _MM:.3g} mm"
            count = int(check.colliding_points(q)) if ok else 0
        else:
            ok, _, why = _accept(model, check, options, formulation, q, p)
            count = 0
            if ok and check is not None and check.has_obstacles:
                ok, why = _move_is_clear(check, q_prev, q, options.sample_resolution_rad)
        if i == 1 and retries and (not ok or count > 0):
            starts.extend(_restart_points(model, q_prev, rng, retries))
        if not ok:
            first_why = first_why or why
            continue
        if not model.arm.has_limits:
            q = q_prev + wrap_angle(q - q_prev)  # the same configuration, reached the shorter way round
        cost = float(np.sum((q - q_prev) ** 2)) + options.penalty * count
        found.append((cost, i, q))
        if penalty and count == 0:
            break
        if not penalty and (i == 1 or len(found) >= 3):
            break
    attempts = i
    if found:
        return min(found, key=lambda c: (c[0], c[1]))[2], attempts, ""
    unreachable = _unreachable_reason(model, p)
    if unreachable:
        return None, attempts, unreachable
    return None, attempts, (
        f"no verified solution from the warm start ({first_why}) nor from {attempts - 1} restarts"
    )


def _path_reason(result) -> str:
    """``solve_ik``'s reason for a failed waypoint (a path keeps no closest configuration)."""
    return (result.reason or result.status).replace("; closest configuration reported", "")


def _free_start(model, p, options, check, formulation, seed):
    """First waypoint without a home configuration: plain IK, verified."""
    ik_options = IkOptions(solver=options.solver, tolerance_m=options.tolerance_m, history=False,
                           time_budget_s=options.baseline_time_budget_s)
    accept = None
    if check is not None and check.has_obstacles:
        def accept(q):
            ok, _, _ = _accept(model, check, options, formulation, q, p)
            return ok, {}
    r = solve_ik(model, p, options=ik_options, seed=seed, accept=accept)
    if r.success:
        return r.q, r.attempts, ""
    return None, r.attempts, _path_reason(r)


def solve_path_baseline(
    model: ArmModel,
    path: TaskPath,
    *,
    q_home: np.ndarray | None = None,
    options: PathOptions | None = None,
    check: ObstacleCheck | None = None,
    seed: int = 0,
) -> PathSolution:
    """The paper's "no redundancy resolution": plain IK (Eq. 5) per waypoint from a fresh start.

    Waypoint k is solved by ``solve_ik`` from a random start seeded with
    ``seed + k`` (with obstacles, colliding answers are rejected and the solve
    restarts), and its answer is wrapped to (-180, 180] deg (the same
    configuration, since the joints turn freely).  The first failure ends the
    solve, as in ``solve_path``.
    """
    options = options or PathOptions()
    t0 = time.perf_counter()
    has_obs = check is not None and check.has_obstacles
    ik_options = IkOptions(solver=options.baseline_solver, tolerance_m=options.tolerance_m, history=False,
                           time_budget_s=options.baseline_time_budget_s)
    program = build_ik(model, ik_options)
    qs, attempts, failed, reason = [], [], None, ""
    for k, p in enumerate(path.waypoints_m):
        accept = None
        if has_obs:
            def accept(q, p=p):
                ok, _, _ = _accept(model, check, options, "constraint", q, p)
                return ok, {}
        r = solve_ik(model, p, options=ik_options, seed=seed + k, program=program, accept=accept)
        attempts.append(r.attempts)
        if not r.success:
            failed = k
            reason = f"waypoint {k} at {np.round(p / _MM, 3).tolist()} mm: {_path_reason(r)}"
            break
        q = r.q if model.arm.has_limits else wrap_angle(r.q)
        qs.append(q)
    return PathSolution(
        method="baseline",
        path=path,
        q=np.asarray(qs, dtype=float).reshape(-1, model.num_positions),
        q_home=None if q_home is None else np.asarray(q_home, dtype=float),
        solver=options.baseline_solver,
        formulation="collision-check" if has_obs else "none",
        solve_time_s=time.perf_counter() - t0,
        failed_waypoint=failed,
        reason=reason,
        seed=seed,
        attempts=attempts,
        tolerance_m=options.tolerance_m,
    )


def verify_path(
    model: ArmModel,
    solution: PathSolution,
    *,
    check: ObstacleCheck | None = None,
    resolution_rad: float | None = None,
) -> PathSolution:
    """Verify every waypoint independently and sample the motion between them (in place).

    At each solved waypoint: the position error by Drake forward kinematics; with
    obstacles the exact clearance (SceneGraph) and the point-test count.
    Between consecutive configurations (home to the first included), the
    joint-space segment q_k + t * wrap(q_{k+1} - q_k) is sampled so that no joint
    moves more than ``resolution_rad`` between samples; at each sample the exact
    clearance and, on waypoint-to-waypoint segments, the end-effector's distance
    (D-H forward kinematics) from the task path between those waypoints
    (``TaskPath.piece_distance_m``).

    Returns:
        ``solution``, with ``errors_m``, ``clearance_m``, ``colliding_points``
        and ``between`` filled: ``samples_between``, ``resolution_deg``,
        ``max_deviation_m``, ``worst_deviation_segment`` and, with obstacles,
        ``min_clearance_m`` and ``worst_clearance_segment`` (a segment is named
        by the waypoint it starts from; -1 is the move from home).
    """
    t0 = time.perf_counter()
    res = resolution_rad or math.radians(1.0)
    path, q = solution.path, solution.q
    has_obs = check is not None and check.has_obstacles
    solution.errors_m = np.array(
        [model.position_error_m(q[k], path.waypoints_m[k]) for k in range(len(q))], dtype=float
    )
    if has_obs:
        solution.clearance_m = np.array([check.clearance_m(x) for x in q], dtype=float)
        solution.colliding_points = np.asarray(check.colliding_points(q), dtype=int).reshape(-1)
    seq = q if solution.q_home is None else np.vstack([solution.q_home[None], q])
    offset = 0 if solution.q_home is None else 1  # seq index of waypoint 0
    min_clear, worst_clear_seg = math.inf, None
    max_dev, worst_dev_seg = 0.0, None
    samples = 0
    for i in range(len(seq) - 1):
        delta = wrap_angle(seq[i + 1] - seq[i])
        # At least the midpoint, where a segment strays farthest from the path.
        m = max(2, int(math.ceil(float(np.abs(delta).max()) / res)))
        t = np.arange(1, m) / m
        if not len(t):
            continue
        qs = seq[i] + t[:, None] * delta
        samples += len(t)
        k = i - offset  # waypoint index of the segment's start (-1: from home)
        if k >= 0:
            dev = path.piece_distance_m(k, ee_position(model.arm, qs))
            if dev.max() > max_dev:
                max_dev, worst_dev_seg = float(dev.max()), k
        if has_obs:
            c = min(check.clearance_m(x) for x in qs)
            if c < min_clear:
                min_clear, worst_clear_seg = c, k
    solution.between = {
        "samples_between": samples,
        "resolution_deg": math.degrees(res),
        "max_deviation_m": max_dev,
        "worst_deviation_segment": worst_dev_seg,
    }
    if has_obs:
        solution.between["min_clearance_m"] = min_clear
        solution.between["worst_clearance_segment"] = worst_clear_seg
    solution.verify_time_s = time.perf_counter() - t0
    return solution


def bench_paths(seed: int = 0) -> int:
    """Print time, total joint motion and clearance per path and method (``hyperik bench paths``).

    Returns:
        0 when every target is met, 1 otherwise.
    """
    from drake_hyperik.path_report import bench_main

    return bench_main(seed=seed)
