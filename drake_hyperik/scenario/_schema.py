"""Scenario files: the schema, in millimetres and degrees.

A scenario is one YAML file (the bundled ones in ``scenarios/``) loaded into
the ``Scenario`` dataclass (``scenario._load``); every field is commented with
its meaning and unit, and carries the unit in its name.  The one conversion to
the solvers' SI options is ``scenario._options``; the methods below delegate
to it.
"""

import dataclasses
import typing

MULTISTART_KINDS = ("none", "multistart", "global")


@dataclasses.dataclass
class ArmConfig:
    # Number of universal joints; the arm has 2 * modules + 1 DOF.
    modules: int = 4
    # Link lengths (mm), base link first: modules + 1 values, or one value for all.
    link_lengths_mm: list[float] = dataclasses.field(default_factory=lambda: [20.0])
    # Link radius (mm) of the collision/visual cylinders; with `model`, of the capsules given
    # to links that have no usable collision geometry.
    link_radius_mm: float = 2.0
    # Optional lower joint limits (deg), one per joint; empty means none.
    q_lower_deg: list[float] = dataclasses.field(default_factory=list)
    # Optional upper joint limits (deg), one per joint; empty means none.
    q_upper_deg: list[float] = dataclasses.field(default_factory=list)
    # Bring your own arm: a .urdf or .sdf model file, relative to this scenario file; empty:
    # the built-in arm above.  With a model, modules, link_lengths_mm and q_*_deg must stay
    # unset (the file gives the geometry and the limits).
    model: str = ""
    # Package name -> folder (relative to this scenario file), for package:// URIs in the model.
    package_paths: dict[str, str] = dataclasses.field(default_factory=dict)
    # Frame welded to the world at the start of the chain; empty: the model's root link.
    base_frame: str = ""
    # Frame at the end of the chain (required with a model); its orientation is what poses set.
    tip_frame: str = ""
    # Tool point in tip_frame coordinates (mm): the point targets_mm and poses place.
    tip_offset_mm: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    # The tool's axis in the tool frame (approach_axis constraints); empty: the tip frame's z
    # axis for a model, the last link for the built-in arm.  A direction (unitless).
    tool_axis: list[float] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class SolverConfig:
    # auto (default: the fastest verified method -- Levenberg-Marquardt on the chain kernel,
    # then SNOPT, then IPOPT; each result's solver says which), lm (the kernel), snopt
    # (constraint formulation), ipopt, or nelder-mead (the paper's Eq. 5).
    name: str = "auto"
    # first: the first verified solution; nearest: the verified one closest to q_seed_deg.
    solve_type: str = "first"
    # Wall-time safety net per target (s): counts (max_attempts...) decide the answer;
    # a solve this stops says so (stopped_by: time_budget).
    time_budget_s: float = 30.0
    # Most local solves per target (count).
    max_attempts: int = 200
    # Largest position error counted as success (mm).
    tolerance_mm: float = 1e-6
    # Record the objective at every evaluation (Fig. 5 convergence plots); a flag.
    history: bool = True
    # Seed configuration (deg) for the first start and for nearest mode; empty: none.
    q_seed_deg: list[float] = dataclasses.field(default_factory=list)
    # Optional approach constraint: the last link within approach_angle_deg of this axis,
    # a direction in world coordinates (unitless; its length does not matter); empty: none.
    approach_axis: list[float] = dataclasses.field(default_factory=list)
    # Largest angle (deg) between the last link and approach_axis; 180 leaves it free.
    approach_angle_deg: float = 180.0


@dataclasses.dataclass
class MultiStartConfig:
    # none, multistart (Table 3, Table 6) or global (scatter-search global search, Table 7).
    kind: str = "none"
    # Local solves (start points actually solved; count).
    starts: int = 10
    # Uniform points sampled per round and scored with the cheap D-H screen (count).
    samples_per_round: int = 200
    # Critical distance (deg, wrapped joint space) of the start filters.
    critical_distance_deg: float = 30.0
    # Two solutions are distinct when their wrapped joint distance exceeds this (deg).
    distinct_deg: float = 5.0
    # Local solver of each start: auto (the fastest verified: the kernel, then SNOPT, then
    # IPOPT), lm, nelder-mead (the paper's: Tables 6-7 name it), snopt or ipopt.
    local_solver: str = "auto"
    # Converged value against the number of starts (Fig. 8): the counts of starts to try;
    # empty: skip.
    starts_sweep: list[int] = dataclasses.field(default_factory=list)


