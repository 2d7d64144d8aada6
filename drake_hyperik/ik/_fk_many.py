"""Drake forward kinematics of many configurations in one pydrake call.

Verifying answers one at a time costs two pydrake calls each on the model's
plant (``SetPositions``, ``CalcPointsPositions``), and each call's
Python-to-C++ crossing costs more than the kinematics it runs.  :class:`TipFk`
holds, per model, a ``PositionConstraint`` (``pydrake.multibody.
inverse_kinematics``) of the tool point in the world on the model's own plant
and a context of that plant, bound in a ``MathematicalProgram`` to all its
positions; ``MathematicalProgram.EvalBindingVectorized`` then evaluates it
at every column of a matrix of configurations in one call.  For each column
the constraint sets the context's positions and returns
``CalcPointsPositions`` of the tool point: Drake's own kinematics on the
model's own plant, the same numbers as the two calls give, one crossing for
the whole batch (below ``ONE_CALL_FROM`` configurations, the constraint's
``Eval`` per configuration: one crossing each).

A model whose constraint does not give exactly the two calls' tool point on
a check at build (seeded random configurations) has none (``tip_fk``
returns None), and its callers verify one configuration at a time.
"""

from __future__ import annotations

import threading
import weakref

import numpy as np
from pydrake.multibody.inverse_kinematics import PositionConstraint
from pydrake.solvers import MathematicalProgram

ONE_CALL_FROM = 16
"""From this many configurations one ``EvalBindingVectorized`` call (~13 us of fixed cost, then ~1.3 us
each here), below it the constraint's ``Eval`` per configuration (~1.5 us each)."""

_BUILT: "weakref.WeakKeyDictionary[object, TipFk | None]" = weakref.WeakKeyDictionary()


class TipFk:
    """The tool point in the world of many configurations of ``model`` by Drake FK, one pydrake call each batch.

    One context per model: threads take turns (a lock; the pydrake call holds the GIL too).
    """

    def __init__(self, model):
        plant = model.plant
        self.context = plant.CreateDefaultContext()  # kept alive here: the constraint holds a pointer to it
        self.nq = plant.num_positions()
        prog = MathematicalProgram()
        q = prog.NewContinuousVariables(self.nq, "q")
        free = np.full(3, np.inf)
        tip = PositionConstraint(plant, plant.world_frame(), -free, free, model.tip, np.zeros(3), self.context)
        self.program, self.binding = prog, prog.AddConstraint(tip, q)
        self._eval = tip.Eval
        self._lock = threading.Lock()

    def tip_point(self, q: np.ndarray) -> np.ndarray:
        """The tool point (3,) of plant positions ``q`` (nq,): the constraint's ``Eval``, one pydrake call."""
        with self._lock:
            return self._eval(q)

    def tip_positions(self, Q: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The tool point (N, 3) of each row of plant positions ``Q`` (N, nq); into ``out`` (3, N) when given
        (the result is then its transpose, a view)."""
        Q = np.asarray(Q, dtype=float).reshape(-1, self.nq)
        with self._lock:
            if len(Q) < ONE_CALL_FROM:
                # The constraint's own Eval per configuration: the vectorized call's fixed cost is more here.
                cols = np.array([self._eval(q) for q in Q]).reshape(-1, 3).T
            else:
                cols = self.program.EvalBindingVectorized(self.binding, Q.T)  # (3, N): one per configuration
        if out is None:
            return cols.T
        out[:] = cols
        return out.T


def tip_fk(model, *, check: np.ndarray | None = None) -> TipFk | None:
    """The model's :class:`TipFk` (built once, cached), or None when its check fails.

    ``check``: configurations (M, nq) on which it must equal ``SetPositions``
    and ``CalcPointsPositions`` on a context of the model's plant exactly;
    default 8 seeded random ones within the limits.
    """
    if model in _BUILT:
        return _BUILT[model]
    from drake_hyperik.ik._starts import random_configurations

    fk: TipFk | None = TipFk(model)
    Q = check if check is not None else random_configurations(model.arm, np.random.default_rng(0), 8)
    if fk is not None and not np.array_equal(fk.tip_positions(Q), two_call_tips(model, Q)):
        fk = None
    _BUILT[model] = fk
    return fk


def two_call_tips(model, Q: np.ndarray, context=None) -> np.ndarray:
    """The tool point (N, 3) of each row of plant positions ``Q`` by ``SetPositions`` and ``CalcPointsPositions``
    per row, on ``context`` (a context of the model's plant; default a new one)."""
    plant = model.plant
    ctx = plant.CreateDefaultContext() if context is None else context
    Q = np.asarray(Q, dtype=float).reshape(-1, plant.num_positions())
    set_positions, points, frame, world = plant.SetPositions, plant.CalcPointsPositions, model.tip, plant.world_frame()
    origin = np.zeros((3, 1))
    cols = []
    for q in Q:
        set_positions(ctx, q)
        cols.append(points(ctx, frame, origin, world))
    return np.concatenate(cols, axis=1).T if cols else np.zeros((0, 3))
