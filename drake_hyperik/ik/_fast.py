"""Fast single-target position IK of any serial arm: Levenberg-Marquardt on the chain kernel.

``solve_ik_fast`` is the latency path.  It never builds a
``MathematicalProgram``: the local solve is box-constrained damped least
squares on the analytic Jacobian of the arm's serial chain
(``ik._chain_kernel``; compiled by numba when installed), read from the plant
(:func:`chain_of`: the paper's arm and any user model file alike), from the
given start and then from seeded random restarts (count-limited, never
time-limited), converging to ~1e-13 m.  Only the answer it returns is then
checked, once, by Drake forward kinematics (``model.tip_position``):
``success`` means that recomputed error is within ``tolerance_m``.

The public interface is in plant positions (Drake's order, every position);
the kernel works on the chain's columns (``KinematicChain.position_indices``)
and every other position stays at its held value (equal limits) or default.

``FastSolver`` holds the packed chain and work buffers of one model, so
repeated calls allocate almost nothing; ``solve_ik_fast`` keeps one per model
(:func:`fast_solver`).  Pose targets: ``ik._fast_pose``.
"""

from __future__ import annotations

import math
import time

import numpy as np

import drake_hyperik.ik._chain_kernel as chain_kernel
from drake_hyperik.arm._plant import ArmModel, build_model
from drake_hyperik.errors import InputError
from drake_hyperik.ik._packed_chain import chain_of, damping, kernel_settings, length_scale_m, pack_chain, work_buffer
from drake_hyperik.ik._result import IkResult
from drake_hyperik.units import M_TO_MM

SOLVER = "lm"
_MASK64 = (1 << 64) - 1
_PCG_INC = 0xDA3E39CB94B95BDB  # any odd 128-bit increment


def _splitmix64(x: int) -> int:
    """The splitmix64 finaliser: a well-mixed 64-bit integer from any 64-bit integer."""
    x = (x + 0x9E3779B97F4A7C15) & _MASK64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _MASK64
    return x ^ (x >> 31)


