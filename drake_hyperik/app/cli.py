"""The ``hyperik`` command line.

Subcommands:
    run      Run scenario files (default: every file in scenarios/), write results.
    ik       Solve IK for targets given on the command line.
    urdf     Write the URDF of an arm with N universal joints.
    bench    Benchmarks that print figures: ik, clutter, paths.
    compare  Penalty vs constraint formulations over seeds, per scene.

User mistakes print one line naming the file, field and value, and exit 2.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import sys
import warnings
from pathlib import Path

from drake_hyperik.errors import HyperIkError, InputError

__all__ = ["main"]

DESCRIPTION = ("Inverse kinematics and redundancy resolution of hyper-redundant arms with universal joints,\n"
               "on Drake (mm and degrees at the command line).")
EPILOG = """\
exit codes:
  0  every target and path solved (and verified)
  1  some target or path not solved (each is reported; the others go on)
  2  bad input: a scenario file, a field or an argument (one line each:
     "hyperik: error: FILE: field 'PATH': VALUE PROBLEM"; the other files still run)
  3  an internal error (a bug; its traceback is written beside the results)
"""

# Bounds of the numeric arguments; the scenario limits are scenario.options.MAX_*.
MAX_MM = 1e6
MAX_SEED = 2**63 - 1
MAX_TIME_S = 1e6
MAX_SEEDS = 1000


def _int_in(lo: int, hi: int):
    """An argparse type: an integer in [lo, hi]."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} must be an integer") from None
        if not lo <= value <= hi:
            bound = f">= {lo:,}" if hi >= 2**62 else f"between {lo:,} and {hi:,}"
            raise argparse.ArgumentTypeError(f"{value} must be {bound}")
        return value

    return parse


