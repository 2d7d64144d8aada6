"""The command line of capability maps (``hyperik reach --directions N``) and of ``hyperik place``.

Kept apart from ``app._cli`` so that its table of sub-commands stays short:
``add_capability_args`` adds the ``--directions`` family to ``reach``,
``capability_settings`` turns them into ``reach._capmap.CapabilitySettings``,
``add_place_command`` adds ``place``.
"""

from __future__ import annotations

from drake_hyperik.app._args import MAX_MM, MAX_SEED, add_command, add_engine_args, float_in, int_in
from drake_hyperik.errors import InputError


def add_capability_args(p) -> None:
    """``hyperik reach``'s capability-map flags (each needs ``--directions``)."""
    p.add_argument(
        "--directions",
        type=int_in(1, 1000),
        default=None,
        metavar="N",
        help="capability map: N approach directions per point (a Fibonacci sphere)",
    )
    p.add_argument(
        "--direction-tolerance-deg",
        type=float_in(0, 180, open_low=True),
        default=10.0,
        metavar="T",
        help="with --directions: largest tool-axis angle to a direction (deg)",
    )
    p.add_argument(
        "--cone",
        type=float_in(-MAX_MM, MAX_MM),
        nargs=4,
        default=None,
        metavar=("AX", "AY", "AZ", "HALF_ANGLE_DEG"),
        help="with --directions: only directions in this cone",
    )
    p.add_argument(
        "--tool-axis",
        type=float_in(-MAX_MM, MAX_MM),
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="with --directions: the tool axis in the tool frame (a model arm; default the arm's)",
    )
    p.add_argument(
        "--snopt-attempts",
        type=int_in(0, 1000),
        default=1,
        help="with --directions: SNOPT solves per pair when the cheap LM stage fails (0: LM only)",
    )
    p.add_argument(
        "--snopt-iterations",
        type=int_in(1, 100_000),
        default=100,
        help="with --directions: major-iteration cap of each SNOPT solve",
    )
    p.add_argument("--lm-starts", type=int_in(1, 1000), default=4, help="with --directions: LM starts per pair")
    p.add_argument("--rolls", type=int_in(1, 64), default=2, help="with --directions: tool rolls per LM start")
    p.add_argument(
        "--needles-at-mm",
        type=float_in(-MAX_MM, MAX_MM),
        nargs=3,
        default=None,
        metavar=("X", "Y", "Z"),
        help="with --directions: draw the reached directions at this point",
    )


def capability_settings(args):
    """The ``CapabilitySettings`` of ``--directions`` and its flags, or None without ``--directions``.

    Raises:
        InputError: a capability flag given without ``--directions``.
    """
    if args.directions is None:
        for flag in ("cone", "tool_axis", "needles_at_mm"):
            if getattr(args, flag) is not None:
                raise InputError(f"--{flag.replace('_', '-')}", getattr(args, flag), "needs --directions N")
        return None
    from drake_hyperik.reach._capmap import CapabilitySettings
    from drake_hyperik.reach._directions import DirectionSettings

    cone = args.cone or [None, None, None, 180.0]
    directions = DirectionSettings(
        args.directions,
        args.direction_tolerance_deg,
        tuple(cone[:3]) if args.cone else None,
        cone[3],
        tuple(args.tool_axis) if args.tool_axis else None,
    )
    return CapabilitySettings(directions, args.snopt_attempts, args.lm_starts, args.rolls, args.snopt_iterations)


def _cmd_place(args) -> int:
    from drake_hyperik.reach._commands import place_main

    return place_main(
        args.scenario,
        tasks=args.tasks,
        base_region_mm=args.base_region_mm,
        step_mm=args.step_mm,
        yaw_deg=args.yaw_deg,
        seed=args.seed,
        attempts=args.attempts,
        chunk_candidates=args.chunk_candidates,
        workers=args.workers,
        scheduler=args.scheduler,
        out=args.out,
        max_chunks=args.max_chunks,
    )


def add_place_command(sub) -> None:
    """``hyperik place SCENARIO --tasks TASKS.yaml --base-region-mm ... --step-mm S [--yaw-deg ...]``."""
    p = add_command(
        sub, "place", "rank base placements by the tasks they reach (Parquet chunks, resumable)", _cmd_place
    )
    p.add_argument("scenario", help="scenario YAML file or bundled name (its obstacles and arm)")
    p.add_argument("--tasks", required=True, help="tasks YAML: points (and approach axes) in the world (mm)")
    p.add_argument(
        "--base-region-mm",
        type=float_in(-MAX_MM, MAX_MM),
        nargs=6,
        required=True,
        metavar=("X0", "X1", "Y0", "Y1", "Z0", "Z1"),
        help="base positions to try (mm)",
    )
    p.add_argument("--step-mm", type=float_in(0, MAX_MM, open_low=True), required=True, help="their spacing (mm)")
    p.add_argument(
        "--yaw-deg",
        type=float_in(-360, 360),
        nargs="+",
        default=None,
        help="base yaws about z to try at every position (deg; default 0)",
    )
    p.add_argument("--attempts", type=int_in(0, 1000), default=2, help="SNOPT solves per task after the cheap stage")
    p.add_argument("--chunk-candidates", type=int_in(1, 100_000), default=4, help="candidates per chunk")
    p.add_argument("--seed", type=int_in(0, MAX_SEED), default=None, help="seed (default: the scenario's)")
    p.add_argument("--out", default=None, help="output folder (default: out/place/<scenario>)")
    add_engine_args(p)
