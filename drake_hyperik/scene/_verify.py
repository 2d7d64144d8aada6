"""Independent collision verification: exact SceneGraph signed distances to the true shapes.

Whatever formulation produced a configuration (the paper's boxes and points,
or Drake's distance constraints on boxes or shapes), it is checked here the
same way: the arm model is rebuilt with every obstacle's exact solid (sphere,
cylinder, box; a cone as a convex mesh circumscribing it), and SceneGraph's
``ComputeSignedDistancePairwiseClosestPoints`` gives the signed distance
between every link cylinder and every solid.  Link-link pairs are filtered
out (self-collision is not part of the paper's problem).  Alongside, the
paper's own figure is recomputed: how many link points lie in bounding boxes
(Table 2).

Accuracy: sphere pairs are solved in closed form; a link cylinder against a
box, cylinder or convex mesh is solved iteratively (GJK/EPA) to about 1e-6 m,
far below the clearances used here.

``CollisionVerifier.accept`` has the signature of ``solve_ik``'s ``accept``
hook, so a solve only stops at a configuration that passes.
"""

from __future__ import annotations

import dataclasses
import math
from typing import cast

import numpy as np
from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import ArmModel, as_arm, build_model
from drake_hyperik.scene._obstacles import Scene
from drake_hyperik.scene._point_kernel import PointCounter
from drake_hyperik.scene._points import LinkPointModel
from drake_hyperik.units import M_TO_MM

# Pairs farther apart than this (m) are culled by SceneGraph's broad phase in
# ``CollisionVerifier.check`` (if none is nearer: 2x, 4x, 8x, 16x, then all pairs).
NEAR_M = 0.005
# Widenings of the near radius before every pair is queried.
_WIDENINGS = 4
# Up to this many obstacle shapes the last closest pair's distance (or NEAR_M) is the one query radius.
FEW_OBSTACLES = 16


@dataclasses.dataclass
class CollisionReport:
    """Verified collision figures of one configuration.

    Attributes:
        min_distance_m: Least signed distance between any link and any true
            solid (m; negative is penetration; +inf without obstacles).
        collision_free: ``min_distance_m >= clearance`` of the verifier
            (clearance 0 by default: touching is allowed, overlap is not).
        colliding_pairs: ``(link, obstacle part, signed distance m)`` for
            every pair below the clearance, worst first.
        closest_pair: ``(link, obstacle part)`` of the least distance.
        box_points: The paper's count: (point, box) pairs with a link point
            inside a bounding box (Table 2), with the verifier's point model.
    """

    min_distance_m: float
    collision_free: bool
    colliding_pairs: list[tuple[str, str, float]]
    closest_pair: tuple[str, str] | None
    box_points: int
    self_checked: bool = False
    self_min_distance_m: float = math.inf
    self_colliding_pairs: list = dataclasses.field(default_factory=list)

    def to_json(self) -> dict:
        """The figures ``results.json`` records per solution (mm)."""
        d = self.min_distance_m
        out = {
            "min_distance_mm": d * M_TO_MM if math.isfinite(d) else None,
            "collision_free": bool(self.collision_free),
            "colliding_pairs": [
                {"link": a, "obstacle": b, "distance_mm": dist * M_TO_MM} for a, b, dist in self.colliding_pairs
            ],
            "closest_pair": list(self.closest_pair) if self.closest_pair else None,
            "points_in_boxes": int(self.box_points),
        }
        if self.self_checked:
            sd = self.self_min_distance_m
            out["self_min_distance_mm"] = sd * M_TO_MM if math.isfinite(sd) else None
            out["self_colliding_pairs"] = [
                {"link": a, "other": b, "distance_mm": dist * M_TO_MM} for a, b, dist in self.self_colliding_pairs
            ]
        return out


def link_geometry_ids(model: ArmModel) -> list:
    """Collision geometry ids of the arm's links, in link order."""
    plant = model.plant
    ids = []
    for body in model.link_bodies:
        ids.extend(plant.GetCollisionGeometriesForBody(body))
    return ids


