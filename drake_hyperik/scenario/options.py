"""The one conversion from a ``Scenario`` (mm, degrees) to the solvers' options (SI).

Every option object of the stages downstream (``ArmSpec``, ``IkOptions``,
``MultiStartOptions``, ``ClutterOptions``, ``LinkPointModel``,
``PathOptions``) is made from a scenario here and nowhere else.  ``validate``
checks a loaded scenario in the user's words: the checks that need the
scenario's context (counts per joint, limits in degrees, sizes) are written
here; the rest are the option classes' own checks, run by building every
option object and re-labelled with the scenario's field path and units.
"""

from __future__ import annotations

import contextlib
import math
from typing import cast

import numpy as np

from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.scenario.expect import EXPECTED_OUTCOMES  # noqa: F401 -- re-exported
from drake_hyperik.units import M_TO_MM, deg_to_rad, mm_to_m

__all__ = [
    "MAX_MODULES",
    "MAX_TARGETS",
    "MAX_WAYPOINTS",
    "MAX_STARTS",
    "MAX_OBSTACLES",
    "MAX_LINK_POINTS",
    "MAX_OBSTACLE_MM",
    "MAX_SWEEP",
    "arm_spec",
    "targets_m",
    "ik_options",
    "q_seed",
    "multistart_options",
    "link_point_model",
    "clutter_options",
    "path_options",
    "validate",
    "EXPECTED_OUTCOMES",
]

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



# SI field of an option class -> (the scenario's field, factor from SI to the edge unit).
_SI_TO_EDGE = {
    "link_lengths_m": ("link_lengths_mm", M_TO_MM),
    "link_radius_m": ("link_radius_mm", M_TO_MM),
    "q_lower_rad": ("q_lower_deg", math.degrees(1.0)),
    "q_upper_rad": ("q_upper_deg", math.degrees(1.0)),
    "tolerance_m": ("tolerance_mm", M_TO_MM),
    "approach_angle_rad": ("approach_angle_deg", math.degrees(1.0)),
    "orientation_tolerance_rad": ("tolerance_deg", math.degrees(1.0)),
    "orientation_rpy_rad": ("rpy_deg", math.degrees(1.0)),
    "critical_distance_rad": ("critical_distance_deg", math.degrees(1.0)),
    "distinct_rad": ("distinct_deg", math.degrees(1.0)),
    "clearance_m": ("clearance_mm", M_TO_MM),
    "points_per_m": ("points_per_mm", 1.0 / M_TO_MM),
    "min_clearance_m": ("clearance_mm", M_TO_MM),
    "sample_resolution_rad": ("sample_resolution_deg", math.degrees(1.0)),
    "solver": ("method", 1.0),
}


def _edge_value(value, factor: float):
    if factor == 1.0 or isinstance(value, (str, bool)) or value is None:
        return value
    try:
        arr = np.asarray(value, dtype=float) * factor
    except (TypeError, ValueError):
        return value
    return arr.tolist() if arr.ndim else float(arr)


@contextlib.contextmanager
def _in_section(section: str, renames: dict[str, str] | None = None):
    """Re-label an option class's ``InputError`` with ``section.field`` in edge units."""
    try:
        yield
    except InputError as e:
        field = e.field or ""
        base, _, index = field.partition("[")
        index = f"[{index}" if index else ""
        if renames and base in renames:
            name, factor = renames[base], _SI_TO_EDGE.get(base, (None, 1.0))[1]
        elif base in _SI_TO_EDGE:
            name, factor = _SI_TO_EDGE[base]
        else:
            name, factor = base, 1.0
        path = f"{section}.{name}{index}" if section else f"{name}{index}"
        problem = e.problem.replace("pi]", "180]").replace("[0, pi", "[0, 180")
        raise InputError(path, _edge_value(e.value, factor), problem) from None