@dataclasses.dataclass
class ObstacleConfig:
    # Unique name of the obstacle (names its geometry in reports and distances).
    name: str = ""
    # sphere, cylinder, cone, box (primitives); duct, frame, chamber (composites of
    # primitives).  Shapes and frames: see drake_hyperik/scene/_obstacles.py.
    kind: str = ""
    # Position of the obstacle's frame in the world (mm).
    # sphere/cylinder/box: the centre; cone: the centre of its base (apex along +z);
    # duct/frame: the centre; chamber: the centre of its floor.
    position_mm: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Orientation of the obstacle's frame: roll, pitch, yaw (deg) about the world's x, y, z.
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
    # Surface points per circle of the cylinder link model (count).
    circle_points: int = 8
    # Eq. (6)'s penalty C_i per link point inside a bounding box (objective units, as the
    # squared error in mm^2; the paper: 100).
    # (Formerly `penalty`, still read with a deprecation message.)
    box_penalty: float = 100.0
    # Constraint formulation: least signed distance between links and obstacles (mm).
    clearance_mm: float = 0.5
    # Constraint formulation's obstacles: boxes (the paper's bounding boxes) or exact shapes.
    geometry: str = "boxes"
    # Also keep the arm's own links apart (links joined by a joint, and pairs touching at the
    # default configuration, are filtered and listed in the results); a flag.  Empty: on for a
    # model file's arm, off for the built-in arm (the paper has no self-collision).
    self_collision: bool | None = None


@dataclasses.dataclass
class PathOrientationConfig:
    # Orientation of the tool frame held along the path: roll, pitch, yaw (deg) about the
    # world's x, y, z axes, as poses' rpy_deg; empty: the orientation is free.
    rpy_deg: list[float] = dataclasses.field(default_factory=list)
    # Largest angle (deg) between the tool frame and rpy_deg, at every waypoint and every
    # sample between waypoints (> 0).
    tolerance_deg: float = 1.0


@dataclasses.dataclass
class PathConfig:
    # Unique name of the path (names its files in the report).
    name: str = ""
    # line, circle, semicircle or polyline.
    kind: str = ""
    # Number of waypoints (count).
    waypoints: int = 20
    # line: start and end points; polyline: vertices (mm).
    points_mm: list[list[float]] = dataclasses.field(default_factory=list)
    # circle/semicircle: centre (mm).
    centre_mm: list[float] = dataclasses.field(default_factory=list)
    # circle/semicircle: radius (mm).
    radius_mm: float = 0.0
    # circle/semicircle: normal of the circle's plane (unitless direction).
    normal: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 1.0])
    # circle/semicircle: direction from the centre to the first waypoint (unitless).
    start_direction: list[float] = dataclasses.field(default_factory=lambda: [1.0, 0.0, 0.0])
    # Home configuration (deg) where the path starts; empty: solve the first waypoint freely.
    home_deg: list[float] = dataclasses.field(default_factory=list)
    # Redundancy resolution solver (Eqs. 7-8): snopt (SQP, the paper's method) or ipopt.
    solver: str = "snopt"
    # Solve the baseline "no redundancy resolution" (Eq. 5 from a fresh start per waypoint);
    # a flag.
    baseline: bool = True
    # Whole-path optimisation over all waypoints, warm-started from the sequential answer;
    # a flag.
    whole_path: bool = True
    # With obstacles, also run the paper's penalty method, a flag (Eq. 9, point_penalty 1000 per
    # link point in a box).  (Formerly `penalty`, still read with a deprecation message.)
    # (The constraint formulation keeps collision.clearance_mm from collision.geometry.)
    penalty_method: bool = True
    # Joint-space resolution (deg) of the collision/deviation samples between waypoints.
    sample_resolution_deg: float = 1.0
    # Hold the tool frame's orientation along the path (PathOrientationConfig); honoured by
    # redundancy resolution in the constraint formulation only, so it needs baseline,
    # whole_path and (with obstacles) penalty_method false.
    orientation: PathOrientationConfig = dataclasses.field(default_factory=PathOrientationConfig)
    # Hold an approach axis along the path: the arm's tool axis (the tip frame's z; the
    # paper's arm: its last link) within approach_angle_deg of this world direction
    # (unitless; its length does not matter); empty: free.  Same restrictions as orientation.
    approach_axis: list[float] = dataclasses.field(default_factory=list)
    # Largest angle (deg) between the tool axis and approach_axis, at and between waypoints.
    approach_angle_deg: float = 180.0