def _float_in(lo: float, hi: float, *, open_low: bool = False):
    """An argparse type: a finite number in [lo, hi] (or (lo, hi] with ``open_low``)."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} must be a number") from None
        if not math.isfinite(value) or value > hi or value < lo or (open_low and value == lo):
            low = f"> {lo:g}" if open_low else f">= {lo:g}"
            raise argparse.ArgumentTypeError(f"{value:g} must be finite, {low} and <= {hi:g}")
        return value

    return parse


def _out_dir(option: str, value: str) -> Path:
    """``value`` as an output folder, created; a file in the way or no permission is an ``InputError``."""
    path = Path(value)
    if path.exists() and not path.is_dir():
        raise InputError(option, value, "is an existing file, not a folder")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InputError(option, value, f"cannot be created ({e.strerror or e})") from None
    if not os.access(path, os.W_OK | os.X_OK):
        raise InputError(option, value, "is not writable")
    return path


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
    out = _out_dir("--out", args.out)
    return run_scenarios(paths, out_dir=out, html=not args.no_html, quick=args.quick)


def _arm(args, radius_mm: float = 2.0):
    """The uniform ``ArmSpec`` of ``--modules`` and ``--link-length-mm``; its errors name the arguments (mm)."""
    from drake_hyperik.arm.kinematics import ArmSpec

    names = {"modules": ("--modules", 1.0), "link_radius_m": ("--link-radius-mm", 1000.0)}
    try:
        return ArmSpec.uniform(args.modules, args.link_length_mm / 1000, radius_mm / 1000)
    except InputError as e:
        field = (e.field or "").partition("[")[0]
        name, factor = names.get(field, ("--link-length-mm", 1000.0))
        value = e.value * factor if isinstance(e.value, (int, float)) else e.value
        raise InputError(name, value, e.problem) from None


def _ik_entry(model, t, i: int, args, options, program) -> dict:
    """The JSON entry of target ``t`` (mm); an error becomes an entry, never a raise."""
    import numpy as np

    from drake_hyperik.ik.multistart import MultiStartOptions, multistart
    from drake_hyperik.ik.solve import solve_ik

    p = np.asarray(t) / 1000
    try:
        if args.starts > 1:
            ms = multistart(model, p, options=MultiStartOptions(starts=args.starts, local_solver=args.solver),
                            seed=args.seed + i, ik_options=options)
            entry = ms.best.to_json() if ms.best is not None else {"target_mm": list(t), "success": False,
                                                                     "status": "not solved"}
            entry["solutions"] = [s.to_json() for s in ms.solutions]
            return entry
        return solve_ik(model, p, options=options, program=program, seed=args.seed + i).to_json()
    except Exception as e:  # noqa: BLE001 -- one target (even a bug in it) must not lose the others
        reason = str(e) if isinstance(e, HyperIkError) else f"internal error: {type(e).__name__}: {e}"
        return {"target_mm": list(t), "success": False, "status": "error", "reason": reason, "seed": args.seed + i}


def _print_ik(t, entry: dict, starts: int) -> None:
    status = "ok" if entry["success"] else entry.get("status", "failed")
    q = " ".join(f"{v:8.3f}" for v in entry.get("q_deg", []))
    print(f"target {t} mm: {status}  error {entry.get('error_mm', float('nan')):.3g} mm  "
          f"time {entry.get('solve_time_s', 0) * 1e3:.2f} ms\n  q_deg: {q}")
    if entry.get("reason"):
        print(f"  {entry['reason']}")
    if starts > 1:
        print(f"  {len(entry.get('solutions', []))} distinct solutions")


def _cmd_ik(args) -> int:
    from drake_hyperik.arm.plant import build_model
    from drake_hyperik.ik.program import IkOptions, build_ik

    targets = args.target_mm or []
    if not targets:
        raise InputError("--target-mm", None, "is required (X Y Z in mm, repeatable)")
    model = build_model(_arm(args))
    options = IkOptions(solver=args.solver, time_budget_s=args.time_budget_s)
    program = build_ik(model, options)
    entries = []
    for i, t in enumerate(targets):
        entries.append(_ik_entry(model, t, i, args, options, program))
        if not args.json:
            _print_ik(t, entries[-1], args.starts)
    if args.json:
        json.dump({"results": entries}, sys.stdout, indent=2)
        print()
    return 0 if all(e["success"] for e in entries) else 1


def _cmd_urdf(args) -> int:
    from drake_hyperik.arm.urdf import arm_urdf, write_urdf

    arm = _arm(args, args.link_radius_mm)
    if args.out == "-":
        sys.stdout.write(arm_urdf(arm))
        return 0
    out = _out_dir("--out", args.out)
    try:
        print(write_urdf(arm, out))
    except OSError as e:
        raise InputError("--out", args.out, f"cannot be written ({e.strerror or e})") from None
    return 0


def _cmd_bench(args) -> int:
    if args.what == "ik":
        from drake_hyperik.bench.ik import bench_ik

        return bench_ik(targets=args.targets, seed=args.seed, peer=not args.no_peer)
    if args.what == "clutter":
        from drake_hyperik.bench.clutter import bench_clutter

        return bench_clutter(seeds=args.seeds, seed=args.seed)
    from drake_hyperik.bench.paths import bench_main as bench_paths

    return bench_paths(seed=args.seed)


def _cmd_compare(args) -> int:
    from drake_hyperik.bench.compare import compare_main

    paths = [Path(p) for p in args.scenario]
    return compare_main(paths, seeds=args.seeds, out_dir=_out_dir("--out", args.out))


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose mistakes are one ``InputError`` line, not usage text and ``SystemExit``."""

    def error(self, message: str):
        raise InputError(None, None, f"{message} (see {self.prog} --help)")


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option with its default; the epilog's table kept as written."""

    def __init__(self, prog):
        super().__init__(prog, max_help_position=32)


def _add(sub, name: str, help: str, func):
    p = sub.add_parser(name, help=help, description=help, epilog=EPILOG, formatter_class=_Formatter)
    p.set_defaults(func=func)
    return p