def arm_spec(sc):
    """The ``ArmSpec`` (SI) of the scenario's ``arm`` section."""
    from drake_hyperik.arm.kinematics import ArmSpec

    a = sc.arm
    lengths = list(a.link_lengths_mm)
    if len(lengths) == 1:
        lengths = lengths * (a.modules + 1)
    with _in_section("arm"):
        return ArmSpec(
            modules=a.modules,
            link_lengths_m=tuple(mm_to_m(lengths).tolist()),
            link_radius_m=mm_to_m(a.link_radius_mm),
            q_lower_rad=tuple(deg_to_rad(a.q_lower_deg).tolist()) or None,
            q_upper_rad=tuple(deg_to_rad(a.q_upper_deg).tolist()) or None,
        )


def targets_m(sc) -> np.ndarray:
    """The scenario's targets (m), an (N, 3) array."""
    return mm_to_m(np.asarray(sc.targets_mm, dtype=float).reshape(-1, 3))


def q_seed(sc) -> np.ndarray | None:
    """The seed configuration (rad) of the ``solver`` section, or None."""
    return deg_to_rad(sc.solver.q_seed_deg) if sc.solver.q_seed_deg else None


def ik_options(sc):
    """The ``IkOptions`` of the scenario's ``solver`` section."""
    from drake_hyperik.ik.program import IkOptions

    s = sc.solver
    with _in_section("solver"):
        return IkOptions(
            solver=s.method,
            solve_type=s.solve_type,
            time_budget_s=s.time_budget_s,
            max_attempts=s.max_attempts,
            tolerance_m=mm_to_m(s.tolerance_mm),
            history=s.history,
            approach_axis=tuple(s.approach_axis) if s.approach_axis else None,
            approach_angle_rad=deg_to_rad(s.approach_angle_deg),
        )


def multistart_options(sc, *, quick: bool = False):
    """The ``MultiStartOptions`` of the scenario's ``multistart`` section."""
    from drake_hyperik.ik.multistart import MultiStartOptions

    m = sc.multistart
    with _in_section("multistart"):
        return MultiStartOptions(
            starts=m.starts,
            samples_per_round=m.samples_per_round,
            critical_distance_rad=deg_to_rad(m.critical_distance_deg),
            distinct_rad=deg_to_rad(m.distinct_deg),
            local_solver=m.local_solver,
            time_budget_s=20.0 if quick else 120.0,
        )


def link_point_model(collision):
    """The paper's link point model (Table 2) of a scenario's ``collision`` section."""
    from drake_hyperik.scene.points import LinkPointModel

    c = collision
    with _in_section("collision"):
        return LinkPointModel(c.link_model, c.points_per_mm * M_TO_MM, c.circle_points)


def clutter_options(sc, *, method: str = "constraint", solver: str | None = None):
    """The ``ClutterOptions`` of a scenario (its ``collision`` and ``solver`` sections)."""
    from drake_hyperik.ik.clutter import ClutterOptions

    c, s = sc.collision, sc.solver
    if solver is None:
        # The constraint formulation's solver; auto's kernel first stage is the clutter
        # solver's own (ik.clutter: LM first in first mode), its program SNOPT's.
        solver = "nelder-mead" if method == "penalty" else (s.method if s.method in ("snopt", "ipopt") else "snopt")
    if s.approach_axis and method == "penalty":
        raise Unsupported("solver.approach_axis", list(s.approach_axis),
                         "nelder-mead/penalty cannot take an approach constraint; use snopt or ipopt")
    with _in_section("solver"):
        solver_fields = dict(
            solve_type=s.solve_type,
            time_budget_s=s.time_budget_s,
            max_attempts=s.max_attempts,
            tolerance_m=mm_to_m(s.tolerance_mm),
            approach_axis=tuple(s.approach_axis) if s.approach_axis else None,
            approach_angle_rad=deg_to_rad(s.approach_angle_deg),
        )
        ClutterOptions(**solver_fields)  # the solver section's own checks, labelled solver.*
    with _in_section("collision", {"box_penalty": "box_penalty"}):
        return ClutterOptions(
            method=method,
            solver=solver,
            geometry=c.geometry,
            clearance_m=mm_to_m(c.clearance_mm),
            self_collision=self_collision_on(sc),
            point_model=link_point_model(c),
            box_penalty=c.box_penalty,
            **solver_fields,
        )


