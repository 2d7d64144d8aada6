"""A scenario's models for the runner, each plant built once per scenario and only if used.

``build_setup`` reads the arm and, with obstacles (or self-collision), builds the
scene and its clutter solver (``ik._clutter``: the plant whose obstacles the
distance constraint sees, and the exact verifier).  The plant without obstacles
is built on first use (targets without obstacles, multi-start), and the paths
run on the same plants (``Setup.path_scene``).  A path scenario among obstacles
thus builds two plants (constraint and exact verification) besides the arm's
own, read once per arm and process; a scenario without obstacles builds one.
"""

from __future__ import annotations

import dataclasses

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import ArmModel
from drake_hyperik.ik._clutter import ClutterProblem, build_clutter
from drake_hyperik.ik._program import IkOptions, IkProgram, build_ik
from drake_hyperik.scenario._model import build_scenario_model
from drake_hyperik.scenario._options import clutter_options, self_collision_on
from drake_hyperik.scenario._schema import Scenario
from drake_hyperik.scene._obstacles import Scene, build_scene


@dataclasses.dataclass
class Setup:
    """A scenario's arm and (with obstacles) scene and clutter solver.

    Each plant is built once per scenario, and only if used: the plant without
    obstacles (and its IK program) on first use, the paths' scene on the
    clutter solver's plants (``path_scene``).
    """

    sc: Scenario
    arm: Arm
    options: IkOptions
    scene: Scene | None = None
    clutter: ClutterProblem | None = None
    free: ArmModel | None = dataclasses.field(default=None, repr=False)
    _program: IkProgram | None = dataclasses.field(default=None, repr=False)

    @property
    def model(self) -> ArmModel:
        """The arm's plant without obstacles (free IK, multi-start), built on first use."""
        if self.free is None:
            self.free = build_scenario_model(self.sc)
        return self.free

    @property
    def program(self) -> IkProgram:
        if self._program is None:
            self._program = build_ik(self.model, self.options)
        return self._program

    def built_model(self) -> ArmModel:
        """A plant of the arm already built (its description is the same in each)."""
        if self.free is None and self.clutter is not None:
            return self.clutter.model or self.clutter.verifier.model
        return self.model

    def path_scene(self):
        """The paths' ``PathScene`` on the plants built here (the clutter solver's, or the free one)."""
        from drake_hyperik.scenario._paths import build_path_scene

        if self.clutter is None:
            return build_path_scene(self.sc, model=self.model)
        return build_path_scene(self.sc, model=self.clutter.model, verifier=self.clutter.verifier, scene=self.scene)


def build_setup(sc: Scenario) -> Setup:
    options = sc.ik_options()
    # With obstacles (or self-collision, on by default for a model file's arm), targets are
    # solved by drake_hyperik.ik._clutter (the constraint formulation, or the paper's penalty
    # method when solver.name is nelder-mead) and verified by exact distances to the true shapes.
    if sc.obstacles or self_collision_on(sc):
        arm = sc.load_arm()  # read once per arm and process
        scene = build_scene(sc.obstacles)
        method = "penalty" if sc.solver.name == "nelder-mead" else "constraint"
        return Setup(sc, arm, options, scene, build_clutter(arm, scene, clutter_options(sc, formulation=method)))
    model = build_scenario_model(sc)  # the arm is read from it
    return Setup(sc, model.arm, options, free=model)