def _add_arm(p, radius: bool = False) -> None:
    from drake_hyperik.scenario.options import MAX_MODULES

    p.add_argument("--modules", type=_int_in(1, MAX_MODULES), default=4,
                   help=f"universal joints, DOF = 2N + 1 (4: the paper's 9 DOF; at most {MAX_MODULES})")
    p.add_argument("--link-length-mm", type=_float_in(0, MAX_MM, open_low=True), default=20.0,
                   help="length of every link (mm)")
    if radius:
        p.add_argument("--link-radius-mm", type=_float_in(0, MAX_MM, open_low=True), default=2.0,
                       help="radius of the links' cylinders (mm)")


def _parser() -> argparse.ArgumentParser:
    from drake_hyperik.scenario.options import MAX_STARTS, MAX_TARGETS

    seed = dict(type=_int_in(0, MAX_SEED), default=0, help="seed of every random choice (recorded in the results)")
    ap = _Parser(prog="hyperik", description=DESCRIPTION, epilog=EPILOG, formatter_class=_Formatter)
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")

    p = _add(sub, "run", "run scenario files and write results", _cmd_run)
    p.add_argument("scenario", nargs="*", default=[], help="scenario YAML files (none: all in scenarios/)")
    p.add_argument("--out", default="out", help="output folder (one subfolder per scenario)")
    p.add_argument("--no-html", action="store_true", help="skip the Meshcat HTML views")
    p.add_argument("--quick", action="store_true", help="fewer starts and sweeps (for tests)")

    p = _add(sub, "ik", "solve IK for targets given on the command line", _cmd_ik)
    p.add_argument("--target-mm", nargs=3, type=_float_in(-MAX_MM, MAX_MM), action="append", metavar=("X", "Y", "Z"),
                   help="a target (mm); repeat for more (at least one is required)")
    p.add_argument("--solver", choices=["snopt", "ipopt", "nelder-mead"], default="snopt", help="local solver")
    p.add_argument("--starts", type=_int_in(1, MAX_STARTS), default=1,
                   help="multi-start: local solves per target (1: a single solve)")
    p.add_argument("--seed", **seed)
    _add_arm(p)
    p.add_argument("--time-budget-s", type=_float_in(0, MAX_TIME_S, open_low=True), default=1.0,
                   help="wall-time budget per target (s); with --starts, per local solve")
    p.add_argument("--json", action="store_true", help='print {"results": [...]} instead of text')

    p = _add(sub, "urdf", "write the URDF of an arm with N universal joints", _cmd_urdf)
    _add_arm(p, radius=True)
    p.add_argument("--out", default="urdf", help="output folder, or - for stdout")

    p = _add(sub, "bench", "benchmarks that print figures", _cmd_bench)
    what = p.add_subparsers(dest="what", required=True, parser_class=_Parser, metavar="BENCHMARK")
    b = _add(what, "ik", "IK over random reachable targets, against the peers", _cmd_bench)
    b.add_argument("--targets", type=_int_in(1, MAX_TARGETS), default=1000, help="random reachable targets")
    b.add_argument("--seed", **seed)
    b.add_argument("--no-peer", action="store_true", help="skip the Robotics Toolbox peer")
    b = _add(what, "clutter", "IK in clutter: penalty vs constraint formulations", _cmd_bench)
    b.add_argument("--seeds", type=_int_in(1, MAX_SEEDS), default=10, help="seeds per scene and method")
    b.add_argument("--seed", **seed)
    b = _add(what, "paths", "redundancy resolution along the paper's paths", _cmd_bench)
    b.add_argument("--seed", **seed)

    p = _add(sub, "compare", "penalty vs constraint formulations per scene, over seeds", _cmd_compare)
    p.add_argument("scenario", nargs="+", help="scenario YAML files with obstacles")
    p.add_argument("--seeds", type=_int_in(1, MAX_SEEDS), default=10, help="seeds per scene and method")
    p.add_argument("--out", default="out/compare", help="output folder (compare.md)")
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
            from drake_hyperik.app.run import error_line

            print(error_line(e), file=sys.stderr, flush=True)
            return 2
        except KeyboardInterrupt:
            print("hyperik: interrupted", file=sys.stderr, flush=True)
            return 130


if __name__ == "__main__":
    with contextlib.suppress(BrokenPipeError):
        sys.exit(main())
