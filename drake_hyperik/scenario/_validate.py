"""A loaded scenario checked in the user's words: fields, sizes, combinations.

``validate`` runs the checks that need the scenario's context (counts per joint,
limits in degrees, sizes) and builds every option object through
``scenario._options``, whose classes' own checks are re-labelled with the
scenario's field path and units.  The documented size limits live here
(docs/user-guide.md#limits).
"""

from __future__ import annotations

import numpy as np

from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.scenario._options import (
    arm_spec,
    clutter_options,
    ik_options,
    multistart_options,
    path_options,
)

# Documented size limits (docs/user-guide.md#limits): refused up front, with the limit named.
MAX_MODULES = 100  # 201 DOF
MAX_TARGETS = 100_000
MAX_WAYPOINTS = 100_000
MAX_STARTS = 10_000
MAX_OBSTACLES = 10_000
# Link points of the paper's collision model (Table 2) over the whole arm.
MAX_LINK_POINTS = 100_000
# Every obstacle dimension (a diameter, a height, an edge, an opening, a wall): its
# boundary is sampled every millimetre to find its bounding boxes (Sect. 2.2).
MAX_OBSTACLE_MM = 1000.0


def _check_path_tool(sc, p, i: int) -> None:
    """A path's held orientation / approach axis: well formed, and only where a method honours it."""
    o = p.orientation
    if o.rpy_deg and len(o.rpy_deg) != 3:
        raise InputError(f"paths[{i}].orientation.rpy_deg", o.rpy_deg, "must be [roll, pitch, yaw] in deg")
    if not o.rpy_deg and o.tolerance_deg != 1.0:
        raise InputError(
            f"paths[{i}].orientation.tolerance_deg",
            o.tolerance_deg,
            f"needs paths[{i}].orientation.rpy_deg (the orientation to hold)",
        )
    if p.approach_axis and len(p.approach_axis) != 3:
        raise InputError(f"paths[{i}].approach_axis", p.approach_axis, "must be a non-zero [x, y, z]")
    if not p.approach_axis and p.approach_angle_deg != 180.0:
        raise InputError(
            f"paths[{i}].approach_angle_deg", p.approach_angle_deg, f"needs paths[{i}].approach_axis (the axis to hold)"
        )
    held = [
        (f"paths[{i}].orientation", {"rpy_deg": list(o.rpy_deg), "tolerance_deg": o.tolerance_deg})
        if o.rpy_deg
        else None,
        (f"paths[{i}].approach_axis", list(p.approach_axis)) if p.approach_axis else None,
    ]
    for field, value in filter(None, held):
        # Refused, never dropped: only redundancy resolution (constraint formulation) holds the tool.
        if sc.obstacles and p.penalty_method:
            raise Unsupported(
                field,
                value,
                "cannot be combined with formulation penalty: the paper's Eq. (9) "
                f"program holds the position only; set paths[{i}].penalty_method: false",
            )
        if p.baseline:
            raise Unsupported(
                field,
                value,
                "cannot be combined with the baseline (plain IK, Eq. 5 from a "
                f"fresh start), which holds the position only; set paths[{i}].baseline: false",
            )
        if p.whole_path:
            raise Unsupported(
                field,
                value,
                "cannot be combined with the whole-path program, which holds the "
                f"position only; set paths[{i}].whole_path: false",
            )


def _check_sizes(sc) -> None:
    a = sc.arm
    if not 1 <= a.modules <= MAX_MODULES:
        raise InputError("arm.modules", a.modules, f"must be between 1 and {MAX_MODULES} (the documented limit)")
    if len(sc.targets_mm) > MAX_TARGETS:
        raise InputError("targets_mm", f"<{len(sc.targets_mm)} targets>", f"exceeds the limit of {MAX_TARGETS:,}")
    if len(sc.obstacles) > MAX_OBSTACLES:
        raise InputError("obstacles", f"<{len(sc.obstacles)} obstacles>", f"exceeds the limit of {MAX_OBSTACLES:,}")
    for i, p in enumerate(sc.paths):
        if p.waypoints > MAX_WAYPOINTS:
            raise InputError(f"paths[{i}].waypoints", p.waypoints, f"exceeds the limit of {MAX_WAYPOINTS:,}")
    m = sc.multistart
    for name in ("starts", "samples_per_round"):
        if getattr(m, name) > MAX_STARTS * 100 or (name == "starts" and m.starts > MAX_STARTS):
            raise InputError(f"multistart.{name}", getattr(m, name), f"exceeds the limit of {MAX_STARTS:,}")
    if not 0 <= sc.seed < 2**63:
        raise InputError("seed", sc.seed, "must be an integer >= 0")


