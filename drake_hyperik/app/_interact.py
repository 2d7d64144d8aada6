"""``hyperik interact SCENARIO``: a live Meshcat session where the arm follows a target you drag.

Sliders set the target (x, y, z in mm) and a drop-down-like slider picks the
method; on every change the arm moves there by redundancy resolution from its
current configuration (Eqs. 7-8: least joint motion, SQP), along a short
straight segment so it never jumps, with the scenario's obstacles (the
constraint formulation, exact clearance) or the paper's penalty method
(Eq. 9).  Every answer is verified like any other (Drake FK, exact SceneGraph
distances); a target it cannot reach leaves the arm where it was and says
why.  Error and clearance are printed live and shown in the browser.

The view opens framed on the arm's workspace (its bounding box fills the
camera's field of view, from a side where no wall is in the way; a wall that
still is, is see-through), every obstacle drawn (solids opaque, bounding boxes
as outlines).  ``write_page`` writes the session's page with the controls panel
open (the sliders show) and a legend of the colours (``report._live``).

``InteractiveSession.step()`` does one read-solve-draw cycle, so a test drives
the session through Drake's Meshcat API (``SetSliderValue``) without a person;
``run`` loops until the Stop button is pressed, ``max_steps`` moves were made or
``max_polls`` slider reads were done (the guards that let a test stop it).
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat

from drake_hyperik.errors import InputError, Unsupported
from drake_hyperik.ik._solve import random_configurations
from drake_hyperik.paths._redundancy import solve_path
from drake_hyperik.paths._tasks import line_path
from drake_hyperik.report._live import live_page
from drake_hyperik.report._views import (
    draw_arm,
    draw_obstacles_and_camera,
    draw_point,
    obstacle_legend,
)
from drake_hyperik.scenario._options import path_options
from drake_hyperik.scenario._paths import build_path_scene
from drake_hyperik.units import M_TO_MM, MM

METHODS = ("redundancy", "penalty")
_SLIDERS = ("x (mm)", "y (mm)", "z (mm)")
ARM_RGB, TARGET_RGB = (0.9, 0.4, 0.1), (0.9, 0.1, 0.1)


@dataclasses.dataclass
class StepResult:
    """What one step did: the target, whether the arm moved, and its verified figures."""

    target_mm: list[float]
    method: str
    moved: bool
    q_rad: list[float]
    error_mm: float
    clearance_mm: float | None
    reason: str = ""


class InteractiveSession:
    """The arm of a scenario in a live Meshcat, following the target sliders.

    Args:
        sc: A loaded scenario (its arm, obstacles, collision settings, seed).
        meshcat: A Meshcat to draw in (default: a new one; its URL is printed).
        waypoints: Waypoints of the segment from the current tip to the target.
    """

    def __init__(self, sc, *, meshcat: Meshcat | None = None, waypoints: int = 5):
        if getattr(sc, "poses", None):
            raise Unsupported(
                "poses",
                f"<{len(sc.poses)} poses>",
                "are not supported by hyperik interact yet (position sliders only); use targets_mm",
            )
        self.sc = sc
        self.ps = build_path_scene(sc)
        self.meshcat = meshcat or Meshcat()
        self.waypoints = waypoints
        self.seed = sc.seed
        self.q = self._start_configuration()
        self._last: tuple | None = None
        self._stop_clicks = 0
        self._draw_static()
        self._add_controls()
        self._draw()

    def _start_configuration(self) -> np.ndarray:
        for cfg in self.sc.paths:
            if cfg.home_deg:
                return np.radians(cfg.home_deg)
        arm = self.ps.arm
        q = arm.clip(np.full(arm.num_positions, 0.3))  # a bent, non-singular pose
        if self.ps.check is None or not self.ps.check.has_obstacles:
            return q
        # Among obstacles: the first collision-free of the bent pose and seeded random ones.
        rng = np.random.default_rng(self.sc.seed)
        candidates = [q] + list(random_configurations(arm, rng, 200))
        for c in candidates:
            if self.ps.check.clearance_m(c) > 0:
                return c
        return q

    def workspace_box_m(self) -> np.ndarray:
        """Corners (2, 3) of the arm's workspace bounding box: the shoulder +- the reach, and the base."""
        reach, c = self.ps.arm.reach_m, self.ps.arm.shoulder_m
        box = c + np.array([[-reach] * 3, [reach] * 3])
        return np.array([np.minimum(box[0], 0.0), np.maximum(box[1], 0.0)])

    def _draw_static(self):
        """Obstacles and the camera: framed on the workspace box, walls in the way see-through."""
        lo, hi = self.workspace_box_m()
        corners = np.array([[(lo, hi)[i & 1][0], (lo, hi)[(i >> 1) & 1][1], (lo, hi)[i >> 2][2]] for i in range(8)])
        self._geometry = self.ps.scene.drawing_geometry() if self.ps.scene is not None else []
        arm = self.ps.arm.joint_centres(self.q)  # the arm where it starts: what must be seen
        self._see_through = draw_obstacles_and_camera(self.meshcat, corners, self._geometry, seen_m=arm)

    def legend(self) -> list[tuple[str, tuple[float, float, float]]]:
        """What the colours mean: the arm, the target, the obstacles and their bounding boxes."""
        return [
            ("arm", ARM_RGB),
            ("target (the x, y, z sliders)", TARGET_RGB),
            *obstacle_legend(self._geometry, self._see_through),
        ]

    def write_page(self, out_file) -> Path | None:
        """The session's page with the controls open and the legend (``report._live.live_page``)."""
        return live_page(self.meshcat, out_file, self.legend(), title="hyperik interact")

    def _add_controls(self):
        p = self.ps.model.tip_position(self.q) * M_TO_MM
        r = self.ps.arm.reach_m * M_TO_MM
        centre = self.ps.arm.shoulder_m * M_TO_MM
        for name, value, c in zip(_SLIDERS, p, centre):
            self.meshcat.AddSlider(name, c - r, c + r, 0.01, float(value))
        self.meshcat.AddSlider("method (0 redundancy, 1 penalty)", 0, len(METHODS) - 1, 1, 0)
        self.meshcat.AddButton("Stop")

    def _draw(self):
        draw_arm(self.meshcat, "arm", self.ps.arm, self.q, ARM_RGB)
        draw_point(self.meshcat, "target", self.target_mm() * MM, rgba=(*TARGET_RGB, 1.0))

    def target_mm(self) -> np.ndarray:
        """The target the sliders set (mm)."""
        return np.array([self.meshcat.GetSliderValue(name) for name in _SLIDERS])

    def method(self) -> str:
        return METHODS[int(round(self.meshcat.GetSliderValue("method (0 redundancy, 1 penalty)")))]

    def step(self) -> StepResult | None:
        """Read the sliders; if they changed, move the arm there (verified). None: nothing changed."""
        target, method = self.target_mm(), self.method()
        key = (tuple(np.round(target, 6)), method)
        if key == self._last:
            return None
        self._last = key
        p_from = self.ps.model.tip_position(self.q)
        p_to = target * MM
        if np.linalg.norm(p_to - p_from) < 1e-9:
            return self._result(target, method, False, "")
        formulation = "penalty" if method == "penalty" and self.ps.scene is not None else "constraint"
        try:  # a path holding the tool refuses the penalty formulation: say so, do not move
            options = path_options(self.sc, self._path_config(), formulation)
        except InputError as e:
            return self._result(target, method, False, str(e))
        path = line_path(p_from, p_to, self.waypoints, name="interactive")
        sol = solve_path(self.ps.model, path, q_home=self.q, options=options, check=self.ps.check, seed=self.seed)
        moved = sol.complete
        if moved:
            self.q = sol.q[-1]
        self._draw()
        return self._result(target, method, moved, "" if moved else sol.reason)

    def _path_config(self):
        from drake_hyperik.scenario._schema import PathConfig

        return self.sc.paths[0] if self.sc.paths else PathConfig(name="interactive", kind="line")

    def _result(self, target, method, moved, reason) -> StepResult:
        err = float(np.linalg.norm(self.ps.model.tip_position(self.q) - target * MM)) * M_TO_MM
        clearance = None
        if self.ps.check is not None and self.ps.check.has_obstacles:
            clearance = self.ps.check.clearance_m(self.q) * M_TO_MM
        return StepResult(target.tolist(), method, moved, self.q.tolist(), err, clearance, reason)

    def stop_requested(self) -> bool:
        return self.meshcat.GetButtonClicks("Stop") > self._stop_clicks

    def run(
        self,
        *,
        max_steps: int | None = None,
        max_polls: int | None = None,
        period_s: float = 0.05,
        page=None,
        log=print,
    ) -> None:
        """Follow the sliders until Stop is pressed, ``max_steps`` changes were handled or ``max_polls`` reads done.

        ``page``: where to write the page with the controls open (``write_page``), or None.
        """
        written = self.write_page(page) if page is not None else None
        where = (
            f"open {written} (controls open, legend) or {self.meshcat.web_url()}"
            if written is not None
            else f"open {self.meshcat.web_url()} (the sliders are under Open Controls)"
        )
        log(f"hyperik interact: {where}; press Stop in the browser to end")
        log("  colours: " + ", ".join(label for label, _ in self.legend()))
        handled = polls = 0
        while (
            not self.stop_requested()
            and (max_steps is None or handled < max_steps)
            and (max_polls is None or polls < max_polls)
        ):
            polls += 1
            r = self.step()
            if r is None:
                time.sleep(period_s)
                continue
            handled += 1
            clr = "-" if r.clearance_mm is None else f"{r.clearance_mm:.3f}"
            state = "moved" if r.moved else f"stayed ({r.reason})"
            log(
                f"target {np.round(r.target_mm, 2).tolist()} mm [{r.method}]: {state}; "
                f"error {r.error_mm:.3g} mm, clearance {clr} mm"
            )
