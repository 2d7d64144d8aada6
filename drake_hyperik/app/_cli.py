"""The ``hyperik`` command line.

Subcommands:
    run      Run scenario files (default: every file in scenarios/), write results.
    ik       Solve IK for targets given on the command line.
    urdf     Write the URDF of an arm with N universal joints.
    bench    Benchmarks that print figures: ik, clutter, paths, scale, reach.
    compare  Penalty vs constraint formulations over seeds, per scene.
    reach    Reachability map of a scenario's workspace (Dask, Parquet chunks, resumable);
             with --directions N a capability map (N approach directions per point).
    place    Base placement: candidate base poses ranked by the tasks they reach.
    sweep    Scenarios x methods x seeds from a spec file (Dask, Parquet chunks, resumable).
    reproduce  The paper's scenarios and the paper-fidelity page (index.html).
    interact   A live Meshcat session: the arm follows the target sliders.

User mistakes print one line naming the file, field and value, and exit 2.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings
from pathlib import Path

from drake_hyperik.app._args import (
    EPILOG,
    MAX_MM,
    MAX_SEED,
    MAX_SEEDS,
    MAX_TIME_S,
    Formatter,
    Parser,
    add_arm,
    add_command,
    add_engine_args,
    float_in,
    int_in,
    out_dir,
)
from drake_hyperik.app._capability_args import add_capability_args, add_place_command, capability_settings
from drake_hyperik.errors import HyperIkError, InputError

DESCRIPTION = (
    "Inverse kinematics and redundancy resolution of hyper-redundant arms with universal joints,\n"
    "on Drake (mm and degrees at the command line)."
)


def _default_scenarios() -> list[Path]:
    """``./scenarios/*.yaml`` when run from a folder that has them, else the bundled ones."""
    from drake_hyperik.resources import bundled_scenarios

    here = sorted(Path("scenarios").glob("*.yaml")) if Path("scenarios").is_dir() else []
    return here or bundled_scenarios()


def _cmd_run(args) -> int:
    from drake_hyperik.app._run import run_scenarios

    paths = [Path(p) for p in args.scenario] or _default_scenarios()
    if not paths:
        raise InputError("scenario", "scenarios/", "holds no *.yaml scenario files")
    out = out_dir("--out", args.out)
    return run_scenarios(paths, out_dir=out, html=not args.no_html, quick=args.quick, plots=not args.no_plots)


def _cmd_ik(args) -> int:
    from drake_hyperik.app._ik_command import run_ik

    return run_ik(args)


def _cmd_urdf(args) -> int:
    from drake_hyperik.app._ik_command import generated_arm
    from drake_hyperik.arm._urdf import arm_urdf, write_urdf

    arm = generated_arm(args, args.link_radius_mm)
    if args.out == "-":
        sys.stdout.write(arm_urdf(arm))
        return 0
    out = out_dir("--out", args.out)
    try:
        print(write_urdf(arm, out))
    except OSError as e:
        raise InputError("--out", args.out, f"cannot be written ({e.strerror or e})") from None
    return 0


def _cmd_bench(args) -> int:
    if args.what == "ik":
        if args.model or args.tip_frame:
            return _bench_model(args)
        from drake_hyperik.bench._ik import bench_ik

        return bench_ik(targets=args.targets, seed=args.seed, peer=not args.no_peer)
    if args.what == "reach":
        from drake_hyperik.reach._bench import bench_reach

        return bench_reach(seed=args.seed)
    if args.what == "scale":
        from drake_hyperik.bench._scale import bench_scale

        return bench_scale(targets=args.targets, seed=args.seed)
    if args.what == "clutter":
        from drake_hyperik.bench._clutter import bench_clutter

        return bench_clutter(seeds=args.seeds, seed=args.seed, scenes=args.scene)
    from drake_hyperik.bench._paths import bench_main as bench_paths

    return bench_paths(seed=args.seed)


def _scenario_path(name: str) -> Path:
    """A scenario file, or the name of a bundled one."""
    from drake_hyperik.resources import bundled_scenario

    path = Path(name)
    if path.exists() or path.suffix:
        return path
    return bundled_scenario(name)


def _cmd_reproduce(args) -> int:
    from drake_hyperik.app._run import run_scenarios
    from drake_hyperik.report._paper import REPRODUCE_SCENARIOS
    from drake_hyperik.resources import bundled_scenario

    paths = [bundled_scenario(name) for name in REPRODUCE_SCENARIOS]
    return run_scenarios(
        paths,
        out_dir=out_dir("--out", args.out),
        html=not args.no_html,
        quick=args.quick,
        title="drake_hyperik: the paper reproduced",
    )


def _cmd_interact(args) -> int:
    from drake_hyperik.app._interact import InteractiveSession
    from drake_hyperik.scenario._load import load_scenario

    InteractiveSession(load_scenario(_scenario_path(args.scenario))).run(max_steps=args.max_steps, page=args.page)
    return 0


def _bench_model(args) -> int:
    from drake_hyperik.bench._model_ik import bench_model_ik

    if not (args.model and args.tip_frame):
        raise InputError(
            "--model" if not args.model else "--tip-frame",
            args.model or args.tip_frame,
            "needs --model FILE and --tip-frame NAME together",
        )
    from drake_hyperik.app._ik_command import parse_package_paths

    paths = parse_package_paths(args.package_path)
    return bench_model_ik(
        args.model,
        args.tip_frame,
        base_frame=args.base_frame,
        package_paths=paths,
        targets=min(args.targets, 1000),
        seed=args.seed,
        peer=not args.no_peer,
    )


def _cmd_compare(args) -> int:
    from drake_hyperik.bench._compare import compare_main

    paths = [Path(p) for p in args.scenario]
    return compare_main(paths, seeds=args.seeds, out_dir=out_dir("--out", args.out))


def _cmd_reach(args) -> int:
    from drake_hyperik.reach._commands import reach_main

    capability = capability_settings(args)
    return reach_main(
        args.scenario,
        step_mm=args.step_mm,
        region_mm=args.region_mm,
        starts=args.starts,
        attempts=args.attempts,
        chunk_points=args.chunk_points,
        seed=args.seed,
        workers=args.workers,
        scheduler=args.scheduler,
        out=args.out,
        max_chunks=args.max_chunks,
        html=not args.no_html,
        capability=capability,
        needles_at_mm=args.needles_at_mm,
    )


def _cmd_sweep(args) -> int:
    from drake_hyperik.reach._commands import sweep_main

    return sweep_main(
        args.spec, out=args.out, workers=args.workers, scheduler=args.scheduler, max_chunks=args.max_chunks
    )


def _parser() -> argparse.ArgumentParser:
    """The ``hyperik`` command line: one block per sub-command, in ``--help`` order.

    Long on purpose: it is a table, read top to bottom like the help it
    prints; the shared pieces are already helpers (``add_command``, ``add_arm``,
    ``add_engine_args``), and splitting the blocks would scatter it.
    """
    from drake_hyperik.ik._solvers import SOLVERS
    from drake_hyperik.scenario._validate import MAX_STARTS, MAX_TARGETS

    seed = dict(type=int_in(0, MAX_SEED), default=0, help="seed of every random choice (recorded in the results)")
    ap = Parser(prog="hyperik", description=DESCRIPTION, epilog=EPILOG, formatter_class=Formatter)
    sub = ap.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND")

    p = add_command(sub, "run", "run scenario files and write results", _cmd_run)
    p.add_argument("scenario", nargs="*", default=[], help="scenario YAML files (none: all in scenarios/)")
    p.add_argument("--out", default="out", help="output folder (one subfolder per scenario)")
    p.add_argument("--no-html", action="store_true", help="skip the Meshcat HTML views")
    p.add_argument("--quick", action="store_true", help="fewer starts and sweeps (for tests)")
    p.add_argument(
        "--no-plots", action="store_true", help="skip the PNG plots (results.json, CSV files and the page stay)"
    )

    p = add_command(sub, "ik", "solve IK for targets given on the command line", _cmd_ik)
    p.add_argument(
        "--target-mm",
        nargs=3,
        type=float_in(-MAX_MM, MAX_MM),
        action="append",
        metavar=("X", "Y", "Z"),
        help="a target (mm); repeat for more (at least one is required)",
    )
    p.add_argument(
        "--solver",
        choices=list(SOLVERS),
        default="auto",
        help="auto: the fastest verified method (Levenberg-Marquardt on the chain kernel, then SNOPT, "
        "then IPOPT; each answer names its solver); lm: the kernel alone (SNOPT fallback); "
        "nelder-mead: the paper's Eq. 5",
    )
    p.add_argument(
        "--starts",
        type=int_in(1, MAX_STARTS),
        default=1,
        help="multi-start: local solves per target (1: a single solve)",
    )
    p.add_argument("--seed", **seed)
    add_arm(p)
    p.add_argument(
        "--time-budget-s",
        type=float_in(0, MAX_TIME_S, open_low=True),
        default=1.0,
        help="wall-time safety net per target (s); with --starts, per local solve",
    )
    p.add_argument("--json", action="store_true", help='print {"results": [...]} instead of text')
    p.add_argument("--model", help="your own arm: a .urdf or .sdf model file")
    p.add_argument("--package-path", action="append", metavar="NAME=DIR", help="package:// folder (repeatable)")
    p.add_argument("--base-frame", help="model frame welded to the world (default: its root link)")
    p.add_argument("--tip-frame", help="model frame at the end of the chain (required with --model)")
    p.add_argument(
        "--self-collision",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="keep the arm's own links apart (collision.clearance_mm, 0.5 mm), as hyperik run does "
        "(default: on with --model, off for the built-in arm)",
    )
    p.add_argument(
        "--tip-offset-mm",
        nargs=3,
        type=float_in(-MAX_MM, MAX_MM),
        metavar=("X", "Y", "Z"),
        help="tool point in the tip frame, in mm (default: 0 0 0, the frame's origin)",
    )
    p.add_argument(
        "--rpy-deg",
        nargs=3,
        type=float_in(-MAX_MM, MAX_MM),
        action="append",
        metavar=("R", "P", "Y"),
        help="6-D pose: tip frame roll-pitch-yaw (deg); once, or once per --target-mm",
    )
    p.add_argument(
        "--orientation-tolerance-deg",
        type=float_in(0, 180, open_low=True),
        help="with --rpy-deg: largest orientation error counted as success, in deg (default: 0.01)",
    )

    p = add_command(sub, "urdf", "write the URDF of an arm with N universal joints", _cmd_urdf)
    add_arm(p, radius=True)
    p.add_argument("--out", default="urdf", help="output folder, or - for stdout")

    p = add_command(sub, "bench", "benchmarks that print figures", _cmd_bench)
    what = p.add_subparsers(dest="what", required=True, parser_class=Parser, metavar="BENCHMARK")
    b = add_command(what, "ik", "IK over random reachable targets, against the peers", _cmd_bench)
    b.add_argument("--targets", type=int_in(1, MAX_TARGETS), default=1000, help="random reachable targets")
    b.add_argument("--seed", **seed)
    b.add_argument("--no-peer", action="store_true", help="skip the peers (Robotics Toolbox, Pinocchio, TRAC-IK)")
    b.add_argument("--model", help="your own arm (URDF or SDF; the peers need a URDF) instead of the paper's")
    b.add_argument("--tip-frame", help="with --model: the end-effector frame")
    b.add_argument("--base-frame", help="with --model: the frame welded to the world (default: its root)")
    b.add_argument("--package-path", action="append", metavar="NAME=DIR", help="with --model: package:// folders")
    b = add_command(what, "clutter", "IK in clutter: penalty vs constraint formulations", _cmd_bench)
    b.add_argument("--seeds", type=int_in(1, MAX_SEEDS), default=10, help="seeds per scene and method")
    b.add_argument("--seed", **seed)
    b.add_argument(
        "--scene",
        action="append",
        metavar="NAME",
        help="only this scene (repeatable; the verdicts then judge the scenes run): "
        "fig12_three_spheres ... fig17_frame, arm7_cell, snake_cell",
    )
    b = add_command(what, "paths", "redundancy resolution along the paper's paths", _cmd_bench)
    b.add_argument("--seed", **seed)
    b = add_command(what, "scale", "one IK and the batch over DOF 9/17/33/65, and obstacles 1 to 200", _cmd_bench)
    b.add_argument("--targets", type=int_in(1, MAX_TARGETS), default=200, help="random reachable targets per arm")
    b.add_argument("--seed", **seed)
    b = add_command(what, "reach", "reachability map points per second: serial, 1 and 2 Dask workers", _cmd_bench)
    b.add_argument("--seed", **seed)

    p = add_command(sub, "compare", "penalty vs constraint formulations per scene, over seeds", _cmd_compare)
    p.add_argument("scenario", nargs="+", help="scenario YAML files with obstacles")
    p.add_argument("--seeds", type=int_in(1, MAX_SEEDS), default=10, help="seeds per scene and method")
    p.add_argument("--out", default="out/compare", help="output folder (compare.md)")

    p = add_command(sub, "reach", "reachability map of a scenario (Parquet chunks, resumable)", _cmd_reach)
    p.add_argument("scenario", help="scenario YAML file or bundled name")
    p.add_argument("--step-mm", type=float_in(0, MAX_MM, open_low=True), default=10.0, help="grid spacing (mm)")
    p.add_argument(
        "--region-mm",
        type=float_in(-MAX_MM, MAX_MM),
        nargs=6,
        metavar=("X0", "X1", "Y0", "Y1", "Z0", "Z1"),
        help="grid bounds (mm; default: the arm's reach box about the shoulder, z >= 0)",
    )
    p.add_argument(
        "--starts",
        type=int_in(0, MAX_STARTS),
        default=4,
        help="further distinct solutions sought per point for n_solutions (0: the first only)",
    )
    p.add_argument(
        "--attempts",
        type=int_in(1, 100_000),
        default=10,
        help="most local solves of the cluttered fallback solve of a point the LM stages miss",
    )
    p.add_argument("--chunk-points", type=int_in(1, 1_000_000), default=64, help="points per chunk (file, Dask task)")
    p.add_argument("--seed", type=int_in(0, MAX_SEED), default=None, help="seed (default: the scenario's)")
    p.add_argument("--out", default=None, help="output folder (default: out/reach/<scenario>)")
    p.add_argument("--no-html", action="store_true", help="skip the Meshcat HTML view")
    add_capability_args(p)
    add_engine_args(p)

    add_place_command(sub)

    p = add_command(
        sub, "sweep", "scenarios x methods x seeds from a spec file (Parquet chunks, resumable)", _cmd_sweep
    )
    p.add_argument("spec", help="sweep spec YAML (see drake_hyperik/reach/_sweep.py)")
    p.add_argument("--out", default=None, help="output folder (default: out/sweep/<spec name>)")
    add_engine_args(p)

    p = add_command(sub, "reproduce", "run the paper's scenarios and write the paper-fidelity page", _cmd_reproduce)
    p.add_argument("--out", default="out/reproduce", help="output folder (index.html and one folder per scenario)")
    p.add_argument("--no-html", action="store_true", help="skip the Meshcat HTML views")
    p.add_argument("--quick", action="store_true", help="fewer starts and sweeps")

    p = add_command(sub, "interact", "a live Meshcat session: the arm follows the target sliders", _cmd_interact)
    p.add_argument("scenario", help="scenario YAML file or bundled name")
    p.add_argument("--max-steps", type=int_in(1, 10**9), default=None, help="stop after this many moves")
    p.add_argument(
        "--page",
        default="out/interact.html",
        help="write the session's page here: controls open (the sliders show), with a legend",
    )
    return ap


def _show_warning(message, category, filename, lineno, file=None, line=None):
    """Warnings (deprecated keys) as one ``hyperik: warning:`` line."""
    print(f"hyperik: warning: {message}", file=sys.stderr if file is None else file, flush=True)


def main(argv: list[str] | None = None) -> int:
    """Run ``hyperik`` with ``argv``; returns the exit code (see ``EPILOG``)."""
    with warnings.catch_warnings():
        warnings.showwarning = _show_warning
        try:
            args = _parser().parse_args(argv)
            return args.func(args)
        except HyperIkError as e:
            from drake_hyperik.app._run import error_line

            print(error_line(e), file=sys.stderr, flush=True)
            return 2
        except KeyboardInterrupt:
            print("hyperik: interrupted", file=sys.stderr, flush=True)
            return 130


if __name__ == "__main__":
    with contextlib.suppress(BrokenPipeError):
        sys.exit(main())
