"""Plots and 3-D views of answers and paths: the public API of the run's page.

Implementation modules (private by name): ``_plots`` (configurations, Fig. 5
convergence, basins, Fig. 8 sweeps), ``_views`` (Meshcat HTML of solutions),
``_paths`` (path joints, path configurations, motion views), ``_page`` (the
run's index.html), ``_paper`` (the paper's printed figures beside ours),
``_projections``.
"""

from drake_hyperik.report._paths import motion_html, plot_joint_angles, plot_path_configurations
from drake_hyperik.report._plots import (
    draw_arm_3d,
    draw_scene_3d,
    plot_basins,
    plot_configurations,
    plot_convergence,
    plot_starts_sweep,
)
from drake_hyperik.report._views import solutions_html

__all__ = [
    "plot_configurations",
    "plot_convergence",
    "plot_basins",
    "plot_starts_sweep",
    "plot_joint_angles",
    "plot_path_configurations",
    "solutions_html",
    "motion_html",
    # drawing on a matplotlib 3-D axis
    "draw_arm_3d",
    "draw_scene_3d",
]
