"""The peers' view of a model: D-H chains written as URDF, wrists, targets, seeds."""

from __future__ import annotations

import ctypes
import math
import os
import tempfile
from dataclasses import dataclass, field
from typing import cast

import numpy as np

MARGIN = 0.9
"""Each peer's stopping rule is set to MARGIN * our tolerance."""

TOL_M = 1e-9


ROT_TOL_DEG = 0.01


@dataclass
class UrdfModel:
    """A user's robot for the peers: URDF file, tip link, optional base link (default: root)."""

    path: str
    tip: str
    base: str | None = None


@dataclass
class PeerResult:
    """One peer's answers on a set of targets."""

    name: str
    available: bool
    reason: str = ""
    config: str = ""
    q: np.ndarray | None = None  # (N, n): the joints returned per target (start if it gave none)
    reported_success: np.ndarray | None = None  # (N,) bool: the peer's own claim
    times_s: np.ndarray | None = None  # (N,) wall time per call
    attempts: np.ndarray | None = None  # (N,) starts used (1 = first start); None if unknown
    iterations: np.ndarray | None = None  # (N,) total iterations; None if unknown
    extra: dict = field(default_factory=dict)


def rtb_tol_from_accuracy(tol_m: float = TOL_M, margin: float = MARGIN) -> float:
    """RTB ``ik_LM`` ``tol`` such that its stop ``0.5*|e|^2 < tol`` implies ``|e| < margin*tol_m``."""
    return 0.5 * (margin * tol_m) ** 2