def path_options(sc, cfg, formulation: str = "constraint", *, quick: bool = False):
    """The ``PathOptions`` of one of the scenario's paths."""
    from drake_hyperik.paths.options import PathOptions

    i = next((k for k, p in enumerate(sc.paths) if p is cfg), 0)
    # Each PathOptions field comes from the section the user wrote it in.
    renames = {"tolerance_m": "solver.tolerance_mm", "min_clearance_m": "collision.clearance_mm",
               "sample_resolution_rad": f"paths[{i}].sample_resolution_deg", "solver": f"paths[{i}].solver",
               "orientation_rpy_rad": f"paths[{i}].orientation.rpy_deg",
               "orientation_tolerance_rad": f"paths[{i}].orientation.tolerance_deg",
               "approach_axis": f"paths[{i}].approach_axis",
               "approach_angle_rad": f"paths[{i}].approach_angle_deg"}
    o = cfg.orientation
    with _in_section("", renames):
        return PathOptions(
            solver=cfg.solver,
            formulation=formulation,
            tolerance_m=mm_to_m(sc.solver.tolerance_mm),
            min_clearance_m=mm_to_m(sc.collision.clearance_mm),
            sample_resolution_rad=deg_to_rad(cfg.sample_resolution_deg),
            whole_path_max_iterations=300 if quick else 3000,
            orientation_rpy_rad=tuple(deg_to_rad(o.rpy_deg).tolist()) if o.rpy_deg else None,
            orientation_tolerance_rad=deg_to_rad(o.tolerance_deg),
            approach_axis=cast("tuple[float, float, float]", tuple(float(x) for x in cfg.approach_axis))
            if cfg.approach_axis else None,
            approach_angle_rad=deg_to_rad(cfg.approach_angle_deg),
        )


def _check_path_tool(sc, p, i: int) -> None:
    """A path's held orientation / approach axis: well formed, and only where a method honours it."""
    o = p.orientation
    if o.rpy_deg and len(o.rpy_deg) != 3:
        raise InputError(f"paths[{i}].orientation.rpy_deg", o.rpy_deg, "must be [roll, pitch, yaw] in deg")
    if not o.rpy_deg and o.tolerance_deg != 1.0:
        raise InputError(f"paths[{i}].orientation.tolerance_deg", o.tolerance_deg,
                         f"needs paths[{i}].orientation.rpy_deg (the orientation to hold)")
    if p.approach_axis and len(p.approach_axis) != 3:
        raise InputError(f"paths[{i}].approach_axis", p.approach_axis, "must be a non-zero [x, y, z]")
    if not p.approach_axis and p.approach_angle_deg != 180.0:
        raise InputError(f"paths[{i}].approach_angle_deg", p.approach_angle_deg,
                         f"needs paths[{i}].approach_axis (the axis to hold)")
    held = [(f"paths[{i}].orientation", {"rpy_deg": list(o.rpy_deg), "tolerance_deg": o.tolerance_deg})
            if o.rpy_deg else None,
            (f"paths[{i}].approach_axis", list(p.approach_axis)) if p.approach_axis else None]
    for field, value in filter(None, held):
        # Refused, never dropped: only redundancy resolution (constraint formulation) holds the tool.
        if sc.obstacles and p.penalty_method:
            raise Unsupported(field, value, "cannot be combined with formulation penalty: the paper's Eq. (9) "
                             f"program holds the position only; set paths[{i}].penalty_method: false")
        if p.baseline:
            raise Unsupported(field, value, "cannot be combined with the baseline (plain IK, Eq. 5 from a "
                             f"fresh start), which holds the position only; set paths[{i}].baseline: false")
        if p.whole_path:
            raise Unsupported(field, value, "cannot be combined with the whole-path program, which holds the "
                             f"position only; set paths[{i}].whole_path: false")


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
        raise InputError("arm.q_upper_deg" if a.q_lower_deg else "arm.q_lower_deg", [],
                         "is missing: give both q_lower_deg and q_upper_deg, or neither")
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
        for name, factor in (("radius_mm", 2), ("column_radius_mm", 2), ("height_mm", 1), ("wall_mm", 1),
                             ("size_mm", 1), ("opening_mm", 1)):
            value = getattr(ob, name)
            items = enumerate(value) if isinstance(value, list) else [(None, value)]
            for k, v in items:
                if abs(v) * factor > MAX_OBSTACLE_MM:
                    field = f"obstacles[{i}].{name}" + (f"[{k}]" if k is not None else "")
                    what = "a diameter" if factor == 2 else "a dimension"
                    raise InputError(field, v, f"is over the obstacle size limit ({what} at most {MAX_OBSTACLE_MM:g} mm: "
                                               "the boundary is sampled every mm)")


