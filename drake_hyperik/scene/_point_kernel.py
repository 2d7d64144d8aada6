"""The paper's collision count m (Table 2, Eq. 6) from the joints, compiled: no point array is ever built.

``scene.points`` builds every link point of a batch of configurations in numpy
and tests it against every box; for one configuration that costs ~1 ms of
array set-up.  Here one compiled pass per configuration walks the chain
(``arm.chain``: p <- p + R p_before, R <- R R_before, then the axis' rotation or
slide), takes the skeleton points (``Arm.joint_centres``), and for each link
tests its points (the same axis fractions and, for the cylinder model, the same
surface circles as ``scene.points.link_points``) only against the boxes that
the link's own bounding box touches (the link's broad phase: a box far from
every link costs one overlap test per link).  The count equals
``points_in_boxes(link_points(...)).sum()`` up to rounding on a box face.

One source, two backends, as ``ik._chain_kernel``: compiled by numba when it is
installed, else plain Python on numpy arrays.
"""

from __future__ import annotations

import math
import os

import numpy as np

from drake_hyperik.arm._arm import Arm
from drake_hyperik.arm._plant import as_arm
from drake_hyperik.scene._points import LinkPointModel, axis_weights

_SKEL_COLUMNS = 18  # kind, column, axis (3), R_before (9), p_before (3), revolute-about-unit flag


