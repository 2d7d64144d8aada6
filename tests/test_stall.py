"""Restarts that stop making progress (ik.stall): the shortfall's order and the count that ends them."""

import math

import pytest

from drake_hyperik.errors import InputError
from drake_hyperik.ik._program import IkOptions
from drake_hyperik.ik._stall import Stall, shortfall


def test_a_candidate_at_the_target_is_nearer_than_any_off_it():
    """At the target the shortfall is the clearance missing (mm), and it ranks before every error off the target."""
    on = shortfall(True, 0.5, {"clearance_mm": 0.2, "clearance_required_mm": 0.5})
    assert on == (0, pytest.approx(0.3))
    assert on < shortfall(False, 1e-12, {})
    assert shortfall(True, 0.0, {"clearance_mm": 0.7, "clearance_required_mm": 0.5}) == (0, 0.0)
    assert shortfall(False, math.nan, {}) == (1, math.inf)


def test_stall_stops_after_limit_attempts_without_progress():
    """The limit-th attempt in a row that lowers nothing says stop; an improvement starts the count again."""
    stall = Stall(3)
    assert not stall.update((1, 10.0))
    assert not stall.update((1, 10.0))
    assert not stall.update((1, 9.9999999))  # below the relative step: not progress
    assert not stall.update((1, 5.0))  # progress: the count starts again
    assert stall.since == 0 and stall.best == (1, 5.0)
    assert not stall.update((1, 6.0)) and not stall.update((1, 5.0))
    assert stall.update((1, 5.0))


def test_limit_zero_never_stops():
    """A Stall of limit 0 never says stop, however many attempts make no progress."""
    stall = Stall(0)
    assert not any(stall.update((1, 1.0)) for _ in range(1000))


def test_negative_stall_attempts_are_an_input_error():
    """IkOptions refuses a negative stall_attempts, naming the field."""
    with pytest.raises(InputError, match="stall_attempts"):
        IkOptions(stall_attempts=-1)
