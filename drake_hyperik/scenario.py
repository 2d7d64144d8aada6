"""Scenario files: what to solve, in millimetres and degrees.

A scenario is one YAML file in ``scenarios/`` loaded into the ``Scenario``
dataclass with ``pydrake.common.yaml.yaml_load_typed`` (unknown keys are
errors).  Before that, the raw YAML is walked against the schema so that a
mistake is reported as one error naming the file, the field path and the bad
value (``scenarios/x.yaml: field 'arm.link_lengths_mm[2]': -3.0 must be > 0``).

Every field carries its unit in its name; the ``to_*`` helpers convert to SI.
"""


import dataclasses
import math
import types
import typing
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_load_typed

from drake_hyperik.arm import ArmSpec
from drake_hyperik.errors import InputError
from drake_hyperik.ik import SOLVE_TYPES, SOLVERS, IkOptions

__all__ = [
    "ArmConfig",
    "SolverConfig",
    "MultiStartConfig",
    "ObstacleConfig",
    "CollisionConfig",
    "PathConfig",
    "Scenario",
    "load_scenario",
    "load_scenario_text",
    "MULTISTART_KINDS",
]

MULTISTART_KINDS = ("none", "multistart", "global")


@dataclasses.dataclass
class ArmConfig:
    # Number of universal joints; the arm has 2 * modules + 1 DOF.
    modules: int = 4
    # Link lengths (mm), base link first: modules + 1 values, or one value for all.
    link_lengths_mm: list[float] = dataclasses.field(default_factory=lambda: [20.0])
    # Link radius (mm) of the collision/visual cylinders.
    link_radius_mm: float = 2.0
    # Optional joint limits (deg), one per joint; empty means none.
    q_lower_deg: list[float] = dataclasses.field(default_factory=list)
    q_upper_deg: list[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class SolverConfig:
    # snopt (constraint formulation, default), ipopt, or nelder-mead (the paper's Eq. 5).
    method: str = "snopt"
    # first: the first verified solution; nearest: the verified one closest to q_seed_deg.
    solve_type: str = "first"
    # Wall-time budget per target (s).
    time_budget_s: float = 2.0
    # Most local solves per target.
    max_attempts: int = 200
    # Largest position error counted as success (mm).
    tolerance_mm: float = 1e-6
    # Record the objective at every evaluation (Fig. 5 convergence plots).
    history: bool = True
    # Seed configuration (deg) for the first start and for nearest mode; empty: none.
    q_seed_deg: list[float] = dataclasses.field(default_factory=list)
    # Optional approach constraint: the last link within approach_angle_deg of this axis.
    approach_axis: list[float] = dataclasses.field(default_factory=list)
    approach_angle_deg: float = 180.0


@dataclasses.dataclass
class MultiStartConfig:
    # none, multistart (Table 3, Table 6) or global (scatter-search global search, Table 7).
    kind: str = "none"
    # Local solves (start points actually solved).
    starts: int = 10
    # Uniform points sampled per round and scored with the cheap D-H screen.
    samples_per_round: int = 200
    # Critical distance (deg, wrapped joint space) of the start filters.
    critical_distance_deg: float = 30.0
    # Two solutions are distinct when their wrapped joint distance exceeds this (deg).
    distinct_deg: float = 5.0
    # Local solver of each start: nelder-mead (the paper's), snopt or ipopt.
    local_solver: str = "nelder-mead"
    # Converged value against the number of starts (Fig. 8): the counts to try; empty: skip.
    starts_sweep: list[int] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class ObstacleConfig:
    # Unique name.
    name: str = ""
    # sphere, cylinder, cone, box (primitives); duct, frame, chamber (composites of
    # primitives).  Shapes and frames: see drake_hyperik/obstacles.py.
    type: str = ""
    # Pose of the obstacle's frame: position (mm) and roll, pitch, yaw (deg).
    # sphere/cylinder/box: the centre; cone: the centre of its base (apex along +z);
    # duct/frame: the centre; chamber: the centre of its floor.
    position_mm: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy_deg: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Sphere and cylinder radius, cone base radius, chamber sphere radius (mm).
    radius_mm: float = 0.0
    # Cylinder and cone height along the local z axis (mm).
    height_mm: float = 0.0
    # box: edge lengths (x, y, z); duct: outer (length along x, width, height);
    # frame: outer (thickness along x, width, height); chamber: inner (x, y, z) (mm).
    size_mm: list[float] = dataclasses.field(default_factory=list)
    # frame: the centred window (width, height) (mm).
    opening_mm: list[float] = dataclasses.field(default_factory=list)
    # duct and chamber wall thickness (mm).
    wall_mm: float = 0.0
    # chamber: centre of its sphere relative to the chamber's frame (mm).
    sphere_offset_mm: list[float] = dataclasses.field(default_factory=list)
    # chamber: radius of the column from the floor up to the sphere (mm).
    column_radius_mm: float = 0.0


@dataclasses.dataclass
class CollisionConfig:
    # How the paper's penalty method (Eq. 6, Table 2) models a link: points (its axis,
    # discretised) or cylinder (circles of surface points around those axis points).
    link_model: str = "points"
    # Axis points per mm of link (the paper: 20 points on a 20 mm link).
    points_per_mm: float = 1.0
    # Surface points per circle of the cylinder link model.
    circle_points: int = 8
    # Penalty C_i per colliding point of Eq. (6).
    penalty: float = 100.0
    # Constraint formulation: least signed distance between links and obstacles (mm).
    clearance_mm: float = 0.5
    # Constraint formulation's obstacles: boxes (the paper's bounding boxes) or exact shapes.
    geometry: str = "boxes"
    # Also keep non-adjacent links apart (off in the paper).
    self_collision: bool = False


@dataclasses.dataclass
class PathConfig:
    # Name of the path.
    name: str = ""
    # line, circle, semicircle or polyline.
    type: str = ""
    # Number of waypoints.
    waypoints: int = 20
    # line: start and end points; polyline: vertices (mm).
    points_mm: list[list[float]] = dataclasses.field(default_factory=list)
    # circle/semicircle: centre (mm), radius (mm), plane normal, start direction.
    centre_mm: list[float] = dataclasses.field(default_factory=list)
    radius_mm: float = 0.0
    normal: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    start_direction: list[float] = dataclasses.field(default_factory=lambda: [1.0, 0.0, 0.0])
    # Home configuration (deg) where the path starts; empty: solve the first waypoint freely.
    home_deg: list[float] = dataclasses.field(default_factory=list)
    # Redundancy resolution solver (Eqs. 7-8): snopt (SQP, the paper's method) or ipopt.
    solver: str = "snopt"
    # Solve the baseline "no redundancy resolution" (Eq. 5 from a fresh start per waypoint).
    baseline: bool = True
    # Whole-path optimisation over all waypoints, warm-started from the sequential answer.
    whole_path: bool = True
    # With obstacles, also run the paper's penalty formulation (Eq. 9, 1000 per colliding point).
    # (The constraint formulation keeps collision.clearance_mm from collision.geometry.)
    penalty: bool = True
    # Joint-space resolution (deg) of the collision/deviation samples between waypoints.
    sample_resolution_deg: float = 1.0


@dataclasses.dataclass
class Scenario:
    # What the scenario shows (and where its numbers come from).
    description: str = ""
    # The arm.
    arm: ArmConfig = dataclasses.field(default_factory=ArmConfig)
    # Targets of the end-effector (mm).
    targets_mm: list[list[float]] = dataclasses.field(default_factory=list)
    # Solver settings.
    solver: SolverConfig = dataclasses.field(default_factory=SolverConfig)
    # Multiple solutions.
    multistart: MultiStartConfig = dataclasses.field(default_factory=MultiStartConfig)
    # Obstacles of a cluttered workspace.
    obstacles: list[ObstacleConfig] = dataclasses.field(default_factory=list)
    # Collision models and the obstacle formulations' settings.
    collision: CollisionConfig = dataclasses.field(default_factory=CollisionConfig)
    # Paths for redundancy resolution.
    paths: list[PathConfig] = dataclasses.field(default_factory=list)
    # Seed of every random choice.
    seed: int = 0

    # --- conversions to SI -------------------------------------------------
    def arm_spec(self) -> ArmSpec:
        a = self.arm
        lengths = list(a.link_lengths_mm)
        if len(lengths) == 1:
            lengths = lengths * (a.modules + 1)
        lo = tuple(math.radians(x) for x in a.q_lower_deg) or None
        hi = tuple(math.radians(x) for x in a.q_upper_deg) or None
        return ArmSpec(
            modules=a.modules,
            link_lengths_m=tuple(x / 1000 for x in lengths),
            link_radius_m=a.link_radius_mm / 1000,
            q_lower_rad=lo,
            q_upper_rad=hi,
        )

    def targets_m(self) -> np.ndarray:
        return np.asarray(self.targets_mm, dtype=float).reshape(-1, 3) / 1000

    def ik_options(self) -> IkOptions:
        s = self.solver
        return IkOptions(
            solver=s.method,
            solve_type=s.solve_type,
            time_budget_s=s.time_budget_s,
            max_attempts=s.max_attempts,
            tolerance_m=s.tolerance_mm / 1000,
            history=s.history,
            approach_axis=tuple(s.approach_axis) if s.approach_axis else None,
            approach_angle_rad=math.radians(s.approach_angle_deg),
        )

    def q_seed(self) -> np.ndarray | None:
        return np.radians(self.solver.q_seed_deg) if self.solver.q_seed_deg else None


# --- schema walk -------------------------------------------------------------


def _type_name(t) -> str:
    return getattr(t, "__name__", str(t))


def _check(value, schema, path: str):
    """Raise InputError (no file yet) if ``value`` does not fit ``schema``."""
    origin = typing.get_origin(schema)
    if dataclasses.is_dataclass(schema):
        if not isinstance(value, dict):
            raise InputError(path or "<top>", value, f"must be a mapping of {_type_name(schema)} fields")
        hints = typing.get_type_hints(schema)
        for key, sub in value.items():
            if key not in hints:
                known = ", ".join(hints)
                raise InputError(f"{path}.{key}" if path else str(key), sub, f"is an unknown key (known: {known})")
            _check(sub, hints[key], f"{path}.{key}" if path else key)
        return
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(schema) if a is not type(None)]
        if value is None:
            return
        return _check(value, args[0], path)
    if origin is list:
        if not isinstance(value, list):
            raise InputError(path, value, "must be a list")
        (item,) = typing.get_args(schema)
        for i, v in enumerate(value):
            _check(v, item, f"{path}[{i}]")
        return
    if schema is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise InputError(path, value, "must be a number")
        if not math.isfinite(value):
            raise InputError(path, value, "must be finite")
        return
    if schema is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(path, value, "must be an integer")
        return
    if schema is bool:
        if not isinstance(value, bool):
            raise InputError(path, value, "must be true or false")
        return
    if schema is str:
        if not isinstance(value, str):
            raise InputError(path, value, "must be a string")
        return


