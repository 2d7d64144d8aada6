"""Drake forward kinematics of many configurations at once: one plant holding K copies of the arm.

Verifying a batch costs two pydrake calls per answer on the model's own plant
(``SetPositions``, ``CalcPointsPositions``), and each call's Python-to-C++
crossing costs more than the kinematics it runs.  :class:`FkCopies` builds,
once per model, a second ``MultibodyPlant`` holding ``K`` copies of the arm,
each parsed from the same model file by the same loader as the model
(``arm._model_file.add_model_file``: base weld, joints, tip frame and tool
offset; the parser renames the copies' model instances).  A chunk of K
configurations is then one ``SetPositions`` of all copies' positions, one
pass of Drake's kinematics over the whole plant (at the first query), and one
cached ``CalcPointsPositions`` per copy: Drake's own kinematics on every
answer, fewer crossings.

The copies are checked when built: on seeded random configurations within the
limits each copy's tool point must equal the model's own plant's
(``CalcPointsPositions`` on one context) to ``MATCH_M``; a model they cannot
be built for (its plant not made from a model file, the check failing) has
none, and its callers verify on the model's own plant.
"""

from __future__ import annotations

import weakref
from itertools import starmap

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import FixedOffsetFrame, JointIndex
from pydrake.planning import RobotDiagramBuilder

COPIES = 8
"""Arms in the verification plant (K): ``SetPositions`` per answer falls as 1/K; the build time grows as K
(16 saved 0.1-0.4 us per answer and cost ~0.4 s more to build, once per model: 8 serves one batch better)."""

MATCH_M = 1e-12
"""How close each copy's tool point must be to the model plant's when built (m)."""

_BUILT: "weakref.WeakKeyDictionary[object, FkCopies | None]" = weakref.WeakKeyDictionary()


def _frame(plant, instances, name: str):
    if name == "world":
        return plant.world_frame()
    return plant.GetFrameByName(name, next(m for m in instances if plant.HasFrameNamed(name, m)))


class FkCopies:
    """``copies`` copies of ``model``'s arm in one plant, and a map from model positions to the copies'.

    Raises:
        ValueError: The model's plant was not built from a model file (no
            ``loaded`` chain or source spec), or a copy's positions do not map
            one to one onto the model's.
    """

    def __init__(self, model, copies: int = COPIES):
        from drake_hyperik.arm._kinematics import ArmSpec
        from drake_hyperik.arm._model_file import ModelFileSpec, add_model_file
        from drake_hyperik.arm._plant import TIP_FRAME, generated_model_spec

        source, loaded = getattr(model.arm, "source", None), getattr(model, "loaded", None)
        spec = generated_model_spec(source) if isinstance(source, ArmSpec) else source
        if not isinstance(spec, ModelFileSpec) or loaded is None:
            raise ValueError("the model's plant was not built from a model file")
        builder = RobotDiagramBuilder(time_step=0.0)
        plant, parser = builder.plant(), builder.parser()
        parser.SetAutoRenaming(True)
        loads = [add_model_file(spec, plant, parser) for _ in range(copies)]
        self.tips = []
        for ld in loads:
            offset = RigidTransform(ld.tip_offset_m)  # type: ignore[call-overload]  # pydrake stub: p takes any 3-sequence
            tip = FixedOffsetFrame(TIP_FRAME, _frame(plant, ld.model_instances, ld.tip_frame), offset)
            self.tips.append(plant.AddFrame(tip))
        plant.Finalize()
        self.diagram = builder.Build()  # owns the plant
        self.plant, self.copies, self.nq = plant, copies, model.num_positions
        self.context = plant.CreateDefaultContext()
        # Column (copy k, model position i) -> position of the verification plant.
        mine = model.plant
        index = np.full((copies, self.nq), -1, dtype=np.int64)
        order = list(loaded.model_instances)
        for j in (mine.get_joint(JointIndex(i)) for i in range(mine.num_joints())):
            if j.num_positions() == 0:
                continue
            slot = order.index(j.model_instance())
            for k, ld in enumerate(loads):
                twin = plant.GetJointByName(j.name(), ld.model_instances[slot])
                for a in range(j.num_positions()):
                    index[k, j.position_start() + a] = twin.position_start() + a
        if plant.num_positions() != copies * self.nq or sorted(index.ravel().tolist()) != list(range(copies * self.nq)):
            raise ValueError("the copies' positions do not map one to one onto the model's")
        self.index = index.ravel()
        self._in_order = bool(np.array_equal(self.index, np.arange(self.index.size)))  # copy k = positions k nq ...
        self.x = np.zeros(copies * self.nq)
        self._origin = np.zeros((3, 1))  # the tip frame's origin, in the tip frame
        # The arguments of each copy's CalcPointsPositions, made once (a chunk maps the call over them).
        self._calls = [(self.context, tip, self._origin, plant.world_frame()) for tip in self.tips]

    def tip_positions(self, Q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The tool point in the world (N, 3) of each row of model positions ``Q`` (N, nq), by Drake FK of the copies.

        Per chunk of K rows one ``SetPositions`` (the chunk itself when the
        copies' positions are the rows laid end to end, the usual case), then
        one ``CalcPointsPositions`` per copy, mapped over the tips without a
        Python frame per answer; the columns joined once at the end, into
        ``out`` (3, N) when given (the result is then its transpose, a view).
        """
        flat = np.ascontiguousarray(Q, dtype=float).reshape(-1)
        nq, x, index, step = self.nq, self.x, self.index, self.copies * self.nq
        set_positions, points, ctx, calls = (
            self.plant.SetPositions,
            self.plant.CalcPointsPositions,
            self.context,
            self._calls,
        )
        cols: list = []
        more = cols.extend
        for s in range(0, flat.size, step):
            chunk = flat[s : s + step]
            if chunk.size == step:
                if self._in_order:
                    set_positions(ctx, chunk)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
                else:
                    x[index] = chunk
                    set_positions(ctx, x)
                more(starmap(points, calls))
            else:
                x[index[: chunk.size]] = chunk
                set_positions(ctx, x)
                more(starmap(points, calls[: chunk.size // nq]))
        if not cols:
            return np.zeros((0, 3)) if out is None else out.T
        return np.concatenate(cols, axis=1, out=out).T


def fk_copies(model, *, check: np.ndarray | None = None) -> FkCopies | None:
    """The model's verification plant of ``COPIES`` arms (built once, cached), or None when it has none.

    ``check``: configurations (M, nq) on which the copies must match the
    model's own plant to ``MATCH_M``; default 4 K seeded random ones within the limits.
    """
    if model in _BUILT:
        return _BUILT[model]
    from drake_hyperik.ik._starts import random_configurations

    try:
        copies: FkCopies | None = FkCopies(model)
    except ValueError:
        copies = None
    if copies is not None:
        Q = check if check is not None else random_configurations(model.arm, np.random.default_rng(0), 4 * COPIES)
        plant, ctx = model.plant, model.plant.CreateDefaultContext()
        mine = np.empty((len(Q), 3))
        for i, q in enumerate(Q):
            plant.SetPositions(ctx, q)
            mine[i] = plant.CalcPointsPositions(ctx, model.tip, np.zeros((3, 1)), plant.world_frame())[:, 0]
        if not np.max(np.abs(copies.tip_positions(Q) - mine), initial=0.0) <= MATCH_M:
            copies = None
    _BUILT[model] = copies
    return copies