def split_targets(targets: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """(N,3) positions or (N,4,4) poses -> (positions (N,3), rotations (N,3,3) or None)."""
    t = np.asarray(targets, dtype=float)
    if t.ndim == 2 and t.shape[1] == 3:
        return t, None
    if t.ndim == 3 and t.shape[1:] == (4, 4):
        return t[:, :3, 3].copy(), t[:, :3, :3].copy()
    raise ValueError(f"targets must be (N,3) positions or (N,4,4) poses, got {t.shape}")


def dh_fixed(a: float, alpha: float, d: float) -> np.ndarray:
    """The fixed part Tz(d) Tx(a) Rx(alpha) of one standard D-H link."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array([[1.0, 0.0, 0.0, a], [0.0, ca, -sa, 0.0], [0.0, sa, ca, d], [0.0, 0.0, 0.0, 1.0]])


def unavailable(name: str, exc: Exception) -> PeerResult:
    return PeerResult(name=name, available=False, reason=f"{type(exc).__name__}: {exc}")


def seed_c_rand(seed: int) -> None:
    """RTB restarts use Eigen's Random(), i.e. C ``rand()``: seed it for repeatable runs."""
    try:
        ctypes.CDLL(None).srand(ctypes.c_uint(seed & 0xFFFFFFFF))
    except (OSError, AttributeError):  # not fatal: runs are then not repeatable
        pass


def dh_to_urdf(
    dh, *, lower: float = -math.pi, upper: float = math.pi, wrist: bool = False, name: str = "dh_arm"
) -> str:
    """A plain URDF of a standard D-H chain: links ``link0..linkN``, tip link ``tip``.

    Joint i (revolute about z) is placed by the fixed part of link i-1
    (``origin xyz="a 0 d" rpy="alpha 0 0"``, identity for the first); the tip
    is a fixed joint with the last link's fixed part.  ``wrist=True`` adds
    three zero-offset revolute joints (z, y, x) ending in link ``wrist_tip``,
    which lets a full-pose solver such as TRAC-IK do a position-only task.
    """
    a, alpha, d = ([float(x) for x in np.asarray(v, dtype=float)] for v in dh)
    n = len(a)
    lower, upper = float(lower), float(upper)
    out = ['<?xml version="1.0"?>', f'<robot name="{name}">']
    links = [f"link{i}" for i in range(n + 1)] + ["tip"]
    lim = f'<limit lower="{lower!r}" upper="{upper!r}" effort="0" velocity="1"/>'

    def origin(i):
        if i < 0:
            return '<origin xyz="0 0 0" rpy="0 0 0"/>'
        return f'<origin xyz="{a[i]!r} 0 {d[i]!r}" rpy="{alpha[i]!r} 0 0"/>'

    for ln in links:
        out.append(f'  <link name="{ln}"/>')
    for i in range(n):
        out.append(
            f'  <joint name="q{i + 1}" type="revolute"><parent link="link{i}"/>'
            f'<child link="link{i + 1}"/>{origin(i - 1)}<axis xyz="0 0 1"/>{lim}</joint>'
        )
    out.append(
        f'  <joint name="tip_fixed" type="fixed"><parent link="link{n}"/><child link="tip"/>{origin(n - 1)}</joint>'
    )
    if wrist:
        prev = "tip"
        for k, ax in enumerate(("0 0 1", "0 1 0", "1 0 0")):
            child = ("wrist_a", "wrist_b", "wrist_tip")[k]
            out.append(f'  <link name="{child}"/>')
            out.append(
                f'  <joint name="wrist{k}" type="revolute"><parent link="{prev}"/>'
                f'<child link="{child}"/><origin xyz="0 0 0" rpy="0 0 0"/>'
                f'<axis xyz="{ax}"/>{lim}</joint>'
            )
            prev = child
    out.append("</robot>")
    return "\n".join(out) + "\n"


def write_temp_urdf(text: str) -> str:
    fd, path = tempfile.mkstemp(suffix=".urdf", prefix="peer_")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    return path


def urdf_with_wrist(path: str, tip: str) -> str:
    """The URDF text of ``path`` with a zero-offset z-y-x revolute wrist after link ``tip``."""
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    if tip not in {ln.get("name") for ln in root.findall("link")}:
        raise ValueError(f"{path}: no link {tip!r}")
    prev = tip
    for k, ax in enumerate(("0 0 1", "0 1 0", "1 0 0")):
        child = ("peer_wrist_a", "peer_wrist_b", "peer_wrist_tip")[k]
        ET.SubElement(root, "link", name=child)
        j = ET.SubElement(root, "joint", name=f"peer_wrist{k}", type="revolute")
        ET.SubElement(j, "parent", link=prev)
        ET.SubElement(j, "child", link=child)
        ET.SubElement(j, "origin", xyz="0 0 0", rpy="0 0 0")
        ET.SubElement(j, "axis", xyz=ax)
        ET.SubElement(j, "limit", lower=repr(-math.pi), upper=repr(math.pi), effort="0", velocity="1")
        prev = child
    return ET.tostring(root, encoding="unicode")


def urdf_root_link(path: str) -> str:
    import xml.etree.ElementTree as ET

    root = ET.parse(path).getroot()
    links = {ln.get("name") for ln in root.findall("link")}
    children = {j.find("child").get("link") for j in root.findall("joint")}  # type: ignore[union-attr]  # a URDF joint has a child
    roots = sorted(cast("set[str]", links - children))  # a URDF link has a name
    if len(roots) != 1:
        raise ValueError(f"{path}: cannot tell the root link among {roots}")
    return roots[0]


def quat_wxyz(Rm: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (w, x, y, z) of a rotation matrix (Shepperd's method)."""
    m = Rm
    t = m[0, 0] + m[1, 1] + m[2, 2]
    if t > 0:
        s = 2.0 * math.sqrt(1.0 + t)
        w, x, y, z = 0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        w, x, y, z = (m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        w, x, y, z = (m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        w, x, y, z = (m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s
    return w, x, y, z


DRAKE_NS = "http://drake.mit.edu"


def urdf_without_drake_joints(path: str, *, unlimited: float = math.pi) -> tuple[str, int] | None:
    """The URDF text of ``path`` with each ``<drake:joint type="universal">`` as two revolute joints.

    Drake's universal joint is R_FM = Rx(q0) Ry(q1): a revolute joint about x at the
    joint's origin, then one about y at the same point (an added massless link
    between), in the same position order.  Drake reads no ``<limit>`` on a
    ``drake:joint``, so each gets [-``unlimited``, ``unlimited``] (the peers need
    finite limits for their restarts; the box ours restart in).  Returns
    ``(text, joints converted)``, or None when the file has no ``drake:joint``.
    """
    import xml.etree.ElementTree as ET

    ET.register_namespace("drake", DRAKE_NS)
    root = ET.parse(path).getroot()
    found = root.findall(f"{{{DRAKE_NS}}}joint")
    if not found:
        return None
    for j in found:
        if j.get("type") != "universal":
            raise ValueError(f"{path}: drake:joint {j.get('name')!r} of type {j.get('type')!r} has no URDF peer")
        name = j.get("name")
        parent, child = cast(str, j.find("parent").get("link")), cast(str, j.find("child").get("link"))  # type: ignore[union-attr]  # a URDF joint has both
        origin = j.find("origin")
        mid = f"{name}_peer_x_link"
        root.remove(j)
        ET.SubElement(root, "link", name=mid)
        for k, (axis, a, b) in enumerate((("1 0 0", parent, mid), ("0 1 0", mid, child))):
            r = ET.SubElement(root, "joint", name=f"{name}_{'xy'[k]}", type="revolute")
            ET.SubElement(r, "parent", link=a)
            ET.SubElement(r, "child", link=b)
            if k == 0 and origin is not None:
                ET.SubElement(r, "origin", xyz=origin.get("xyz", "0 0 0"), rpy=origin.get("rpy", "0 0 0"))
            else:
                ET.SubElement(r, "origin", xyz="0 0 0", rpy="0 0 0")
            ET.SubElement(r, "axis", xyz=axis)
            ET.SubElement(r, "limit", lower=repr(-unlimited), upper=repr(unlimited), effort="1", velocity="1")
    # Serial order: a joint element after its parent's (the parsers sort by the tree, but keep it plain).
    return ET.tostring(root, encoding="unicode"), len(found)