def _validate(sc: Scenario):
    """Semantic checks of a loaded scenario (field paths relative to the file)."""
    a = sc.arm
    if a.modules < 1:
        raise InputError("arm.modules", a.modules, "must be >= 1")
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
    for i, t in enumerate(sc.targets_mm):
        if len(t) != 3:
            raise InputError(f"targets_mm[{i}]", t, "must be [x, y, z] in mm")
    s = sc.solver
    if s.method not in SOLVERS:
        raise InputError("solver.method", s.method, f"is not one of {list(SOLVERS)}")
    if s.solve_type not in SOLVE_TYPES:
        raise InputError("solver.solve_type", s.solve_type, f"is not one of {list(SOLVE_TYPES)}")
    for name in ("time_budget_s", "tolerance_mm"):
        if getattr(s, name) <= 0:
            raise InputError(f"solver.{name}", getattr(s, name), "must be > 0")
    if s.max_attempts < 1:
        raise InputError("solver.max_attempts", s.max_attempts, "must be >= 1")
    if s.q_seed_deg and len(s.q_seed_deg) != n:
        raise InputError("solver.q_seed_deg", s.q_seed_deg, f"needs {n} values or none")
    if s.approach_axis:
        if len(s.approach_axis) != 3 or np.linalg.norm(s.approach_axis) == 0:
            raise InputError("solver.approach_axis", s.approach_axis, "must be a non-zero [x, y, z]")
        if not 0 <= s.approach_angle_deg <= 180:
            raise InputError("solver.approach_angle_deg", s.approach_angle_deg, "must be in [0, 180]")
        if s.method == "nelder-mead":
            raise InputError("solver.method", s.method, "cannot take an approach constraint; use snopt or ipopt")
    m = sc.multistart
    if m.kind not in MULTISTART_KINDS:
        raise InputError("multistart.kind", m.kind, f"is not one of {list(MULTISTART_KINDS)}")
    if m.local_solver not in SOLVERS:
        raise InputError("multistart.local_solver", m.local_solver, f"is not one of {list(SOLVERS)}")
    for name in ("starts", "samples_per_round"):
        if getattr(m, name) < 1:
            raise InputError(f"multistart.{name}", getattr(m, name), "must be >= 1")
    for name in ("critical_distance_deg", "distinct_deg"):
        if getattr(m, name) <= 0:
            raise InputError(f"multistart.{name}", getattr(m, name), "must be > 0")
    for i, k in enumerate(m.starts_sweep):
        if k < 1:
            raise InputError(f"multistart.starts_sweep[{i}]", k, "must be >= 1")
    # Obstacles and paths are checked by their own modules when they are built.
    from drake_hyperik.paths import check_path_config

    for i, p in enumerate(sc.paths):
        check_path_config(p, prefix=f"paths[{i}]", num_joints=n)
    from drake_hyperik.obstacles import validate_obstacles
    from drake_hyperik.collision import validate_collision_config

    validate_obstacles(sc.obstacles)
    validate_collision_config(sc.collision, prefix="collision")


def load_scenario_text(text: str, *, file: str = "<text>") -> Scenario:
    """Parse and check scenario YAML ``text``; errors name ``file``."""
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise InputError("<yaml>", str(e).splitlines()[0], "is not valid YAML", file=file) from None
    if raw is None:
        raw = {}
    try:
        _check(raw, Scenario, "")
    except InputError as e:
        raise e.in_file(file) from None
    try:
        sc = yaml_load_typed(schema=Scenario, data=text)
    except (RuntimeError, ValueError) as e:  # should not happen after the walk
        raise InputError("<yaml>", str(e), "could not be loaded", file=file) from None
    try:
        _validate(sc)
    except InputError as e:
        raise e.in_file(file) from None
    return sc


def load_scenario(path: str | Path) -> Scenario:
    """Load and check the scenario file at ``path``."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise InputError("<file>", str(path), f"cannot be read ({e.strerror})", file=str(path)) from None
    return load_scenario_text(text, file=str(path))
