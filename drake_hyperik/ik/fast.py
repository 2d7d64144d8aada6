"""Fast single-target position IK: Levenberg-Marquardt on the chain's own D-H Jacobian.

``solve_ik_fast`` is the latency path.  It never builds a
``MathematicalProgram``: the local solve is damped least squares on the
analytic D-H Jacobian (``ik.lm_kernel``; compiled by numba when installed),
from the given start and then from seeded random restarts (count-limited,
never time-limited), converging to ~1e-13 m.  Only the answer it returns is
then checked, once, by Drake forward kinematics (``ArmModel.ee_position``):
``success`` means that recomputed error is within ``tolerance_m``.

``FastSolver`` holds the D-H table and work buffers of one model, so repeated
calls allocate almost nothing; ``solve_ik_fast`` keeps one per model.
"""

from __future__ import annotations

import math
import time
import weakref

import numpy as np

from drake_hyperik.arm.kinematics import dh_table
from drake_hyperik.arm.plant import ArmModel
from drake_hyperik.errors import InputError
from drake_hyperik.ik import lm_kernel
from drake_hyperik.ik.lm_numpy import lm_batch
from drake_hyperik.ik.result import IkResult
from drake_hyperik.units import M_TO_MM

__all__ = ["FastSolver", "kernel_tables", "solve_ik_fast", "lm_solve_many"]

SOLVER = "lm"
_MASK64 = (1 << 64) - 1
_PCG_INC = 0xDA3E39CB94B95BDB  # any odd 128-bit increment


