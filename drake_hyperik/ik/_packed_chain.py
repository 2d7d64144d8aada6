"""A plant's serial chain in the layout of the chain kernel (``ik._chain_kernel``), and its settings.

``pack_chain`` writes one row per joint axis (kind, column, axis, the fixed
transform before it) and the limits; ``damping`` and ``kernel_settings`` pack
the Levenberg-Marquardt scalars; ``work_buffer`` sizes the kernel's scratch
space; ``chain_of`` reads (and caches) a model's chain from its plant.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from drake_hyperik.arm._chain import KinematicChain

GEOM_COLUMNS = 19
"""Columns of a packed chain row: kind, column, axis (3), R_before (9, row-major), p_before (3),
R_before-is-identity flag, axis code (1, 2, 3 for +x, +y, +z; 0 any other axis)."""

_BIG = 1e300  # "no limit" inside the kernel (finite, so the clamps stay branch-free)


def pack_chain(chain, q_lower, q_upper) -> tuple[np.ndarray, np.ndarray]:
    """A chain in the kernel's layout.

    Args:
        chain: A :class:`~drake_hyperik.arm._chain.KinematicChain`.
        q_lower: Lower limit per chain column (rad or m), -inf where none.
        q_upper: Upper limit per chain column, +inf where none.

    Returns:
        ``(geom, limits)``: ``geom`` (m + 1, 19), one row per axis (kind 0
        revolute / 1 prismatic, column, axis, R_before, p_before, identity
        flag, axis code) and a last row with R_tip in the R slot and p_tip in the p slot;
        ``limits`` (2, n) lower and upper, +-1e300 where there is none.
    """
    rows = []
    for ax in list(chain.axes) + [None]:
        row = np.zeros(GEOM_COLUMNS)
        if ax is None:
            R, p = np.asarray(chain.R_tip, float), np.asarray(chain.p_tip, float)
        else:
            R, p = np.asarray(ax.R_before, float), np.asarray(ax.p_before, float)
            row[0] = 0.0 if ax.kind == "revolute" else 1.0
            row[1] = ax.column
            row[2:5] = ax.axis
            for code, unit in ((1.0, (1, 0, 0)), (2.0, (0, 1, 0)), (3.0, (0, 0, 1))):
                if np.array_equal(np.asarray(ax.axis, float), unit):
                    row[18] = code
        row[5:14] = R.reshape(9)
        row[14:17] = p
        row[17] = 1.0 if np.array_equal(R, np.eye(3)) else 0.0
        rows.append(row)
    lo = np.where(np.isfinite(q_lower), q_lower, -_BIG).astype(float)
    hi = np.where(np.isfinite(q_upper), q_upper, _BIG).astype(float)
    if lo.shape != (chain.num_positions,) or hi.shape != lo.shape:
        raise ValueError(f"limits need {chain.num_positions} values per side")
    return np.ascontiguousarray(np.vstack(rows)), np.ascontiguousarray(np.vstack([lo, hi]))


def length_scale_m(chain, q_lower, q_upper) -> float:
    """The chain's length (m): its fixed offsets plus the finite ranges of its prismatic axes."""
    total = sum(float(np.linalg.norm(ax.p_before)) for ax in chain.axes)
    total += float(np.linalg.norm(chain.p_tip))
    for ax in chain.axes:
        if ax.kind == "prismatic":
            span = max(abs(float(q_lower[ax.column])), abs(float(q_upper[ax.column])))
            total += span if math.isfinite(span) else 0.0
    return max(total, 1e-3)


def damping(scale_m: float) -> tuple[float, float, float]:
    """lambda^2 initial, smallest and largest (m^2) for a chain of length ``scale_m`` (|J J^T| ~ scale^2)."""
    s2 = scale_m * scale_m
    return 1e-4 * s2, 1e-24 * s2, 1e4 * s2


def kernel_settings(
    mode: int, w: float, max_iterations: int, converge_m: float, converge_rad: float, lam2: tuple[float, float, float]
) -> np.ndarray:
    """The packed scalars of ``chain_kernel.lm_run``."""
    return np.array([mode, w, max_iterations, converge_m * converge_m, converge_rad * converge_rad, *lam2])


def work_buffer(n: int, m: int) -> np.ndarray:
    """The kernel's work buffer for ``n`` columns and ``m`` axes."""
    k = max(6, n)
    return np.zeros(15 * n + 6 * m + k * k + k + 24)


_CHAINS: "weakref.WeakKeyDictionary[object, KinematicChain]" = weakref.WeakKeyDictionary()


def chain_of(model) -> KinematicChain:
    """The chain from the world to ``model.tip``: ``model.chain``, else read from the plant (cached)."""
    chain = getattr(model, "chain", None)
    if chain is not None:
        return chain
    chain = _CHAINS.get(model)
    if chain is None:
        chain = _CHAINS[model] = KinematicChain(model.plant, model.plant.world_frame(), model.tip)
    return chain
