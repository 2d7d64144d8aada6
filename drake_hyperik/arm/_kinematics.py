"""The hyper-redundant arm: its description and the paper's D-H kinematics.

The arm of the paper (Sect. 1.1, Table 1) is joint 1, a revolute joint about the
base z axis at the bottom of a vertical first link, followed by ``modules``
universal joints, each two intersecting orthogonal axes (the paper's pitch/yaw
pairs), each followed by a link.  The default is the paper's 9-DOF arm: four
universal joints and five links of 20 mm.

Everything here is plain numpy and vectorised over batches of configurations:
it is the reference the Drake model is tested against, and the cheap screen
that scores thousands of multi-start points at once.  SI units (metres,
radians) throughout.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

from drake_hyperik.errors import InputError


@dataclasses.dataclass(frozen=True)
class ArmSpec:
    """Geometry of a hyper-redundant arm with universal joints.

    Attributes:
        modules: Number of universal joints (>= 1).  The arm has
            ``2 * modules + 1`` joints and ``modules + 1`` links.
        link_lengths_m: Length of each link in metres, base link first
            (``modules + 1`` values).
        link_radius_m: Radius of the links' cylinders in metres (collision and
            visual geometry).
        q_lower_rad: Optional lower joint limits (one per joint), radians.
        q_upper_rad: Optional upper joint limits (one per joint), radians.
    """

    modules: int = 4
    link_lengths_m: tuple[float, ...] = (0.02, 0.02, 0.02, 0.02, 0.02)
    link_radius_m: float = 0.002
    q_lower_rad: tuple[float, ...] | None = None
    q_upper_rad: tuple[float, ...] | None = None

    def __post_init__(self):
        object.__setattr__(self, "link_lengths_m", tuple(float(x) for x in self.link_lengths_m))
        if not isinstance(self.modules, (int, np.integer)) or self.modules < 1:
            raise InputError("modules", self.modules, "must be an integer >= 1")
        if len(self.link_lengths_m) != self.modules + 1:
            raise InputError(
                "link_lengths_m",
                list(self.link_lengths_m),
                f"needs modules + 1 = {self.modules + 1} values",
            )
        for i, length in enumerate(self.link_lengths_m):
            if not math.isfinite(length) or length <= 0:
                raise InputError(f"link_lengths_m[{i}]", length, "must be finite and > 0")
        if not math.isfinite(self.link_radius_m) or self.link_radius_m <= 0:
            raise InputError("link_radius_m", self.link_radius_m, "must be finite and > 0")
        for name in ("q_lower_rad", "q_upper_rad"):
            values = getattr(self, name)
            if values is None:
                continue
            values = tuple(float(x) for x in values)
            object.__setattr__(self, name, values)
            if len(values) != self.num_positions:
                raise InputError(name, list(values), f"needs {self.num_positions} values")
            for i, v in enumerate(values):
                if math.isnan(v):
                    raise InputError(f"{name}[{i}]", v, "must be a number")
        lo, hi = self.q_lower, self.q_upper
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            i = int(bad[0])
            raise InputError(f"q_lower_rad[{i}]", lo[i], f"is above q_upper_rad[{i}] = {hi[i]}")

    @classmethod
    def uniform(cls, modules: int, link_length_m: float = 0.02, link_radius_m: float = 0.002):
        """An arm of ``modules`` universal joints and equal links."""
        if not isinstance(modules, (int, np.integer)) or modules < 1:
            raise InputError("modules", modules, "must be an integer >= 1")
        return cls(
            modules=int(modules),
            link_lengths_m=(link_length_m,) * (modules + 1),
            link_radius_m=link_radius_m,
        )

    @property
    def num_positions(self) -> int:
        """Number of joint angles (degrees of freedom)."""
        return 2 * self.modules + 1

    @property
    def num_links(self) -> int:
        return self.modules + 1

    @property
    def reach_m(self) -> float:
        """Largest distance from the shoulder (top of link 1) the tip can reach."""
        return float(sum(self.link_lengths_m[1:]))

    @property
    def shoulder_m(self) -> np.ndarray:
        """Position of the first universal joint, fixed whatever theta_1."""
        return np.array([0.0, 0.0, self.link_lengths_m[0]])

    @functools.cached_property
    def q_lower(self) -> np.ndarray:
        """Lower joint limits (rad), -inf where none; read-only."""
        if self.q_lower_rad is None:
            out = np.full(self.num_positions, -np.inf)
        else:
            out = np.asarray(self.q_lower_rad, dtype=float)
        out.setflags(write=False)
        return out

    @functools.cached_property
    def q_upper(self) -> np.ndarray:
        """Upper joint limits (rad), +inf where none; read-only."""
        if self.q_upper_rad is None:
            out = np.full(self.num_positions, np.inf)
        else:
            out = np.asarray(self.q_upper_rad, dtype=float)
        out.setflags(write=False)
        return out

    @property
    def has_limits(self) -> bool:
        return self.q_lower_rad is not None or self.q_upper_rad is not None

    def distance_to_workspace_m(self, p_W: np.ndarray) -> float:
        """How far ``p_W`` lies outside the reachable ball (0 when inside).

        The reachable set of the unconstrained arm is the ball of radius
        ``reach_m`` about the shoulder (every link can fold back on itself
        only partly, so points very near the shoulder are reachable too
        whenever the links can form a closed-enough chain; this check is
        the outer bound only).
        """
        r = float(np.linalg.norm(np.asarray(p_W, dtype=float) - self.shoulder_m))
        return max(0.0, r - self.reach_m)


PAPER_ARM = ArmSpec()
"""The paper's 9-DOF arm: four universal joints, five links of 20 mm."""