def _splitmix64(x: int) -> int:
    """The splitmix64 finaliser: a well-mixed 64-bit integer from any 64-bit integer."""
    x = (x + 0x9E3779B97F4A7C15) & _MASK64
    x = ((x ^ (x >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    x = ((x ^ (x >> 27)) * 0x94D049BB133111EB) & _MASK64
    return x ^ (x >> 31)


def kernel_tables(arm) -> tuple[np.ndarray, tuple[float, float, float]]:
    """The kernel's D-H rows (a, d, cos alpha, sin alpha, lower, upper; 6 x n) and damping.

    The damping triple is lambda^2 initial, smallest and largest (m^2), relative
    to |J J^T| ~ (the arm's length)^2.
    """
    a, alpha, d = dh_table(arm)
    ca, sa = np.cos(alpha), np.sin(alpha)
    ca[np.abs(ca) < 1e-15] = 0.0  # exact zeros for the right angles
    lo = np.where(np.isfinite(arm.q_lower), arm.q_lower, -1e300)
    hi = np.where(np.isfinite(arm.q_upper), arm.q_upper, 1e300)
    scale2 = max(arm.reach_m + arm.link_lengths_m[0], 1e-3) ** 2
    return np.vstack([a, d, ca, sa, lo, hi]), (1e-4 * scale2, 1e-24 * scale2, 1e4 * scale2)


class FastSolver:
    """The D-H model of ``model.arm`` in the kernel's layout, with reusable buffers.

    Not thread-safe (the buffers are shared): one solver per thread.

    Attributes:
        model: The Drake model answers are verified on.
        backend: ``numba`` or ``python`` (see ``ik.lm_kernel``).
    """

    def __init__(self, model: ArmModel):
        arm = model.arm
        self.model = model
        self.backend = lm_kernel.BACKEND
        self.n = n = arm.num_joints
        self.limited = bool(arm.has_limits)
        self.reach_m = arm.reach_m
        tables, self.lam2 = kernel_tables(arm)
        # Random restarts: uniform within the limits, or [-pi, pi] where there are none.
        self.start_lo = np.where(np.isfinite(arm.q_lower), arm.q_lower, -math.pi)
        self.start_span = np.where(np.isfinite(arm.q_upper), arm.q_upper, math.pi) - self.start_lo
        self._bits = np.random.PCG64(0)
        self._rng = np.random.Generator(self._bits)
        if self.backend == "numba":
            self.tables, self.work = tables, np.empty((13, n))
        else:  # plain Python indexes lists far faster than numpy arrays
            self.tables, self.work = tables.tolist(), np.zeros((13, n)).tolist()

    def local(self, x: float, y: float, z: float, q0, *, max_iterations: int,
              converge_m: float) -> tuple[np.ndarray, float, int]:
        """One Levenberg-Marquardt solve towards (x, y, z) from ``q0``: ``(q, D-H error (m), steps)``."""
        if self.backend == "numba":
            q = np.array(q0, dtype=float)
        else:
            q = [float(v) for v in q0]
        if len(q) != self.n:  # the compiled kernel does not check bounds
            raise ValueError(f"expected {self.n} joint angles, got {len(q)}")
        err2, it = lm_kernel.lm_run(self.n, self.tables, self.limited, x, y, z, q, self.work,
                                    max_iterations, converge_m * converge_m, *self.lam2)
        return np.asarray(q, dtype=float), math.sqrt(err2), it

    def random_start(self, rng: np.random.Generator) -> np.ndarray:
        return self.start_lo + self.start_span * rng.random(self.n)

    def generator(self, seed: int) -> np.random.Generator:
        """This solver's generator, reset to a state that depends only on ``seed``.

        ``np.random.default_rng(seed)`` hashes the seed through a
        ``SeedSequence`` (~7 us, as long as a whole solve); setting a PCG64
        state from two splitmix64 mixes of the seed costs ~1 us and is as
        reproducible.
        """
        s = _splitmix64(seed & _MASK64)
        self._bits.state = {"bit_generator": "PCG64", "has_uint32": 0, "uinteger": 0,
                            "state": {"state": (s << 64) | _splitmix64(s), "inc": _PCG_INC}}
        return self._rng


_SOLVERS: "weakref.WeakKeyDictionary[ArmModel, FastSolver]" = weakref.WeakKeyDictionary()


def _solver_for(model: ArmModel) -> FastSolver:
    s = _SOLVERS.get(model)
    if s is None:
        s = _SOLVERS[model] = FastSolver(model)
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
    """Position IK of one target by Levenberg-Marquardt on the D-H Jacobian, verified by Drake FK.

    Args:
        model: The arm model (a D-H arm; its joint limits are respected).
        p_W: Target position P in the world (m).
        seed: Seed of the random restarts (and of the first start when
            ``q_seed`` is None); recorded in the result.
        q_seed: First start (clamped to the limits); default a seeded random one.
        tolerance_m: Success threshold of the Drake-recomputed error (1e-9 m = 1e-6 mm).
        converge_m: D-H error at which a local solve stops.
        max_iterations: Steps per local solve.
        max_restarts: Random restarts after the first start (a count, never a time).

    Returns:
        An ``IkResult`` (solver ``lm``).  ``success`` is False with status
        ``unreachable`` (target beyond the arm's reach: the closest
        configuration found is returned) or ``not_solved``.
    """
    t0 = time.perf_counter()
    p, x, y, z = _checked_target(p_W)
    solver = _solver_for(model)
    arm = model.arm
    # arm.distance_to_workspace_m, in scalars; the shoulder is (0, 0, link 1).
    outside = math.sqrt(x * x + y * y + (z - arm.link_lengths_m[0]) ** 2) - solver.reach_m
    rng, start = _first_start(solver, arm, seed, q_seed)
    # Beyond reach every local solve ends at the same stretched-out pose: a few suffice.
    budget = 1 + (min(max_restarts, 2) if outside > 0 else max_restarts)
    best_q, best_err, steps, attempts = _restarts(
        solver, (x, y, z), start, rng, seed=seed, q_seed=q_seed, budget=budget,
        tolerance_m=tolerance_m, converge_m=converge_m, max_iterations=max_iterations)
    # The one independent check: Drake forward kinematics from the returned joints.
    ee = model.ee_position(best_q)
    ex, ey, ez = ee.tolist()
    error = math.sqrt((ex - x) ** 2 + (ey - y) ** 2 + (ez - z) ** 2)
    success = error <= tolerance_m
    result = IkResult(target_m=p, q=best_q, success=success, error_m=error, ee_m=ee, solver=SOLVER,
                      iterations=steps, attempts=attempts, solve_time_s=time.perf_counter() - t0,
                      seed=seed, error_before_polish_m=best_err)
    if not success:
        _explain_failure(result, arm, p, outside=outside, attempts=attempts, steps=steps, error=error)
    return result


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


def _first_start(solver: FastSolver, arm, seed: int, q_seed):
    """The first start and the generator drawn for it (None when ``q_seed`` is given)."""
    rng = None
    if q_seed is None:
        rng = solver.generator(seed)
        start = solver.random_start(rng)
    elif len(q_seed) != solver.n:
        raise InputError("q_seed", q_seed, f"needs {solver.n} finite joint angles")
    elif solver.limited:
        start = np.clip(np.asarray(q_seed, dtype=float), arm.q_lower, arm.q_upper)
    else:
        start = q_seed
    return rng, start


def _restarts(solver: FastSolver, xyz, start, rng, *, seed: int, q_seed, budget: int,
              tolerance_m: float, converge_m: float, max_iterations: int):
    """Local solves from ``start`` then seeded random starts: ``(best q, best error, steps, attempts)``."""
    x, y, z = xyz
    best_q, best_err, steps, attempts = None, math.inf, 0, 0
    while attempts < budget:
        attempts += 1
        try:
            q, err, it = solver.local(x, y, z, start, max_iterations=max_iterations, converge_m=converge_m)
        except ValueError:  # math.cos(inf) in the plain-Python kernel
            err = math.nan
        # A non-finite start is found here, not before: checking every angle first
        # would cost more than the solve.  (Random starts are always finite.)
        if math.isnan(err):
            raise InputError("q_seed", q_seed, f"needs {solver.n} finite joint angles")
        steps += it
        if best_q is None or err < best_err:
            best_q, best_err = q, err
        if err <= tolerance_m:
            break
        if rng is None:
            rng = solver.generator(seed)
        start = solver.random_start(rng)
    return best_q, best_err, steps, attempts


def _explain_failure(result: IkResult, arm, p: np.ndarray, *, outside: float, attempts: int,
                     steps: int, error: float) -> None:
    """Set a failed result's status (``unreachable`` or ``not_solved``) and reason."""
    if outside > 0:
        result.status = "unreachable"
        dist = float(np.linalg.norm(p - arm.shoulder_m))
        result.reason = (f"target is {dist * M_TO_MM:.3f} mm from the shoulder, beyond the arm's "
                         f"reach of {arm.reach_m * M_TO_MM:.3f} mm; closest configuration reported")
    else:
        result.status = "not_solved"
        result.reason = (f"no verified solution in {attempts} starts ({steps} LM steps); "
                         f"best error {error * M_TO_MM:.3g} mm")


def lm_solve_many(arm, P: np.ndarray, q0: np.ndarray, *, max_iterations: int = 100,
                  converge_m: float = 1e-13) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Levenberg-Marquardt for many targets, each from its own start (a drop-in for ``lm_batch``).

    Compiled (numba), this is one loop over targets, each stopping as soon as
    it converges; without numba it is the vectorised ``ik.batch.lm_batch``.

    Returns:
        ``(q, err, iterations)``: joints (N, n), D-H errors (N,) in metres,
        and steps per target.
    """
    P = np.ascontiguousarray(P, dtype=float).reshape(-1, 3)
    Q = np.array(q0, dtype=float, order="C").reshape(len(P), arm.num_joints)
    if lm_kernel.BACKEND != "numba":
        return lm_batch(arm, P, Q, max_iterations=max_iterations, converge_m=converge_m)
    tables, lam2 = kernel_tables(arm)
    err2 = np.empty(len(P))
    iters = np.empty(len(P), dtype=np.int64)
    lm_kernel.lm_many(arm.num_joints, tables, bool(arm.has_limits), P, Q, err2, iters,
                      np.empty((13, arm.num_joints)), int(max_iterations), converge_m * converge_m, *lam2)
    return Q, np.sqrt(err2), iters
