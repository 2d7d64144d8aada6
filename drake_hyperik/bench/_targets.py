"""How a benchmark reports: speed targets as ``[met]``/``[missed]``, verification as its exit code.

A benchmark measures time on a shared machine, so a missed time (or quality)
target is printed and never fails the process; only a verification failure
(an answer that does not hold when it is recomputed independently) makes a
bench command return non-zero.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence


@dataclasses.dataclass(frozen=True)
class Target:
    """A figure the project aims at (a time, a ratio): reported, never a failure.

    Attributes:
        label: What is aimed at, with its bound ("batch <= 10 us per target").
        met: Whether this run met it.
        figure: The measured figure, with its unit.
    """

    label: str
    met: bool
    figure: str


@dataclasses.dataclass(frozen=True)
class Check:
    """A verification: answers recomputed independently; a failed one fails the command.

    Attributes:
        label: What was verified ("drake snopt: claimed successes, by D-H FK").
        ok: Whether every answer held.
        figure: The counts or worst error, with units.
    """

    label: str
    ok: bool
    figure: str


def print_targets(
    targets: Sequence[Target], *, title: str = "targets (reported; a miss never fails the command):"
) -> None:
    """Print one ``[met]``/``[missed]`` line per target."""
    print(title)
    for t in targets:
        print(f"  [{'met' if t.met else 'missed'}] {t.label}: {t.figure}")


def print_checks(checks: Sequence[Check], *, title: str = "verification (a failure fails the command):") -> int:
    """Print one ``[verified]``/``[FAILED]`` line per check; returns 0 if all held, else 1."""
    print(title)
    for c in checks:
        print(f"  [{'verified' if c.ok else 'FAILED'}] {c.label}: {c.figure}")
    return 0 if all(c.ok for c in checks) else 1
