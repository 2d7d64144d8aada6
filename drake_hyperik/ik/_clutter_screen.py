"""The LM stage's compiled screen: LM from seeded starts, each answer scored, threaded starts laid on the way.

``lm_screen`` solves the position task by LM (``ik._chain_kernel.lm_solve``)
from rows of chain starts one after the other and scores each answer (m: link
points in the bounding boxes; g: axis points in the grown boxes), stopping at
the first on the target with g = 0.  ``lm_stage`` is the same loop with the
target's box terms (``scene._free_grid.box_terms``: the radius g leaves out,
the way out of the nearest box) and the threaded starts (``ik._clutter_thread.
thread_rows``) computed inside it, when the loop reaches them: one compiled
call per solve instead of one per step (each call's dispatch checks every
argument's type, ~1 us an argument on a cold cache), with the same answers
row for row.  Used by ``ik._clutter_lm``; nothing here decides success.

One source, two backends, as ``ik._chain_kernel``.
"""

from __future__ import annotations

import os

import drake_hyperik.ik._chain_kernel as chain_kernel
import drake_hyperik.ik._clutter_thread as clutter_thread
import drake_hyperik.scene._free_grid as free_grid
import drake_hyperik.scene._point_kernel as point_kernel

_lm_solve = chain_kernel.lm_solve
_walk = point_kernel.skeleton_walk
_count = point_kernel.count_in_boxes
_count_away = point_kernel.count_axis_away
_box_terms = free_grid.box_terms
_thread_rows = clutter_thread.thread_rows


def lm_screen(
    geom,
    limits,
    target,
    Q,
    first,
    last,
    out,
    work,
    max_iterations,
    converge_p2,
    lam2,
    lam2_min,
    lam2_max,
    sgeom,
    skel,
    C,
    aw,
    ow,
    wts,
    wstart,
    lfirst,
    radius,
    cosv,
    sinv,
    lo,
    hi,
    gfirst,
    glo,
    ghi,
    tol2,
    rho2,
    link_radius,
):
    """LM from rows ``first`` ... ``last - 1`` of ``Q`` (chain positions, in place) until one is clear.

    Fills ``out[k]`` with |e_p|^2 (m^2), m and g of each row solved, and returns
    the next row: one past the first row with |e_p|^2 <= ``tol2`` and g = 0, or
    ``last`` when there is none.
    """
    for k in range(first, last):
        ep2, er2, it = _lm_solve(
            geom, limits, 3, target, 0.0, Q[k], work, max_iterations, converge_p2, 0.0, lam2, lam2_min, lam2_max
        )
        _walk(sgeom, skel, Q[k], C, aw, ow)
        out[k, 0] = ep2
        out[k, 1] = _count(C, wts, wstart, lfirst, radius, cosv, sinv, lo, hi)
        out[k, 2] = _count_away(C, wts, wstart, gfirst, glo, ghi, target, rho2, link_radius, cosv, sinv)
        if ep2 <= tol2 and out[k, 2] == 0:
            return k + 1
    return last


def rho2_of(rho):
    """The squared radius g leaves out from ``box_terms``' largest ``margin - d`` (0 when none is positive)."""
    return 0.0 if rho <= 0.0 else (rho * (1.0 + 1e-6)) ** 2


def lm_stage(
    geom,
    limits,
    target,
    Q,
    first,
    last,
    thread_at,
    thread_count,
    out,
    work,
    max_iterations,
    converge_p2,
    lam2,
    lam2_min,
    lam2_max,
    sgeom,
    skel,
    C,
    aw,
    ow,
    wts,
    wstart,
    lfirst,
    radius,
    cosv,
    sinv,
    lo,
    hi,
    gfirst,
    glo,
    ghi,
    tol2,
    margin,
    link_radius,
    normal,
    cells,
    n,
    origin,
    h,
    skips,
    shoulder,
    lengths,
    s0,
    dirs,
    cosmin,
    base,
    scratch,
    points,
    J,
    A,
    y,
    fit_iterations,
    fit_raises,
    fit_tol2,
):
    """``lm_screen`` of rows ``first`` ... ``last - 1``, rows ``thread_at`` ... ``thread_at + thread_count - 1`` threaded first.

    The rows from ``thread_at`` are fitted to the skeleton laid to ``target``
    (``thread_rows``, ``normal`` filled with the way out of the nearest box)
    just before LM reaches them; a negative ``thread_at`` (threaded already)
    threads none.  Returns the next row, as ``lm_screen``: past ``thread_at``
    only once the rows were threaded.
    """
    rho2 = rho2_of(_box_terms(lo, hi, target, margin, normal))
    k = first
    if 0 <= thread_at < last and k <= thread_at:
        k = lm_screen(
            geom,
            limits,
            target,
            Q,
            k,
            thread_at,
            out,
            work,
            max_iterations,
            converge_p2,
            lam2,
            lam2_min,
            lam2_max,
            sgeom,
            skel,
            C,
            aw,
            ow,
            wts,
            wstart,
            lfirst,
            radius,
            cosv,
            sinv,
            lo,
            hi,
            gfirst,
            glo,
            ghi,
            tol2,
            rho2,
            link_radius,
        )
        if k < thread_at or k > first and out[k - 1, 0] <= tol2 and out[k - 1, 2] == 0:
            return k  # a clear answer before the threaded rows
        _thread_rows(
            cells,
            n,
            origin,
            h,
            skips,
            target,
            normal,
            shoulder,
            lengths,
            s0,
            dirs,
            cosmin,
            base,
            scratch,
            points,
            sgeom,
            skel,
            limits,
            Q,
            thread_at,
            min(thread_at + thread_count, last),
            C,
            aw,
            ow,
            J,
            A,
            y,
            fit_iterations,
            fit_raises,
            fit_tol2,
        )
    return lm_screen(
        geom,
        limits,
        target,
        Q,
        k,
        last,
        out,
        work,
        max_iterations,
        converge_p2,
        lam2,
        lam2_min,
        lam2_max,
        sgeom,
        skel,
        C,
        aw,
        ow,
        wts,
        wstart,
        lfirst,
        radius,
        cosv,
        sinv,
        lo,
        hi,
        gfirst,
        glo,
        ghi,
        tol2,
        rho2,
        link_radius,
    )


if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA") and chain_kernel.BACKEND == "numba":
    import numba

    _jit = numba.njit(cache=True, nogil=True)
    lm_screen = _jit(lm_screen)
    rho2_of = _jit(rho2_of)
    lm_stage = _jit(lm_stage)