class FastSolver:
    """The chain of one model in the kernel's layout, with reusable buffers.

    Not thread-safe (the buffers are shared): one solver per thread.

    Attributes:
        model: The Drake model answers are verified on.
        chain: Its :class:`~drake_hyperik.arm._chain.KinematicChain` (:func:`chain_of`).
        backend: ``numba`` or ``python`` (see ``ik._chain_kernel``).
        n: Chain columns; ``nq``: plant positions.
        columns: Plant index of each chain column.
        continuous: Per plant position, True where it has no limits (its distances wrap); read only.
        q_fixed: Plant positions with every off-chain entry at its held
            value (equal limits) or its default.
        scale_m: The chain's length (m); the damping is relative to its square.
        orientation_weight_m: Default weight (m/rad) of the orientation
            residual of pose targets: ``scale_m / pi`` (half a turn costs as
            much as the chain's length).
    """

    def __init__(self, model):
        arm = model.arm
        chain = chain_of(model)
        self.model, self.chain = model, chain
        self.backend = chain_kernel.BACKEND
        self.n = n = chain.num_positions
        self.nq = nq = model.num_positions
        self.columns = np.array(chain.position_indices, dtype=np.int64)
        self.identity = n == nq and bool(np.all(self.columns == np.arange(nq)))
        lower, upper = np.asarray(arm.q_lower, float), np.asarray(arm.q_upper, float)
        self.q_lower, self.q_upper = lower, upper
        self.limited = bool(arm.has_limits)
        self.continuous = ~(np.isfinite(lower) | np.isfinite(upper))
        self.continuous.setflags(write=False)
        self.limit_pairs = tuple(zip(lower.tolist(), upper.tolist()))  # plain floats, for cheap checks
        # A bare plant context for the Drake FK that verifies answers (cheaper to update than the diagram's).
        self.fk_context = model.plant.CreateDefaultContext()
        default = np.asarray(model.plant.GetPositions(self.fk_context), float)
        self.q_fixed = np.where(lower == upper, lower, default)
        lo, hi = lower[self.columns], upper[self.columns]
        self.geom, self.limits = pack_chain(chain, lo, hi)
        self.scale_m = length_scale_m(chain, lo, hi)
        self.lam2 = damping(self.scale_m)
        self.orientation_weight_m = self.scale_m / math.pi
        self.reach_m = float(arm.reach_m)
        self.joint_names = tuple(getattr(model, "joint_names", ()))
        self.shoulder = tuple(float(v) for v in arm.shoulder_m)
        # Random restarts: uniform within the limits, or [-pi, pi] where there are none (every
        # plant position is drawn, so the stream matches ``random_configurations``'s box).
        self.start_lo = np.where(np.isfinite(lower), lower, -math.pi)
        self.start_span = np.where(np.isfinite(upper), upper, math.pi) - self.start_lo
        self._bits = np.random.PCG64(0)
        self._rng = np.random.Generator(self._bits)
        self.work = work_buffer(n, len(chain.axes))
        self._settings: dict = {}  # packed kernel scalars per (mode, weight, iterations, tolerances)

    def local(
        self, target: np.ndarray, q0, *, max_iterations: int, converge_m: float, converge_rad: float = 1e-12
    ) -> tuple[np.ndarray, float, float, int]:
        """One Levenberg-Marquardt solve from chain positions ``q0``.

        Args:
            target: (3,) position P (m), or (12,) P then R_WT row-major (a pose).
            q0: Chain start (n,), clamped into the limits.
            max_iterations: Steps tried.
            converge_m, converge_rad: Stop when the position error and (poses)
                the orientation error are at most these.

        Returns:
            ``(q, position error (m), orientation error (rad), steps)`` by the
            kernel's own forward kinematics (q: chain columns).
        """
        q = np.array(q0, dtype=float)
        if q.shape != (self.n,):  # the compiled kernel does not check bounds
            raise ValueError(f"expected {self.n} chain positions, got {q.shape}")
        if self.limited:
            np.clip(q, self.limits[0], self.limits[1], out=q)
        key = (len(target), self.orientation_weight_m, max_iterations, converge_m, converge_rad)
        packed = self._settings.get(key)
        if packed is None:
            packed = self._settings[key] = kernel_settings(
                3 if len(target) == 3 else 6,
                self.orientation_weight_m,
                max_iterations,
                converge_m,
                converge_rad,
                self.lam2,
            )
        ep2, er2, it = chain_kernel.lm_run(self.geom, self.limits, target, q, self.work, packed)
        return q, math.sqrt(ep2), math.sqrt(er2), it

    def tip_transform(self, q_plant: np.ndarray):
        """The tool frame's pose X_WE at plant positions ``q_plant`` by Drake forward kinematics (``fk_context``)."""
        self.model.plant.SetPositions(self.fk_context, q_plant)
        return self.model.tip.CalcPoseInWorld(self.fk_context)

    def to_plant(self, q_chain: np.ndarray) -> np.ndarray:
        """Plant positions (nq,) of chain positions: off-chain entries at ``q_fixed``."""
        if self.identity:
            return q_chain
        q = self.q_fixed.copy()
        q[self.columns] = q_chain
        return q

    def to_chain(self, q_plant: np.ndarray) -> np.ndarray:
        """The chain columns of plant positions."""
        return q_plant if self.identity else np.asarray(q_plant, float)[self.columns]

    def random_start(self, rng: np.random.Generator) -> np.ndarray:
        """Seeded uniform chain start within the limits ([-pi, pi] where there are none)."""
        return self.to_chain(self.start_lo + self.start_span * rng.random(self.nq))

    def random_configurations(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``ik._starts.random_configurations`` of the model's arm (the same draws), its box computed once."""
        return self.start_lo + self.start_span * rng.random((count, self.nq))

    def generator(self, seed: int) -> np.random.Generator:
        """This solver's generator, reset to a state that depends only on ``seed``.

        ``default_rng(seed)`` hashes through a ``SeedSequence`` (~7 us, a whole solve);
        a PCG64 state from two splitmix64 mixes costs ~1 us and is as reproducible.
        """
        s = _splitmix64(seed & _MASK64)
        self._bits.state = {
            "bit_generator": "PCG64",
            "has_uint32": 0,
            "uinteger": 0,
            "state": {"state": (s << 64) | _splitmix64(s), "inc": _PCG_INC},
        }
        return self._rng

    def first_start(self, seed: int, q_seed):
        """The first chain start and the generator drawn for it (None when ``q_seed`` is given).

        Raises:
            InputError: ``q_seed`` is not one value per plant position.
        """
        if q_seed is None:
            rng = self.generator(seed)
            return rng, self.random_start(rng)
        if len(q_seed) != self.nq:
            raise InputError("q_seed", q_seed, f"needs {self.nq} finite joint angles")
        # A non-finite start is found by the solve (NaN), not here: checking first costs more.
        return None, self.to_chain(np.asarray(q_seed, dtype=float))

    def outside_m(self, x: float, y: float, z: float) -> float:
        """How far (x, y, z) lies beyond the reach ball about the shoulder (m; <= 0 inside)."""
        sx, sy, sz = self.shoulder
        return math.sqrt((x - sx) ** 2 + (y - sy) ** 2 + (z - sz) ** 2) - self.reach_m


_SOLVERS: dict[int, FastSolver] = {}
"""Per model (by ``id``): its solver.  A solver holds its model, so a model with a solver is never freed
(as with a weak-keyed map, whose value would hold its key) and its ``id`` is never reused."""


def fast_solver(model) -> FastSolver:
    """The cached :class:`FastSolver` of ``model``."""
    s = _SOLVERS.get(id(model))
    if s is None or s.model is not model:
        s = _SOLVERS[id(model)] = FastSolver(model)
    return s


def solve_ik_fast(
    model: ArmModel,
    p_W,
    *,
    seed: int = 0,
    q_seed: np.ndarray | None = None,
    tolerance_m: float = 1e-9,
    converge_m: float = 1e-13,
    max_iterations: int = 100,
    max_restarts: int = 20,
) -> IkResult:
    """Position IK of one target by Levenberg-Marquardt on the chain Jacobian, verified by Drake FK.

    Args:
        model: The arm model (``build_model`` or ``build_model_from_file``;
            its joint limits are respected, its held joints keep their value).
        p_W: Target position P in the world (m).
        seed: Seed of the random restarts (and of the first start when
            ``q_seed`` is None); recorded in the result.
        q_seed: First start, plant positions (clamped to the limits); default a
            seeded random one.
        tolerance_m: Success threshold of the Drake-recomputed error (1e-9 m = 1e-6 mm).
        converge_m: Kernel error at which a local solve stops.
        max_iterations: Steps per local solve.
        max_restarts: Random restarts after the first start (a count, never a time).

    Returns:
        An ``IkResult`` (solver ``lm``, ``q`` in plant positions).  ``success``
        is False with status ``unreachable`` (target beyond the arm's reach:
        the closest configuration found is returned) or ``not_solved``.
    """
    t0 = time.perf_counter()
    p, best_q, best_err, steps, attempts, outside = kernel_answer(
        model,
        p_W,
        seed=seed,
        q_seed=q_seed,
        tolerance_m=tolerance_m,
        converge_m=converge_m,
        max_iterations=max_iterations,
        max_restarts=max_restarts,
    )
    solver = fast_solver(model)
    # The one independent check: Drake forward kinematics from the returned joints.
    ee = solver.tip_transform(best_q).translation()
    ex, ey, ez = ee.tolist()
    x, y, z = p.tolist()
    error = math.sqrt((ex - x) ** 2 + (ey - y) ** 2 + (ez - z) ** 2)
    success = error <= tolerance_m
    result = IkResult(
        target_m=p,
        q=best_q,
        success=success,
        error_m=error,
        tip_m=ee,
        solver=SOLVER,
        iterations=steps,
        attempts=attempts,
        solve_time_s=time.perf_counter() - t0,
        seed=seed,
        error_before_polish_m=best_err,
        joint_names=solver.joint_names,
    )
    if not success:
        explain_failure(result, model.arm, outside=outside, steps=steps)
    return result


def kernel_answer(
    model: ArmModel,
    p_W,
    *,
    seed: int,
    q_seed: np.ndarray | None,
    tolerance_m: float,
    converge_m: float = 1e-13,
    max_iterations: int = 100,
    max_restarts: int = 20,
) -> tuple[np.ndarray, np.ndarray, float, int, int, float]:
    """The kernel's local solves of ``solve_ik_fast``, unverified: ``(P, q, kernel error, steps, attempts, outside)``.

    ``P`` is the checked target (3,), ``q`` the best answer in plant positions,
    its error by the kernel's own forward kinematics (m), the LM steps and the
    starts used, and how far ``P`` lies beyond the reach ball (m; <= 0 inside).
    The caller verifies ``q`` (``solve_ik_fast`` by Drake FK, ``solve_ik`` by
    ``ik._acceptance.accept_position``).  ``tolerance_m`` stops the restarts (the
    kernel's error within it); the arguments are ``solve_ik_fast``'s.
    """
    p, x, y, z = _checked_target(p_W)
    solver = fast_solver(model)
    outside = solver.outside_m(x, y, z)
    rng, start = solver.first_start(seed, q_seed)
    # Beyond reach every local solve ends at the same stretched-out pose: a few suffice.
    budget = 1 + (min(max_restarts, 2) if outside > 0 else max_restarts)
    best_q, best_err, steps, attempts = _restarts(
        solver,
        p,
        start,
        rng,
        seed=seed,
        q_seed=q_seed,
        budget=budget,
        tolerance_m=tolerance_m,
        converge_m=converge_m,
        max_iterations=max_iterations,
    )
    return p, solver.to_plant(best_q), best_err, steps, attempts, outside


def _checked_target(p_W) -> tuple[np.ndarray, float, float, float]:
    """The target as an array and three plain floats; InputError unless three finite numbers."""
    # Plain floats from here on: in this wrapper numpy scalars would cost more than the solve.
    p = np.array(p_W, dtype=float)
    if p.shape != (3,):
        raise InputError("target", p_W, "must be three finite numbers")
    x, y, z = p.tolist()
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise InputError("target", p_W, "must be three finite numbers")
    return p, x, y, z


def _restarts(
    solver: FastSolver,
    p: np.ndarray,
    start,
    rng,
    *,
    seed: int,
    q_seed,
    budget: int,
    tolerance_m: float,
    converge_m: float,
    max_iterations: int,
):
    """Local solves from ``start`` then seeded random starts: ``(best chain q, best error, steps, attempts)``."""
    best_q, best_err, steps, attempts = None, math.inf, 0, 0
    while attempts < budget:
        attempts += 1
        try:
            q, err, _, it = solver.local(p, start, max_iterations=max_iterations, converge_m=converge_m)
        except ValueError:  # math.cos(inf) in the plain-Python kernel
            err = math.nan
        # A non-finite start is found here, not before: checking every angle first
        # would cost more than the solve.  (Random starts are always finite.)
        if math.isnan(err):
            raise InputError("q_seed", q_seed, f"needs {solver.nq} finite joint angles")
        steps += it
        if best_q is None or err < best_err:
            best_q, best_err = q, err
        if err <= tolerance_m:
            break
        if rng is None:
            rng = solver.generator(seed)
        start = solver.random_start(rng)
    return best_q, best_err, steps, attempts


def explain_failure(result: IkResult, arm, *, outside: float, steps: int) -> None:
    """Set a failed kernel result's status (``unreachable`` or ``not_solved``) and reason.

    ``outside``: how far the target lies beyond the reach ball (m); ``steps``: LM steps made.
    """
    if outside > 0:
        result.status = "unreachable"
        dist = float(np.linalg.norm(result.target_m - arm.shoulder_m))
        result.reason = (
            f"target is {dist * M_TO_MM:.3f} mm from the shoulder, beyond the arm's "
            f"reach of {arm.reach_m * M_TO_MM:.3f} mm; closest configuration reported"
        )
    else:
        result.status = "not_solved"
        result.reason = (
            f"no verified solution in {result.attempts} starts ({steps} LM steps); "
            f"best error {result.error_m * M_TO_MM:.3g} mm"
        )


_DH_MODELS: dict = {}


def _model_of(arm_or_model):
    """``arm_or_model`` if it has a plant, else the ``ArmSpec``'s Drake model (built once)."""
    if hasattr(arm_or_model, "plant"):
        return arm_or_model
    model = _DH_MODELS.get(arm_or_model)
    if model is None:
        model = _DH_MODELS[arm_or_model] = build_model(arm_or_model)
    return model


def lm_solve_many(
    arm, P: np.ndarray, q0: np.ndarray, *, max_iterations: int = 100, converge_m: float = 1e-13
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Levenberg-Marquardt for many position targets, each from its own start .

    Compiled (numba), this is one loop over targets, each stopping as soon as
    it converges; without numba the same kernel runs as plain Python.

    Args:
        arm: A model (``build_model``, ``build_model_from_file``) or an
            ``ArmSpec`` (its Drake model is built once and kept).
        P: Targets (N, 3), metres.
        q0: Starts (N, nq), plant positions (clamped to the limits).

    Returns:
        ``(q, err, iterations)``: joints (N, nq) in plant positions, the
        kernel's position errors (N,) in metres, and steps per target.
    """
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
    solver = fast_solver(_model_of(arm))
    Q = np.array(q0, dtype=float).reshape(len(P), solver.nq)
    Qc = np.ascontiguousarray(Q[:, solver.columns])
    if solver.limited:
        np.clip(Qc, solver.limits[0], solver.limits[1], out=Qc)
    out = np.empty((len(P), 3))
    chain_kernel.lm_many(
        solver.geom,
        solver.limits,
        3,
        P,
        solver.orientation_weight_m,
        Qc,
        out,
        solver.work,
        int(max_iterations),
        converge_m * converge_m,
        0.0,
        *solver.lam2,
    )
    Q[:] = solver.q_fixed
    Q[:, solver.columns] = Qc
    return Q, np.sqrt(out[:, 0]), out[:, 2].astype(np.int64)
