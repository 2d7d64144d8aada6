"""``hyperik ik``: solve the command line's targets on any arm, each answer verified.

The arm is the model file's chain from ``--base-frame`` to ``--tip-frame``
(plus ``--tip-offset-mm``) with ``--model``, else the built-in arm of
``--modules``/``--link-length-mm``: one model either way (``arm._plant.build_model``)
and one code path for both.  Each ``--target-mm`` is solved as a position
target (``--starts N`` > 1: a multi-start keeping the distinct solutions), or,
with ``--rpy-deg``, as a pose (``ik._pose.solve_pose_ik``); every answer is
verified from the returned joints.  With self-collision (on for a model arm,
as ``hyperik run`` has it; ``--no-self-collision`` turns it off,
``--self-collision`` on for the built-in arm) each target goes through the
runner's solver and acceptance (``ik._clutter``: the arm's own link pairs kept
``collision.clearance_mm`` apart, 0.5 mm by default).  Mistakes in the model
file are one-line errors naming the file and the element (the CLI exits 2).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from drake_hyperik.errors import HyperIkError, InputError
from drake_hyperik.units import mm_to_m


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


def generated_arm(args, radius_mm: float = 2.0):
    """The uniform ``ArmSpec`` of ``--modules`` and ``--link-length-mm``; its errors name the arguments (mm)."""
    from drake_hyperik.arm._kinematics import ArmSpec

    names = {"modules": ("--modules", 1.0), "link_radius_m": ("--link-radius-mm", 1000.0)}
    try:
        return ArmSpec.uniform(args.modules, args.link_length_mm / 1000, radius_mm / 1000)
    except InputError as e:
        field = (e.field or "").partition("[")[0]
        name, factor = names.get(field, ("--link-length-mm", 1000.0))
        value = e.value * factor if isinstance(e.value, (int, float)) else e.value
        raise InputError(name, value, e.problem) from None


def model_from_args(args):
    """The ``ArmModel`` the command line names: ``--model``'s chain, or the built-in arm."""
    from drake_hyperik.arm._model_file import ModelFileSpec
    from drake_hyperik.arm._plant import build_model

    if not args.model:
        for flag, value in (
            ("--tip-frame", args.tip_frame),
            ("--base-frame", args.base_frame),
            ("--package-path", args.package_path),
            ("--tip-offset-mm", args.tip_offset_mm),
        ):
            if value:
                raise InputError(flag, value, "needs --model (a model file)")
        return build_model(generated_arm(args))
    if args.modules != 4 or args.link_length_mm != 20.0:
        raise InputError(
            "--model", args.model, "cannot be combined with --modules or --link-length-mm: the model file gives the arm"
        )
    if not args.tip_frame:
        raise InputError("--tip-frame", None, "is required with --model (the chain's last frame)")
    spec = ModelFileSpec(
        Path(args.model),
        tip_frame=args.tip_frame,
        package_paths=parse_package_paths(args.package_path),
        base_frame=args.base_frame or None,
        tip_offset_m=tuple(mm_to_m(args.tip_offset_mm or [0.0, 0.0, 0.0]).tolist()),
    )
    try:
        return build_model(spec)
    except InputError as e:
        raise _one_line(e) from None


def self_collision_clutter(model, args):
    """The runner's clutter problem for the arm's own links if self-collision is on, else None.

    On by default for ``--model`` (as ``collision.self_collision`` in a scenario),
    off for the built-in arm; ``--self-collision`` / ``--no-self-collision`` decide.
    The options are a scenario's defaults (``scenario._options.clutter_options``).
    """
    from drake_hyperik.ik._clutter import build_clutter
    from drake_hyperik.scenario._options import clutter_options
    from drake_hyperik.scenario._schema import ArmConfig, CollisionConfig, Scenario, SolverConfig
    from drake_hyperik.scene._obstacles import Scene

    on = args.self_collision if args.self_collision is not None else bool(args.model)
    if not on:
        return None
    sc = Scenario(
        arm=ArmConfig(model=args.model or ""),
        collision=CollisionConfig(self_collision=True),
        solver=SolverConfig(name=args.solver, time_budget_s=args.time_budget_s),
    )
    method = "penalty" if args.solver == "nelder-mead" else "constraint"
    return build_clutter(model.arm, Scene(), clutter_options(sc, formulation=method))


def _named(result, model) -> dict:
    """``result``'s JSON entry with the arm's joint names (as the runner writes it)."""
    result.joint_names = result.joint_names or tuple(model.arm.joint_names)
    return result.to_json()