def arm_geometry_ids(model: ArmModel) -> list:
    """Collision geometry ids of every body of the arm's model (fixed base links too)."""
    plant = model.plant
    return [
        gid
        for instance in model.loaded.model_instances
        for index in plant.GetBodyIndices(instance)
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index))
    ]


def filter_self_collisions(model: ArmModel) -> None:
    """Exclude every pair among the arm's own bodies from the collision queries of ``model.context``."""
    sg_context = model.scene_graph.GetMyMutableContextFromRoot(model.context)
    manager = model.scene_graph.collision_filter_manager(sg_context)
    manager.Apply(CollisionFilterDeclaration().ExcludeWithin(GeometrySet(arm_geometry_ids(model))))


def filter_fixed_links_from_obstacles(model: ArmModel) -> None:
    """Exclude the pairs of the arm's fixed bodies (moved by no chain joint) and the obstacles.

    No joint moves them, so no answer can change those distances (a table the
    base stands on touches it whatever the joints); the verification checks
    the moving links only, and the constraint formulation does the same.
    """
    plant = model.plant
    moving = {b.index() for b in model.link_bodies}
    fixed = [
        gid
        for instance in model.loaded.model_instances
        for index in plant.GetBodyIndices(instance)
        if index not in moving
        for gid in plant.GetCollisionGeometriesForBody(plant.get_body(index))
    ]
    if fixed and model.obstacle_geometry_ids:
        sg_context = model.scene_graph.GetMyMutableContextFromRoot(model.context)
        manager = model.scene_graph.collision_filter_manager(sg_context)
        manager.Apply(
            CollisionFilterDeclaration().ExcludeBetween(
                GeometrySet(fixed), GeometrySet(list(model.obstacle_geometry_ids))
            )
        )


def filter_pairs_touching_at_default(model: ArmModel, margin_m: float = 1e-4) -> list[tuple[str, str]]:
    """Exclude the arm's body pairs closer than ``margin_m`` at its default configuration; their names.

    MultibodyPlant already filters the pairs of bodies joined by a joint; what
    remains touching at the default configuration (a model's links that
    overlap by design) is excluded here, so self-collision checks only pairs
    that the motion brings together.  Returns the pairs filtered here, sorted.
    """
    plant = model.plant
    ids = set(arm_geometry_ids(model))
    body_of = {gid: plant.GetBodyFromFrameId(model.scene_graph.model_inspector().GetFrameId(gid)) for gid in ids}
    query = model.query_object(model.arm.q_default)
    pairs = {}
    for pair in query.ComputeSignedDistancePairwiseClosestPoints(margin_m):
        if pair.id_A in ids and pair.id_B in ids and pair.distance < margin_m:
            a, b = body_of[pair.id_A], body_of[pair.id_B]
            if a.index() != b.index():
                key = cast("tuple[str, str]", tuple(sorted((a.name(), b.name()))))
                pairs[key] = (a, b)
    sg_context = model.scene_graph.GetMyMutableContextFromRoot(model.context)
    manager = model.scene_graph.collision_filter_manager(sg_context)
    for a, b in pairs.values():
        manager.Apply(
            CollisionFilterDeclaration().ExcludeBetween(
                GeometrySet(plant.GetCollisionGeometriesForBody(a)), GeometrySet(plant.GetCollisionGeometriesForBody(b))
            )
        )
    return sorted(pairs)


