"""When restarts stop making progress: attempts in a row that improve nothing end a target's solve.

A target that no configuration answers (a pose whose only solutions cut an
obstacle, a clearance no solution keeps) would otherwise run every one of its
``max_attempts`` local solves.  Each unverified candidate has a shortfall:
``(1, error in tolerances)`` before it reaches the target, ``(0, clearance
missing in mm)`` at it (from the acceptance's ``clearance_mm`` and
``clearance_required_mm``; 0 when another check failed), compared as tuples.
An attempt makes progress when it lowers the least shortfall so far by more
than ``RELATIVE`` of it (and more than ``ABSOLUTE``); after ``limit`` attempts
in a row without progress :meth:`Stall.update` says stop.  Counts only, so the
stop is as deterministic as the seeded starts.
"""

from __future__ import annotations

import math

RELATIVE = 1e-3
ABSOLUTE = 1e-9


def shortfall(reached: bool, error_score: float, figures: dict) -> tuple[int, float]:
    """How far a candidate falls short: ``(1, error_score)`` off the target, ``(0, clearance missing mm)`` on it."""
    if not reached:
        return (1, error_score if math.isfinite(error_score) else math.inf)
    kept, asked = figures.get("clearance_mm"), figures.get("clearance_required_mm")
    if kept is None or asked is None:
        return (0, 0.0)
    return (0, max(0.0, float(asked) - float(kept)))


class Stall:
    """Attempts since the least shortfall last improved; ``limit`` 0 never stops.

    Attributes:
        best: The least shortfall so far (None before the first attempt).
        since: Attempts in a row without progress.
    """

    def __init__(self, limit: int):
        self.limit = int(limit)
        self.best: tuple[int, float] | None = None
        self.since = 0

    def better(self, short: tuple[int, float]) -> bool:
        """Whether ``short`` is progress over the least shortfall so far."""
        if self.best is None or short[0] < self.best[0]:
            return True
        return short[0] == self.best[0] and short[1] < self.best[1] - max(ABSOLUTE, RELATIVE * self.best[1])

    def update(self, short: tuple[int, float]) -> bool:
        """Record one unverified attempt; True when ``limit`` attempts in a row made no progress."""
        if self.better(short):
            self.best, self.since = short, 0
        else:
            self.since += 1
        return self.limit > 0 and self.since >= self.limit
