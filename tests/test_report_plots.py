"""PNG plots (report.plots): written on Figure objects, capped in lines, drawing the figures they claim."""

from __future__ import annotations

import matplotlib.axes
import numpy as np

from drake_hyperik.arm._kinematics import PAPER_ARM
from drake_hyperik.ik._multistart import MultiStartOptions, starts_sweep
from drake_hyperik.report._plots import (
    plot_configurations,
    plot_convergence,
    plot_starts_sweep,
)

P = np.array([0.018, 0.018, 0.02])
PNG = b"\x89PNG\r\n\x1a\n"


def test_convergence_draws_at_most_max_lines_curves(tmp_path, monkeypatch):
    """plot_convergence draws no more than max_lines curves, each the running minimum of its history."""
    drawn = []
    original = matplotlib.axes.Axes.semilogy
    monkeypatch.setattr(
        matplotlib.axes.Axes,
        "semilogy",
        lambda self, x, y, *a, **k: drawn.append(list(y)) or original(self, x, y, *a, **k),
    )
    histories = [(f"t{i}", [5.0, 7.0, 1.0, 2.0]) for i in range(20)]
    out = plot_convergence(histories, tmp_path / "conv.png", max_lines=3)
    assert out.read_bytes().startswith(PNG)
    assert drawn == [[5.0, 5.0, 1.0, 1.0]] * 3


def test_configurations_draw_at_most_max_panels(tmp_path, monkeypatch):
    """plot_configurations draws one 3-D panel per configuration up to max_panels, and writes a PNG."""
    import drake_hyperik.report._plots as plots

    figures = []
    original = plots.save_figure
    monkeypatch.setattr(
        plots, "save_figure", lambda fig, out, *a, **k: figures.append(fig) or original(fig, out, *a, **k)
    )
    q = np.full(PAPER_ARM.num_positions, 0.3)
    configurations = [(f"solution {k}", q * k, P) for k in range(5)]
    out = plot_configurations(PAPER_ARM, configurations, tmp_path / "c.png", max_panels=2)
    assert out.read_bytes().startswith(PNG)
    assert len(figures) == 1 and len(figures[0].axes) == 2


def test_fig8_plots_the_objective_before_polishing(paper_model, tmp_path, monkeypatch):
    """The Fig. 8 plot draws each solution's converged f before polishing, not the polished value."""
    sweep = starts_sweep(paper_model, P, [3], options=MultiStartOptions(local_solver="nelder-mead"), seed=1)
    drawn = []
    original = matplotlib.axes.Axes.semilogy
    monkeypatch.setattr(
        matplotlib.axes.Axes,
        "semilogy",
        lambda self, x, y, *a, **k: drawn.append(list(y)) or original(self, x, y, *a, **k),
    )
    assert plot_starts_sweep(sweep, tmp_path / "fig8.png").exists()
    assert drawn == [sweep[3].converged_f_mm2()]
