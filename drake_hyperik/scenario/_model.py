"""Scenario -> model: the built-in arm or the user's model file, and the pose targets.

``build_scenario_model`` is the one place a scenario's ``arm`` section becomes
an ``ArmModel``: ``arm.model`` empty gives the built-in arm of
``scenario._options.arm_spec``; otherwise the model file (relative to the
scenario file, like ``arm.package_paths``) is loaded by
``arm._model_arm.build_model_from_file``.  ``pose_targets`` converts the
``poses`` section (mm, degrees) to ``ik._pose.PoseTarget`` (SI).

``validate_model_arm`` checks both sections in the user's words (called by
``scenario._validate.validate``): a model together with the built-in arm's
geometry or limits is an error naming ``arm.model``.  Every capability runs
on either arm; what remains refused is what no method can honour (an
approach axis beside a pose, a pose by the penalty method).
"""

from __future__ import annotations

from pathlib import Path

from drake_hyperik.arm._model_file import ModelFileSpec
from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.units import mm_to_m

MAX_POSES = 100_000
_BUILT_IN = {"modules": 4, "link_lengths_mm": [20.0], "q_lower_deg": [], "q_upper_deg": []}


def _base_dir(sc) -> Path:
    return Path(getattr(sc, "_base_dir", None) or Path.cwd())


def model_file_spec(sc) -> ModelFileSpec | None:
    """The ``ModelFileSpec`` of the scenario's ``arm`` section (paths resolved), or None."""
    a = sc.arm
    if not a.model:
        return None
    base = _base_dir(sc)
    return ModelFileSpec(
        path=(base / a.model).resolve(),
        tip_frame=a.tip_frame,
        package_paths={name: str((base / folder).resolve()) for name, folder in a.package_paths.items()},
        base_frame=a.base_frame or None,
        tip_offset_m=tuple(mm_to_m(a.tip_offset_mm).tolist()),
        link_radius_m=mm_to_m(a.link_radius_mm),
        tool_axis=tuple(a.tool_axis) if a.tool_axis else None,
    )


def arm_source(sc):
    """What the scenario's arm is built from: its ``ModelFileSpec``, or the built-in arm's ``ArmSpec``."""
    spec = model_file_spec(sc)
    return sc.arm_spec() if spec is None else spec


def build_scenario_model(sc, obstacles=()):
    """The ``ArmModel`` of the scenario (its model file's arm, or the built-in arm), one loading path."""
    from drake_hyperik.arm._plant import build_model

    return build_model(arm_source(sc), obstacles)


def scenario_arm(sc):
    """The scenario's :class:`~drake_hyperik.arm._arm.Arm` (either kind), read from its plant."""
    from drake_hyperik.arm._plant import load_arm

    return load_arm(arm_source(sc))


def pose_targets(sc) -> list:
    """The scenario's ``poses`` as ``PoseTarget`` (SI)."""
    from drake_hyperik.ik._pose import PoseTarget

    out = []
    for i, pose in enumerate(sc.poses):
        try:
            out.append(PoseTarget.from_mm_deg(pose.position_mm, pose.rpy_deg, pose.orientation_tolerance_deg))
        except InputError as e:
            raise InputError(f"poses[{i}].{e.field}", e.value, e.problem) from None
    return out


def _refuse(field: str, value, why: str):
    raise Unsupported(field, value, why)


def validate_model_arm(sc) -> None:
    """Check the ``arm`` section's model fields and the ``poses``; errors name the field."""
    a = sc.arm
    if len(sc.poses) > MAX_POSES:
        raise InputError("poses", f"<{len(sc.poses)} poses>", f"exceeds the limit of {MAX_POSES:,}")
    for i, pose in enumerate(sc.poses):
        if len(pose.position_mm) != 3:
            raise InputError(f"poses[{i}].position_mm", pose.position_mm, "must be [x, y, z] in mm")
        if len(pose.rpy_deg) != 3:
            raise InputError(f"poses[{i}].rpy_deg", pose.rpy_deg, "must be [roll, pitch, yaw] in deg")
        if not 0 < pose.orientation_tolerance_deg <= 180:
            raise InputError(
                f"poses[{i}].orientation_tolerance_deg", pose.orientation_tolerance_deg, "must be in (0, 180]"
            )
    if len(a.tip_offset_mm) != 3:
        raise InputError("arm.tip_offset_mm", a.tip_offset_mm, "must be [x, y, z] in mm")
    if not a.model:
        for name in ("base_frame", "tip_frame"):
            if getattr(a, name):
                raise InputError(f"arm.{name}", getattr(a, name), "needs arm.model (a model file)")
        if a.package_paths:
            raise InputError("arm.package_paths", a.package_paths, "needs arm.model (a model file)")
        if any(a.tip_offset_mm):
            raise InputError("arm.tip_offset_mm", a.tip_offset_mm, "needs arm.model (a model file)")
        if a.tool_axis:
            raise InputError(
                "arm.tool_axis", a.tool_axis, "needs arm.model (the built-in arm's tool axis is its last link)"
            )
    elif a.tool_axis and (len(a.tool_axis) != 3 or not any(a.tool_axis)):
        raise InputError("arm.tool_axis", a.tool_axis, "must be a non-zero [x, y, z]")
    if sc.poses and sc.solver.approach_axis:
        _refuse(
            "solver.approach_axis",
            sc.solver.approach_axis,
            "cannot be combined with poses: a pose fixes the orientation",
        )
    if sc.poses and sc.obstacles and sc.solver.name == "nelder-mead":
        _refuse(
            "solver.name",
            sc.solver.name,
            "cannot solve poses among obstacles: the paper's penalty "
            "method (Eq. 6) has no orientation term; use snopt or ipopt",
        )
    if not a.model:
        return
    changed = [name for name, default in _BUILT_IN.items() if getattr(a, name) != default]
    if changed:
        raise InputError(
            "arm.model",
            a.model,
            "cannot be combined with arm."
            + ", arm.".join(changed)
            + ": the model file gives the arm's geometry and joint limits",
        )
    if not a.tip_frame:
        raise InputError("arm.tip_frame", a.tip_frame, "is required with arm.model (the chain's last frame)")
    spec = model_file_spec(sc)
    assert spec is not None  # arm.model is set
    if not spec.path.is_file():
        raise InputError("arm.model", a.model, f"does not exist (looked for {spec.path})")
    try:
        scenario_arm(sc)  # builds the plant once per model file and process (the runner reuses it)
    except InputError as e:
        raise InputError("arm.model", a.model, f"cannot be used: {e}") from None