class CollisionVerifier:
    """Exact distances between the arm's links and a scene's true solids (and between its links).

    Args:
        arm: The arm.
        scene: The obstacles.
        clearance_m: Least distance counted as collision free (default 0).
        point_model: The paper's link points for the box count.
        self_collision: Also check the arm's own body pairs (those joined by a
            joint, and those touching at the default configuration, filtered:
            ``filtered_pairs``): an overlap is a collision.
        model: Verify on this model as it is (a user's own diagram,
            ``arm._own_plant.model_from_plant``: its other geometry is the
            obstacles) instead of building the arm with the scene's exact shapes.
    """

    def __init__(
        self,
        arm: Arm,
        scene: Scene,
        *,
        clearance_m: float = 0.0,
        point_model: LinkPointModel = LinkPointModel(),
        self_collision: bool = False,
        model=None,
    ):
        arm = as_arm(arm)
        self.arm = arm
        self.scene = scene
        self.clearance_m = float(clearance_m)
        self.point_model = point_model
        self.self_collision = bool(self_collision)
        self.model = model if model is not None else build_model(arm, scene.exact_geometry())
        self.filtered_pairs: list[tuple[str, str]] = []
        if self.self_collision:
            self.filtered_pairs = filter_pairs_touching_at_default(self.model)
        else:
            filter_self_collisions(self.model)
        plant = self.model.plant
        self._arm_of = {}
        for gid in arm_geometry_ids(self.model):
            self._arm_of[gid] = plant.GetBodyFromFrameId(
                self.model.scene_graph.model_inspector().GetFrameId(gid)
            ).name()
        self._link_of = {}
        for body in self.model.link_bodies:
            for gid in plant.GetCollisionGeometriesForBody(body):
                self._link_of[gid] = body.name()
        self._obstacle_of = {}
        inspector = self.model.query_object(np.zeros(arm.num_positions)).inspector()
        for gid in self.model.obstacle_geometry_ids:
            self._obstacle_of[gid] = inspector.GetName(gid)
        self._lower, self._upper = scene.box_bounds_m()
        self._last: tuple[bytes, CollisionReport] | None = None  # (joints as bytes, their CollisionReport)
        self._hint = None  # geometry ids of the last check's closest link-obstacle pair
        self._unmeasurable: set = set()  # pairs ComputeSignedDistancePairClosestPoints refused
        self._solo: tuple | None = None  # (context, plant context) without the arm's own pairs (self-collision on)
        self._counter = PointCounter(arm, self._lower, self._upper, point_model)  # Table 2's count, compiled
        self._port = plant.get_geometry_query_input_port()

    def distances(self, q: np.ndarray, max_distance_m: float = math.inf) -> list[tuple[str, str, float]]:
        """Signed distance (m) of every (link, obstacle part) pair at ``q`` (those within ``max_distance_m``).

        SceneGraph's broad phase drops the pairs farther apart than
        ``max_distance_m`` before any exact distance is computed, so a far
        obstacle costs almost nothing.
        """
        return self._pairs(self.model.query_object(q), max_distance_m)

    def self_distances(self, q: np.ndarray, max_distance_m: float = NEAR_M) -> list[tuple[str, str, float]]:
        """Signed distance (m) of the arm's own unfiltered body pairs within ``max_distance_m`` (self-collision on)."""
        return self._all_pairs(self.model.query_object(q), max_distance_m)[1]

    def _pairs(self, query, max_distance_m: float) -> list[tuple[str, str, float]]:
        return self._all_pairs(query, max_distance_m)[0]

    def _all_pairs(self, query, max_distance_m: float):
        """``(link-obstacle pairs, arm self pairs, ids)`` within ``max_distance_m``, each pair ``(a, b, distance m)``.

        ``ids`` are the geometry ids of the least link-obstacle distance (None without one).
        """
        return self._sorted_out(self._query_pairs(query, max_distance_m))

    @staticmethod
    def _query_pairs(query, max_distance_m: float) -> list:
        if math.isinf(max_distance_m):
            return query.ComputeSignedDistancePairwiseClosestPoints()
        return query.ComputeSignedDistancePairwiseClosestPoints(max_distance_m)

    def _sorted_out(self, pairs):
        """``_all_pairs`` of SceneGraph's ``pairs``: one Python record per pair."""
        out: dict[tuple[str, ...], float]
        own: dict[tuple[str, ...], float]
        key: tuple
        out, own = {}, {}  # (a, b) -> least distance: a link's several shapes give one pair
        link_of, obstacle_of, arm_of = self._link_of, self._obstacle_of, self._arm_of
        least, ids = math.inf, None
        for pair in pairs:
            a, b = pair.id_A, pair.id_B
            ob = obstacle_of.get(b)
            if ob is None:
                ob = obstacle_of.get(a)
                a = b
            link = link_of.get(a) if ob is not None else None
            d = pair.distance
            if link is not None:
                key, into = (link, ob), out
                if d < least:
                    least, ids = d, (pair.id_A, pair.id_B)
            elif self.self_collision and pair.id_A in arm_of and pair.id_B in arm_of:
                key, into = tuple(sorted((arm_of[pair.id_A], arm_of[pair.id_B]))), own
            else:
                continue
            if d < into.get(key, math.inf):
                into[key] = float(d)
        return [(*k, d) for k, d in out.items()], [(*k, d) for k, d in own.items()], ids

    def _least(self, pairs):
        """``(least distance, closest pair, colliding pairs worst first, ids)`` of SceneGraph's ``pairs``.

        None when no pair is a link against an obstacle.  The distances are
        read first (one float per pair); only the least pair is named, unless
        it lies below the clearance or ties another pair's distance, when
        every pair is (``_sorted_out``): the figures are the same either way.
        """
        ds = [pair.distance for pair in pairs]
        if not any(d != d for d in ds):  # no NaN: the order is total
            link_of, obstacle_of = self._link_of, self._obstacle_of
            order = sorted(range(len(ds)), key=ds.__getitem__)
            for k, i in enumerate(order):
                pair = pairs[i]
                a, b = pair.id_A, pair.id_B
                ob = obstacle_of.get(b)
                if ob is None:
                    ob = obstacle_of.get(a)
                    b, a = a, b
                link = link_of.get(a) if ob is not None else None
                if link is None:
                    continue  # a pair the verification leaves out (a fixed link, another body)
                d = ds[i]
                if d >= self.clearance_m and (k + 1 == len(order) or ds[order[k + 1]] != d):
                    return float(d), (link, ob), [], (pair.id_A, pair.id_B)
                break  # below the clearance, or a tie: every pair is named
            else:
                return None
        out, _, ids = self._sorted_out(pairs)
        if not out:
            return None
        out.sort(key=lambda t: t[2])
        return out[0][2], (out[0][0], out[0][1]), [p for p in out if p[2] < self.clearance_m], ids

    def _obstacle_query(self, q: np.ndarray):
        """The query object at ``q`` for link-obstacle pairs: with self-collision on, a context without arm pairs.

        The widening radii would otherwise measure every pair of the arm's own
        links within them; the clone is made at the first check, once every
        filter of the model's context is in place, and then filters the arm's
        pairs (the self-collision check queries the model's own context, near).
        """
        plant = self.model.plant
        if not self.self_collision:
            plant_context = self.model.plant_context
        else:
            if self._solo is None:
                context = self.model.context.Clone()
                sg_context = self.model.scene_graph.GetMyMutableContextFromRoot(context)
                self.model.scene_graph.collision_filter_manager(sg_context).Apply(
                    CollisionFilterDeclaration().ExcludeWithin(GeometrySet(arm_geometry_ids(self.model)))
                )
                self._solo = (context, plant.GetMyContextFromRoot(context))
            plant_context = self._solo[1]
        return self._query_at(plant_context, q)

    def _query_at(self, plant_context, q: np.ndarray):
        """The query object of ``plant_context`` at ``q``; set only when its joints differ (the poses are kept)."""
        plant = self.model.plant
        if plant.GetPositions(plant_context).tobytes() != q.tobytes():
            plant.SetPositions(plant_context, q)  # type: ignore[arg-type]  # pydrake stub: shape-less ndarray
        return self._port.Eval(plant_context)

    def _radii(self, query, near: float) -> list[float]:
        """The query radii of ``check``: doubling from ``near``, capped by the last closest pair's distance now.

        The last configuration's closest pair, measured at this one (one exact
        distance), bounds the least distance from above: the first radius past
        it is replaced by it, so that query holds a pair; with few obstacles
        (``FEW_OBSTACLES``) it is the only radius (one query, measured cheaper
        than a near one first).
        """
        radii = [near * 2**k for k in range(_WIDENINGS + 1)]
        if self._hint is None:
            return radii
        try:
            bound = float(query.ComputeSignedDistancePairClosestPoints(*self._hint).distance)
        except RuntimeError:  # a pair the query cannot measure alone (a throw is slow: never again)
            self._unmeasurable.add(self._hint)
            self._hint = None
            return radii
        bound = bound * (1 + 1e-9) + 1e-12  # a pair at exactly the bound is within it
        if len(self._obstacle_of) <= FEW_OBSTACLES:
            return [max(near, bound)]  # few obstacles: every pair within the bound is cheap; one query
        return [r for r in radii if r < bound] + [max(near, bound)]

    def check(self, q: np.ndarray, *, count_points: bool = True) -> CollisionReport:
        """The verified figures of configuration ``q``.

        Exact distances are computed only for the pairs within ``NEAR_M`` (the
        least distance and every pair below the clearance are among them); when
        no pair is that close, within 2, 4, 8 and then 16 times ``NEAR_M``, and
        then every pair, so ``min_distance_m`` is always the exact least distance
        (doubling, the radius that decides holds few pairs even among hundreds of
        obstacles: each pair is an exact distance and a Python record).  The
        last check's closest pair, measured here, caps the radii (``_radii``):
        a radius at least that distance holds the least one (with few obstacles
        it is the only radius).  Of the pairs a query returns, the distances are
        read and only the least pair is named (``_least``), every pair when
        one lies below the clearance.  The joints are set only when the
        context's differ, so a ``HasCollisions`` screen of the same joints just
        before leaves its poses for the distances.  The report of the
        last configuration is kept: checking the same joints again costs nothing.
        Without ``count_points`` the paper's box count is left for later
        (``box_points`` -1; a later ``check`` of the same joints adds it).
        """
        q = np.array(q, dtype=float)
        key = q.tobytes()
        if self._last is not None and self._last[0] == key:
            report = self._last[1]
            if count_points and report.box_points < 0:
                report.box_points = self._box_points(q)
            return report
        near, least = max(NEAR_M, 2 * self.clearance_m), None
        query = self._obstacle_query(q)
        for radius in self._radii(query, near):  # the first radius holding a pair decides
            least = self._least(self._query_pairs(query, radius))
            if least is not None:
                break
        if least is None:
            least = self._least(self._query_pairs(query, math.inf))
        min_d, closest, colliding, ids = least if least is not None else (math.inf, None, [], None)
        if ids is not None and ids not in self._unmeasurable:
            self._hint = ids
        count = self._box_points(q) if count_points else -1
        report = CollisionReport(min_d, not colliding, colliding, closest, count)
        if self.self_collision:  # the arm's own pairs: any overlap is a collision
            own = sorted(self._all_pairs(self._query_at(self.model.plant_context, q), NEAR_M)[1], key=lambda t: t[2])
            report.self_checked = True
            report.self_min_distance_m = own[0][2] if own else math.inf
            report.self_colliding_pairs = [p for p in own if p[2] < 0]
            report.collision_free = report.collision_free and not report.self_colliding_pairs
        self._last = (key, report)
        return report

    def _box_points(self, q: np.ndarray) -> int:
        if len(self._lower) == 0:
            return 0
        return int(self._counter.counts(q))

    def accept(self, q: np.ndarray) -> tuple[bool, dict]:
        """``solve_ik``'s hook: ``(collision free, figures for results.json)``."""
        report = self.check(q)
        return report.collision_free, report.to_json()
