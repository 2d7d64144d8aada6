"""Verification of a solved path at and between its waypoints (exact clearance, deviation)."""

from __future__ import annotations

import math
import time

import numpy as np

from drake_hyperik.arm._arm import wrap_angle
from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.paths._check import ObstacleCheck
from drake_hyperik.paths._held_tool import tool_angles_rad
from drake_hyperik.paths._solution import PathSolution


def _sample_segments(model: ArmModel, solution: PathSolution, check: ObstacleCheck | None, res: float):
    """Sample every joint-space segment (home to waypoint 0 included) at ``res`` (rad) per joint.

    Returns:
        ``(samples, max_deviation_m, worst_deviation_segment, min_clearance_m,
        worst_clearance_segment)``; the clearance figures only with ``check``
        (else ``inf`` and None).
    """
    path = solution.path
    has_obs = check is not None
    min_clear, worst_clear_seg = math.inf, None
    max_dev, worst_dev_seg = 0.0, None
    samples = 0
    for k, qs in _samples(solution, res):  # k: waypoint index of the segment's start (-1: from home)
        samples += len(qs)
        if k >= 0:
            dev = path.piece_distance_m(k, model.arm.tip_position(qs))
            if dev.max() > max_dev:
                max_dev, worst_dev_seg = float(dev.max()), k
        if has_obs:
            assert check is not None
            c = min(check.clearance_m(x) for x in qs)
            if c < min_clear:
                min_clear, worst_clear_seg = c, k
    return samples, max_dev, worst_dev_seg, min_clear, worst_clear_seg


def _verify_held_tool(model: ArmModel, solution: PathSolution, res: float) -> None:
    """The held tool's angles by Drake FK at every waypoint and at every sample between (``_samples``).

    Fills ``orientation_error_rad`` / ``approach_angle_rad`` per waypoint and, in
    ``between``, ``max_orientation_error_rad`` / ``max_approach_angle_rad`` with the
    segment where each is worst (-1: the move from home).
    """
    held = solution.held_tool
    assert held is not None  # called only for a path that holds a tool
    at = [tool_angles_rad(model, x, held) for x in solution.q]
    if held.orientation_rpy_rad is not None:
        solution.orientation_error_rad = np.array([o for o, _ in at], dtype=float)
    if held.approach_axis is not None:
        solution.approach_angle_rad = np.array([a for _, a in at], dtype=float)
    worst = {"orientation_error": (0.0, None), "approach_angle": (0.0, None)}
    for k, qs in _samples(solution, res):
        for x in qs:
            for name, value in zip(worst, tool_angles_rad(model, x, held)):
                if value is not None and value > worst[name][0]:
                    worst[name] = (value, k)
    for name, asked in (("orientation_error", held.orientation_rpy_rad), ("approach_angle", held.approach_axis)):
        if asked is not None:
            solution.between[f"max_{name}_rad"] = worst[name][0]
            solution.between[f"worst_{name}_segment"] = worst[name][1]


def _samples(solution: PathSolution, res: float):
    """``(segment, configurations)`` of every joint-space segment, sampled as ``_sample_segments`` does."""
    q = solution.q
    seq = q if solution.q_home is None else np.vstack([solution.q_home[None], q])
    offset = 0 if solution.q_home is None else 1
    for i in range(len(seq) - 1):
        delta = wrap_angle(seq[i + 1] - seq[i])
        m = max(2, int(math.ceil(float(np.abs(delta).max()) / res)))
        t = np.arange(1, m) / m
        yield i - offset, seq[i] + t[:, None] * delta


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
        by the waypoint it starts from; -1 is the move from home).  When the
        path holds the tool (``solution.held_tool``), ``orientation_error_rad``
        and/or ``approach_angle_rad`` per waypoint and, between,
        ``max_orientation_error_rad`` / ``max_approach_angle_rad`` with their worst
        segments, all by Drake FK at the same samples.
    """
    t0 = time.perf_counter()
    res = resolution_rad or math.radians(1.0)
    path, q = solution.path, solution.q
    has_obs = check is not None and check.has_obstacles
    solution.errors_m = np.array(
        [model.position_error_m(q[k], path.waypoints_m[k]) for k in range(len(q))], dtype=float
    )
    if has_obs:
        assert check is not None
        solution.clearance_m = np.array([check.clearance_m(x) for x in q], dtype=float)
        solution.colliding_points = np.asarray(check.colliding_points(q), dtype=int).reshape(-1)
    samples, max_dev, worst_dev_seg, min_clear, worst_clear_seg = _sample_segments(
        model, solution, check if has_obs else None, res
    )
    solution.between = {
        "samples_between": samples,
        "resolution_deg": math.degrees(res),
        "max_deviation_m": max_dev,
        "worst_deviation_segment": worst_dev_seg,
    }
    if has_obs:
        solution.between["min_clearance_m"] = min_clear
        solution.between["worst_clearance_segment"] = worst_clear_seg
    if solution.held_tool is not None:
        _verify_held_tool(model, solution, res)
    solution.verify_time_s = time.perf_counter() - t0
    return solution