def skeleton_walk(geom, skel, q, C, aw, ow):
    """World skeleton points ``C`` (S + 1, 3) of chain positions ``q``: the points after axes ``skel``, then the tool.

    Also fills each axis' world direction ``aw`` (m, 3) and origin ``ow`` (m, 3)
    (a point's Jacobian column: a x (x - o) revolute, a prismatic).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    px, py, pz = 0.0, 0.0, 0.0
    m = geom.shape[0] - 1
    s = 0
    for i in range(m):
        g = geom[i]
        bx, by, bz = g[14], g[15], g[16]
        px += r00 * bx + r01 * by + r02 * bz
        py += r10 * bx + r11 * by + r12 * bz
        pz += r20 * bx + r21 * by + r22 * bz
        a00 = r00 * g[5] + r01 * g[8] + r02 * g[11]
        a01 = r00 * g[6] + r01 * g[9] + r02 * g[12]
        a02 = r00 * g[7] + r01 * g[10] + r02 * g[13]
        a10 = r10 * g[5] + r11 * g[8] + r12 * g[11]
        a11 = r10 * g[6] + r11 * g[9] + r12 * g[12]
        a12 = r10 * g[7] + r11 * g[10] + r12 * g[13]
        a20 = r20 * g[5] + r21 * g[8] + r22 * g[11]
        a21 = r20 * g[6] + r21 * g[9] + r22 * g[12]
        a22 = r20 * g[7] + r21 * g[10] + r22 * g[13]
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = a00, a01, a02, a10, a11, a12, a20, a21, a22
        ux, uy, uz = g[2], g[3], g[4]
        t = q[int(g[1])]
        aw[i, 0] = r00 * ux + r01 * uy + r02 * uz
        aw[i, 1] = r10 * ux + r11 * uy + r12 * uz
        aw[i, 2] = r20 * ux + r21 * uy + r22 * uz
        ow[i, 0], ow[i, 1], ow[i, 2] = px, py, pz
        if g[0] == 0.0:  # revolute: R <- R Rot(u, t), Rodrigues I + sin K + (1 - cos) K^2
            sn, cs = math.sin(t), math.cos(t)
            vc = 1.0 - cs
            m00, m01, m02 = cs + ux * ux * vc, ux * uy * vc - uz * sn, ux * uz * vc + uy * sn
            m10, m11, m12 = uy * ux * vc + uz * sn, cs + uy * uy * vc, uy * uz * vc - ux * sn
            m20, m21, m22 = uz * ux * vc - uy * sn, uz * uy * vc + ux * sn, cs + uz * uz * vc
            a00 = r00 * m00 + r01 * m10 + r02 * m20
            a01 = r00 * m01 + r01 * m11 + r02 * m21
            a02 = r00 * m02 + r01 * m12 + r02 * m22
            a10 = r10 * m00 + r11 * m10 + r12 * m20
            a11 = r10 * m01 + r11 * m11 + r12 * m21
            a12 = r10 * m02 + r11 * m12 + r12 * m22
            a20 = r20 * m00 + r21 * m10 + r22 * m20
            a21 = r20 * m01 + r21 * m11 + r22 * m21
            a22 = r20 * m02 + r21 * m12 + r22 * m22
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = a00, a01, a02, a10, a11, a12, a20, a21, a22
        else:  # prismatic: p <- p + (R u) t
            px += aw[i, 0] * t
            py += aw[i, 1] * t
            pz += aw[i, 2] * t
        while s < skel.shape[0] and skel[s] == i:
            C[s, 0], C[s, 1], C[s, 2] = px, py, pz
            s += 1
    g = geom[m]
    C[s, 0] = px + r00 * g[14] + r01 * g[15] + r02 * g[16]
    C[s, 1] = py + r10 * g[14] + r11 * g[15] + r12 * g[16]
    C[s, 2] = pz + r20 * g[14] + r21 * g[15] + r22 * g[16]


def count_in_boxes(C, wts, wstart, first, radius, cosv, sinv, lo, hi):
    """(point, box) pairs with a link point of skeleton ``C`` inside a box (bounds included).

    Link k (from ``first``) has axis fractions ``wts[wstart[k]:wstart[k + 1]]``; with
    ``radius`` > 0 each axis point is replaced by a circle of ``len(cosv)`` surface points.
    """
    total = 0
    nb = lo.shape[0]
    for k in range(first, C.shape[0] - 1):
        ax, ay, az = C[k, 0], C[k, 1], C[k, 2]
        dx, dy, dz = C[k + 1, 0] - ax, C[k + 1, 1] - ay, C[k + 1, 2] - az
        xmin, xmax = min(ax, ax + dx) - radius, max(ax, ax + dx) + radius
        ymin, ymax = min(ay, ay + dy) - radius, max(ay, ay + dy) + radius
        zmin, zmax = min(az, az + dz) - radius, max(az, az + dz) + radius
        e1x = e1y = e1z = e2x = e2y = e2z = 0.0
        if radius > 0.0:
            nrm = math.sqrt(dx * dx + dy * dy + dz * dz)
            if nrm == 0.0:
                continue  # no axis, no circle (numpy's points are NaN there: in no box)
            ux, uy, uz = dx / nrm, dy / nrm, dz / nrm
            hx, hy, hz = (0.0, 0.0, 1.0) if abs(uz) < 0.9 else (1.0, 0.0, 0.0)
            e1x, e1y, e1z = uy * hz - uz * hy, uz * hx - ux * hz, ux * hy - uy * hx
            n1 = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
            e1x, e1y, e1z = e1x / n1, e1y / n1, e1z / n1
            e2x, e2y, e2z = uy * e1z - uz * e1y, uz * e1x - ux * e1z, ux * e1y - uy * e1x
        for b in range(nb):
            if (
                xmax < lo[b, 0]
                or xmin > hi[b, 0]
                or ymax < lo[b, 1]
                or ymin > hi[b, 1]
                or zmax < lo[b, 2]
                or zmin > hi[b, 2]
            ):
                continue  # the link's bounding box misses this box: none of its points is inside
            for j in range(wstart[k], wstart[k + 1]):
                t = wts[j]
                x = ax * (1 - t) + (ax + dx) * t
                y = ay * (1 - t) + (ay + dy) * t
                z = az * (1 - t) + (az + dz) * t
                if radius > 0.0:
                    for c in range(cosv.shape[0]):
                        sx = x + radius * (cosv[c] * e1x + sinv[c] * e2x)
                        sy = y + radius * (cosv[c] * e1y + sinv[c] * e2y)
                        sz = z + radius * (cosv[c] * e1z + sinv[c] * e2z)
                        if lo[b, 0] <= sx <= hi[b, 0] and lo[b, 1] <= sy <= hi[b, 1] and lo[b, 2] <= sz <= hi[b, 2]:
                            total += 1
                elif lo[b, 0] <= x <= hi[b, 0] and lo[b, 1] <= y <= hi[b, 1] and lo[b, 2] <= z <= hi[b, 2]:
                    total += 1
    return total


def count_axis_away(C, wts, wstart, first, lo, hi, target, rho2, radius, cosv, sinv):
    """Axis points in boxes grown by the link radius (and more); near ``target``, surface points instead.

    The axis points farther than sqrt(``rho2``) from ``target`` are tested against
    the boxes ``lo``/``hi`` as they are; each nearer one is replaced by its circle of
    ``len(cosv)`` points at ``radius`` (the link's surface, as ``count_in_boxes``
    places them) tested against the boxes shrunk by ``radius``.  With ``rho2`` 0 it
    is the axis-point count itself.  A target within a grown box holds the tool's
    axis points near it in that box whatever the configuration; its surface points
    say whether the link's end keeps clear.
    """
    total = 0
    nb = lo.shape[0]
    tx, ty, tz = target[0], target[1], target[2]
    for k in range(first, C.shape[0] - 1):
        ax, ay, az = C[k, 0], C[k, 1], C[k, 2]
        dx, dy, dz = C[k + 1, 0] - ax, C[k + 1, 1] - ay, C[k + 1, 2] - az
        bx, by, bz = ax + dx, ay + dy, az + dz  # as count_in_boxes rounds them
        e1x = e1y = e1z = e2x = e2y = e2z = 0.0
        if rho2 > 0.0:
            nrm = math.sqrt(dx * dx + dy * dy + dz * dz)
            if nrm > 0.0:
                ux, uy, uz = dx / nrm, dy / nrm, dz / nrm
                hx, hy, hz = (0.0, 0.0, 1.0) if abs(uz) < 0.9 else (1.0, 0.0, 0.0)
                e1x, e1y, e1z = uy * hz - uz * hy, uz * hx - ux * hz, ux * hy - uy * hx
                n1 = math.sqrt(e1x * e1x + e1y * e1y + e1z * e1z)
                e1x, e1y, e1z = e1x / n1, e1y / n1, e1z / n1
                e2x, e2y, e2z = uy * e1z - uz * e1y, uz * e1x - ux * e1z, ux * e1y - uy * e1x
        for b in range(nb):
            if (
                max(ax, bx) < lo[b, 0]
                or min(ax, bx) > hi[b, 0]
                or max(ay, by) < lo[b, 1]
                or min(ay, by) > hi[b, 1]
                or max(az, bz) < lo[b, 2]
                or min(az, bz) > hi[b, 2]
            ):
                continue
            for j in range(wstart[k], wstart[k + 1]):
                t = wts[j]
                x = ax * (1 - t) + bx * t
                y = ay * (1 - t) + by * t
                z = az * (1 - t) + bz * t
                if not (lo[b, 0] <= x <= hi[b, 0] and lo[b, 1] <= y <= hi[b, 1] and lo[b, 2] <= z <= hi[b, 2]):
                    continue
                if rho2 > 0.0 and (x - tx) ** 2 + (y - ty) ** 2 + (z - tz) ** 2 < rho2:
                    for c in range(cosv.shape[0]):
                        sx = x + radius * (cosv[c] * e1x + sinv[c] * e2x)
                        sy = y + radius * (cosv[c] * e1y + sinv[c] * e2y)
                        sz = z + radius * (cosv[c] * e1z + sinv[c] * e2z)
                        if (
                            lo[b, 0] + radius <= sx <= hi[b, 0] - radius
                            and lo[b, 1] + radius <= sy <= hi[b, 1] - radius
                            and lo[b, 2] + radius <= sz <= hi[b, 2] - radius
                        ):
                            total += 1
                else:
                    total += 1
    return total


def count_many(geom, skel, Q, C, aw, ow, wts, wstart, first, radius, cosv, sinv, lo, hi, out):
    """``count_in_boxes`` of every row of chain positions ``Q`` into ``out``."""
    for k in range(Q.shape[0]):
        skeleton_walk(geom, skel, Q[k], C, aw, ow)
        out[k] = count_in_boxes(C, wts, wstart, first, radius, cosv, sinv, lo, hi)


def eq6_one(geom, skel, q, C, aw, ow, target, penalty, wts, wstart, first, radius, cosv, sinv, lo, hi):
    """Eq. (6) of one configuration: |E - P|^2 (mm^2) + ``penalty`` m."""
    skeleton_walk(geom, skel, q, C, aw, ow)
    s = C.shape[0] - 1
    ex, ey, ez = (C[s, 0] - target[0]) * 1000.0, (C[s, 1] - target[1]) * 1000.0, (C[s, 2] - target[2]) * 1000.0
    m = count_in_boxes(C, wts, wstart, first, radius, cosv, sinv, lo, hi) if lo.shape[0] else 0
    return ex * ex + ey * ey + ez * ez + penalty * m


if not os.environ.get("DRAKE_HYPERIK_NO_NUMBA"):
    try:
        import numba
    except ImportError:  # the plain-Python fallback stays in place
        numba = None  # type: ignore[assignment]  # the optional module's absence
    if numba is not None:
        _jit = numba.njit(cache=True, nogil=True)
        skeleton_walk = _jit(skeleton_walk)
        count_in_boxes = _jit(count_in_boxes)
        count_axis_away = _jit(count_axis_away)
        count_many = _jit(count_many)
        eq6_one = _jit(eq6_one)


def pack_skeleton(arm: Arm) -> tuple[np.ndarray, np.ndarray]:
    """``(geom, skel)``: the chain's axes as rows (and the tool last), and the axis after which each skeleton point lies."""
    chain = arm.chain
    rows = []
    for ax in chain.axes:
        row = np.zeros(_SKEL_COLUMNS)
        row[0] = 0.0 if ax.kind == "revolute" else 1.0
        row[1] = ax.column
        row[2:5] = np.asarray(ax.axis, float)
        row[5:14] = np.asarray(ax.R_before, float).reshape(9)
        row[14:17] = np.asarray(ax.p_before, float)
        rows.append(row)
    tool = np.zeros(_SKEL_COLUMNS)
    tool[14:17] = np.asarray(chain.p_tip, float)
    rows.append(tool)
    last_axis = {ax.joint: i for i, ax in enumerate(chain.axes)}
    skel = np.array([last_axis[j] for j in arm.skeleton_joints], dtype=np.int64)
    if np.any(np.diff(skel) < 0):
        raise ValueError("skeleton joints must run base to tip")
    return np.ascontiguousarray(np.vstack(rows)), skel


