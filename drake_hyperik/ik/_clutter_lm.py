"""The latency stage of the constraint formulation among obstacles: the position task first, by compiled LM.

Most targets of the paper's scenes have collision-free solutions all around, so
the constraint formulation's SNOPT solve (position constraint + minimum-distance
constraint, Sect. 3.3) is usually more than is needed.  ``LmScreen.run`` solves
the position task alone, E(theta) = P, by Levenberg-Marquardt on the chain's
analytic Jacobian (``ik._chain_kernel.lm_solve``) from seeded random starts, one
after the other in one compiled loop, and scores each answer as it comes:

* m, the paper's Eq. (6) count (link points in bounding boxes, Table 2), and
* g, the same count of the axis points against the boxes grown by the link
  radius plus the clearance asked (the link's own surface kept that far off).

The loop stops at the first answer that reaches the target with g = 0 (the
likeliest to keep the clearance), so a target with free solutions all around
costs one or two LM solves and no point array.  A target inside a grown box
holds the tool's own axis points near it in that box whatever the joints: g
counts those by the link's surface points against the box shrunk back
(``scene._point_kernel.count_axis_away``, ``LmScreen.rho2``).  The starts:
``LM_RANDOM_FIRST`` seeded random ones, then ``LM_THREADED`` threaded through
the free space to the target (``ik._clutter_thread``: a duct's or a window's
way in, which few random starts find), then random ones again.  The caller verifies that answer
exactly, as it verifies a SNOPT answer (Drake FK, exact SceneGraph distances >=
the clearance asked, the formulation's own clearance, the joint limits), goes on
from the next start if it fails, then tries the answers with m = 0, and falls
back to SNOPT with the distance constraint, warm-started from the best Eq. (6)
answer, when none passes.  Nothing here decides success.
"""

from __future__ import annotations

import math

import numpy as np

import drake_hyperik.scene._free_grid as free_grid
from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.ik._clutter_push import push_buffers, push_clear
from drake_hyperik.ik._clutter_screen import lm_screen, lm_stage
from drake_hyperik.ik._clutter_thread import FreeSpace
from drake_hyperik.ik._fast import fast_solver
from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._skeleton_fit import FIT_ITERATIONS, FIT_RAISES, FIT_TOLERANCE_M
from drake_hyperik.ik._solve import constraint_checks
from drake_hyperik.scene._point_kernel import PointCounter
from drake_hyperik.scene._points import LinkPointModel
from drake_hyperik.units import M_TO_MM

# Seeded starts the LM stage may solve before SNOPT takes over (a count, never a time).
LM_STARTS = 128
# Starts screened against the grown boxes before the answers with no point in a box and at
# most LM_NEAR_G points in the grown boxes are tried.
LM_GROWN_STARTS = 16
LM_NEAR_G = 2
# Answers pushed out of the grown boxes (ik.clutter_push) after all starts (one after the first
# LM_GROWN_STARTS), fewest points first, and steps per push.
LM_PUSHES = 4
LM_PUSH_STEPS = 10
# Random starts solved before LM_THREADED starts fitted to a skeleton laid through the free space
# (ik.clutter_thread).
LM_RANDOM_FIRST = 4
LM_THREADED = 2
# Most LM answers the stage verifies exactly before SNOPT takes over.
LM_EXACT_CHECKS = 24

_box_terms = free_grid.box_terms


def _static_links(arm: Arm, first: int) -> int:
    """Leading links that no joint moves (a base link: its grown count is the scene's, not the answer's)."""
    rng = np.random.default_rng(0)
    lo = np.where(np.isfinite(arm.q_lower), arm.q_lower, -np.pi)
    hi = np.where(np.isfinite(arm.q_upper), arm.q_upper, np.pi)
    C = arm.joint_centres(rng.uniform(lo, hi, (4, arm.num_positions)))
    k = first
    while k < C.shape[1] - 1 and np.all(np.ptp(C[:, k : k + 2, :], axis=0) < 1e-12):
        k += 1
    return k


