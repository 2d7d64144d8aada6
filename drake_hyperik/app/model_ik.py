"""``hyperik ik`` for your own arm (``--model``) or 6-D targets (``--rpy-deg``).

``app.cli`` hands the ``ik`` subcommand here when ``--model`` or
``--rpy-deg`` is given: the arm is the model file's chain from
``--base-frame`` to ``--tip-frame`` (plus ``--tip-offset-mm``), or the
built-in arm of ``--modules``/``--link-length-mm``; each ``--target-mm`` is
solved as a position target, or, with ``--rpy-deg``, as a pose
(``ik.pose.solve_pose_ik``); every answer is verified from the returned
joints.  Mistakes in the model file are one-line errors naming the file and
the element (the CLI exits 2).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from drake_hyperik.errors import InputError
from drake_hyperik.units import mm_to_m

__all__ = ["run_model_ik", "wants_model_ik", "parse_package_paths"]

_FLAGS = ("model", "package_path", "base_frame", "tip_frame", "tip_offset_mm", "rpy_deg",
          "orientation_tolerance_deg")


def wants_model_ik(args) -> bool:
    """Whether any of this module's flags is on the command line (then it checks them all)."""
    return any(getattr(args, name, None) not in (None, [], "") for name in _FLAGS)


def parse_package_paths(items) -> dict[str, str]:
    """``NAME=DIR`` strings -> ``{name: dir}``; InputError on a malformed one."""
    out = {}
    for item in items or ():
        name, sep, folder = item.partition("=")
        if not sep or not name or not folder:
            raise InputError("--package-path", item, "must be NAME=DIR")
        out[name] = folder
    return out


def _one_line(error: InputError) -> InputError:
    problem = " ".join(str(error.problem).split())
    return InputError(error.field, error.value, problem, file=error.file)


def _build(args):
    from drake_hyperik.arm.kinematics import ArmSpec
    from drake_hyperik.arm.model_arm import build_model_from_file
    from drake_hyperik.arm.model_file import ModelFileSpec
    from drake_hyperik.arm.plant import build_model

    if not args.model:
        for flag, value in (("--tip-frame", args.tip_frame), ("--base-frame", args.base_frame),
                            ("--package-path", args.package_path), ("--tip-offset-mm", args.tip_offset_mm)):
            if value:
                raise InputError(flag, value, "needs --model (a model file)")
        return build_model(ArmSpec.uniform(args.modules, mm_to_m(args.link_length_mm)))
    if args.modules != 4 or args.link_length_mm != 20.0:
        raise InputError("--model", args.model, "cannot be combined with --modules or --link-length-mm: "
                         "the model file gives the arm")
    if not args.tip_frame:
        raise InputError("--tip-frame", None, "is required with --model (the chain's last frame)")
    spec = ModelFileSpec(Path(args.model), tip_frame=args.tip_frame,
                         package_paths=parse_package_paths(args.package_path),
                         base_frame=args.base_frame or None,
                         tip_offset_m=tuple(mm_to_m(args.tip_offset_mm or [0.0, 0.0, 0.0]).tolist()))
    try:
        return build_model_from_file(spec)
    except InputError as e:
        raise _one_line(e) from None


def run_model_ik(args) -> int:
    """Solve the command line's targets on a model-file arm or as poses; the exit code."""
    from drake_hyperik.ik.pose import PoseTarget, solve_pose_ik
    from drake_hyperik.ik.program import IkOptions, build_ik
    from drake_hyperik.ik.solve import solve_ik

    targets = args.target_mm or []
    if not targets:
        raise InputError("--target-mm", None, "is required (X Y Z in mm, repeatable)")
    for t in targets:
        if not all(math.isfinite(v) for v in t):
            raise InputError("--target-mm", t, "must be finite numbers")
    rpys = args.rpy_deg or []
    if rpys and len(rpys) not in (1, len(targets)):
        raise InputError("--rpy-deg", rpys, f"must be given once or once per --target-mm ({len(targets)})")
    if args.starts > 1:
        raise InputError("--starts", args.starts, "is not supported with --model or --rpy-deg yet")
    if args.orientation_tolerance_deg is not None and not rpys:
        raise InputError("--orientation-tolerance-deg", args.orientation_tolerance_deg, "needs --rpy-deg")
    model = _build(args)
    if args.solver in ("auto", "lm") and not args.json:
        from drake_hyperik.app.run import warm_up_kernels

        warm_up_kernels()  # the compiled kernel loads once (~0.3 s); the times below are per target
    options = IkOptions(solver=args.solver, time_budget_s=args.time_budget_s)
    program = None if rpys else build_ik(model, options)
    tolerance = 0.01 if args.orientation_tolerance_deg is None else args.orientation_tolerance_deg
    entries = []
    for i, t in enumerate(targets):
        if rpys:
            pose = PoseTarget.from_mm_deg(t, rpys[i if len(rpys) > 1 else 0], tolerance)
            r = solve_pose_ik(model, pose, options=options, seed=args.seed + i)
        else:
            r = solve_ik(model, mm_to_m(np.asarray(t)), options=options, program=program, seed=args.seed + i)
        entry = r.to_json()
        entries.append(entry)
        if not args.json:
            status = "ok" if entry["success"] else entry.get("status", "failed")
            angle = (f"  orientation error {entry['orientation_error_deg']:.3g} deg"
                     if "orientation_error_deg" in entry else "")
            q = " ".join(f"{v:8.3f}" for v in entry["q_deg"])
            print(f"target {t} mm{' rpy ' + str(rpys[i if len(rpys) > 1 else 0]) + ' deg' if rpys else ''}: "
                  f"{status}  error {entry['error_mm']:.3g} mm{angle}  time {entry['solve_time_s'] * 1e3:.2f} ms\n"
                  f"  joints: {' '.join(entry['joint_names'])}\n  q_deg: {q}")
            if entry.get("reason"):
                print(f"  {entry['reason']}")
    if args.json:
        json.dump({"results": entries}, sys.stdout, indent=2)
        print()
    return 0 if all(e["success"] for e in entries) else 1
