"""Where local solves start: seeded random configurations within the limits, and the arm stretched at a far target."""

from __future__ import annotations

import math

import numpy as np

from drake_hyperik.arm._plant import ArmModel


def random_configurations(arm, rng: np.random.Generator, count: int) -> np.ndarray:
    """Uniform start points: within the joint limits, or [-pi, pi] where a joint has none."""
    lo = np.where(np.isfinite(arm.q_lower), arm.q_lower, -math.pi)
    hi = np.where(np.isfinite(arm.q_upper), arm.q_upper, math.pi)
    # rng.uniform(lo, hi, size) draws the same numbers (lo + (hi - lo) U) at twice the cost with array bounds.
    return lo + (hi - lo) * rng.random((count, arm.num_positions))


def stretched_toward(model: ArmModel, p_W_target: np.ndarray) -> np.ndarray | None:
    """The closest configuration to an out-of-reach target: the arm stretched from the shoulder at it.

    For the paper's arm (joint 1 about the base z axis, then pitch/yaw pairs,
    straight and level at q = 0) theta_1 is the target's azimuth, the first
    pitch its elevation seen from the shoulder, every other joint 0; the tip
    is then ``reach`` from the shoulder on the line to the target, at the
    least possible distance ``|P - shoulder| - reach``.  Returns None when the
    construction does not give that distance by Drake FK (another geometry) or
    leaves the joint limits.
    """
    arm = model.arm
    d = np.asarray(p_W_target, dtype=float) - arm.shoulder_m
    dist = float(np.linalg.norm(d))
    if dist <= arm.reach_m or arm.num_positions < 2:
        return None
    azimuth, elevation = math.atan2(d[1], d[0]), math.atan2(d[2], math.hypot(d[0], d[1]))
    best = None
    for a, e in (
        (azimuth, elevation),
        (azimuth + math.pi, math.pi - elevation),
        (azimuth - math.pi, math.pi - elevation),
        (azimuth, -elevation),
    ):
        q = np.zeros(arm.num_positions)
        q[0], q[1] = a, e
        if np.any(q < arm.q_lower) or np.any(q > arm.q_upper):
            continue
        err = model.position_error_m(q, p_W_target)
        if abs(err - (dist - arm.reach_m)) <= 1e-12 and (best is None or err < best[0]):
            best = (err, q)
    return None if best is None else best[1]
