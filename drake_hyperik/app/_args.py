"""The command line's argument types and parser pieces: bounded numbers, one-line errors, defaults in --help."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from drake_hyperik.errors import InputError

EPILOG = """\
exit codes:
  0    every target and path solved (and verified), or ended as its scenario's
       expect declares
  1    some target or path not solved, or not as declared (each is named with its
       reason in the run's last lines; the others go on)
  2    bad input: a scenario file, a field or an argument (one line each:
       "hyperik: error: FILE: field 'PATH': VALUE PROBLEM"; the other files still run)
  3    an internal error (a bug; its traceback is written beside the results)
  130  interrupted (Ctrl-C); hyperik run writes what was solved so far
"""


# Bounds of the numeric arguments; the scenario limits are scenario.validate.MAX_*.
MAX_MM = 1e6


MAX_SEED = 2**63 - 1


MAX_TIME_S = 1e6


MAX_SEEDS = 1000


def int_in(lo: int, hi: int):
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


def float_in(lo: float, hi: float, *, open_low: bool = False):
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


def out_dir(option: str, value: str) -> Path:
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


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose mistakes are one ``InputError`` line, not usage text and ``SystemExit``."""

    def error(self, message: str):
        raise InputError(None, None, f"{message} (see {self.prog} --help)")


class Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Every option with its default; the epilog's table kept as written.

    A help text that already says its default ("default: ...") keeps its own words (no second
    "(default: None)"); a flag shows "(default: off)" and an option that is not given by default
    "(default: none)".
    """

    def __init__(self, prog):
        super().__init__(prog, max_help_position=32)

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.default is argparse.SUPPRESS or not action.option_strings:
            return text
        if action.default is False:
            return f"{text} (default: off)"
        if action.default is None or action.default == []:
            return f"{text} (default: none)"
        return super()._get_help_string(action)


def add_command(sub, name: str, help: str, func):
    p = sub.add_parser(name, help=help, description=help, epilog=EPILOG, formatter_class=Formatter)
    p.set_defaults(func=func)
    return p


def add_arm(p, radius: bool = False) -> None:
    from drake_hyperik.scenario._validate import MAX_MODULES

    p.add_argument(
        "--modules",
        type=int_in(1, MAX_MODULES),
        default=4,
        help=f"universal joints, DOF = 2N + 1 (4: the paper's 9 DOF; at most {MAX_MODULES})",
    )
    p.add_argument(
        "--link-length-mm", type=float_in(0, MAX_MM, open_low=True), default=20.0, help="length of every link (mm)"
    )
    if radius:
        p.add_argument(
            "--link-radius-mm",
            type=float_in(0, MAX_MM, open_low=True),
            default=2.0,
            help="radius of the links' cylinders (mm)",
        )


def add_engine_args(p) -> None:
    p.add_argument(
        "--workers",
        type=int_in(0, 1024),
        default=None,
        help="local Dask worker processes (default: CPUs); 0: serial, without Dask",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="an existing Dask scheduler, e.g. tcp://host:8786 (default: $DASK_SCHEDULER_ADDRESS)",
    )
    p.add_argument("--max-chunks", type=int_in(1, 10**9), default=None, help="compute at most this many chunks now")