def _check_arm(sc) -> None:
    a = sc.arm
    if len(a.link_lengths_mm) not in (1, a.modules + 1):
        raise InputError("arm.link_lengths_mm", a.link_lengths_mm, f"needs 1 or modules + 1 = {a.modules + 1} values")
    for i, x in enumerate(a.link_lengths_mm):
        if x <= 0:
            raise InputError(f"arm.link_lengths_mm[{i}]", x, "must be > 0")
    if a.link_radius_mm <= 0:
        raise InputError("arm.link_radius_mm", a.link_radius_mm, "must be > 0")
    n = 2 * a.modules + 1
    for name in ("q_lower_deg", "q_upper_deg"):
        v = getattr(a, name)
        if v and len(v) != n:
            raise InputError(f"arm.{name}", v, f"needs {n} values (one per joint) or none")
    if bool(a.q_lower_deg) != bool(a.q_upper_deg):
        raise InputError(
            "arm.q_upper_deg" if a.q_lower_deg else "arm.q_lower_deg",
            [],
            "is missing: give both q_lower_deg and q_upper_deg, or neither",
        )
    for i, (lo, hi) in enumerate(zip(a.q_lower_deg, a.q_upper_deg)):
        if lo > hi:
            raise InputError(f"arm.q_lower_deg[{i}]", lo, f"is above arm.q_upper_deg[{i}] = {hi!r}")


def _check_path_points(p, i: int) -> None:
    """A path's points in the user's millimetres (the path classes check them in metres)."""
    pts = [list(v) for v in p.points_mm]
    if any(len(v) != 3 for v in pts):
        return  # the path classes name the bad point
    if p.kind == "line" and len(pts) == 2 and pts[0] == pts[1]:
        raise InputError(f"paths[{i}].points_mm", pts, "start and end must differ")
    if p.kind == "polyline":
        if len(pts) < 2:
            raise InputError(f"paths[{i}].points_mm", pts, "needs at least two vertices")
        for k in range(1, len(pts)):
            if pts[k] == pts[k - 1]:
                raise InputError(f"paths[{i}].points_mm[{k}]", pts[k], "repeats the vertex before it")


def _check_obstacle_sizes(sc) -> None:
    """Every obstacle dimension within ``MAX_OBSTACLE_MM`` (radii count twice: a diameter)."""
    for i, ob in enumerate(sc.obstacles):
        for name, factor in (
            ("radius_mm", 2),
            ("column_radius_mm", 2),
            ("height_mm", 1),
            ("wall_mm", 1),
            ("size_mm", 1),
            ("opening_mm", 1),
        ):
            value = getattr(ob, name)
            items = enumerate(value) if isinstance(value, list) else [(None, value)]
            for k, v in items:
                if abs(v) * factor > MAX_OBSTACLE_MM:
                    field = f"obstacles[{i}].{name}" + (f"[{k}]" if k is not None else "")
                    what = "a diameter" if factor == 2 else "a dimension"
                    raise InputError(
                        field,
                        v,
                        f"is over the obstacle size limit ({what} at most {MAX_OBSTACLE_MM:g} mm: "
                        "the boundary is sampled every mm)",
                    )


def _check_link_points(sc) -> None:
    """The collision model's point count stays within ``MAX_LINK_POINTS``."""
    c, a = sc.collision, sc.arm
    lengths = list(a.link_lengths_mm) * (a.modules + 1 if len(a.link_lengths_mm) == 1 else 1)
    per_circle = c.circle_points if c.link_model == "cylinder" else 1
    total = sum(max(2, round(x * c.points_per_mm)) for x in lengths) * max(per_circle, 1)
    if total > MAX_LINK_POINTS:
        field = (
            "collision.circle_points" if per_circle * len(lengths) * 2 > MAX_LINK_POINTS else "collision.points_per_mm"
        )
        raise InputError(
            field,
            getattr(c, field.split(".")[1]),
            f"makes {total:,} link points, over the limit of {MAX_LINK_POINTS:,}",
        )


