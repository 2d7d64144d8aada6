"""The paper's penalty method in clutter (Eq. 6 by Nelder-Mead).

It solves one target of a :class:`~drake_hyperik.ik._clutter.ClutterProblem`
and leaves the final acceptance to it: ``ClutterProblem.solve`` re-checks the
returned joints (exact distances, clearance asked) whichever way they came.
"""

from __future__ import annotations

import time

import numpy as np

from drake_hyperik.ik._result import IkResult
from drake_hyperik.ik._solve import constraint_checks, polish
from drake_hyperik.units import M_TO_MM


def solve_penalty(
    problem, p: np.ndarray, rng: np.random.Generator, seed: int, q_seed: np.ndarray | None, *, q_start=None
) -> IkResult:
    """Eq. (6) by Nelder-Mead from screened starts, ``options.attempt_limit`` solves at most.

    ``first`` mode stops at the first verified answer; ``nearest`` makes
    every solve and keeps the verified answer closest to ``q_seed``.
    ``q_start``: one solve from this start alone (a multi-start's local solve).
    """
    o = problem.options
    prog = problem.penalty_program
    prog.target_m = p
    model = problem.verifier.model
    nearest = o.solve_type == "nearest"
    q_ref = None
    if nearest:
        q_ref = np.zeros(problem.arm.num_positions) if q_seed is None else q_seed
        q_ref = np.clip(q_ref, problem.arm.q_lower, problem.arm.q_upper)
    t0 = time.perf_counter()
    best_any = None  # (Eq. 6 value, q, capped)
    found = None  # (seed distance, q, figures)
    attempts = 0
    limit = o.attempt_limit if q_start is None else 1
    stopped_by = "attempts"
    while attempts < limit:
        attempts += 1
        q, capped = prog.solve_once(problem.screened_start(p, rng) if q_start is None else np.asarray(q_start, float))
        if np.all(np.isfinite(q)):
            q_p = polish(model, q, p)
            # Polishing moves only along the position error; keep it if Eq. (6) agrees.
            if prog.value(q_p) <= prog.value(q):
                q = q_p
            err = model.position_error_m(q, p)
            f = prog.value(q)
            if best_any is None or f < best_any[0]:
                best_any = (f, q, capped)
            if err <= o.tolerance_m and f - (err * M_TO_MM) ** 2 < o.box_penalty / 2:
                held, figures = constraint_checks(model, q, q_ref=q_ref)
                ok, collision = problem.verifier.accept(q)
                figures.update(collision)
                if ok and held:
                    score = float(np.linalg.norm(q - q_ref)) if nearest else 0.0
                    if found is None or score < found[0]:
                        found = (score, q, figures)
                    if not nearest:
                        stopped_by = "first_verified"
                        break
        if time.perf_counter() - t0 >= o.time_budget_s and attempts < limit:
            stopped_by = "time_budget"
            break
    if found:
        q, figures = found[1], found[2]
    else:
        q = best_any[1] if best_any else np.zeros(problem.arm.num_positions)
        figures = constraint_checks(model, q, q_ref=q_ref)[1]
    figures["stopped_by"] = stopped_by
    ee = model.tip_position(q)
    err = float(np.linalg.norm(ee - p))
    result = IkResult(
        target_m=p,
        q=q,
        success=found is not None,
        error_m=err,
        tip_m=ee,
        solver="nelder-mead",
        attempts=attempts,
        seed=seed,
        checks=dict(figures),
    )
    if found is None:
        capped = bool(best_any and best_any[2])
        result.status = "not_converged" if capped else "not_solved"
        budget = "the time budget" if stopped_by == "time_budget" else f"{attempts} attempts"
        result.reason = (
            f"no verified collision-free solution in {budget} "
            f"({time.perf_counter() - t0:.3f} s); best error {err * M_TO_MM:.3g} mm"
            + ("; its solve stopped at the evaluation cap unconverged" if capped else "")
        )
    return result
