"""What a map point's fallback tried, in counts: the reason text of a point left ``blocked`` or ``not_solved``.

A failing SNOPT attempt of the cluttered fallback (``ik._clutter``, the
constraint formulation) mostly ends at its major-iteration cap
(``ClutterOptions.max_solver_iterations``); the reason says how many did, so a
``blocked`` row tells a restart that converged to an infeasible point from one
the cap stopped.  Counts only: rows do not depend on the machine.
"""

from __future__ import annotations

from drake_hyperik.ik._program import IkOptions


def tried_text(lm_solves: int, result, options) -> str:
    """``"<n> LM solve(s) and <k> attempt(s) of the <formulation> formulation (<notes>)"``.

    Args:
        lm_solves: The point's LM solves before the fallback.
        result: The fallback's ``IkResult`` (``checks["attempts_at_cap"]``, from
            ``ik._solve``, and ``checks["stopped_by"]``).
        options: Its ``ClutterOptions`` (the cap and ``stall_attempts``).
    """
    capped = result.checks.get("attempts_at_cap")
    notes = (
        []
        if capped is None
        else [f"{capped} stopped at {options.solver}'s {options.max_solver_iterations}-iteration cap"]
    )
    if result.checks.get("stopped_by") == "stalled":
        notes.append(f"the last {options.stall_attempts} in a row made no progress")
    tried = f"{lm_solves} LM solve(s) and {result.attempts} attempt(s) of the {options.formulation} formulation"
    return tried + (f" ({'; '.join(notes)})" if notes else "")


def free_options(attempts: int, tolerance_m: float, stall_attempts: int, time_budget_s: float) -> IkOptions:
    """The obstacle-free SNOPT IK that decides ``reachable`` when no LM answer reached the point.

    Its restarts end as the cluttered solve's do: after ``attempts``, or once ``stall_attempts`` in a
    row bring no lower error (``ik._stall``).  A point outside the arm's true workspace but inside
    its reach ball (a snake whose limits keep it from curling back) ends every restart at the same
    least error: 3 solves, not ``attempts``.
    """
    return IkOptions(
        solver="snopt",
        time_budget_s=time_budget_s,
        max_attempts=attempts,
        tolerance_m=tolerance_m,
        stall_attempts=stall_attempts,
    )


def free_text(result, options) -> str:
    """``"<k> obstacle-free SNOPT attempt(s)"``, and when they stalled, how many in a row made no progress.

    Args:
        result: The obstacle-free ``IkResult`` (None: none ran).
        options: Its ``IkOptions`` (``stall_attempts``).
    """
    if result is None:
        return "0 obstacle-free SNOPT attempt(s)"
    stalled = result.checks.get("stopped_by") == "stalled"
    note = f" (the last {options.stall_attempts} in a row made no progress)" if stalled else ""
    return f"{result.attempts} obstacle-free SNOPT attempt(s){note}"
