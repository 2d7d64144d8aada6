"""Every solver's set-up, written once: SNOPT, IPOPT and NLopt's Nelder-Mead.

The names users may give (``SOLVERS`` for one IK, ``GRADIENT_SOLVERS`` for the
constraint formulations) live here too, so a list of solver names is never
written twice.
"""

from __future__ import annotations

import dataclasses

from pydrake.solvers import IpoptSolver, NloptSolver, SnoptSolver, SolverOptions

from drake_hyperik.errors import InputError

SOLVERS = ("auto", "snopt", "ipopt", "nelder-mead", "lm")
# ``auto`` (the default): the fastest verified method -- the chain kernel's
# Levenberg-Marquardt (``lm``) when the task is one it takes (``KERNEL_TASKS``),
# then the constraint formulation, SNOPT then IPOPT, when its answer does not
# verify or the task asks what it cannot take (an approach axis, nearest mode).
# ``lm``: the kernel (ik.fast), compiled with numba; position and pose targets in
# ``first`` mode only, SNOPT as its fallback.
GRADIENT_SOLVERS = ("snopt", "ipopt")
FALLBACK_SOLVERS = ("snopt", "ipopt")
"""What ``auto`` runs, in order, after the kernel (or instead of it)."""
SOLVE_TYPES = ("first", "nearest")


def make_gradient_solver(name: str, *, max_iterations: int | None = None, ipopt_tol: float = 1e-10):
    """SNOPT or IPOPT with the project's options: ``(solver, SolverOptions)``.

    Args:
        name: ``snopt`` or ``ipopt``.
        max_iterations: Optional cap (SNOPT major iterations, IPOPT ``max_iter``).
        ipopt_tol: IPOPT's convergence tolerance.
    """
    opts = SolverOptions()
    solver: SnoptSolver | IpoptSolver
    if name == "snopt":
        solver = SnoptSolver()
        if max_iterations:
            opts.SetOption(solver.id(), "Major iterations limit", int(max_iterations))
    elif name == "ipopt":
        solver = IpoptSolver()
        opts.SetOption(solver.id(), "print_level", 0)
        opts.SetOption(solver.id(), "tol", ipopt_tol)
        if max_iterations:
            opts.SetOption(solver.id(), "max_iter", int(max_iterations))
    else:
        raise InputError("solver", name, f"is not one of {list(GRADIENT_SOLVERS)}")
    if not solver.available() or not solver.enabled():
        raise InputError("solver", name, "is not available in this Drake build")
    return solver, opts


def make_nelder_mead_solver(*, max_evals: int, xtol_rel: float):
    """NLopt's ``LN_NELDERMEAD`` (the paper's simplex search): ``(solver, SolverOptions)``.

    Args:
        max_evals: Objective evaluations per local solve (a count, so the
            answer does not depend on machine load).
        xtol_rel: Relative step tolerance.
    """
    solver = NloptSolver()
    opts = SolverOptions()
    opts.SetOption(solver.id(), "algorithm", "LN_NELDERMEAD")
    opts.SetOption(solver.id(), "max_eval", int(max_evals))
    opts.SetOption(solver.id(), "xtol_rel", float(xtol_rel))
    if not solver.available() or not solver.enabled():
        raise InputError("solver", "nelder-mead", "is not available in this Drake build")
    return solver, opts


def program_solver(name: str) -> str:
    """The solver of the ``MathematicalProgram`` behind ``name``: ``auto`` and ``lm`` run outside
    Drake first and fall back to SNOPT's program."""
    return "snopt" if name in ("auto", "lm") else name


def make_solver(name: str, *, max_iterations: int | None = None, nm_max_evals: int = 20000, nm_xtol_rel: float = 1e-10):
    """Any of ``SOLVERS`` with the project's options: ``(solver, SolverOptions)``."""
    name = program_solver(name)
    if name == "nelder-mead":
        return make_nelder_mead_solver(max_evals=nm_max_evals, xtol_rel=nm_xtol_rel)
    return make_gradient_solver(name, max_iterations=max_iterations)


def solve_in_turn(requested: str, options, solve):
    """The program formulation's answer: the solver asked, or ``auto``'s SNOPT then IPOPT in turn.

    ``solve(options, k)`` solves with the ``k``-th method's options.  A method
    this Drake build lacks is skipped (while another remains); the first
    success (or an ``unreachable`` answer) ends the turn, else the least error
    is kept.  The result records ``solver_requested``.
    """
    methods = FALLBACK_SOLVERS if requested == "auto" else (program_solver(requested),)
    result = None
    for k, method in enumerate(methods):
        opts = options if method == options.solver else dataclasses.replace(options, solver=method)
        try:
            r = solve(opts, k)
        except InputError as e:
            if e.field == "solver" and k + 1 < len(methods):  # this Drake build lacks it: the next one
                continue
            raise
        r.solver_requested = requested
        if result is None or r.success or r.error_m < result.error_m:
            result = r
        if r.success or r.status == "unreachable":
            break
    assert result is not None  # the last method raises rather than be skipped
    return result