def _position_entry(model, t, i: int, args, options, program, clutter=None) -> dict:
    """The JSON entry of position target ``t`` (mm): one solve, or a multi-start with ``--starts``."""
    from drake_hyperik.ik._multistart import MultiStartOptions, multistart
    from drake_hyperik.ik._solve import solve_ik

    p = mm_to_m(np.asarray(t))
    if args.starts > 1:
        # With self-collision: starts screened and every kept solution accepted as the runner does.
        hooks = dict(zip(("score", "accept", "local"), clutter.multistart_hooks(p))) if clutter is not None else {}
        ms = multistart(
            model,
            p,
            options=MultiStartOptions(starts=args.starts, local_solver=args.solver),
            seed=args.seed + i,
            ik_options=options,
            **hooks,
        )
        if ms.best is not None:
            entry = ms.best.to_json()
        else:
            from drake_hyperik.paths._check import unreachable_reason

            beyond = unreachable_reason(model, p)
            entry = {
                "target_mm": list(t),
                "success": False,
                "status": "unreachable" if beyond else "not_solved",
                "reason": beyond or f"no verified solution from {len(ms.starts)} local solve(s)",
                "solve_time_s": ms.elapsed_s,
                "seed": ms.seed,
            }
        entry["solutions"] = [s.to_json() for s in ms.solutions]
        return entry
    if clutter is not None:
        return _named(clutter.solve(p, seed=args.seed + i), model)
    return solve_ik(model, p, options=options, program=program, seed=args.seed + i).to_json()


def _print(t, rpy, entry: dict, starts: int) -> None:
    status = "ok" if entry["success"] else entry.get("status", "failed")
    angle = f"  orientation error {entry['orientation_error_deg']:.3g} deg" if "orientation_error_deg" in entry else ""
    q = " ".join(f"{v:8.3f}" for v in entry.get("q_deg", []))
    print(
        f"target {t} mm{' rpy ' + str(rpy) + ' deg' if rpy else ''}: {status}  "
        f"error {entry.get('error_mm', float('nan')):.3g} mm{angle}  time {entry.get('solve_time_s', 0) * 1e3:.2f} ms"
    )
    if entry.get("joint_names"):
        print(f"  joints: {' '.join(entry['joint_names'])}")
    print(f"  q_deg: {q}")
    if entry.get("reason"):
        print(f"  {entry['reason']}")
    if starts > 1:
        solutions = entry.get("solutions", [])
        print(f"  {len(solutions)} distinct solutions (q in degrees, wrapped to (-180, 180]; error by Drake FK)")
        if solutions:
            n = len(solutions[0].get("q_deg", []))
            print("  " + f"{'#':>3} " + " ".join(f"{'q' + str(j + 1):>8}" for j in range(n)) + f" {'error mm':>10}")
            for k, s in enumerate(solutions, 1):
                print(
                    "  "
                    + f"{k:>3} "
                    + " ".join(f"{v:8.2f}" for v in s.get("q_deg", []))
                    + f" {s.get('error_mm', float('nan')):10.2e}"
                )


def run_ik(args) -> int:
    """Solve the command line's targets (positions or poses) on the arm it names; the exit code."""
    from drake_hyperik.ik._pose import PoseTarget, solve_pose_ik
    from drake_hyperik.ik._program import IkOptions, build_ik

    targets = args.target_mm or []
    if not targets:
        raise InputError("--target-mm", None, "is required (X Y Z in mm, repeatable)")
    for t in targets:
        if not all(math.isfinite(v) for v in t):
            raise InputError("--target-mm", t, "must be finite numbers")
    rpys = args.rpy_deg or []
    if rpys and len(rpys) not in (1, len(targets)):
        raise InputError("--rpy-deg", rpys, f"must be given once or once per --target-mm ({len(targets)})")
    if args.starts > 1 and rpys:
        raise InputError("--starts", args.starts, "is for position targets; with --rpy-deg each pose is one solve")
    if args.orientation_tolerance_deg is not None and not rpys:
        raise InputError("--orientation-tolerance-deg", args.orientation_tolerance_deg, "needs --rpy-deg")
    model = model_from_args(args)
    if args.solver in ("auto", "lm"):
        from drake_hyperik.app._run import warm_up_kernels

        # The compiled kernel loads once (~0.3 s), so the times below are per target; with --json
        # its line goes to stderr (stdout is the JSON alone).
        warm_up_kernels(log=(lambda msg: print(msg, file=sys.stderr, flush=True)) if args.json else None)
    options = IkOptions(solver=args.solver, time_budget_s=args.time_budget_s)
    clutter = self_collision_clutter(model, args)
    program = None if rpys or clutter is not None else build_ik(model, options)
    tolerance = 0.01 if args.orientation_tolerance_deg is None else args.orientation_tolerance_deg
    entries = []
    for i, t in enumerate(targets):
        rpy = rpys[i if len(rpys) > 1 else 0] if rpys else None
        try:
            if rpy is not None:
                pose = PoseTarget.from_mm_deg(t, rpy, tolerance)
                entry = (
                    _named(clutter.solve_pose(pose, seed=args.seed + i), model)
                    if clutter is not None
                    else solve_pose_ik(model, pose, options=options, seed=args.seed + i).to_json()
                )
            else:
                entry = _position_entry(model, t, i, args, options, program, clutter)
        except Exception as e:  # noqa: BLE001 -- one target (even a bug in it) must not lose the others
            reason = str(e) if isinstance(e, HyperIkError) else f"internal error: {type(e).__name__}: {e}"
            entry = {"target_mm": list(t), "success": False, "status": "error", "reason": reason, "seed": args.seed + i}
        entries.append(entry)
        if not args.json:
            _print(t, rpy, entry, args.starts)
    if args.json:
        json.dump({"results": entries}, sys.stdout, indent=2)
        print()
    return 0 if all(e["success"] for e in entries) else 1
