"""The one conversion from a ``Scenario`` (mm, degrees) to the solvers' options (SI).

Every option object of the stages downstream (``ArmSpec``, ``IkOptions``,
``MultiStartOptions``, ``ClutterOptions``, ``LinkPointModel``,
``PathOptions``) is made from a scenario here and nowhere else.  The checks of
a loaded scenario in the user's words are ``scenario._validate``; the option
classes' own checks run when these functions build them, re-labelled with the
scenario's field path and units.
"""

from __future__ import annotations

import contextlib
import math
from typing import cast

import numpy as np

from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.units import M_TO_MM, deg_to_rad, mm_to_m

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
    "solver": ("name", 1.0),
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
    from drake_hyperik.arm._kinematics import ArmSpec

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
    from drake_hyperik.ik._program import IkOptions

    s = sc.solver
    with _in_section("solver"):
        return IkOptions(
            solver=s.name,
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
    from drake_hyperik.ik._multistart import MultiStartOptions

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
    from drake_hyperik.scene._points import LinkPointModel

    c = collision
    with _in_section("collision"):
        return LinkPointModel(c.link_model, c.points_per_mm * M_TO_MM, c.circle_points)


def clutter_options(sc, *, formulation: str = "constraint", solver: str | None = None):
    """The ``ClutterOptions`` of a scenario (its ``collision`` and ``solver`` sections)."""
    from drake_hyperik.ik._clutter import ClutterOptions

    c, s = sc.collision, sc.solver
    if solver is None:
        # The constraint formulation's solver; auto's kernel first stage is the clutter
        # solver's own (ik.clutter: LM first in first mode), its program SNOPT's.
        solver = "nelder-mead" if formulation == "penalty" else (s.name if s.name in ("snopt", "ipopt") else "snopt")
    if s.approach_axis and formulation == "penalty":
        raise Unsupported(
            "solver.approach_axis",
            list(s.approach_axis),
            "nelder-mead/penalty cannot take an approach constraint; use snopt or ipopt",
        )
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
            formulation=formulation,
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
    from drake_hyperik.paths._options import PathOptions

    i = next((k for k, p in enumerate(sc.paths) if p is cfg), 0)
    # Each PathOptions field comes from the section the user wrote it in.
    renames = {
        "tolerance_m": "solver.tolerance_mm",
        "min_clearance_m": "collision.clearance_mm",
        "sample_resolution_rad": f"paths[{i}].sample_resolution_deg",
        "solver": f"paths[{i}].solver",
        "orientation_rpy_rad": f"paths[{i}].orientation.rpy_deg",
        "orientation_tolerance_rad": f"paths[{i}].orientation.tolerance_deg",
        "approach_axis": f"paths[{i}].approach_axis",
        "approach_angle_rad": f"paths[{i}].approach_angle_deg",
    }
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
            if cfg.approach_axis
            else None,
            approach_angle_rad=deg_to_rad(cfg.approach_angle_deg),
        )


def self_collision_on(sc) -> bool:
    """Whether the scenario checks self-collision: as asked, else on for a model file's arm."""
    c = sc.collision.self_collision
    return bool(sc.arm.model) if c is None else bool(c)