def _check_link_points(sc) -> None:
    """The collision model's point count stays within ``MAX_LINK_POINTS``."""
    c, a = sc.collision, sc.arm
    lengths = list(a.link_lengths_mm) * (a.modules + 1 if len(a.link_lengths_mm) == 1 else 1)
    per_circle = c.circle_points if c.link_model == "cylinder" else 1
    total = sum(max(2, round(x * c.points_per_mm)) for x in lengths) * max(per_circle, 1)
    if total > MAX_LINK_POINTS:
        field = "collision.circle_points" if per_circle * len(lengths) * 2 > MAX_LINK_POINTS else "collision.points_per_mm"
        raise InputError(field, getattr(c, field.split(".")[1]),
                         f"makes {total:,} link points, over the limit of {MAX_LINK_POINTS:,}")


MIN_SAMPLE_RESOLUTION_DEG = 0.01  # paths' collision samples between waypoints
MAX_SWEEP = 20  # counts in multistart.starts_sweep (one multi-start and one figure panel each)


def _check_combinations(sc) -> None:
    """Refuse options that the chosen solvers would not honour (never silently dropped)."""
    m, s = sc.multistart, sc.solver
    if m.starts_sweep and m.kind == "none":
        raise InputError("multistart.starts_sweep", m.starts_sweep, "needs multistart.kind: multistart or global")
    if len(m.starts_sweep) > MAX_SWEEP:
        raise InputError("multistart.starts_sweep", f"<{len(m.starts_sweep)} counts>", f"exceeds the limit of {MAX_SWEEP}")
    if not sc.obstacles:
        return
    # The clutter solvers honour solve_type, q_seed_deg and (constraint formulation) the
    # approach constraint; a multi-start among obstacles keeps the distinct solutions that the
    # one acceptance verifies collision free; lm alone knows no obstacles.
    if s.method == "lm":
        raise Unsupported("solver.method", s.method, "knows no obstacles; use snopt or ipopt (distance constraints) "
                         "or nelder-mead (the paper's penalty method)")


def self_collision_on(sc) -> bool:
    """Whether the scenario checks self-collision: as asked, else on for a model file's arm."""
    c = sc.collision.self_collision
    return bool(sc.arm.model) if c is None else bool(c)


def validate(sc) -> None:
    """Check a loaded scenario; errors name the field path as the user wrote it."""
    from drake_hyperik.scenario.expect import check_expect
    from drake_hyperik.scenario.model import (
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
        raise InputError("solver.q_seed_deg", s.q_seed_deg, f"needs {n} values (one per position, in "
                         "the arm's joint_names order) or none")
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
    from drake_hyperik.paths.tasks import check_path_config
    from drake_hyperik.scene.obstacles import validate_obstacles
    from drake_hyperik.scene.points import validate_collision_config

    validate_obstacles(sc.obstacles)
    validate_collision_config(sc.collision, prefix="collision")
    for i, p in enumerate(sc.paths):
        _check_path_points(p, i)
        check_path_config(p, prefix=f"paths[{i}]", num_joints=arm.num_joints)
        if p.sample_resolution_deg < MIN_SAMPLE_RESOLUTION_DEG:
            raise InputError(f"paths[{i}].sample_resolution_deg", p.sample_resolution_deg,
                             f"must be >= {MIN_SAMPLE_RESOLUTION_DEG:g} (finer would check millions of configurations per step)")
        _check_path_tool(sc, p, i)
        path_options(sc, p)
    check_expect(sc)
    if sc.obstacles:
        _check_obstacle_sizes(sc)
        _check_link_points(sc)
        clutter_options(sc)