@dataclasses.dataclass
class PoseConfig:
    # Position of the tool point (mm).
    position_mm: list[float] = dataclasses.field(default_factory=list)
    # Orientation of the tip frame: roll, pitch, yaw (deg) about the world's x, y, z axes.
    rpy_deg: list[float] = dataclasses.field(default_factory=lambda: [0.0, 0.0, 0.0])
    # Largest angle (deg) between the tip frame and rpy_deg that counts as success (> 0);
    # the constraint formulation's bound on that angle too.
    orientation_tolerance_deg: float = 0.01


@dataclasses.dataclass
class ExpectConfig:
    # Exactly one of target, pose, path names what is declared.
    # Index (count, from 0) into targets_mm.
    target: typing.Optional[int] = None
    # Index (count, from 0) into poses.
    pose: typing.Optional[int] = None
    # Name of a path in paths.
    path: str = ""
    # The outcome declared: for a target or a pose its status, one of infeasible (inside an
    # obstacle), unreachable (out of the arm's reach) or not_solved; for a path only
    # not_solved (its redundancy-resolution answer is not a verified success).
    outcome: str = ""
    # Why it is expected (free text, shown in the run's summary).
    why: str = ""


@dataclasses.dataclass
class Scenario:
    # What the scenario shows (and where its numbers come from); free text.
    description: str = ""
    # The arm: built-in modules or a model file (ArmConfig).
    arm: ArmConfig = dataclasses.field(default_factory=ArmConfig)
    # Targets of the end-effector (mm), position only.
    targets_mm: list[list[float]] = dataclasses.field(default_factory=list)
    # 6-D targets: a position and an orientation of the tool point each (solved by ik.pose).
    poses: list[PoseConfig] = dataclasses.field(default_factory=list)
    # Solver settings of position IK (SolverConfig).
    solver: SolverConfig = dataclasses.field(default_factory=SolverConfig)
    # Multiple solutions: multi-start or global search (MultiStartConfig).
    multistart: MultiStartConfig = dataclasses.field(default_factory=MultiStartConfig)
    # Obstacles of a cluttered workspace, in the world frame (ObstacleConfig each).
    obstacles: list[ObstacleConfig] = dataclasses.field(default_factory=list)
    # Collision models and the obstacle formulations' settings (CollisionConfig).
    collision: CollisionConfig = dataclasses.field(default_factory=CollisionConfig)
    # Paths for redundancy resolution (PathConfig each).
    paths: list[PathConfig] = dataclasses.field(default_factory=list)
    # Seed of every random choice (an integer; results record it).
    seed: int = 0
    # Outcomes declared on purpose (ExpectConfig each): a target declared infeasible that ends
    # infeasible counts "as declared" and the run still exits 0; a declared target that is
    # solved is a surprise (exit 1).
    expect: list[ExpectConfig] = dataclasses.field(default_factory=list)

    # --- conversions to SI (scenario.options does the work) -----------------
    def load_arm(self):
        """The scenario's :class:`~drake_hyperik.arm._arm.Arm`: its model file's, or the built-in arm."""
        from drake_hyperik.scenario._model import scenario_arm

        return scenario_arm(self)

    def arm_spec(self):
        """The ``ArmSpec`` (SI) of the generated arm of the ``arm`` section.

        Raises:
            InputError: the scenario names a model file (``arm.model``): the
                caller works on the generated arm only, and must not silently
                solve that arm instead.
        """
        import drake_hyperik.scenario._options as options
        from drake_hyperik.errors import InputError

        if self.arm.model:
            raise InputError(
                "arm.model",
                self.arm.model,
                "names a model file, and this command works on the "
                "generated arm only (hyperik run and hyperik ik --model take model files)",
                file=getattr(self, "_file", None),
            )
        return options.arm_spec(self)

    def targets_m(self):
        """The targets (m), an (N, 3) array."""
        import drake_hyperik.scenario._options as options

        return options.targets_m(self)

    def ik_options(self):
        """The ``IkOptions`` of the ``solver`` section."""
        import drake_hyperik.scenario._options as options

        return options.ik_options(self)

    def q_seed(self):
        """The seed configuration (rad), or None."""
        import drake_hyperik.scenario._options as options

        return options.q_seed(self)
