"""The D-H model of Table 1 (arm.kinematics): its tables, Jacobian, batches and checks reproduce the paper."""

import math

import numpy as np
import pytest

from drake_hyperik.arm._kinematics import (
    PAPER_ARM,
    ArmSpec,
    dh_table,
    ee_jacobian,
    joint_centres,
    tip_position,
    wrap_angle,
)
from drake_hyperik.errors import InputError

# Paper Table 4 (Nelder-Mead, Eq. 5): printed target (mm) and joints (deg).
TABLE4 = [
    ((18, 18, 20), [-23.69, -17.01, -64.86, 10.12, 100.68, 3.53, 53.67, 43.87, 49.54]),
    ((28, 28, 20), [42.20, -25.64, 63.96, 261.04, -84.29, -40.09, -5.61, -15.03, -113.1]),
    ((38, 35, 25), [-63.29, -10.33, 39.40, 89.77, 77.20, 43.95, 4.84, -89.56, 19.27]),
    # Printed as (-18, -18, -20): a sign typo, the printed angles reach z = +20.
    ((-18, -18, 20), [-27.16, -107.0, -4.96, 80.52, -45.78, -43.66, -83.03, -114.28, -101.1]),
    ((-28, -28, 20), [-17.57, 74.0, -72.33, 16.89, -20.60, 64.60, 30.46, -19.58, -136.5]),
    ((-38, -35, 25), [22.13, 32.43, -96.91, 23.98, -33.32, 38.20, -52.29, 46.21, 20.45]),
]
# Paper Table 7 (global search).
TABLE7 = [
    ((18, 18, 20), [-239.05, 0, -239.05, 0, 183.73, 0, 386.28, 0, 260.72]),
    ((28, 28, 20), [-18.333, 0, -18.333, 0, 48.447, 0, 66.641, 0, 47.152]),
    ((38, 35, 25), [-13.515, -0.321, -10.035, 0.626, 39.576, 10.441, 53.674, 11.184, 36.676]),
    # Printed as (-18, -18, 20): a sign typo, the printed angles reach z = -20.
    ((-18, -18, -20), [-47.67, -121.9, -11.07, -114.45, -72.44, -108.7, -71.70, -52.96, -40.06]),
    ((-28, -28, 20), [-24.74, 0, -24.74, 0, -53.32, 0, -65.87, 0, -43.40]),
    ((-38, -35, 25), [-72.46, 49.945, -57.04, 59.662, -157.07, 58.02, -180.36, -3.564, -31.59]),
]


def _printed_unit_deg(values):
    """One unit of the last printed digit of each angle; printed zeros are exact.

    The paper's angles are rounded or truncated to that digit, so the true
    angle lies within one unit of the printed one.
    """
    out = []
    for v in values:
        s = repr(float(v))
        decimals = len(s.split(".")[1]) if "." in s and not s.endswith(".0") else 0
        out.append(0.0 if v == 0 else 10.0 ** (-decimals))
    return np.array(out)


def _rounding_bound_mm(q_deg):
    """First-order bound of the end-effector error caused by the printed precision."""
    _, J = ee_jacobian(PAPER_ARM, np.radians(q_deg))
    return float(np.linalg.norm(J * 1000, axis=0) @ np.radians(_printed_unit_deg(q_deg))) * 1.05 + 1e-9


@pytest.mark.parametrize("target_mm,q_deg", TABLE4 + TABLE7)
def test_paper_tables_reach_their_targets(target_mm, q_deg):
    """Every configuration of Tables 4 and 7 lands on its target within the rounding of its angles."""
    p_mm = tip_position(PAPER_ARM, np.radians(q_deg)) * 1000
    assert np.linalg.norm(p_mm - np.array(target_mm)) <= _rounding_bound_mm(q_deg)


@pytest.mark.parametrize("row,printed_mm", [(TABLE4[3], (-18, -18, -20)), (TABLE7[3], (-18, -18, 20))])
def test_misprinted_targets_are_not_reached(row, printed_mm):
    """Table 4 row 4 and Table 7 row 4 print the wrong z sign: their angles miss the printed target."""
    _, q_deg = row
    p_mm = tip_position(PAPER_ARM, np.radians(q_deg)) * 1000
    # The z sign flips a 40 mm difference, far beyond the printed precision.
    assert np.linalg.norm(p_mm - np.array(printed_mm)) > 39 > 100 * _rounding_bound_mm(q_deg)


def test_table1_dh_parameters():
    """The D-H table is Table 1: alternating +-90 deg twists, link lengths in d1 and a3, a5, ..."""
    a, alpha, d = dh_table(PAPER_ARM)
    assert np.allclose(np.degrees(alpha), [90, -90, 90, -90, 90, -90, 90, -90, 0])
    assert np.allclose(a * 1000, [0, 0, 20, 0, 20, 0, 20, 0, 20])
    assert np.allclose(d * 1000, [20, 0, 0, 0, 0, 0, 0, 0, 0])


def test_jacobian_matches_finite_differences():
    """The analytic D-H Jacobian equals central differences."""
    rng = np.random.default_rng(3)
    q = rng.uniform(-3, 3, 9)
    _, J = ee_jacobian(PAPER_ARM, q)
    h = 1e-6
    Jn = np.stack(
        [(tip_position(PAPER_ARM, q + h * e) - tip_position(PAPER_ARM, q - h * e)) / (2 * h) for e in np.eye(9)], axis=1
    )
    assert np.allclose(J, Jn, atol=1e-8)


def test_batches_are_vectorised():
    """A batch of configurations gives the same points as one at a time."""
    rng = np.random.default_rng(1)
    q = rng.uniform(-3, 3, (7, 9))
    batch = joint_centres(PAPER_ARM, q)
    assert batch.shape == (7, 6, 3)
    for i in range(7):
        assert np.allclose(batch[i], joint_centres(PAPER_ARM, q[i]))
    # Link end points are one link length apart.
    assert np.allclose(np.linalg.norm(np.diff(batch, axis=1), axis=-1), 0.02)


def test_wrap_angle_range():
    """Wrapped angles lie in (-pi, pi] and differ from the input by whole turns."""
    q = np.array([-math.pi, math.pi, 3 * math.pi, -7.0, 0.0, 100.0])
    w = wrap_angle(q)
    assert np.all(w > -math.pi) and np.all(w <= math.pi)
    assert np.allclose(np.mod(q - w, 2 * math.pi) * (np.abs(np.mod(q - w, 2 * math.pi) - 2 * math.pi) > 1e-9), 0)


@pytest.mark.parametrize(
    "kwargs,field",
    [
        (dict(modules=0, link_lengths_m=(0.02,)), "modules"),
        (dict(modules=1, link_lengths_m=(0.02, -0.01)), "link_lengths_m[1]"),
        (dict(modules=1, link_lengths_m=(0.02,)), "link_lengths_m"),
        (dict(modules=1, link_lengths_m=(0.02, 0.02), link_radius_m=0.0), "link_radius_m"),
    ],
)
def test_bad_arm_is_refused_with_the_field(kwargs, field):
    """A bad arm description raises InputError naming the field."""
    with pytest.raises(InputError) as e:
        ArmSpec(**kwargs)
    assert e.value.field == field
