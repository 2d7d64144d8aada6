"""The ``hyperik`` command line.

Subcommands:
    run      Run scenario files (default: every file in scenarios/), write results.
    ik       Solve IK for targets given on the command line.
    urdf     Write the URDF of an arm with N universal joints.
    bench    Benchmarks that print figures: ik, clutter, paths.
    compare  Penalty vs constraint formulations over seeds, per scene.
    reach    Reachability map of a scenario's workspace (Dask, Parquet chunks, resumable).
    sweep    Scenarios x methods x seeds from a spec file (Dask, Parquet chunks, resumable).

User mistakes print one line naming the file, field and value, and exit 2.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from drake_hyperik.errors import HyperIkError, InputError

__all__ = ["main"]

def _default_scenarios() -> list[Path]:
    """``./scenarios/*.yaml`` when run from a folder that has them, else the bundled ones."""
    from drake_hyperik.resources import bundled_scenarios

    here = sorted(Path("scenarios").glob("*.yaml")) if Path("scenarios").is_dir() else []
    return here or bundled_scenarios()


def _cmd_run(args) -> int:
    from drake_hyperik.app.run import run_scenarios

    paths = [Path(p) for p in args.scenario] or _default_scenarios()
    if not paths:
        raise InputError("scenario", "scenarios/", "holds no *.yaml scenario files")
    return run_scenarios(paths, out_dir=Path(args.out), html=not args.no_html, quick=args.quick)


def _cmd_ik(args) -> int:
    import math

    import numpy as np

    from drake_hyperik.app.model_ik import run_model_ik, wants_model_ik
    from drake_hyperik.arm.kinematics import ArmSpec
    from drake_hyperik.arm.plant import build_model
    from drake_hyperik.ik.multistart import MultiStartOptions, multistart
    from drake_hyperik.ik.program import IkOptions, build_ik
    from drake_hyperik.ik.solve import solve_ik

    if wants_model_ik(args):  # your own arm or 6-D poses (or one of their flags: checked there)
        return run_model_ik(args)
    targets = args.target_mm or []
    if not targets:
        raise InputError("--target-mm", None, "is required (X Y Z in mm, repeatable)")
    for t in targets:
        for v in t:
            if not math.isfinite(v):
                raise InputError("--target-mm", t, "must be finite numbers")
    arm = ArmSpec.uniform(args.modules, args.link_length_mm / 1000)
    model = build_model(arm)
    options = IkOptions(solver=args.solver, time_budget_s=args.time_budget_s)
    program = build_ik(model, options)
    entries = []
    for i, t in enumerate(targets):
        p = np.asarray(t) / 1000
        if args.starts > 1:
            ms = multistart(
                model, p, options=MultiStartOptions(starts=args.starts, local_solver=args.solver), seed=args.seed
            )
            entry = ms.best.to_json() if ms.best is not None else {"target_mm": list(t), "success": False}
            entry["solutions"] = [s.to_json() for s in ms.solutions]
        else:
            entry = solve_ik(model, p, options=options, program=program, seed=args.seed + i).to_json()
        entries.append(entry)
        if not args.json:
            status = "ok" if entry["success"] else entry.get("status", "failed")
            q = " ".join(f"{v:8.3f}" for v in entry.get("q_deg", []))
            print(
                f"target {t} mm: {status}  error {entry.get('error_mm', float('nan')):.3g} mm  "
                f"time {entry.get('solve_time_s', 0) * 1e3:.2f} ms\n  q_deg: {q}"
            )
            if entry.get("reason"):
                print(f"  {entry['reason']}")
            if args.starts > 1:
                print(f"  {len(entry['solutions'])} distinct solutions")
    if args.json:
        json.dump({"results": entries}, sys.stdout, indent=2)
        print()
    return 0 if all(e["success"] for e in entries) else 1


def _cmd_urdf(args) -> int:
    from drake_hyperik.arm.kinematics import ArmSpec
    from drake_hyperik.arm.urdf import arm_urdf, write_urdf

    arm = ArmSpec.uniform(args.modules, args.link_length_mm / 1000, args.link_radius_mm / 1000)
    if args.out == "-":
        sys.stdout.write(arm_urdf(arm))
    else:
        print(write_urdf(arm, args.out))
    return 0


def _cmd_bench(args) -> int:
    if args.what == "ik":
        from drake_hyperik.bench.ik import bench_ik

        return bench_ik(targets=args.targets, seed=args.seed, peer=not args.no_peer)
    if args.what == "reach":
        from drake_hyperik.reach.bench import bench_reach

        return bench_reach(seed=args.seed)
    if args.what == "clutter":
        from drake_hyperik.bench.clutter import bench_clutter

        return bench_clutter(seeds=args.seeds, seed=args.seed)
    from drake_hyperik.bench.paths import bench_main as bench_paths

    return bench_paths(seed=args.seed)


def _cmd_compare(args) -> int:
    from drake_hyperik.bench.compare import compare_main

    paths = [Path(p) for p in args.scenario]
    return compare_main(paths, seeds=args.seeds, out_dir=Path(args.out))


def _cmd_reach(args) -> int:
    from drake_hyperik.reach.commands import reach_main

    return reach_main(args.scenario, step_mm=args.step_mm, region_mm=args.region_mm, starts=args.starts,
                      attempts=args.attempts, chunk_points=args.chunk_points, seed=args.seed, workers=args.workers,
                      scheduler=args.scheduler, out=args.out, max_chunks=args.max_chunks, html=not args.no_html)


def _cmd_sweep(args) -> int:
    from drake_hyperik.reach.commands import sweep_main

    return sweep_main(args.spec, out=args.out, workers=args.workers, scheduler=args.scheduler,
                      max_chunks=args.max_chunks)


def _add_engine_args(p) -> None:
    p.add_argument("--workers", type=int, default=None,
                   help="local Dask worker processes (default: CPUs); 0: serial, without Dask")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing Dask scheduler, e.g. tcp://host:8786 (default: $DASK_SCHEDULER_ADDRESS)")
    p.add_argument("--max-chunks", type=int, default=None, help="compute at most this many chunks now")


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="hyperik", description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("run", help="run scenario files and write results")
    p.add_argument("scenario", nargs="*", help="scenario YAML files (default: all in scenarios/)")
    p.add_argument("--out", default="out", help="output directory (default: out)")
    p.add_argument("--no-html", action="store_true", help="skip the Meshcat HTML views")
    p.add_argument("--quick", action="store_true", help="fewer starts and sweeps (for tests)")
    p.set_defaults(func=_cmd_run)

    p = sub.add_parser("ik", help="solve IK for targets")
    p.add_argument("--target-mm", nargs=3, type=float, action="append", metavar=("X", "Y", "Z"))
    p.add_argument("--solver", choices=["snopt", "ipopt", "nelder-mead"], default="snopt")
    p.add_argument("--starts", type=int, default=1, help="multi-start: number of local solves")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--modules", type=int, default=4, help="universal joints (default 4: the paper's 9 DOF)")
    p.add_argument("--link-length-mm", type=float, default=20.0)
    p.add_argument("--time-budget-s", type=float, default=1.0)
    p.add_argument("--json", action="store_true", help='print {"results": [...]}')
    p.add_argument("--model", help="your own arm: a .urdf or .sdf model file")
    p.add_argument("--package-path", action="append", metavar="NAME=DIR", help="package:// folder (repeatable)")
    p.add_argument("--base-frame", help="model frame welded to the world (default: its root link)")
    p.add_argument("--tip-frame", help="model frame at the end of the chain (required with --model)")
    p.add_argument("--tip-offset-mm", nargs=3, type=float, metavar=("X", "Y", "Z"), help="tool point in the tip frame")
    p.add_argument("--rpy-deg", nargs=3, type=float, action="append", metavar=("R", "P", "Y"),
                   help="6-D pose: tip frame roll-pitch-yaw (deg); once, or once per --target-mm")
    p.add_argument("--orientation-tolerance-deg", type=float, help="with --rpy-deg (default 0.01)")
    p.set_defaults(func=_cmd_ik)

    p = sub.add_parser("urdf", help="write the URDF of an arm")
    p.add_argument("--modules", type=int, default=4, help="universal joints (DOF = 2N + 1)")
    p.add_argument("--link-length-mm", type=float, default=20.0)
    p.add_argument("--link-radius-mm", type=float, default=2.0)
    p.add_argument("--out", default="urdf", help="directory, or - for stdout")
    p.set_defaults(func=_cmd_urdf)

    p = sub.add_parser("bench", help="benchmarks (print figures)")
    p.add_argument("what", choices=["ik", "clutter", "paths", "reach"])
    p.add_argument("--targets", type=int, default=1000, help="ik: random reachable targets")
    p.add_argument("--seeds", type=int, default=10, help="clutter: seeds per scene and method")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--no-peer", action="store_true", help="ik: skip the Robotics Toolbox peer")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("compare", help="penalty vs constraint formulations per scene")
    p.add_argument("scenario", nargs="+")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--out", default="out/compare")
    p.set_defaults(func=_cmd_compare)

    p = sub.add_parser("reach", help="reachability map of a scenario (Parquet chunks, resumable)")
    p.add_argument("scenario", help="scenario YAML file or bundled name")
    p.add_argument("--step-mm", type=float, default=10.0, help="grid spacing (mm, default 10)")
    p.add_argument("--region-mm", type=float, nargs=6, metavar=("X0", "X1", "Y0", "Y1", "Z0", "Z1"),
                   help="grid bounds (mm; default: the arm's reach box about the shoulder, z >= 0)")
    p.add_argument("--starts", type=int, default=4, help="multi-start solves per point for n_solutions (0: skip)")
    p.add_argument("--attempts", type=int, default=10, help="most local solves of a point's single solve")
    p.add_argument("--chunk-points", type=int, default=64, help="points per chunk (file, Dask task)")
    p.add_argument("--seed", type=int, default=None, help="seed (default: the scenario's)")
    p.add_argument("--out", default=None, help="output folder (default: out/reach/<scenario>)")
    p.add_argument("--no-html", action="store_true", help="skip the Meshcat HTML view")
    _add_engine_args(p)
    p.set_defaults(func=_cmd_reach)

    p = sub.add_parser("sweep", help="scenarios x methods x seeds from a spec file (Parquet chunks, resumable)")
    p.add_argument("spec", help="sweep spec YAML (see drake_hyperik/reach/sweep.py)")
    p.add_argument("--out", default=None, help="output folder (default: out/sweep/<spec name>)")
    _add_engine_args(p)
    p.set_defaults(func=_cmd_sweep)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.func(args)
    except HyperIkError as e:
        print(f"hyperik: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
