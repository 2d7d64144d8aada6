"""The paper's printed figures, to set beside ours on the run's page.

*An efficient approach for inverse kinematics and redundancy resolution of
spatial redundant robots for cluttered environment*: Tables 4, 6 and 7 (task
space target in mm, the nine joint angles in degrees, the positional error in
mm) and the computational times it reports (MATLAB, Intel Xeon E5 3.5 GHz).
``check_row`` lands each printed row's angles on the D-H model of Table 1 and
reports where they really reach, which exposes the two misprinted target signs.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM, tip_position
from drake_hyperik.units import M_TO_MM, deg_to_rad

# The bundled scenarios behind every table and time the paper reports (``hyperik reproduce``).
REPRODUCE_SCENARIOS = (
    "table4_ik",
    "table4_snopt",
    "table6_multistart",
    "table7_global",
    "fig09_line",
    "fig09_circle",
    "fig12_three_spheres",
    "fig12_four_spheres",
    "fig13_mixed",
    "fig14_cylinders_cones",
    "fig15_cylinder_links",
    "fig16_duct",
    "fig17_frame",
    "fig18_circle_sphere",
    "fig19_semicircle_sphere",
    "fig20_chamber",
)


@dataclasses.dataclass(frozen=True)
class PaperRow:
    """One printed row: target (mm), joint angles (deg), positional error (mm)."""

    target_mm: tuple[float, float, float]
    q_deg: tuple[float, ...]
    error_mm: float


def _rows(data) -> tuple[PaperRow, ...]:
    return tuple(PaperRow(tuple(t), tuple(q), e) for t, q, e in data)


TABLE4 = _rows(
    [
        ((18, 18, 20), (-23.69, -17.01, -64.86, 10.12, 100.68, 3.53, 53.67, 43.87, 49.54), 4.23e-10),
        ((28, 28, 20), (42.20, -25.64, 63.96, 261.04, -84.29, -40.09, -5.61, -15.03, -113.1), 6.16e-11),
        ((38, 35, 25), (-63.29, -10.33, 39.40, 89.77, 77.20, 43.95, 4.84, -89.56, 19.27), 7.39e-11),
        ((-18, -18, -20), (-27.16, -107.0, -4.96, 80.52, -45.78, -43.66, -83.03, -114.28, -101.1), 6.78e-11),
        ((-28, -28, 20), (-17.57, 74.0, -72.33, 16.89, -20.60, 64.60, 30.46, -19.58, -136.5), 6.22e-10),
        ((-38, -35, 25), (22.13, 32.43, -96.91, 23.98, -33.32, 38.20, -52.29, 46.21, 20.45), 8.08e-10),
    ]
)

TABLE6 = _rows(
    [
        ((18, 18, 20), (-268.04, -5.78, 740.7, -546.1, -100.4, -403.1, -3.06, 360.02, -310.1), 9.023e-13),
        ((18, 18, 20), (301.13, 8.85, 104.97, -680.9, -756.1, -391.9, 113.14, -211.6, 296.41), 1.55e-12),
        ((18, 18, 20), (476.55, -31.048, 622.50, -116.6, -159.6, 166.92, 577.33, 81.96, 858.93), 2.462e-12),
        ((18, 18, 20), (-807.8, -67.03, 192.53, -404.8, -747.6, 480.14, -827.6, -566.3, 575.05), 9.37e-12),
        ((18, 18, 20), (544.99, 678.83, 260.47, -571.4, -481.76, -128.7, -526.0, -248.6, -730.6), 1.03e-11),
        ((18, 18, 20), (-383.3, 558.38, -274.0, -377.9, 807.81, -479.6, -490.4, 84.97, 781.19), 1.74e-11),
        ((18, 18, 20), (359.32, -127.1, -296.4, 649.42, 799.88, -549.4, 878.67, -24.502, -765.2), 2.16e-11),
        ((18, 18, 20), (-834.7, 690.71, 139.19, -191.3, -173.47, 84.70, -136.5, 963.91, 421.78), 8.27e-11),
        ((18, 18, 20), (-721.8, -415.0, 832.9, -628.4, 1020.7, -792.9, 444.98, 238.99, -488.9), 1.30e-10),
        ((18, 18, 20), (122.74, 890.86, 294.89, -590.8, -429.16, 181.93, -815.3, 910.6, -925.4), 1.07e-09),
    ]
)

TABLE7 = _rows(
    [
        ((18, 18, 20), (-239.05, 0, -239.05, 0, 183.73, 0, 386.28, 0, 260.72), 1.529e-13),
        ((28, 28, 20), (-18.333, 0, -18.333, 0, 48.447, 0, 66.641, 0, 47.152), 1.801e-13),
        ((38, 35, 25), (-13.515, -0.321, -10.035, 0.626, 39.576, 10.441, 53.674, 11.184, 36.676), 1.950e-13),
        ((-18, -18, 20), (-47.67, -121.9, -11.07, -114.45, -72.44, -108.7, -71.70, -52.96, -40.06), 6.711e-13),
        ((-28, -28, 20), (-24.74, 0, -24.74, 0, -53.32, 0, -65.87, 0, -43.40), 8.975e-14),
        ((-38, -35, 25), (-72.46, 49.945, -57.04, 59.662, -157.07, 58.02, -180.36, -3.564, -31.59), 3.188e-12),
    ]
)

# The computational times the paper reports (s), with where it reports them.
PAPER_TIMES_S = {
    "one IK (Sect. 3.1, Nelder-Mead)": 10.0,
    "10 distinct solutions (Sect. 3.1.1, multi-start)": 45.0,
    "one path with redundancy resolution (Sect. 3.2)": 90.0,
    "one IK in clutter (Sect. 3.3, upper bound)": 120.0,
    "the Fig. 20 chamber path (Sect. 3.3)": 400.0,
}

MISPRINTS = {
    ("Table 4", 4): "printed target (-18, -18, -20), but the printed angles reach (-18, -18, +20)",
    ("Table 7", 4): "printed target (-18, -18, 20), but the printed angles reach (-18, -18, -20)",
}


def check_row(row: PaperRow, tolerance_mm: float = 0.05) -> dict:
    """Where the printed angles reach on the D-H model, and whether that is the printed target.

    The angles are printed to 2-3 decimals, so a row "lands" when it reaches
    within ``tolerance_mm`` of its target.
    """
    reach_mm = tip_position(PAPER_ARM, deg_to_rad(np.asarray(row.q_deg))) * M_TO_MM
    miss = float(np.linalg.norm(reach_mm - np.asarray(row.target_mm, dtype=float)))
    return {"reaches_mm": [round(float(x), 3) for x in reach_mm], "miss_mm": miss, "lands": miss <= tolerance_mm}