def dh_table(arm: ArmSpec) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Standard D-H parameters (a, alpha, d) of Table 1, generalised to any module count.

    Returns:
        ``(a_m, alpha_rad, d_m)``, each of length ``arm.num_positions``.
    """
    n = arm.num_positions
    a = np.zeros(n)
    alpha = np.zeros(n)
    d = np.zeros(n)
    lengths = arm.link_lengths_m
    d[0] = lengths[0]
    alpha[0] = math.pi / 2
    for k in range(arm.modules):
        i_pitch, i_yaw = 1 + 2 * k, 2 + 2 * k
        alpha[i_pitch] = -math.pi / 2
        a[i_yaw] = lengths[k + 1]
        alpha[i_yaw] = math.pi / 2 if k < arm.modules - 1 else 0.0
    return a, alpha, d


def _dh_chain(arm: ArmSpec, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Origins and axes of every D-H frame, by column operations (no 4x4 products).

    With R_i = R_{i-1} Rz(theta_i) Rx(alpha_i) and
    p_i = p_{i-1} + R_{i-1} (a_i cos theta_i, a_i sin theta_i, d_i) -- Eq. (1)
    chained as Eq. (2) -- each step is a few vectorised column updates.

    Returns:
        ``(p, R)`` with shapes ``(..., n + 1, 3)`` and ``(..., n + 1, 3, 3)``.
    """
    q = np.asarray(q, dtype=float)
    a, alpha, d = dh_table(arm)
    n = arm.num_positions
    if q.shape[-1] != n:
        raise ValueError(f"expected {n} joint angles, got shape {q.shape}")
    batch = q.shape[:-1]
    ct, st = np.cos(q), np.sin(q)
    ca, sa = np.cos(alpha), np.sin(alpha)
    p_all = np.empty(batch + (n + 1, 3))
    R_all = np.empty(batch + (n + 1, 3, 3))
    x = np.broadcast_to(np.array([1.0, 0.0, 0.0]), batch + (3,))
    y = np.broadcast_to(np.array([0.0, 1.0, 0.0]), batch + (3,))
    z = np.broadcast_to(np.array([0.0, 0.0, 1.0]), batch + (3,))
    p = np.zeros(batch + (3,))
    p_all[..., 0, :] = p
    R_all[..., 0, :, :] = np.eye(3)
    for i in range(n):
        c, s_ = ct[..., i, None], st[..., i, None]
        # Rz(theta): rotate x and y about z.
        xr = c * x + s_ * y
        yr = c * y - s_ * x
        p = p + a[i] * xr + d[i] * z
        # Rx(alpha): rotate y and z about the new x.
        x, y, z = xr, ca[i] * yr + sa[i] * z, ca[i] * z - sa[i] * yr
        p_all[..., i + 1, :] = p
        R_all[..., i + 1, :, 0] = x
        R_all[..., i + 1, :, 1] = y
        R_all[..., i + 1, :, 2] = z
    return p_all, R_all


def tip_position(arm: ArmSpec, q: np.ndarray) -> np.ndarray:
    """End-effector position p_WE (m), shape ``(..., 3)``, from the D-H model."""
    return _dh_chain(arm, q)[0][..., -1, :]


def joint_centres(arm: ArmSpec, q: np.ndarray) -> np.ndarray:
    """Centres of the link end points, base to tip, shape ``(..., num_links + 1, 3)``.

    Link ``k`` is the segment from entry ``k`` to entry ``k + 1``: the base, the
    top of link 1, each universal joint's centre, and the tip.
    """
    idx = [0, 1] + [3 + 2 * k for k in range(arm.modules)]
    return _dh_chain(arm, q)[0][..., idx, :]


def ee_jacobian(arm: ArmSpec, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """End-effector position and its Jacobian d p_WE / d q.

    Every joint is a revolute axis z_{i-1} of the D-H chain, so column i is
    ``z_{i-1} x (p_E - p_{i-1})``.

    Returns:
        ``(p, J)`` with shapes ``(..., 3)`` and ``(..., 3, n)``.
    """
    p, R = _dh_chain(arm, q)
    p_e = p[..., -1, :]
    z = R[..., :-1, :, 2]
    o = p[..., :-1, :]
    J = np.cross(z, p_e[..., None, :] - o)
    return p_e, np.swapaxes(J, -1, -2)


def wrap_angle(q: np.ndarray) -> np.ndarray:
    """Wrap angles to (-pi, pi]."""
    q = np.asarray(q, dtype=float)
    w = np.mod(q + math.pi, 2 * math.pi) - math.pi
    return np.where(w == -math.pi, math.pi, w)