MIN_SAMPLE_RESOLUTION_DEG = 0.01  # paths' collision samples between waypoints
MAX_SWEEP = 20  # counts in multistart.starts_sweep (one multi-start and one figure panel each)


def _check_combinations(sc) -> None:
    """Refuse options that the chosen solvers would not honour (never silently dropped)."""
    m, s = sc.multistart, sc.solver
    if m.starts_sweep and m.kind == "none":
        raise InputError("multistart.starts_sweep", m.starts_sweep, "needs multistart.kind: multistart or global")
    if len(m.starts_sweep) > MAX_SWEEP:
        raise InputError(
            "multistart.starts_sweep", f"<{len(m.starts_sweep)} counts>", f"exceeds the limit of {MAX_SWEEP}"
        )
    if not sc.obstacles:
        return
    # The clutter solvers honour solve_type, q_seed_deg and (constraint formulation) the
    # approach constraint; a multi-start among obstacles keeps the distinct solutions that the
    # one acceptance verifies collision free; lm alone knows no obstacles.
    if s.name == "lm":
        raise Unsupported(
            "solver.name",
            s.name,
            "knows no obstacles; use snopt or ipopt (distance constraints) or nelder-mead (the paper's penalty method)",
        )


def validate(sc) -> None:
    """Check a loaded scenario; errors name the field path as the user wrote it."""
    from drake_hyperik.scenario._expect import check_expect
    from drake_hyperik.scenario._model import (
        validate_model_arm,  # arm.model, tip frame, poses
    )

    validate_model_arm(sc)
    _check_sizes(sc)
    _check_arm(sc)
    n = sc.load_arm().num_positions if sc.arm.model else 2 * sc.arm.modules + 1
    for i, t in enumerate(sc.targets_mm):
        if len(t) != 3:
            raise InputError(f"targets_mm[{i}]", t, "must be [x, y, z] in mm")
    s = sc.solver
    if s.q_seed_deg and len(s.q_seed_deg) != n:
        raise InputError(
            "solver.q_seed_deg",
            s.q_seed_deg,
            f"needs {n} values (one per position, in the arm's joint_names order) or none",
        )
    if s.approach_axis and (len(s.approach_axis) != 3 or np.linalg.norm(s.approach_axis) == 0):
        raise InputError("solver.approach_axis", s.approach_axis, "must be a non-zero [x, y, z]")
    arm = sc.load_arm() if sc.arm.model else arm_spec(sc)
    ik_options(sc)
    if sc.multistart.kind not in ("none", "multistart", "global"):
        raise InputError("multistart.kind", sc.multistart.kind, "is not one of ['none', 'multistart', 'global']")
    multistart_options(sc)
    _check_combinations(sc)
    for i, k in enumerate(sc.multistart.starts_sweep):
        if not 1 <= k <= MAX_STARTS:
            raise InputError(f"multistart.starts_sweep[{i}]", k, f"must be between 1 and {MAX_STARTS:,}")
    from drake_hyperik.paths._tasks import check_path_config
    from drake_hyperik.scene._obstacles import validate_obstacles
    from drake_hyperik.scene._points import validate_collision_config

    validate_obstacles(sc.obstacles)
    validate_collision_config(sc.collision, prefix="collision")
    for i, p in enumerate(sc.paths):
        _check_path_points(p, i)
        check_path_config(p, prefix=f"paths[{i}]", num_positions=arm.num_positions)
        if p.sample_resolution_deg < MIN_SAMPLE_RESOLUTION_DEG:
            raise InputError(
                f"paths[{i}].sample_resolution_deg",
                p.sample_resolution_deg,
                f"must be >= {MIN_SAMPLE_RESOLUTION_DEG:g} (finer would check millions of configurations per step)",
            )
        _check_path_tool(sc, p, i)
        path_options(sc, p)
    check_expect(sc)
    if sc.obstacles:
        _check_obstacle_sizes(sc)
        _check_link_points(sc)
        clutter_options(sc)