class PointCounter:
    """Eq. (6)'s m for one arm, point model and set of boxes, built once; ``counts(q)`` per configuration.

    Args:
        arm: The arm.
        lower_m, upper_m: Box corners (B, 3).
        point_model: Where the points sit (``scene.points.LinkPointModel``).
        grow_m: Grow every box by this much on each side (a screen with a margin).
        axis_only: Test the axis points only, also for the cylinder model.
    """

    def __init__(
        self,
        arm: Arm,
        lower_m: np.ndarray,
        upper_m: np.ndarray,
        point_model: LinkPointModel = LinkPointModel(),
        *,
        grow_m: float = 0.0,
        axis_only: bool = False,
    ):
        arm = as_arm(arm)
        self.arm = arm
        self.geom, self.skel = pack_skeleton(arm)
        self.columns = list(arm.chain.position_indices)
        weights = axis_weights(arm, point_model)
        self.wts = np.ascontiguousarray(np.concatenate(weights)) if weights else np.zeros(0)
        self.wstart = np.concatenate([[0], np.cumsum([len(w) for w in weights])]).astype(np.int64)
        self.first = 1 if point_model.skip_base_link else 0
        cylinder = point_model.link_model == "cylinder" and not axis_only
        self.radius = float(arm.link_radius_m) if cylinder else 0.0
        ang = 2 * math.pi * np.arange(point_model.circle_points) / point_model.circle_points
        self.cosv, self.sinv = np.cos(ang), np.sin(ang)
        self.lower = np.ascontiguousarray(np.asarray(lower_m, float).reshape(-1, 3) - grow_m)
        self.upper = np.ascontiguousarray(np.asarray(upper_m, float).reshape(-1, 3) + grow_m)
        self.C = np.zeros((len(self.skel) + 1, 3))
        self.aw = np.zeros((len(self.geom) - 1, 3))  # per axis: world direction and origin (scratch)
        self.ow = np.zeros((len(self.geom) - 1, 3))

    def chain_q(self, q) -> np.ndarray:
        """Chain positions (..., n) of plant positions (..., nq), C-contiguous."""
        return np.ascontiguousarray(np.asarray(q, dtype=float)[..., self.columns])

    def counts(self, q) -> np.ndarray:
        """m per configuration of plant positions ``q`` (..., nq): shape ``q.shape[:-1]``."""
        q = np.asarray(q, dtype=float)
        lead = q.shape[:-1]
        if len(self.lower) == 0:
            return np.zeros(lead, dtype=np.int64)
        Q = self.chain_q(q.reshape(-1, q.shape[-1]))
        out = np.zeros(len(Q), dtype=np.int64)
        count_many(
            self.geom,
            self.skel,
            Q,
            self.C,
            self.aw,
            self.ow,
            self.wts,
            self.wstart,
            self.first,
            self.radius,
            self.cosv,
            self.sinv,
            self.lower,
            self.upper,
            out,
        )
        return out.reshape(lead)

    def eq6_mm2(self, q, p_W_target: np.ndarray, penalty: float) -> float:
        """Eq. (6) of one configuration of plant positions: |E - P|^2 (mm^2) + ``penalty`` m."""
        return float(
            eq6_one(
                self.geom,
                self.skel,
                self.chain_q(q),
                self.C,
                self.aw,
                self.ow,
                np.asarray(p_W_target, dtype=float),
                float(penalty),
                *self.kernel_args(),
            )
        )

    def kernel_args(self) -> tuple:
        """The arguments after ``C`` of ``count_in_boxes`` (for a compiled caller)."""
        return (self.wts, self.wstart, self.first, self.radius, self.cosv, self.sinv, self.lower, self.upper)