class LmScreen:
    """The LM stage of one scene, built once: the packed chain, the boxes, the grown boxes, work buffers.

    Args:
        arm: The arm.
        model: The arm's ``ArmModel`` whose chain the LM runs on (the verifier's).
        lower_m, upper_m: The bounding boxes (B, 3).
        point_model: The paper's link points (Table 2).
        margin_m: Growth of the boxes for g: the link radius plus the clearance asked.
        tolerance_m: Position error counted as reached.
    """

    def __init__(
        self,
        arm: Arm,
        model,
        lower_m: np.ndarray,
        upper_m: np.ndarray,
        *,
        point_model: LinkPointModel,
        margin_m: float,
        tolerance_m: float,
    ):
        self.arm = arm = as_arm(arm)
        self.solver = fast_solver(model)
        self.counter = PointCounter(arm, lower_m, upper_m, point_model)
        self.grown = PointCounter(arm, lower_m, upper_m, point_model, grow_m=margin_m, axis_only=True)
        if list(self.solver.columns) != self.counter.columns:
            raise ValueError("the model's chain and the arm's chain have different columns")
        self.gfirst = _static_links(arm, self.counter.first)
        self.tol2 = float(tolerance_m) ** 2
        self.margin_m = float(margin_m)
        self._push = push_buffers(self.solver.n)
        # The free-space grid of the threaded starts: only among boxes, for a finite reach (a
        # prismatic joint without limits has none: its starts stay random).
        self.free: FreeSpace | None = None
        if len(self.grown.lower) and math.isfinite(arm.reach_m) and arm.reach_m > 0:
            self.free = FreeSpace(
                self.counter,
                self.solver.limits,
                self.solver.n,
                arm.shoulder_m,
                _static_links(arm, 0),
                arm.reach_m,
                self.grown.lower,
                self.grown.upper,
                margin_m,
            )
        # ``lm_stage``'s arguments that stay the same (buffers filled in place), laid out once.
        self._stage_args: tuple | None = None
        if self.free is not None:
            c, g, s, f = self.counter, self.grown, self.solver, self.free
            self._stage_args = (
                (s.work, 100, 1e-26, *s.lam2, c.geom, c.skel, c.C, c.aw, c.ow, c.wts, c.wstart, c.first, c.radius)
                + (c.cosv, c.sinv, c.lower, c.upper, self.gfirst, g.lower, g.upper, self.tol2, self.margin_m)
                + (arm.link_radius_m, np.zeros(3), f.grids(), f.n, f.origin, f.h, f._skips, f.shoulder, f.lengths)
                + (f.s0, f._dirs, f.cosmin, f.base, f._scratch, f.points, f.J, f.A, f.y, FIT_ITERATIONS, FIT_RAISES)
                + (FIT_TOLERANCE_M**2,)
            )
        # Built with the problem, not in a timed solve: the grids, and each compiled function loaded once.
        Q = self.random_starts(self.solver.generator(0), 2)
        if self.free is not None:
            self.free.thread(arm.shoulder_m + np.array([arm.reach_m, 0.0, 0.0]) * 0.5, Q, 0, 1)
        self.run(arm.shoulder_m, Q, 0, 1, np.zeros((2, 3)))
        self.stage(arm.shoulder_m, Q, 0, 2, 1, np.zeros((2, 3)))

    def random_starts(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` chain starts drawn as ``ik._starts.random_configurations`` draws plant positions."""
        s = self.solver
        Q = rng.random((count, s.nq))
        Q *= s.start_span  # in place: the same figures as start_lo + start_span * u
        Q += s.start_lo
        return Q if s.identity else np.ascontiguousarray(Q[:, s.columns])

    def thread(self, p: np.ndarray, Qc: np.ndarray, first: int, last: int, normal: np.ndarray | None = None) -> None:
        """Rows ``first`` ... ``last - 1`` of ``Qc`` fitted to the skeleton laid through the free space to ``p``.

        ``ik._clutter_thread``; the rows stay random when nothing is laid (``p`` in free sight of the
        shoulder, or no grid: no boxes, or no finite reach).  ``normal``: :meth:`terms` of ``p``'s
        (computed when None).
        """
        if self.free is not None:
            self.free.thread(p, Qc, first, last, self.terms(p)[1] if normal is None else normal)

    def run(
        self, p: np.ndarray, Qc: np.ndarray, first: int, last: int, out: np.ndarray, rho2: float | None = None
    ) -> int:
        """``lm_screen`` of rows ``first`` to ``last - 1``, stopping at g = 0; the next row.

        ``rho2``: :meth:`rho2` of ``p`` (computed when None; a caller running many calls passes it once).
        """
        c, g, s = self.counter, self.grown, self.solver
        lam2, lam2_min, lam2_max = s.lam2
        return int(
            lm_screen(
                s.geom,
                s.limits,
                p,
                Qc,
                first,
                last,
                out,
                s.work,
                100,
                1e-26,
                lam2,
                lam2_min,
                lam2_max,
                c.geom,
                c.skel,
                c.C,
                c.aw,
                c.ow,
                c.wts,
                c.wstart,
                c.first,
                c.radius,
                c.cosv,
                c.sinv,
                c.lower,
                c.upper,
                self.gfirst,
                g.lower,
                g.upper,
                self.tol2,
                self.rho2(p) if rho2 is None else rho2,
                self.arm.link_radius_m,
            )
        )

    def stage(self, p: np.ndarray, Qc: np.ndarray, first: int, last: int, thread_at: int, out: np.ndarray) -> int:
        """:meth:`run` of rows ``first`` to ``last - 1``, rows ``thread_at`` on threaded (:meth:`thread`) when it reaches them.

        One compiled call (``ik._clutter_screen.lm_stage``); a negative ``thread_at`` threads none (no
        grid: :meth:`run`).  Past ``thread_at`` only once those rows were threaded.
        """
        if self._stage_args is None:
            return self.run(p, Qc, first, last, out)
        s = self.solver
        return int(lm_stage(s.geom, s.limits, p, Qc, first, last, thread_at, LM_THREADED, out, *self._stage_args))

    def rho2(self, p: np.ndarray) -> float:
        """The squared radius around target ``p`` whose axis points g leaves out (0 unless ``p`` is in a grown box).

        An axis point within ``margin - d`` of a target at distance d from a bounding
        box lies in that grown box whatever the configuration, so g = 0 could never
        happen; g counts the points beyond that radius (their direction decides), and
        the exact check decides the tool's end.
        """
        return self.terms(p)[0]

    def terms(self, p: np.ndarray) -> tuple[float, np.ndarray]:
        """``(rho2, normal)`` of target ``p``: :meth:`rho2`, and the way out of the box nearest ``p`` (``FreeSpace.normal``).

        One compiled pass over the boxes (``scene._free_grid.box_terms``), once per solve.
        """
        c = self.counter
        normal = np.zeros(3)
        rho = float(_box_terms(c.lower, c.upper, np.asarray(p, dtype=float), self.margin_m, normal))
        return (0.0 if rho <= 0.0 else (rho * (1.0 + 1e-6)) ** 2), normal

    def push(self, p: np.ndarray, q: np.ndarray) -> int:
        """``ik._clutter_push.push_clear`` of one chain answer ``q`` (in place); the grown-box points left."""
        c, g, s = self.counter, self.grown, self.solver
        lam2, lam2_min, lam2_max = s.lam2
        grad, qn = self._push
        return int(
            push_clear(
                s.geom,
                s.limits,
                p,
                q,
                s.work,
                lam2,
                lam2_min,
                lam2_max,
                c.geom,
                c.skel,
                c.C,
                c.aw,
                c.ow,
                c.wts,
                c.wstart,
                self.gfirst,
                g.lower,
                g.upper,
                grad,
                qn,
                self.tol2,
                LM_PUSH_STEPS,
            )
        )

    def to_plant(self, q_chain: np.ndarray) -> np.ndarray:
        """Plant positions of one chain answer."""
        return self.solver.to_plant(np.array(q_chain, dtype=float))


def eq6_values_mm2(
    arm: Arm, Q: np.ndarray, p_W_target: np.ndarray, counter: PointCounter, *, box_penalty: float
) -> np.ndarray:
    """Eq. (6), f = D^2 (mm^2) + C m, as ``scene.points.penalty_objective_mm2``, m counted by ``counter``."""
    arm = as_arm(arm)
    e = (arm.tip_position(Q) - np.asarray(p_W_target, dtype=float)) * 1000.0
    return np.sum(e * e, axis=-1) + box_penalty * counter.counts(Q)


def solve_lm_first(problem, p: np.ndarray, rng: np.random.Generator, seed: int):
    """The LM stage of ``problem`` (a ``ClutterProblem``) for target ``p``: ``(verified IkResult or None, start)``.

    The compiled screen stops at each answer clear of the grown boxes (g = 0),
    from ``LM_RANDOM_FIRST`` random starts, then ``LM_THREADED`` threaded ones
    (``LmScreen.thread``), then random ones; after the first ``LM_GROWN_STARTS`` starts, the answers so far with no link
    point in a box (m = 0) and at most ``LM_NEAR_G`` grown-box points are tried,
    fewest first (a target near an obstacle may have no g = 0 answer), then the
    one with the fewest grown-box points, pushed out (``ik._clutter_push``); after
    all ``LM_STARTS``, the same with ``LM_PUSHES`` pushes, then every remaining
    m = 0 answer.
    Each is verified as a SNOPT answer is (``problem._accept_constraint``, joint
    limits, Drake FK error), at most ``LM_EXACT_CHECKS`` of them.  The best
    Eq. (6) answer (plant positions) is SNOPT's start when none passes.
    """
    screen = problem._screen
    Qc = screen.random_starts(rng, LM_STARTS)
    out = np.zeros((LM_STARTS, 3))
    tried: set[int] = set()
    pushed: set[int] = set()

    def verify(j: int, attempts: int) -> IkResult | None:
        tried.add(j)
        return _verified(problem, p, screen.to_plant(Qc[j]), seed, attempts)

    k = 0
    threaded = False
    for last, g_most, pushes in ((LM_GROWN_STARTS, LM_NEAR_G, 1), (LM_STARTS, None, LM_PUSHES)):
        while k < last and len(tried) < LM_EXACT_CHECKS:
            # One compiled call to the next clear answer, the threaded rows laid on the way.
            k = screen.stage(p, Qc, k, last, -1 if threaded else LM_RANDOM_FIRST, out)
            threaded = threaded or k > LM_RANDOM_FIRST
            if out[k - 1, 0] <= screen.tol2 and out[k - 1, 2] == 0:
                result = verify(k - 1, k)
                if result is not None:
                    return result, result.q
        reached = out[:k, 0] <= screen.tol2
        near = reached & (out[:k, 1] == 0) & (out[:k, 2] <= (LM_NEAR_G if g_most is None else g_most))
        # The answers on the target nearly clear (m = 0, few grown-box points), fewest first; then
        # (a push costs ~20 LM starts) those still in a grown box pushed out; then the other m = 0 ones.
        for stage in ("near", "push", "rest"):
            if stage == "push":
                rows = np.flatnonzero(reached & (out[:k, 2] > 0) & ~np.isin(np.arange(k), list(pushed)))
                rows = rows[np.argsort(out[rows, 2], kind="stable")][:pushes]
                for j in rows:
                    pushed.add(int(j))
                    out[j, 2] = screen.push(p, Qc[j])
                    out[j, 1] = screen.counter.counts(screen.to_plant(Qc[j]))
                    tried.discard(int(j))
                rows = rows[out[rows, 2] == 0]
            else:
                pick = near if stage == "near" else (reached & (out[:k, 1] == 0) & (g_most is None))
                rows = np.flatnonzero(pick)
                rows = rows[np.argsort(out[rows, 2], kind="stable")]
            for j in rows:
                if len(tried) >= LM_EXACT_CHECKS:
                    break
                if int(j) not in tried:
                    result = verify(int(j), k)
                    if result is not None:
                        return result, result.q
    f = out[:k, 0] * (M_TO_MM * M_TO_MM) + problem.options.box_penalty * out[:k, 1]  # Eq. (6), mm^2
    return None, screen.to_plant(Qc[int(np.argmin(f))])


def _verified(problem, p: np.ndarray, q: np.ndarray, seed: int, attempts: int) -> IkResult | None:
    """An LM answer verified as a SNOPT answer is, as an ``IkResult``; None if it fails."""
    model = problem.verifier.model
    ee = model.tip_position(q)
    d = ee - p
    err = math.sqrt(d.dot(d))  # as np.linalg.norm of a vector
    if err > problem.options.tolerance_m:
        return None
    held, figures = constraint_checks(model, q)
    if not held:
        return None
    report = problem.verifier.check(q, count_points=False)  # kept: _accept_constraint reads it again
    if not (report.collision_free and problem._clearance_figures(report.min_distance_m)["clearance_holds"]):
        return None  # the exact distances fail already: no need to evaluate the formulation's own constraint
    ok, extra = problem._accept_constraint(q)
    if not ok:
        return None
    figures.update(extra)
    figures.update({"stopped_by": "first_verified", "stage": "lm"})
    return IkResult(
        target_m=p, q=q, success=True, error_m=err, tip_m=ee, solver="lm", attempts=attempts, seed=seed, checks=figures
    )
